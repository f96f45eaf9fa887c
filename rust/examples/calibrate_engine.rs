//! Re-derives the engine's calibrated constants from the physics: bounded
//! Levenberg–Marquardt on the map shapes from the TASOPT constants, inertias
//! by row projection, then the HP trim term if B₂₁ is still out of bounds.
//! Prints the table ours vs (47) and the constants for `params.rs`.
//!
//!     cargo run --release --example calibrate_engine

use bomac::engine::calibration::*;
use bomac::engine::linearize::{eigenvalues, Mat2};
use bomac::engine::params::EngineParams;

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
            row(
                &format!("A{}{}", i + 1, j + 1),
                a[i][j],
                pa[i][j],
                TARGET_A[i][j],
            );
        }
    }
    for i in 0..2 {
        for j in 0..2 {
            row(
                &format!("B{}{}", i + 1, j + 1),
                b[i][j],
                pb[i][j],
                TARGET_B[i][j],
            );
        }
    }
    let (ours, phys, target) = (eigenvalues(a), eigenvalues(pa), eigenvalues(&TARGET_A));
    for k in 0..2 {
        row(&format!("eig{}", k + 1), ours[k].0, phys[k].0, target[k].0);
    }
}

fn main() {
    let anchor = EngineParams::uncalibrated();
    let cal = match calibrate(&anchor, &fitted_values(&anchor), 500) {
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
