//! RK4 steps of the paper's 2×2 BOMAC loop inside a sweep, per step and per
//! case: one case at a time (`sweep::run_case`, the scalar path) against a
//! lane group (`lanes::run_group_at`, the SIMD path) of each kernel build the
//! CPU runs (baseline SSE2, AVX2, AVX-512) at each lane width, 4 and 8 (a
//! sweep runs the widest build at its own width: AVX-512 at 8, the others at
//! 4), all on one thread with the sweep's indices accumulated. Throughput is
//! in steps·cases, so 1e3 / (Melem/s) is ns per RK4 step per case.

use bomac::simulate::{Hold, RunOptions};
use bomac::sweep::lanes::{self, Work, WIDTHS};
use bomac::sweep::{run_case, ErrorSignal, IndexOptions, IndexPlan};
use bomac::testing::turbofan;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

fn bench_lanes(c: &mut Criterion) {
    let dt = 1e-3;
    let r = turbofan::mission(dt, 5.0);
    let steps = (r.len() / 2 - 1) as u64;
    let opts = RunOptions::new(dt, Hold::Linear);
    let index = IndexOptions::new(&[10065.0, 12832.0], ErrorSignal::Command);
    let plan = IndexPlan::new(&index, &r, 2, dt).expect("the mission is a command");
    let widest = WIDTHS[WIDTHS.len() - 1];
    let cases: Vec<_> = (0..widest)
        .map(|_| turbofan::closed_loop().expect("paper case builds"))
        .collect();
    let mut g = c.benchmark_group("sweep_step_per_case_paper_2x2");
    g.sample_size(20);
    g.throughput(Throughput::Elements(steps));
    g.bench_function("scalar_one_case", |b| {
        b.iter(|| run_case(&cases[0], &[0.0, 0.0], black_box(&r), &opts, &plan))
    });
    for width in WIDTHS {
        let (key, group) = match &lanes::plan(&cases[..width], width)[..] {
            [Work::Lanes(key, group)] => (*key, group.clone()),
            other => panic!("the paper's cases should form one lane group, got {other:?}"),
        };
        g.throughput(Throughput::Elements(steps * width as u64));
        // Each build of the lane kernel this CPU runs (the sweep uses the widest).
        for isa in lanes::Isa::ALL.into_iter().filter(|i| i.available()) {
            g.bench_function(format!("lanes_{width}_cases_{isa:?}"), |b| {
                b.iter(|| {
                    lanes::run_group_at(
                        isa,
                        width,
                        &cases,
                        key,
                        &group,
                        &[0.0, 0.0],
                        black_box(&r),
                        &opts,
                        &plan,
                    )
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench_lanes);
criterion_main!(benches);
