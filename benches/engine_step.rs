//! One RK4 step (four `derivative` calls) of the nonlinear engine through the
//! `PlantModel` interface, at 1 ms, along a slow open-loop fuel and nozzle
//! sweep around sea-level full thrust; prints the Newton statistics.
//!
//!     cargo bench --bench engine_step

use bomac::engine::{EngineParams, EnginePlant, FlightCondition, Health};
use bomac::plant::PlantModel;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

/// A fixed-step RK4 step on a 2-state plant (the crate's loop does the same).
fn rk4_step(plant: &mut EnginePlant, x: &mut [f64; 2], u: &[f64; 2], dt: f64) {
    let (mut k1, mut k2, mut k3, mut k4) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
    plant.derivative(0.0, x, u, &mut k1);
    let xa = [x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1]];
    plant.derivative(0.0, &xa, u, &mut k2);
    let xb = [x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1]];
    plant.derivative(0.0, &xb, u, &mut k3);
    let xc = [x[0] + dt * k3[0], x[1] + dt * k3[1]];
    plant.derivative(0.0, &xc, u, &mut k4);
    for i in 0..2 {
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// The input at step k: fuel swept between full thrust and −30 %, A₈ ±5 %,
/// with a 20 s period, so every step moves the operating point.
fn input(k: u64) -> [f64; 2] {
    let phase = (k % 20_000) as f64 / 20_000.0 * std::f64::consts::TAU;
    [-0.15 * (1.0 - phase.cos()), 0.05 * phase.sin()]
}

fn bench_engine_step(c: &mut Criterion) {
    let mut plant = EnginePlant::new(
        EngineParams::calibrated(),
        FlightCondition::SLS,
        Health::default(),
    )
    .expect("the calibrated engine trims at SLC");
    let mut x = [0.0; 2];
    let mut k = 0u64;
    c.bench_function("engine_rk4_step_1ms", |b| {
        b.iter(|| {
            let u = input(k);
            rk4_step(&mut plant, &mut x, &u, black_box(1e-3));
            k += 1;
            black_box(&x);
        })
    });
    if let Some(reason) = plant.take_failure() {
        panic!("the sweep left the engine's range: {reason}");
    }
    println!(
        "engine: {} derivative evaluations, {:.3} Newton iterations per evaluation, {} Jacobian refreshes, x = {x:?}",
        plant.evaluations,
        plant.iterations as f64 / plant.evaluations as f64,
        plant.solver.newton.refreshes
    );
}

criterion_group!(benches, bench_engine_step);
criterion_main!(benches);
