//! One RK4 step of the paper's 2×2 BOMAC closed loop (target ≤ 200 ns on one
//! core), and the same step forced through the dynamic-size path; one step of
//! synthetic loops of other sizes on both paths; the whole 35 s mission.

use bomac::closed_loop::Stepper;
use bomac::dims::Dynamic;
use bomac::turbofan;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench_step(c: &mut Criterion) {
    let cl = turbofan::closed_loop().expect("paper case builds");
    let r = [-0.1, -0.05];
    let mut group = c.benchmark_group("rk4_step_paper_2x2");
    let mut fixed = Stepper::new(cl.clone(), &[0.0, 0.0]).expect("stepper");
    group.bench_function("fixed_size", |b| {
        b.iter(|| {
            fixed.step(black_box(1e-3), [&r, &r, &r]);
            black_box(&fixed.y);
        })
    });
    let mut dynamic = Stepper::new(cl, &[0.0, 0.0]).expect("stepper");
    let d = Dynamic { n: 2, m: 2, q: 2 };
    group.bench_function("dynamic_size", |b| {
        b.iter(|| {
            dynamic.step_with(d, black_box(1e-3), [&r, &r, &r]);
            black_box(&dynamic.y);
        })
    });
    group.finish();
}

/// One step at other sizes, fixed-size path against the dynamic one.
fn bench_sizes(c: &mut Criterion) {
    let mut group = c.benchmark_group("rk4_step_sizes");
    for (n, m, q) in [(3, 2, 2), (4, 2, 2), (4, 4, 4)] {
        let cl = bomac::synthetic::closed_loop(n, m, q).expect("synthetic loop builds");
        let x0 = vec![0.0; n];
        let r = vec![0.1; q];
        let mut fixed = Stepper::new(cl.clone(), &x0).expect("stepper");
        group.bench_function(format!("{n}x{m}x{q}_fixed"), |b| {
            b.iter(|| {
                fixed.step(black_box(1e-4), [&r, &r, &r]);
                black_box(&fixed.y);
            })
        });
        let mut dynamic = Stepper::new(cl, &x0).expect("stepper");
        let d = Dynamic { n, m, q };
        group.bench_function(format!("{n}x{m}x{q}_dynamic"), |b| {
            b.iter(|| {
                dynamic.step_with(d, black_box(1e-4), [&r, &r, &r]);
                black_box(&dynamic.y);
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_step, bench_sizes, bench_mission);
criterion_main!(benches);

fn bench_mission(c: &mut Criterion) {
    use bomac::simulate::{simulate, Hold, RunOptions};
    use bomac::sweep::{run_case, ErrorSignal, IndexOptions, IndexPlan};
    let cl = turbofan::closed_loop().expect("paper case builds");
    let r = turbofan::mission(1e-3, 35.0);
    let opts = RunOptions::new(1e-3, Hold::Linear);
    let index = IndexOptions::new(&[1.0, 1.0], ErrorSignal::Command);
    let plan = IndexPlan::new(&index, &r, 2, 1e-3).expect("the mission is a command");
    let mut group = c.benchmark_group("mission_35s_1khz");
    group.sample_size(20);
    group.bench_function("indices_only", |b| {
        b.iter(|| run_case(&cl, &[0.0, 0.0], &r, &opts, &plan))
    });
    let mut st = Stepper::new(cl.clone(), &[0.0, 0.0]).expect("stepper");
    group.bench_function("recorded", |b| {
        b.iter(|| simulate(&mut st, &[0.0, 0.0], &r, None, &opts, 1))
    });
    group.finish();
}
