//! Every constant of the engine model, with its source.
//!
//! Sources are abbreviated as: [paper] the seed paper's section IV and (47);
//! [TASOPT] MIT-LAE/TASOPT.jl `src/engine/turbomachinery/maps.jl` (Drela's
//! tfmap constants); [pyCycle] OpenMDAO/pyCycle `mixedflow_turbofan.py`;
//! [F404-pyCycle] Jhawk414/F404-pyCycle `run_design_od.py`; [ISA] ISO 2533;
//! [MIL-E-5008B] the standard inlet recovery schedule. "ours" marks a value we
//! chose (a GUESS for a dry F404-class mixed-flow turbofan, no public source;
//! the component efficiencies are below F404-pyCycle's to stand in for the
//! turbine cooling flows the model does not have);
//! "calibrated" marks a value written by `examples/calibrate_engine.rs`.

/// Gas constant of air and combustion gas, J/(kg K) [ISA] (ours: the same
/// for the gas, so the mixer needs no composition tracking).
pub const R_GAS: f64 = 287.052_87;
/// Ratio of specific heats of cold air (fan, HPC, bypass) [ISA].
pub const GAMMA_AIR: f64 = 1.4;
/// Ratio of specific heats of hot gas (burner to mixer), a common
/// constant-cp textbook value (ours).
pub const GAMMA_GAS: f64 = 4.0 / 3.0;
/// Lower heating value of the fuel, J/kg (ours: a Jet-A/JP-8 value).
pub const FUEL_LHV: f64 = 43.0e6;
/// Burner efficiency (ours).
pub const BURNER_EFFICIENCY: f64 = 0.99;
/// Mechanical efficiency of both shafts (ours).
pub const MECH_EFFICIENCY: f64 = 0.99;
/// Lean flame-out fuel–air ratio (ours, GUESS: a typical lean blow-out
/// limit of an aero combustor at idle).
pub const FLAMEOUT_FAR: f64 = 0.004;

/// Design point: the paper's full-thrust state at sea level, Mach 0 [paper]
/// and a cycle around it (ours, an F404-class GUESS close to [F404-pyCycle]).
#[derive(Clone, Debug, PartialEq)]
pub struct CycleDesign {
    /// Fan speed at the design point, rpm [paper].
    pub n_fan_rpm: f64,
    /// Core (HP) speed at the design point, rpm [paper].
    pub n_core_rpm: f64,
    /// Fuel flow at the design point, kg/s [paper].
    pub fuel_flow: f64,
    /// Fan pressure ratio (ours, 4.3; [F404-pyCycle] uses 4.1).
    pub fan_pr: f64,
    /// HPC pressure ratio (ours, 6.0; [F404-pyCycle] 6.5), OPR 25.8.
    pub hpc_pr: f64,
    /// Turbine inlet total temperature T4, K (starting value; [F404-pyCycle]
    /// 1722 K; calibrated to 1706 K).
    pub t4: f64,
    /// Fan polytropic efficiency (ours, 0.87: with the lowered turbine
    /// efficiencies it gives the F404's BPR without cooling flows).
    pub fan_eff: f64,
    /// HPC polytropic efficiency (ours, 0.86).
    pub hpc_eff: f64,
    /// HPT polytropic efficiency (ours, 0.88).
    pub hpt_eff: f64,
    /// LPT polytropic efficiency (ours, 0.88).
    pub lpt_eff: f64,
    /// Burner total-pressure loss fraction ([pyCycle] 5.4 %; ours 5 %).
    pub burner_dp: f64,
    /// Bypass-duct total-pressure loss fraction (ours).
    pub bypass_dp: f64,
    /// Core duct (LPT exit to mixer) loss fraction (ours).
    pub core_duct_dp: f64,
    /// Mixer total-pressure loss fraction (ours).
    pub mixer_dp: f64,
    /// HP shaft power offtake, W (ours: none).
    pub hp_offtake: f64,
}

/// The design point used everywhere unless a caller gives another.
pub const DESIGN: CycleDesign = CycleDesign {
    n_fan_rpm: 10065.0,
    n_core_rpm: 12832.0,
    fuel_flow: 1.144,
    fan_pr: 4.3,
    hpc_pr: 6.0,
    t4: 1720.0,
    fan_eff: 0.87,
    hpc_eff: 0.86,
    hpt_eff: 0.88,
    lpt_eff: 0.88,
    burner_dp: 0.05,
    bypass_dp: 0.02,
    core_duct_dp: 0.01,
    mixer_dp: 0.01,
    hp_offtake: 0.0,
};

/// TASOPT analytic compressor map shape (see `maps.rs` for the forms).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompressorShape {
    /// PR–speed exponent of the spine, p_s = N^(a b).
    pub a: f64,
    /// Flow–speed exponent of the spine, m_s = N^b.
    pub b: f64,
    /// Speed-line curvature: choke asymptote at m = N^b + k.
    pub k: f64,
    /// Flow of peak efficiency along the spine.
    pub m_o: f64,
    /// Exponent correction of the efficiency ridge.
    pub da: f64,
    /// Exponent of the off-ridge efficiency loss.
    pub c: f64,
    /// Exponent of the off-peak-flow efficiency loss.
    pub d: f64,
    /// Weight of the off-ridge loss.
    pub cc: f64,
    /// Weight of the off-peak-flow loss.
    pub dd: f64,
    /// Surge margin at the design point, %, which places the surge line: the
    /// β line of the map through the design speed line's point of this
    /// margin (ours; TASOPT has no surge line; the values are typical design
    /// margins of a fan and an HPC, GUESS). See `maps.rs`.
    pub design_surge_margin: f64,
    /// Position of the design point on its speed line, the β line
    /// β = (m − N^b)/k (0: on the spine as in TASOPT; → 1: choke). The
    /// "design R-line" of map scaling (GSPy, T-MATS, pyCycle); calibrated,
    /// kept mid-map (0.3–0.6) for the fan.
    pub design_beta: f64,
}

/// [TASOPT] fan constants; surge margin ours; design β 0.45, mid-map (ours:
/// the fit's start).
pub const FAN_TASOPT: CompressorShape = CompressorShape {
    a: 3.50,
    b: 0.80,
    k: 0.03,
    m_o: 0.75,
    da: -0.50,
    c: 3.0,
    d: 6.0,
    cc: 2.5,
    dd: 15.0,
    design_surge_margin: 20.0,
    design_beta: 0.45,
};

/// [TASOPT] HPC constants ("best match the E3 compressor data"); surge
/// offset ours.
pub const HPC_TASOPT: CompressorShape = CompressorShape {
    a: 1.5,
    b: 5.0,
    k: 0.03,
    m_o: 0.75,
    da: -0.35,
    c: 3.0,
    d: 5.0,
    cc: 10.5,
    dd: 3.0,
    design_surge_margin: 25.0,
    design_beta: 0.0,
};

/// TASOPT turbine efficiency fall-off e = e_D [1 − pcon (1 − π/π_D)² −
/// ncon (1 − N m/(N m)_D)²].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurbineShape {
    pub pcon: f64,
    pub ncon: f64,
    /// Flow capacity = (Stodola ellipse ratio)^ellipse_weight: 0 is a choked
    /// turbine (TASOPT's vertical-line map), 1 the Stodola ellipse (ours: the
    /// blend lets the calibration choose how choked each turbine is).
    pub ellipse_weight: f64,
}

/// HPT: [TASOPT] pcon = ncon = 0.15, choked.
pub const HPT_TASOPT: TurbineShape = TurbineShape {
    pcon: 0.15,
    ncon: 0.15,
    ellipse_weight: 0.0,
};

/// LPT: [TASOPT] pcon = ncon = 0.15, Stodola ellipse [BasicAeroEngines].
pub const LPT_STODOLA: TurbineShape = TurbineShape {
    pcon: 0.15,
    ncon: 0.15,
    ellipse_weight: 1.0,
};

/// Engine health: multipliers of fan and HPC efficiency and flow capacity
/// (1.0 = new engine; health studies use 0.95–0.98).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Health {
    pub fan_eff: f64,
    pub fan_flow: f64,
    pub hpc_eff: f64,
    pub hpc_flow: f64,
}

impl Health {
    /// Each factor must be in (0.5, 1.5] (ours: beyond that the maps are
    /// not an engine any more).
    pub fn validate(&self) -> crate::error::Result<()> {
        let factors = [
            ("health.fan_eff", self.fan_eff),
            ("health.fan_flow", self.fan_flow),
            ("health.hpc_eff", self.hpc_eff),
            ("health.hpc_flow", self.hpc_flow),
        ];
        crate::matrix::check_each_in(&factors, 0.5, 1.5)
    }
}

impl Default for Health {
    fn default() -> Self {
        Health {
            fan_eff: 1.0,
            fan_flow: 1.0,
            hpc_eff: 1.0,
            hpc_flow: 1.0,
        }
    }
}

/// Everything the model needs: cycle, maps, inertias.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineParams {
    pub design: CycleDesign,
    pub fan: CompressorShape,
    pub hpc: CompressorShape,
    pub hpt: TurbineShape,
    pub lpt: TurbineShape,
    /// LP rotor (fan + LPT) polar inertia, kg m² (calibrated).
    pub j_fan: f64,
    /// HP rotor (HPC + HPT) polar inertia, kg m² (calibrated).
    pub j_core: f64,
    /// Trim power term of the HP shaft, the calibration's last resort:
    /// extra HP power hp_fuel_trim · P_HPT · (W_f,corr/W_f,D − 1), with the
    /// corrected fuel flow W_f/(δ₂√θ₂). Zero at the design point; it only
    /// raises ∂(HP power)/∂W_f, which no map shape reaches (see docs/engine.md).
    pub hp_fuel_trim: f64,
    /// A₈/A₈d at the corrected fan speeds [`A8_SCHEDULE_SPEEDS`] (calibrated;
    /// the last knot is the design point and stays 1). See [`a8_schedule`].
    pub a8_schedule: [f64; A8_KNOTS],
}

/// Number of knots of the A₈ schedule.
pub const A8_KNOTS: usize = 4;

/// Corrected fan speeds N_f/√θ₂ (fraction of design) of the A₈ schedule's
/// knots (ours): idle (70 %) to design, one knot per 10 %.
pub const A8_SCHEDULE_SPEEDS: [f64; A8_KNOTS] = [0.7, 0.8, 0.9, 1.0];

/// The engine's working-line nozzle: A₈/A₈d as a function of corrected fan
/// speed N_f/√θ₂ (fraction of design), linear between the knots of
/// `params.a8_schedule` and flat outside them (ours: real variable-nozzle
/// engines open the nozzle at low power to keep the fan away from surge; at
/// and above design corrected speed the nozzle is at its design area, so
/// full thrust at every flight condition is the A₈ = A₈d trim).
pub fn a8_schedule(params: &EngineParams, corrected_fan_fraction: f64) -> f64 {
    let (x, y) = (&A8_SCHEDULE_SPEEDS, &params.a8_schedule);
    if corrected_fan_fraction.is_nan() || corrected_fan_fraction <= x[0] {
        return y[0];
    }
    for k in 1..A8_KNOTS {
        if corrected_fan_fraction <= x[k] {
            let s = (corrected_fan_fraction - x[k - 1]) / (x[k] - x[k - 1]);
            return y[k - 1] + s * (y[k] - y[k - 1]);
        }
    }
    y[A8_KNOTS - 1]
}

impl EngineParams {
    /// The TASOPT shapes with unit inertias: the calibration's starting point.
    pub fn uncalibrated() -> Self {
        EngineParams {
            design: DESIGN,
            fan: FAN_TASOPT,
            hpc: HPC_TASOPT,
            hpt: HPT_TASOPT,
            lpt: LPT_STODOLA,
            j_fan: 1.0,
            j_core: 1.0,
            hp_fuel_trim: 0.0,
            a8_schedule: [1.0; A8_KNOTS],
        }
    }
}

// Calibrated constants: the output of `cargo run --release --example
// calibrate_engine` (bounded, regularised LM from the TASOPT shapes and the
// cycle above, on the (47) errors and the A8-scheduled working-line surge
// margins at three conditions; order of `fitted::FIT_PARAMETERS`: fan b, β,
// a, k, D; HPC b, β, a, k, D; design T4, fan PR, HPC PR; HPT and LPT
// ellipse weights; A8 schedule at 70, 80, 90 % corrected fan speed).
// On a bound, each for a stated reason:
// - fan β 0.6, the top of the mid-map range we allow (0.3–0.6): the fit
//   wants the design nearer choke, where the speed line is steeper and A8
//   moves the LP power balance more (B12), which is what (47) asks for;
// - fan k 0.02, its floor: below it the 100 % line is vertical within 1 %
//   of design flow (the previous fan, k 0.01 and β 0.9, was choked);
// - fan and HPC D 0: the off-peak-flow efficiency weight cannot be
//   negative (an efficiency gain off peak);
// - fan PR 4.3 and HPC PR 6.0 are held (equal bounds): the F404-class cycle
//   (OPR 25.8), not fitted;
// - HPT weight 0: a choked HPT, TASOPT's own vertical-line turbine map.
// B12 ends 41 % below (47): docs/engine.md §4.
pub const CALIBRATED_SHAPE: [f64; 18] = [
    2.0538563499499722,
    0.6,
    2.4595943655163452,
    0.02,
    0.0,
    4.373353501561103,
    0.353178084311726,
    1.377095073764701,
    0.06314487783935734,
    0.0,
    1706.2302394316011,
    4.3,
    6.0,
    0.0,
    0.768233695398106,
    1.0193857024871704,
    1.0352309269238638,
    1.0362602006323365,
];
/// LP rotor inertia by row projection, kg m² (calibrated).
pub const CALIBRATED_J_FAN: f64 = 9.313808753287432;
/// HP rotor inertia by row projection, kg m² (calibrated).
pub const CALIBRATED_J_CORE: f64 = 10.821155602184927;
/// HP trim power term (calibrated, last resort; see `hp_fuel_trim`).
pub const CALIBRATED_HP_FUEL_TRIM: f64 = 0.20515592515045578;
