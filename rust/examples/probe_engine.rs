//! Prints the cost of one gas-path evaluation, Newton statistics of a fuel
//! ramp at three tolerances, the calibrated engine's design point, and
//! trims at the three flight conditions from idle to full thrust.
//!
//!     cargo run --release --example probe_engine [steps]

use bomac::engine::cycle::Engine;
use bomac::engine::params::EngineParams;
use bomac::engine::*;

fn main() {
    if std::env::args().nth(1).as_deref() == Some("steps") {
        // Only the stepping, for `perf stat` (cycles per step do not
        // depend on how loaded the machine is).
        return newton_stats();
    }
    idle_pair();
    linearizations();
    domain_map();
    gas_path_time();
    newton_stats();
    let p = EngineParams::calibrated();
    let e = Engine::new(p.clone()).expect("design closes");
    let d = &e.design.point;
    println!("design: BPR {:.3} W2 {:.2} W25 {:.2} W13 {:.2} W8 {:.2} kg/s  T3 {:.0} T4 {:.0} T45 {:.0} T5 {:.0} T8 {:.0} K", d.w13 / d.w25, d.w2, d.w25, d.w13, d.w8, d.t3, d.t4, d.t45, d.t5, d.t8);
    println!("        P fan {:.2} HPC {:.2} HPT {:.2} LPT {:.2} MW  thrust {:.2} kN  A8 {:.4} m²  PR HPT {:.3} LPT {:.3}  SM fan {:.1} HPC {:.1} %",
        d.power_fan / 1e6, d.power_hpc / 1e6, d.power_hpt / 1e6, d.power_lpt / 1e6, d.thrust / 1e3, e.design.a8, d.pr_hpt, d.pr_lpt, d.fan.surge_margin, d.hpc.surge_margin);
    for (mach, alt) in [(0.0, 0.0), (0.5, 5000.0), (1.0, 10000.0)] {
        let cond = FlightCondition::new(mach, alt).expect("condition");
        for frac in [1.0, 0.8, 0.75, 0.72, 0.7] {
            match trim(&e, cond, Health::default(), TrimTarget::FanSpeed(frac * p.design.n_fan_rpm), 1.0) {
                Ok(t) => println!("M{mach} H{alt}: Nf {:.3} Nc {:.3} Wf {:.4} T4 {:.0} F {:.2} kN SM {:.1}/{:.1} far {:.4} res {:.1e} v {:?}",
                    t.op.n_fan / p.design.n_fan_rpm, t.op.n_core / p.design.n_core_rpm, t.op.fuel, t.path.t4, t.path.thrust / 1e3, t.path.fan.surge_margin, t.path.hpc.surge_margin, t.path.far, t.residual, t.v),
                Err(err) => println!("M{mach} H{alt} {frac}: {err}"),
            }
        }
    }
}

/// Newton statistics along an open-loop fuel ramp at several tolerances.
pub fn newton_stats() {
    use bomac::plant::PlantModel;
    for tol in [1e-8, 1e-9, 1e-10] {
        let mut plant = EnginePlant::new(
            EngineParams::calibrated(),
            FlightCondition::SLS,
            Health::default(),
        )
        .unwrap();
        plant.solver.newton.options.tol = tol;
        let (mut x, dt) = ([0.0f64; 2], 1e-3);
        let mut residual_evals = 0usize;
        let t0 = std::time::Instant::now();
        for k in 0..20000 {
            let t = k as f64 * dt;
            let u = [-0.6 * (t / 5.0).min(1.0), 0.05 * (t).sin()];
            let mut k1 = [0.0; 2];
            let mut k2 = [0.0; 2];
            let mut k3 = [0.0; 2];
            let mut k4 = [0.0; 2];
            plant.derivative(t, &x, &u, &mut k1);
            residual_evals += plant.solver.newton.last_evaluations;
            let xa = [x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1]];
            plant.derivative(t, &xa, &u, &mut k2);
            residual_evals += plant.solver.newton.last_evaluations;
            let xb = [x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1]];
            plant.derivative(t, &xb, &u, &mut k3);
            residual_evals += plant.solver.newton.last_evaluations;
            let xc = [x[0] + dt * k3[0], x[1] + dt * k3[1]];
            plant.derivative(t, &xc, &u, &mut k4);
            residual_evals += plant.solver.newton.last_evaluations;
            for i in 0..2 {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        let per_step = t0.elapsed().as_secs_f64() / 20000.0 * 1e6;
        let failure = plant.take_failure();
        println!("tol {tol:e}: {:.3} iterations and {:.3} residual evaluations per derivative, {} refreshes, {per_step:.2} µs per RK4 step, x {x:?}, failure {:?}",
            plant.iterations as f64 / plant.evaluations as f64, residual_evals as f64 / plant.evaluations as f64, plant.solver.newton.refreshes, failure);
    }
}

/// Time of one gas-path evaluation.
pub fn gas_path_time() {
    use bomac::engine::cycle::{Engine, GasPath, Operating};
    use bomac::engine::gas::Ambient;
    let e = Engine::new(EngineParams::calibrated()).unwrap();
    let amb = Ambient::new(FlightCondition::SLS);
    let mut path = GasPath::default();
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..1_000_000 {
        let s = 1.0 + 1e-7 * (k % 100) as f64;
        let op = Operating {
            n_fan: 10065.0 * s,
            n_core: 12832.0,
            fuel: 1.144,
            a8: e.design.a8,
        };
        e.gas_path(
            &amb,
            &Health::default(),
            &op,
            &[s, 1.0, 1.0, 1.0],
            &mut path,
        );
        acc += path.residual[0];
    }
    println!(
        "gas path: {:.1} ns per evaluation ({acc:e})",
        t0.elapsed().as_secs_f64() * 1e3
    );
}

/// Where `derivative` works: a grid of fuel, nozzle and speed deviations.
pub fn domain_map() {
    use bomac::plant::PlantModel;
    let fresh = EnginePlant::new(
        EngineParams::calibrated(),
        FlightCondition::SLS,
        Health::default(),
    )
    .unwrap();
    for x1 in [-0.3, -0.15, 0.0, 0.05] {
        for x2 in [-0.2, -0.1, 0.0, 0.03] {
            let mut line = format!("x = ({x1:+.2}, {x2:+.2}):");
            for u1 in [-0.7, -0.3, 0.0, 0.2] {
                for u2 in [-0.3, 0.0, 0.3] {
                    let mut dx = [0.0; 2];
                    let mut plant = fresh.clone();
                    plant.solver.newton.options.max_iter = 200;
                    plant.derivative(0.0, &[x1, x2], &[u1, u2], &mut dx);
                    let failure = plant.take_failure();
                    if x1 == -0.3 && x2 == 0.0 && u1 == 0.0 && u2 == 0.0 {
                        println!("{failure:?}");
                    }
                    let mark = match failure {
                        None => "ok".to_string(),
                        Some(r) if r.contains("surge") => "S".to_string(),
                        Some(r) if r.contains("flame") => "F".to_string(),
                        Some(r) if r.contains("converge") => "N".to_string(),
                        Some(_) => "?".to_string(),
                    };
                    line += &format!(" {mark:>2}");
                }
                line += " |";
            }
            println!("{line}");
        }
    }
}

/// (A, B) at design N_f at each condition, against s·(47) with the
/// corrected-parameter factor s = δ₂/√θ₂ of section IV of the paper.
pub fn linearizations() {
    use bomac::engine::gas::{Ambient, P_SL, T_SL};
    use bomac::engine::linearize::{eigenvalues, linearize, DEFAULT_DELTA};
    for (mach, alt) in [(0.0, 0.0), (0.5, 5000.0), (1.0, 10000.0)] {
        let cond = FlightCondition::new(mach, alt).unwrap();
        let plant = EnginePlant::new(EngineParams::calibrated(), cond, Health::default()).unwrap();
        let (a, b) = linearize(&plant, DEFAULT_DELTA).unwrap();
        let amb = Ambient::new(cond);
        let s = (amb.p2 / P_SL) / (amb.t2 / T_SL).sqrt();
        println!(
            "M{mach} H{alt}: s = {s:.3}; A/s = {:.3?}, B/s = {:.3?}, eig {:.3?}",
            a.map(|r| r.map(|v| v / s)),
            b.map(|r| r.map(|v| v / s)),
            eigenvalues(&a)
        );
    }
}

/// Speed pairs held by fuel and nozzle together, up to the paper's idle
/// pair (70 %, 85 %).
pub fn idle_pair() {
    let e = bomac::engine::cycle::Engine::new(EngineParams::calibrated()).unwrap();
    let pairs = [
        (0.0, 0.0, 0.95, 0.97),
        (0.0, 0.0, 0.95, 0.96),
        (0.0, 0.0, 0.9, 0.95),
        (0.0, 0.0, 0.9, 0.91),
        (0.0, 0.0, 0.7, 0.75),
        (0.0, 0.0, 0.7, 0.80),
        (0.0, 0.0, 0.7, 0.85),
        (0.5, 5000.0, 0.7, 0.85),
        (1.0, 10000.0, 0.7, 0.85),
    ];
    for (mach, alt, nf, nc) in pairs {
        let cond = FlightCondition::new(mach, alt).unwrap();
        let target = TrimTarget::Speeds {
            n_fan: nf * 10065.0,
            n_core: nc * 12832.0,
        };
        match trim(&e, cond, Health::default(), target, 1.0) {
            Ok(t) => println!("pair M{mach} ({nf}, {nc}): W_f {:.4} kg/s, A8/A8d {:.3}, T4 {:.0} K, SM {:.1}/{:.1} %, res {:.1e}", t.op.fuel, t.op.a8 / e.design.a8, t.path.t4, t.path.fan.surge_margin, t.path.hpc.surge_margin, t.residual),
            Err(err) => println!("pair M{mach} ({nf}, {nc}): {err}"),
        }
    }
}
