//! The quasi-steady gas path: stations inlet → fan → splitter → HPC →
//! burner → HPT → LPT → core duct ∥ bypass duct → total-pressure mixer →
//! variable-area convergent nozzle, and the residuals Newton drives to zero.
//!
//! Unknowns v (all ≈ 1 at design): fan and HPC normalised pressure rise p,
//! HPT and LPT pressure ratio as ratios to design. Residuals: HPT and LPT
//! flow capacities (each choked, Stodola, or a blend: see `capacity`),
//! mixer total-pressure balance, nozzle flow. Speeds, fuel flow and A₈ are
//! given.

use super::gas::{cp, critical_pressure_ratio, flow_function, Ambient, P_SL, T_SL};
use super::maps::{stodola_capacity, turbine_efficiency, CompressorMap, CompressorPoint};
use super::params::{EngineParams, Health, BURNER_EFFICIENCY, FUEL_LHV, GAMMA_AIR, GAMMA_GAS};
use super::params::{TurbineShape, MECH_EFFICIENCY, R_GAS};
use crate::error::{BomacError, Bound, InvalidKind, Result};
use crate::matrix::check_each_in;

/// Number of gas-path unknowns and residuals.
pub const NV: usize = 4;

/// What drives the gas path: speeds (rpm), fuel flow (kg/s), A₈ (m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Operating {
    pub n_fan: f64,
    pub n_core: f64,
    pub fuel: f64,
    pub a8: f64,
}

/// The stages of the gas path in order, each reading only the unknowns and
/// inputs named and the stages before it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    /// v₀, N_f, ambient, health.
    Fan,
    /// v₁, N_c.
    Hpc,
    /// Burner, HPT and LPT: v₂, v₃, W_f.
    Turbines,
    /// Ducts, mixer, nozzle and shafts: A₈.
    Nozzle,
    /// Nothing changed.
    None,
}

/// Everything a gas-path evaluation reads (the engine aside): where a
/// stored gas path was evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvaluatedAt {
    pub v: [f64; NV],
    pub op: Operating,
    pub amb: Ambient,
    pub health: Health,
}

/// Bit equality (a NaN equals only the same NaN: the evaluation is a
/// function of its inputs' bits).
#[inline]
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

impl EvaluatedAt {
    /// The first stage a gas path evaluated at `self` must recompute to be
    /// the one at `next`: every stage before it read the same bits.
    pub fn first_change(&self, next: &EvaluatedAt) -> Stage {
        let (a, b) = (self, next);
        let same_conditions = a.amb == b.amb && a.health == b.health;
        if !(same_conditions && same(a.op.n_fan, b.op.n_fan) && same(a.v[0], b.v[0])) {
            Stage::Fan
        } else if !(same(a.op.n_core, b.op.n_core) && same(a.v[1], b.v[1])) {
            Stage::Hpc
        } else if !(same(a.op.fuel, b.op.fuel) && same(a.v[2], b.v[2]) && same(a.v[3], b.v[3])) {
            Stage::Turbines
        } else if !same(a.op.a8, b.op.a8) {
            Stage::Nozzle
        } else {
            Stage::None
        }
    }
}

/// Everything one gas-path evaluation computes (SI units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GasPath {
    pub residual: [f64; NV],
    pub fan: CompressorPoint,
    pub hpc: CompressorPoint,
    /// Fan, core, bypass, nozzle mass flows, kg/s.
    pub w2: f64,
    pub w25: f64,
    pub w13: f64,
    pub w8: f64,
    /// Station total temperatures, K, and pressures, Pa.
    pub t13: f64,
    pub t3: f64,
    pub t4: f64,
    pub t45: f64,
    pub t5: f64,
    pub t8: f64,
    pub p13: f64,
    pub p3: f64,
    pub p4: f64,
    pub p45: f64,
    pub p5: f64,
    pub p8: f64,
    pub pr_hpt: f64,
    pub pr_lpt: f64,
    /// Component powers, W (compressor absorbed, turbine delivered).
    pub power_fan: f64,
    pub power_hpc: f64,
    pub power_hpt: f64,
    pub power_lpt: f64,
    /// The calibration's HP trim power term, W (included in surplus_hp).
    pub trim_power_hp: f64,
    /// Net shaft power η_m P_turb − P_comp (+ trim term on HP), W.
    pub surplus_lp: f64,
    pub surplus_hp: f64,
    /// Net thrust, N (set by [`Engine::finish`]).
    pub thrust: f64,
    /// Corrected speeds of fan and HPC as ratios to design.
    pub n_fan_map: f64,
    pub n_hpc_map: f64,
    /// Ratio of specific heats of the mixed nozzle stream.
    pub gamma8: f64,
    /// Fuel–air ratio of the burner.
    pub far: f64,
}

/// Design-point quantities the off-design gas path is scaled by.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DesignScales {
    pub wc_fan: f64,
    pub wc_hpc: f64,
    /// Corrected speeds N/√θ at design, rpm.
    pub nc_fan: f64,
    pub nc_hpc: f64,
    /// Flow capacities W√T/P at the turbine inlets (SI).
    pub phi_hpt: f64,
    pub phi_lpt: f64,
    pub pr_hpt: f64,
    pub pr_lpt: f64,
    /// Turbine N/√T · capacity at design, for the efficiency fall-off.
    pub nm_hpt: f64,
    pub nm_lpt: f64,
    /// Nozzle throat area, m².
    pub a8: f64,
    /// Design nozzle flow, kg/s, scale of the nozzle residual.
    pub w8: f64,
    /// The design-point evaluation itself.
    pub point: GasPath,
}

/// A design-scaled engine: maps and design point, no flight condition.
#[derive(Clone, Debug, PartialEq)]
pub struct Engine {
    pub params: EngineParams,
    pub fan_map: CompressorMap,
    pub hpc_map: CompressorMap,
    pub design: DesignScales,
}

/// Compressor exit temperature ratio at pressure ratio pr, polytropic eff.
#[inline]
fn compressor_temperature_ratio(pr: f64, eff: f64) -> f64 {
    pr.powf((GAMMA_AIR - 1.0) / (GAMMA_AIR * eff))
}

/// Turbine exit temperature ratio at expansion ratio pr, polytropic eff.
#[inline]
fn turbine_temperature_ratio(pr: f64, eff: f64) -> f64 {
    pr.powf(-eff * (GAMMA_GAS - 1.0) / GAMMA_GAS)
}

impl Engine {
    /// Sizes the engine at the design point (sea level static).
    pub fn new(params: EngineParams) -> Result<Self> {
        validate(&params)?;
        let d = &params.design;
        let fan_map = CompressorMap::new(params.fan, d.fan_pr, d.fan_eff);
        let hpc_map = CompressorMap::new(params.hpc, d.hpc_pr, d.hpc_eff);
        let mut engine = Engine {
            fan_map,
            hpc_map,
            design: DesignScales::default(),
            params,
        };
        engine.design = engine.size()?;
        Ok(engine)
    }

    /// The design cycle: fuel and T4 give the core flow, HP work balance the
    /// HPT ratio, the mixer balance the LPT ratio, LP work balance the fan flow.
    fn size(&self) -> Result<DesignScales> {
        let d = &self.params.design;
        let (cpa, cpg) = (cp(GAMMA_AIR), cp(GAMMA_GAS));
        let (t2, p2) = (T_SL, P_SL);
        let t13 = t2 * compressor_temperature_ratio(d.fan_pr, d.fan_eff);
        let p13 = p2 * d.fan_pr;
        let t3 = t13 * compressor_temperature_ratio(d.hpc_pr, d.hpc_eff);
        let p3 = p13 * d.hpc_pr;
        let w25 =
            d.fuel_flow * (BURNER_EFFICIENCY * FUEL_LHV - cpg * d.t4) / (cpg * d.t4 - cpa * t3);
        let w4 = w25 + d.fuel_flow;
        let p4 = p3 * (1.0 - d.burner_dp);
        let power_hpc = w25 * cpa * (t3 - t13);
        let t45 = d.t4 - (power_hpc + d.hp_offtake) / (MECH_EFFICIENCY * w4 * cpg);
        let pr_hpt = (d.t4 / t45).powf(GAMMA_GAS / (d.hpt_eff * (GAMMA_GAS - 1.0)));
        let p45 = p4 / pr_hpt;
        let p5 = p13 * (1.0 - d.bypass_dp) / (1.0 - d.core_duct_dp);
        let pr_lpt = p45 / p5;
        if !(w25 > 0.0 && t45 > 0.0 && pr_lpt > 1.0) {
            return Err(BomacError::invalid(
                "design",
                InvalidKind::Infeasible {
                    what: "the design cycle does not close (core flow, HPT exit temperature or \
                           LPT ratio)"
                        .into(),
                    why: None,
                },
            ));
        }
        let t5 = t45 * turbine_temperature_ratio(pr_lpt, d.lpt_eff);
        let power_lpt = w4 * cpg * (t45 - t5);
        let w2 = MECH_EFFICIENCY * power_lpt / (cpa * (t13 - t2));
        let w13 = w2 - w25;
        if w13 <= 0.0 {
            return Err(BomacError::invalid(
                "design",
                InvalidKind::Infeasible {
                    what: format!("the design cycle needs a negative bypass flow ({w13} kg/s)"),
                    why: None,
                },
            ));
        }
        let w8 = w4 + w13;
        let t8 = (w4 * cpg * t5 + w13 * cpa * t13) / (w4 * cpg + w13 * cpa);
        let p8 = p13 * (1.0 - d.bypass_dp) * (1.0 - d.mixer_dp);
        let gamma8 = mixed_gamma(w4, w13);
        let a8 = w8 * t8.sqrt() / (p8 * flow_function(p8 / P_SL, gamma8));
        let nc_hpc = d.n_core_rpm / (t13 / T_SL).sqrt();
        let scales = DesignScales {
            wc_fan: w2,
            wc_hpc: w25 * (t13 / T_SL).sqrt() / (p13 / P_SL),
            nc_fan: d.n_fan_rpm,
            nc_hpc,
            phi_hpt: w4 * d.t4.sqrt() / p4,
            phi_lpt: w4 * t45.sqrt() / p45,
            pr_hpt,
            pr_lpt,
            nm_hpt: d.n_core_rpm / d.t4.sqrt(),
            nm_lpt: d.n_fan_rpm / t45.sqrt(),
            a8,
            w8,
            point: GasPath::default(),
        };
        Ok(self.with_design_point(scales))
    }

    /// The scales with the off-design gas path evaluated at the design
    /// point (all unknowns 1), which must close by construction.
    fn with_design_point(&self, mut scales: DesignScales) -> DesignScales {
        let d = &self.params.design;
        let design_op = Operating {
            n_fan: d.n_fan_rpm,
            n_core: d.n_core_rpm,
            fuel: d.fuel_flow,
            a8: scales.a8,
        };
        let amb = Ambient::new(super::gas::FlightCondition::SLS);
        let engine = Engine {
            design: scales,
            ..self.clone()
        };
        engine.gas_path(
            &amb,
            &Health::default(),
            &design_op,
            &[1.0; NV],
            &mut scales.point,
        );
        engine.finish(&amb, &design_op, &mut scales.point);
        scales
    }

    /// Evaluates the gas path at unknowns `v`; residuals go to `out.residual`.
    /// Returns false where the unknowns leave the physical domain.
    pub fn gas_path(
        &self,
        amb: &Ambient,
        health: &Health,
        op: &Operating,
        v: &[f64; NV],
        out: &mut GasPath,
    ) -> bool {
        self.gas_path_from(Stage::Fan, amb, health, op, v, out)
    }

    /// The gas path from stage `from` on, with the earlier stages' results
    /// already in `out` from an evaluation whose inputs to them were the
    /// same (see [`EvaluatedAt::first_change`]): the same bits as
    /// [`Engine::gas_path`], for a fraction of the cost when only a late
    /// unknown or input moved (Jacobian and sensitivity columns).
    pub fn gas_path_from(
        &self,
        from: Stage,
        amb: &Ambient,
        health: &Health,
        op: &Operating,
        v: &[f64; NV],
        out: &mut GasPath,
    ) -> bool {
        // A kept compressor point reads as a fresh one: surge margin 0.
        if from <= Stage::Fan {
            self.fan(amb, health, op, v, out);
        } else {
            out.fan.surge_margin = 0.0;
        }
        if from <= Stage::Hpc {
            self.hpc(health, op, v, out);
        } else {
            out.hpc.surge_margin = 0.0;
        }
        if from <= Stage::Turbines {
            self.hot_section(op, v, out);
        }
        if from <= Stage::Nozzle {
            self.mixer_and_nozzle(amb, op, out);
            self.shafts(amb, op, out);
        }
        domain_violation(out).is_none()
    }

    /// Fan (one map for core and bypass streams).
    fn fan(
        &self,
        amb: &Ambient,
        health: &Health,
        op: &Operating,
        v: &[f64; NV],
        out: &mut GasPath,
    ) {
        let s = &self.design;
        let (theta2, delta2) = (amb.t2 / T_SL, amb.p2 / P_SL);
        let n_fan_map = op.n_fan / theta2.sqrt() / s.nc_fan;
        let mut fan = self.fan_map.point(v[0], n_fan_map);
        fan.eff *= health.fan_eff;
        let w2 = health.fan_flow * fan.m * s.wc_fan * delta2 / theta2.sqrt();
        let t13 = amb.t2 * compressor_temperature_ratio(fan.pr, fan.eff);
        (out.fan, out.n_fan_map) = (fan, n_fan_map);
        (out.w2, out.t13, out.p13) = (w2, t13, amb.p2 * fan.pr);
        out.power_fan = w2 * cp(GAMMA_AIR) * (t13 - amb.t2);
    }

    /// HPC, behind the fan's core stream.
    fn hpc(&self, health: &Health, op: &Operating, v: &[f64; NV], out: &mut GasPath) {
        let s = &self.design;
        let (t13, p13) = (out.t13, out.p13);
        let theta25 = t13 / T_SL;
        let n_hpc_map = op.n_core / theta25.sqrt() / s.nc_hpc;
        let mut hpc = self.hpc_map.point(v[1], n_hpc_map);
        hpc.eff *= health.hpc_eff;
        let w25 = health.hpc_flow * hpc.m * s.wc_hpc * (p13 / P_SL) / theta25.sqrt();
        let t3 = t13 * compressor_temperature_ratio(hpc.pr, hpc.eff);
        (out.hpc, out.n_hpc_map) = (hpc, n_hpc_map);
        (out.w25, out.t3, out.p3) = (w25, t3, p13 * hpc.pr);
        out.power_hpc = w25 * cp(GAMMA_AIR) * (t3 - t13);
    }

    /// Burner (fuel flow is the input, T4 follows from the energy balance),
    /// HPT and LPT with their flow-capacity residuals.
    fn hot_section(&self, op: &Operating, v: &[f64; NV], out: &mut GasPath) {
        let d = &self.params.design;
        let s = &self.design;
        let (cpa, cpg) = (cp(GAMMA_AIR), cp(GAMMA_GAS));
        let w4 = out.w25 + op.fuel;
        let t4 = (out.w25 * cpa * out.t3 + BURNER_EFFICIENCY * op.fuel * FUEL_LHV) / (w4 * cpg);
        let p4 = out.p3 * (1.0 - d.burner_dp);
        let pr_hpt = v[2] * s.pr_hpt;
        let nm_hpt = op.n_core / t4.sqrt() / s.nm_hpt;
        let eff_hpt = turbine_efficiency(&self.params.hpt, d.hpt_eff, v[2], nm_hpt);
        let t45 = t4 * turbine_temperature_ratio(pr_hpt, eff_hpt);
        let p45 = p4 / pr_hpt;
        let pr_lpt = v[3] * s.pr_lpt;
        let phi_lpt = w4 * t45.sqrt() / p45;
        let nm_lpt = op.n_fan / t45.sqrt() / s.nm_lpt * (phi_lpt / s.phi_lpt);
        let eff_lpt = turbine_efficiency(&self.params.lpt, d.lpt_eff, v[3], nm_lpt);
        let t5 = t45 * turbine_temperature_ratio(pr_lpt, eff_lpt);
        out.residual[0] =
            w4 * t4.sqrt() / p4 / (s.phi_hpt * capacity(&self.params.hpt, pr_hpt, s.pr_hpt)) - 1.0;
        out.residual[1] =
            phi_lpt / (s.phi_lpt * capacity(&self.params.lpt, pr_lpt, s.pr_lpt)) - 1.0;
        (out.t4, out.t45, out.t5, out.p4, out.p45, out.p5) = (t4, t45, t5, p4, p45, p45 / pr_lpt);
        (out.pr_hpt, out.pr_lpt) = (pr_hpt, pr_lpt);
        out.power_hpt = w4 * cpg * (t4 - t45);
        out.power_lpt = w4 * cpg * (t45 - t5);
        out.far = op.fuel / out.w25;
    }

    /// Core and bypass ducts, total-pressure mixer and A8 nozzle, with the
    /// mixer balance and nozzle flow residuals.
    fn mixer_and_nozzle(&self, amb: &Ambient, op: &Operating, out: &mut GasPath) {
        let d = &self.params.design;
        let (cpa, cpg) = (cp(GAMMA_AIR), cp(GAMMA_GAS));
        let w4 = out.w25 + op.fuel;
        let w13 = out.w2 - out.w25;
        let p6 = out.p5 * (1.0 - d.core_duct_dp);
        let p16 = out.p13 * (1.0 - d.bypass_dp);
        let w8 = w4 + w13;
        let t8 = (w4 * cpg * out.t5 + w13 * cpa * out.t13) / (w4 * cpg + w13 * cpa);
        let p8 = (w4 * p6 + w13 * p16) / w8 * (1.0 - d.mixer_dp);
        let gamma8 = mixed_gamma(w4, w13);
        let w8_nozzle = op.a8 * p8 / t8.sqrt() * flow_function(p8 / amb.p_static, gamma8);
        out.residual[2] = p6 / p16 - 1.0;
        out.residual[3] = (w8 - w8_nozzle) / self.design.w8;
        (out.w13, out.w8, out.t8, out.p8, out.gamma8) = (w13, w8, t8, p8, gamma8);
    }

    /// Net shaft powers, with the calibration's HP trim term.
    fn shafts(&self, amb: &Ambient, op: &Operating, out: &mut GasPath) {
        let d = &self.params.design;
        let (theta2, delta2) = (amb.t2 / T_SL, amb.p2 / P_SL);
        out.surplus_lp = MECH_EFFICIENCY * out.power_lpt - out.power_fan;
        let corrected_fuel = op.fuel / (delta2 * theta2.sqrt()) / d.fuel_flow;
        out.trim_power_hp = self.params.hp_fuel_trim * out.power_hpt * (corrected_fuel - 1.0);
        out.surplus_hp =
            MECH_EFFICIENCY * out.power_hpt - out.power_hpc - d.hp_offtake + out.trim_power_hp;
    }
}

impl Engine {
    /// Completes a converged gas path with what Newton does not need:
    /// surge margins and thrust.
    pub fn finish(&self, amb: &Ambient, op: &Operating, out: &mut GasPath) {
        self.surge_margins(out);
        out.thrust = net_thrust(amb, out.w2, out.w8, out.t8, out.p8, op.a8, out.gamma8);
    }

    /// Whether both compressors are certainly clear of surge (margins ≥ 0),
    /// mostly without computing the margins: see
    /// [`CompressorMap::clear_of_surge`].
    pub fn clear_of_surge(&self, out: &GasPath) -> bool {
        self.fan_map.clear_of_surge(&out.fan, out.n_fan_map)
            && self.hpc_map.clear_of_surge(&out.hpc, out.n_hpc_map)
    }

    /// Surge margins only (thrust waits for `monitored`).
    pub fn surge_margins(&self, out: &mut GasPath) {
        out.fan.surge_margin = self.fan_map.surge_margin_at(&out.fan, out.n_fan_map);
        out.hpc.surge_margin = self.hpc_map.surge_margin_at(&out.hpc, out.n_hpc_map);
    }
}

/// Rejects parameters the maps or the cycle cannot use.
fn validate(p: &EngineParams) -> Result<()> {
    let d = &p.design;
    let positive = [
        ("design.n_fan_rpm", d.n_fan_rpm),
        ("design.n_core_rpm", d.n_core_rpm),
        ("design.fuel_flow", d.fuel_flow),
        ("design.t4", d.t4),
        ("j_fan", p.j_fan),
        ("j_core", p.j_core),
        ("fan.k", p.fan.k),
        ("hpc.k", p.hpc.k),
        ("fan.b", p.fan.b),
        ("hpc.b", p.hpc.b),
    ];
    for (name, value) in positive {
        if !(value.is_finite() && value > 0.0) {
            return Err(BomacError::invalid(
                name,
                InvalidKind::NotPositive { got: value },
            ));
        }
    }
    for (name, value) in [("design.fan_pr", d.fan_pr), ("design.hpc_pr", d.hpc_pr)] {
        if !value.is_finite() {
            return Err(BomacError::invalid(
                name,
                InvalidKind::NotFinite { got: Some(value) },
            ));
        }
        if value <= 1.0 {
            return Err(BomacError::invalid(
                name,
                InvalidKind::OutOfRange {
                    low: Bound::Open(1.0),
                    high: Bound::Unbounded,
                    got: value,
                    unit: None,
                    what: None,
                },
            ));
        }
    }
    let fractions = [
        ("design.fan_eff", d.fan_eff),
        ("design.hpc_eff", d.hpc_eff),
        ("design.hpt_eff", d.hpt_eff),
        ("design.lpt_eff", d.lpt_eff),
    ];
    check_each_in(&fractions, 0.0, 1.0)?;
    for (name, value) in [
        ("fan.design_beta", p.fan.design_beta),
        ("hpc.design_beta", p.hpc.design_beta),
    ] {
        if !value.is_finite() {
            return Err(BomacError::invalid(
                name,
                InvalidKind::NotFinite { got: Some(value) },
            ));
        }
        if value >= 1.0 {
            // Below 1: the choke asymptote.
            return Err(BomacError::invalid(
                name,
                InvalidKind::OutOfRange {
                    low: Bound::Unbounded,
                    high: Bound::Open(1.0),
                    got: value,
                    unit: None,
                    what: None,
                },
            ));
        }
    }
    Ok(())
}

/// What makes a gas path unphysical (None when it is physical): the
/// Newton domain, also reported in failure messages.
pub fn domain_violation(p: &GasPath) -> Option<&'static str> {
    // NaN fails every `above`, so a NaN station is a violation too.
    let above = |x: f64, limit: f64| x > limit;
    if !above(p.fan.pr, 1.0) {
        Some("fan pressure ratio at or below 1")
    } else if !above(p.hpc.pr, 1.0) {
        Some("HPC pressure ratio at or below 1")
    } else if !(above(p.pr_hpt, 1.0) && above(p.pr_lpt, 1.0)) {
        Some("turbine expansion ratio at or below 1")
    } else if !above(p.w25, 0.0) {
        Some("no core flow")
    } else if !above(p.w13, 0.0) {
        Some("bypass flow reversed (core flow exceeds fan flow)")
    } else if !p.residual.iter().all(|r| r.is_finite()) {
        Some("non-finite gas-path residual")
    } else {
        None
    }
}

/// Turbine flow capacity, ratio to design: the Stodola ellipse raised to
/// the turbine's ellipse weight (0 = choked).
#[inline]
fn capacity(shape: &TurbineShape, pr: f64, pr_design: f64) -> f64 {
    // The two ends of the weight skip the pow (x^1 is exactly x).
    if shape.ellipse_weight == 0.0 {
        1.0
    } else if shape.ellipse_weight == 1.0 {
        stodola_capacity(pr, pr_design)
    } else {
        stodola_capacity(pr, pr_design).powf(shape.ellipse_weight)
    }
}

/// Ratio of specific heats of the mixed stream (cp mass-weighted, one R).
#[inline]
fn mixed_gamma(w_gas: f64, w_air: f64) -> f64 {
    let cp_mix = (w_gas * cp(GAMMA_GAS) + w_air * cp(GAMMA_AIR)) / (w_gas + w_air);
    cp_mix / (cp_mix - R_GAS)
}

/// Net thrust of a convergent nozzle: momentum plus pressure thrust when
/// choked, full expansion otherwise, less the ram drag.
fn net_thrust(amb: &Ambient, w2: f64, w8: f64, t8: f64, p8: f64, a8: f64, gamma: f64) -> f64 {
    let pr = p8 / amb.p_static;
    let gross = if pr >= critical_pressure_ratio(gamma) {
        let v_throat = (2.0 * gamma / (gamma + 1.0) * R_GAS * t8).sqrt();
        let p_throat = p8 / critical_pressure_ratio(gamma);
        w8 * v_throat + a8 * (p_throat - amb.p_static)
    } else if pr > 1.0 {
        let cp_mix = gamma * R_GAS / (gamma - 1.0);
        w8 * (2.0 * cp_mix * t8 * (1.0 - pr.powf(-(gamma - 1.0) / gamma))).sqrt()
    } else {
        0.0
    };
    gross - w2 * amb.speed
}
