//! Prints the calibrated engine's design point and trims at the three
//! flight conditions from idle to full thrust.
//!
//!     cargo run --release --example probe_engine

use bomac::engine::cycle::Engine;
use bomac::engine::params::EngineParams;
use bomac::engine::*;

fn main() {
    let p = EngineParams::calibrated();
    let e = Engine::new(p.clone()).expect("design closes");
    let d = &e.design.point;
    println!("design: BPR {:.3} W2 {:.2} W25 {:.2} W13 {:.2} W8 {:.2} kg/s  T3 {:.0} T4 {:.0} T45 {:.0} T5 {:.0} T8 {:.0} K", d.w13 / d.w25, d.w2, d.w25, d.w13, d.w8, d.t3, d.t4, d.t45, d.t5, d.t8);
    println!("        P fan {:.2} HPC {:.2} HPT {:.2} LPT {:.2} MW  thrust {:.2} kN  A8 {:.4} m²  PR HPT {:.3} LPT {:.3}  SM fan {:.1} HPC {:.1} %",
        d.power_fan / 1e6, d.power_hpc / 1e6, d.power_hpt / 1e6, d.power_lpt / 1e6, d.thrust / 1e3, e.design.a8, d.pr_hpt, d.pr_lpt, d.fan.surge_margin, d.hpc.surge_margin);
    for (mach, alt) in [(0.0, 0.0), (0.5, 5000.0), (1.0, 10000.0)] {
        let cond = FlightCondition::new(mach, alt).expect("condition");
        for frac in [1.0, 0.9, 0.8, 0.7] {
            match trim(&e, cond, Health::default(), TrimTarget::FanSpeed(frac * p.design.n_fan_rpm), 1.0) {
                Ok(t) => println!("M{mach} H{alt}: Nf {:.3} Nc {:.3} Wf {:.4} T4 {:.0} F {:.2} kN SM {:.1}/{:.1} far {:.4} res {:.1e}",
                    t.op.n_fan / p.design.n_fan_rpm, t.op.n_core / p.design.n_core_rpm, t.op.fuel, t.path.t4, t.path.thrust / 1e3, t.path.fan.surge_margin, t.path.hpc.surge_margin, t.path.far, t.residual),
                Err(err) => println!("M{mach} H{alt} {frac}: {err}"),
            }
        }
    }
}
