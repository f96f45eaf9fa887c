//! One step of the real-time controller (`HeldController::step`, what
//! `bomac.RealTimeController.step` runs in Rust): the paper's 2×2 BOMAC law,
//! measured x and command r held over one RK4 step of the law's state (target
//! ≤ 150 ns on one core); the same law through the dynamic-size path; and
//! the whole closed-loop step beside it for scale.
//!
//!     cargo bench --features testing --bench realtime_step
//!
//! The per-call latency distribution (p50 … max over 10⁶ calls, pinned) is
//! `cargo bench --features testing --bench realtime_tail`.

use bomac::closed_loop::Stepper;
use bomac::controller::ReferenceModel;
use bomac::controller::{AdaptiveKind, AnyLaw};
use bomac::realtime::HeldController;
use bomac::testing::turbofan;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn paper_controller() -> HeldController<AnyLaw> {
    let (am, bm) = turbofan::reference();
    let law = AnyLaw::Adaptive(turbofan::law(AdaptiveKind::Bomac).expect("paper law"));
    let reference = ReferenceModel::new(&am, &bm).expect("reference model");
    HeldController::new(reference, law, &[0.0, 0.0]).expect("controller")
}

fn bench_realtime(c: &mut Criterion) {
    let mut group = c.benchmark_group("realtime_step_paper_2x2");
    let (x, r) = ([0.01, -0.02], [-0.1, -0.05]);
    let mut v = [0.0; 2];
    let mut ctrl = paper_controller();
    group.bench_function("held_controller", |b| {
        b.iter(|| {
            let ok = ctrl.step(black_box(&x), black_box(&r), 1e-3, 1e6, &mut v);
            black_box((ok.is_ok(), &v));
        })
    });
    let mut ctrl = paper_controller();
    let d = bomac::dims::Dynamic { n: 2, m: 2, q: 2 };
    group.bench_function("held_controller_dynamic_size", |b| {
        b.iter(|| {
            let ok = ctrl.step_with(d, black_box(&x), black_box(&r), 1e-3, 1e6, &mut v);
            black_box((ok.is_ok(), &v));
        })
    });
    let mut st =
        Stepper::new(turbofan::closed_loop().expect("loop"), &[0.0, 0.0]).expect("stepper");
    group.bench_function("closed_loop_checked", |b| {
        b.iter(|| {
            let ok = st.step_checked(black_box(1e-3), [&r, &r, &r], 1e6);
            black_box((ok.is_ok(), &st.y));
        })
    });
    group.finish();
}

criterion_group!(benches, bench_realtime);
criterion_main!(benches);
