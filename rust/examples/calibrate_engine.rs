//! Re-derives the engine's calibrated constants from the physics: bounded
//! Levenberg–Marquardt on the map shapes, the design cycle and the A₈
//! schedule, from the TASOPT constants and the cycle in `params.rs`, on the
//! (47) errors and the working-line surge margins; inertias by row
//! projection, then the HP trim term if B₂₁ is still out of bounds. Prints
//! the table ours vs (47), the working line at the three conditions, the
//! design point, and the constants for `params.rs`.
//!
//!     cargo run --release --example calibrate_engine          # fit
//!     cargo run --release --example calibrate_engine show     # committed constants

use bomac::engine::calibration::*;
use bomac::engine::cycle::Engine;
use bomac::engine::linearize::{eigenvalues, linearize, Mat2, DEFAULT_DELTA};
use bomac::engine::params::EngineParams;
use bomac::engine::*;

fn row(name: &str, ours: f64, physics: f64, target: f64) {
    let rel = 100.0 * (ours - target) / target.abs();
    println!("{name:<8} {ours:>10.4} {physics:>10.4} {target:>10.4} {rel:>+8.1} %");
}

fn table(a: &Mat2, b: &Mat2, pa: &Mat2, pb: &Mat2) {
    println!(
        "{:<8} {:>10} {:>10} {:>10} {:>9}",
        "entry", "ours", "no trim", "(47)", "error"
    );
    for i in 0..2 {
        for j in 0..2 {
            let name = format!("A{}{}", i + 1, j + 1);
            row(&name, a[i][j], pa[i][j], TARGET_A[i][j]);
        }
    }
    for i in 0..2 {
        for j in 0..2 {
            let name = format!("B{}{}", i + 1, j + 1);
            row(&name, b[i][j], pb[i][j], TARGET_B[i][j]);
        }
    }
    let (ours, phys, target) = (eigenvalues(a), eigenvalues(pa), eigenvalues(&TARGET_A));
    for k in 0..2 {
        row(&format!("eig{}", k + 1), ours[k].0, phys[k].0, target[k].0);
    }
}

/// The working line at the three conditions, with B₁₂ = ∂(dN_f/dt)/∂A₈ and
/// the steady ∂W_f/∂A₈ at fixed N_f (both must keep their sign).
fn working_lines(params: &EngineParams) {
    let e = Engine::new(params.clone()).expect("design closes");
    for cond in study_conditions() {
        println!(
            "Ma {} / {} m:\n  N_f %  A8/A8d   N_c %  fan SM  HPC SM     T4    W_f  thrust    B12  dWf/dA8",
            cond.mach, cond.altitude
        );
        for &f in &WORKING_LINE_SPEEDS {
            match trim_on_schedule(&e, cond, Health::default(), f) {
                Ok(t) => {
                    let r = t.op.a8 / e.design.a8;
                    let plant = EnginePlant::at_trim(e.clone(), t);
                    let b12 = linearize(&plant, DEFAULT_DELTA).map_or(f64::NAN, |(_, b)| b[0][1]);
                    let n = TrimTarget::FanSpeed(t.op.n_fan);
                    let h = 0.01;
                    let wf = |r: f64| {
                        trim(&e, cond, Health::default(), n, r).map_or(f64::NAN, |x| x.op.fuel)
                    };
                    let dwf = (wf(r + h) - wf(r - h)) / (2.0 * h) / params.design.fuel_flow;
                    println!(
                        "  {:>5.1} {:>7.3} {:>7.1} {:>7.1} {:>7.1} {:>6.0} {:>6.3} {:>7.2} {:>6.3} {:>8.3}",
                        100.0 * f,
                        r,
                        100.0 * t.op.n_core / params.design.n_core_rpm,
                        t.path.fan.surge_margin,
                        t.path.hpc.surge_margin,
                        t.path.t4,
                        t.op.fuel,
                        t.path.thrust / 1e3,
                        b12,
                        dwf
                    );
                }
                Err(err) => println!("  {:>5.1} {err}", 100.0 * f),
            }
        }
    }
}

/// Design point: BPR, OPR, thrust, SFC (the class statement of docs/engine.md).
fn design_point(params: &EngineParams) {
    let e = Engine::new(params.clone()).expect("design closes");
    let d = &e.design.point;
    // lb/(lbf h) per kg/(N s): 3600 s/h · 9.80665 N/kgf.
    let sfc = params.design.fuel_flow / d.thrust * 3600.0 * 9.806_65;
    println!(
        "design: BPR {:.3}  OPR {:.1}  W2 {:.1} kg/s  thrust {:.1} kN  SFC {:.3} lb/(lbf h)  T3 {:.0} T4 {:.0} K  A8d {:.4} m²  fan PR {:.3} HPC PR {:.3}",
        d.w13 / d.w25,
        params.design.fan_pr * params.design.hpc_pr,
        d.w2,
        d.thrust / 1e3,
        sfc,
        d.t3,
        d.t4,
        e.design.a8,
        params.design.fan_pr,
        params.design.hpc_pr
    );
    println!(
        "        fan surge β line {:.3}, HPC surge β line {:.3}",
        e.fan_map.surge_beta(),
        e.hpc_map.surge_beta()
    );
}

fn main() {
    if std::env::args().nth(1).as_deref() == Some("show") {
        let p = EngineParams::calibrated();
        let (a, b) = linearization_at_design(&p).expect("linearises");
        let mut q = p.clone();
        q.hp_fuel_trim = 0.0;
        let (pa, pb) = linearization_at_design(&q).expect("linearises");
        table(&a, &b, &pa, &pb);
        println!("meets the bounds: {}", meets_bounds(&a, &b));
        design_point(&p);
        working_lines(&p);
        return;
    }
    let anchor = EngineParams::uncalibrated();
    let from = match std::env::args().nth(1).as_deref() {
        Some("resume") => fitted_values(&EngineParams::calibrated()),
        _ => fitted_values(&anchor),
    };
    let cal = match calibrate(&anchor, &from, 500) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("calibration failed: {e}");
            std::process::exit(1);
        }
    };
    println!(
        "shape fit: cost {:.4} after {} LM iterations",
        cal.cost, cal.iterations
    );
    table(&cal.a, &cal.b, &cal.physics_a, &cal.physics_b);
    println!("meets the bounds: {}", meets_bounds(&cal.a, &cal.b));
    design_point(&cal.params);
    working_lines(&cal.params);
    println!("\n// constants for rust/src/engine/params.rs (calibrated)");
    for (k, (name, lo, hi)) in FIT_PARAMETERS.iter().enumerate() {
        println!(
            "// {name} = {:.10} (bounds {lo}..{hi})",
            fitted_values(&cal.params)[k]
        );
    }
    println!(
        "pub const CALIBRATED_SHAPE: [f64; {NP}] = {:?};",
        fitted_values(&cal.params)
    );
    println!("pub const CALIBRATED_J_FAN: f64 = {:?};", cal.params.j_fan);
    println!(
        "pub const CALIBRATED_J_CORE: f64 = {:?};",
        cal.params.j_core
    );
    println!(
        "pub const CALIBRATED_HP_FUEL_TRIM: f64 = {:?};",
        cal.params.hp_fuel_trim
    );
}
