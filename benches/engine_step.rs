//! One RK4 step (four `derivative` calls) of the nonlinear engine through the
//! `PlantModel` interface, at 1 ms, along a slow open-loop fuel and nozzle
//! sweep around sea-level full thrust; prints the Newton statistics.
//!
//! Then the paper's BOMAC flying the engine in the closed loop, without and
//! with limit protection (one `Stepper::step`).
//!
//!     cargo bench --features testing --bench engine_step

use bomac::closed_loop::Stepper;
use bomac::engine::{EngineParams, EnginePlant, FlightCondition, Health};
use bomac::plant::{PlantModel, Protection, Regulator, Schedule, Side};
use bomac::testing::turbofan;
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

/// The engine's default protection in the structure of
/// `bomac.engine.default_protection` (five regulators, two W_f/P₃ schedules;
/// the schedule tables here are round numbers of the same size: this is a
/// timing benchmark).
fn protection() -> Protection {
    use bomac::engine::plant::N_MONITORED;
    let reg = |name: &str, input, output, limit, is_max, gain, side| Regulator {
        name: name.into(),
        input,
        output,
        limit,
        is_max,
        gain,
        side,
    };
    let regs = vec![
        reg("T_4 max", 0, 0, 1800.0, true, 2e-3, Side::Upper),
        reg("HPC SM min", 0, 3, 8.0, false, 0.05, Side::Upper),
        reg("N_c max", 0, 8, 102.0, true, 0.05, Side::Upper),
        reg("FAR min", 0, 6, 0.006, false, 20.0, Side::Lower),
        reg("fan SM min", 1, 2, 8.0, false, 0.03, Side::Lower),
    ];
    let sched = |name: &str, factor: f64, side| Schedule {
        name: name.into(),
        input: 0,
        x_output: 5,
        p_output: Some(4),
        table_x: vec![85.0, 90.0, 95.0, 100.0],
        table_y: vec![
            4.4e-4 * factor,
            4.8e-4 * factor,
            5.1e-4 * factor,
            5.2e-4 * factor,
        ],
        trim: 1.144,
        scale: 1.144,
        side,
    };
    let scheds = vec![
        sched("accel", 1.25, Side::Upper),
        sched("decel", 0.6, Side::Lower),
    ];
    Protection::new(regs, scheds, true, 2, N_MONITORED).unwrap()
}

/// The paper's BOMAC flying the engine, with or without protection: one
/// closed-loop RK4 step (controller, actuator, reference model, engine).
fn bench_closed_loop(c: &mut Criterion) {
    for (name, prot) in [
        ("engine_bomac_step_1ms", None),
        ("engine_bomac_protected_step_1ms", Some(protection())),
    ] {
        let engine = EnginePlant::new(
            EngineParams::calibrated(),
            FlightCondition::SLS,
            Health::default(),
        )
        .expect("the calibrated engine trims at SLC");
        let mut cl = turbofan::bomac_flying(engine).unwrap();
        cl.plant.set_protection(prot).unwrap();
        let mut st = Stepper::new(cl, &[0.0, 0.0]).unwrap();
        let mut k = 0u64;
        c.bench_function(name, |b| {
            b.iter(|| {
                // FTS ↔ a part-power command, 20 s period.
                let phase = (k % 20_000) as f64 / 20_000.0 * std::f64::consts::TAU;
                let frac = 0.5 * (1.0 - phase.cos());
                let r = [-0.2 * frac, -0.15 * frac];
                st.step(black_box(1e-3), [&r, &r, &r]);
                k += 1;
                black_box(&st.y);
            })
        });
        if let Some(reason) = st.take_plant_failure() {
            panic!("{name}: the engine stopped: {reason}");
        }
    }
}

criterion_group!(benches, bench_engine_step, bench_closed_loop);
criterion_main!(benches);
