//! Limit protection between the controller and the actuator, the way an
//! engine's FADEC does it (docs/theory.md, "Limit protection"): schedules
//! and limit regulators driven by the plant's monitored outputs z, combined
//! by min–max selection into a bound on each actuator command.
//!
//! Every limiter gives a *candidate* for one input j, in the normalised
//! units of u, and is either an upper or a lower bound on the command:
//!
//! - a **regulator** on a monitored output z_i with limit L and gain g:
//!   candidate = u_j ± g·margin, margin = L − z_i for a maximum limit and
//!   z_i − L for a minimum one (+ for an upper bound on u_j, − for a lower).
//!   Referenced to the actuator position u_j, it is an integrating limit
//!   regulator through the slow actuator (2): while it owns the command,
//!   u̇_j ∝ margin, so the limit is held exactly in steady state, and it takes
//!   over without a bump (the candidate is u_j itself at margin 0).
//! - a **schedule**: a bound in physical units, table(z_x)·z_p (z_p = 1 when
//!   no multiplier is given), converted with the input's trim and scale,
//!   e.g. fuel flow ≤ (W_f/P₃)_max(N_c,corr)·P₃.
//!
//! The command is v_j ← max(lo_j, min(hi_j, v_j)) with hi_j the least upper
//! and lo_j the greatest lower candidate: a violated lower bound wins over an
//! upper one (flame-out before over-temperature), as in the min–max
//! selection of engine controls. The candidates are computed once per step
//! from the state at the step's start and held over its RK4 stages: one
//! control frame.

use crate::error::{BomacError, InvalidKind, Result};

/// Which side of the command a limiter bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Upper,
    Lower,
}

/// A limit regulator on monitored output `output` acting on input `input`.
#[derive(Clone, Debug, PartialEq)]
pub struct Regulator {
    pub name: String,
    pub input: usize,
    pub output: usize,
    pub limit: f64,
    /// True: keep z ≤ limit; false: keep z ≥ limit.
    pub is_max: bool,
    /// Normalised input per unit of z margin, > 0.
    pub gain: f64,
    pub side: Side,
}

/// A schedule: input `input` bounded by table(z[x_output])·z[p_output] in
/// physical units, physical = trim + scale·u.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    pub name: String,
    pub input: usize,
    pub x_output: usize,
    pub p_output: Option<usize>,
    /// Breakpoints (increasing) and values; linear between, held beyond.
    pub table_x: Vec<f64>,
    pub table_y: Vec<f64>,
    pub trim: f64,
    pub scale: f64,
    pub side: Side,
}

/// Who owns an input's command: the controller, or limiter k (regulators
/// first, then schedules, in the order given).
pub const CONTROLLER: i32 = -1;

/// The limiters of one plant, and the bounds of the current control frame.
#[derive(Clone, Debug)]
pub struct Protection {
    pub regulators: Vec<Regulator>,
    pub schedules: Vec<Schedule>,
    /// Pseudo-control hedging of the adaptive law (docs/theory.md).
    pub hedge: bool,
    /// Bounds of the current frame per input, and which limiter set each
    /// (`CONTROLLER` where none does).
    pub(crate) lo: Vec<f64>,
    pub(crate) hi: Vec<f64>,
    lo_owner: Vec<i32>,
    hi_owner: Vec<i32>,
    /// Monitored outputs at the frame's start.
    pub(crate) z: Vec<f64>,
}

fn side_name(side: Side) -> &'static str {
    match side {
        Side::Upper => "upper",
        Side::Lower => "lower",
    }
}

/// The table's value at x: linear between breakpoints, held beyond them.
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if x <= xs[0] {
        return ys[0];
    }
    for k in 1..xs.len() {
        if x <= xs[k] {
            let w = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
            return ys[k - 1] + w * (ys[k] - ys[k - 1]);
        }
    }
    ys[ys.len() - 1]
}

impl Protection {
    /// Checks every limiter against the plant's m inputs and nz monitored outputs.
    // long: every rule of a limiter table checked in one pass, in the
    // order docs/engine.md lists them.
    pub fn new(
        regulators: Vec<Regulator>,
        schedules: Vec<Schedule>,
        hedge: bool,
        m: usize,
        nz: usize,
    ) -> Result<Self> {
        // "protection: {limiter}: …"
        let bad = |limiter: &str, kind: InvalidKind| {
            Err(BomacError::invalid("protection", kind.at(limiter)))
        };
        let input = |index| InvalidKind::Index {
            what: "input",
            index,
            count: m,
        };
        let output = |index| InvalidKind::Index {
            what: "monitored output",
            index,
            count: nz,
        };
        for r in &regulators {
            if r.input >= m {
                return bad(&r.name, input(r.input));
            }
            if r.output >= nz {
                return bad(&r.name, output(r.output));
            }
            if !r.limit.is_finite() {
                let kind = InvalidKind::NotFinite { got: Some(r.limit) };
                return bad(&r.name, kind.at("limit"));
            }
            if !(r.gain.is_finite() && r.gain > 0.0) {
                let kind = InvalidKind::NotPositive { got: r.gain };
                return bad(&r.name, kind.at("gain"));
            }
        }
        for s in &schedules {
            if s.input >= m {
                return bad(&s.name, input(s.input));
            }
            for o in std::iter::once(s.x_output).chain(s.p_output) {
                if o >= nz {
                    return bad(&s.name, output(o));
                }
            }
            if s.table_x.is_empty() {
                let kind = InvalidKind::TooFew {
                    min: 1,
                    got: 0,
                    what: "breakpoint",
                };
                return bad(&s.name, kind.at("table_x"));
            }
            if s.table_x.len() != s.table_y.len() {
                let kind = InvalidKind::Length {
                    expected: s.table_x.len(),
                    got: s.table_y.len(),
                    each: Some("breakpoint"),
                };
                return bad(&s.name, kind.at("table_y"));
            }
            for (part, table) in [("table_x", &s.table_x), ("table_y", &s.table_y)] {
                if table.iter().any(|v| !v.is_finite()) {
                    return bad(&s.name, InvalidKind::NotFinite { got: None }.at(part));
                }
            }
            if s.table_x.windows(2).any(|w| w[1] <= w[0]) {
                return bad(&s.name, InvalidKind::NotIncreasing.at("table_x"));
            }
            if !s.trim.is_finite() {
                let kind = InvalidKind::NotFinite { got: Some(s.trim) };
                return bad(&s.name, kind.at("trim"));
            }
            if !(s.scale.is_finite() && s.scale > 0.0) {
                let kind = InvalidKind::NotPositive { got: s.scale };
                return bad(&s.name, kind.at("scale"));
            }
        }
        Ok(Protection {
            regulators,
            schedules,
            hedge,
            lo: vec![f64::NEG_INFINITY; m],
            hi: vec![f64::INFINITY; m],
            lo_owner: vec![CONTROLLER; m],
            hi_owner: vec![CONTROLLER; m],
            z: vec![0.0; nz],
        })
    }

    /// Names of the limiters in owner order (regulators, then schedules).
    pub fn names(&self) -> Vec<String> {
        let regs = self.regulators.iter().map(|r| r.name.clone());
        regs.chain(self.schedules.iter().map(|s| s.name.clone()))
            .collect()
    }

    /// A description of each limiter's side, for messages.
    pub fn sides(&self) -> Vec<&'static str> {
        let regs = self.regulators.iter().map(|r| side_name(r.side));
        regs.chain(self.schedules.iter().map(|s| side_name(s.side)))
            .collect()
    }

    /// The frame's bounds from the monitored outputs in `self.z` and the
    /// actuator position u. A non-finite z leaves that limiter out (the plant
    /// reports its own failure).
    pub(crate) fn update(&mut self, u: &[f64]) {
        self.lo.fill(f64::NEG_INFINITY);
        self.hi.fill(f64::INFINITY);
        self.lo_owner.fill(CONTROLLER);
        self.hi_owner.fill(CONTROLLER);
        let z = &self.z;
        for (k, r) in self.regulators.iter().enumerate() {
            let margin = if r.is_max {
                r.limit - z[r.output]
            } else {
                z[r.output] - r.limit
            };
            let c = match r.side {
                Side::Upper => u[r.input] + r.gain * margin,
                Side::Lower => u[r.input] - r.gain * margin,
            };
            offer(
                &mut self.lo,
                &mut self.hi,
                &mut self.lo_owner,
                &mut self.hi_owner,
                r.input,
                r.side,
                c,
                k as i32,
            );
        }
        let nr = self.regulators.len();
        for (k, s) in self.schedules.iter().enumerate() {
            let mut phys = interpolate(&s.table_x, &s.table_y, z[s.x_output]);
            if let Some(p) = s.p_output {
                phys *= z[p];
            }
            let c = (phys - s.trim) / s.scale;
            offer(
                &mut self.lo,
                &mut self.hi,
                &mut self.lo_owner,
                &mut self.hi_owner,
                s.input,
                s.side,
                c,
                (nr + k) as i32,
            );
        }
    }

    /// The protected command: v_j ← max(lo_j, min(hi_j, v_j)).
    #[inline(always)]
    pub(crate) fn apply(&self, v: &[f64], out: &mut [f64]) {
        for j in 0..out.len() {
            out[j] = v[j].min(self.hi[j]).max(self.lo[j]);
        }
    }

    /// Which limiter owns input j's command v_j in this frame.
    pub(crate) fn owner(&self, j: usize, v: f64) -> i32 {
        let upper = v.min(self.hi[j]);
        if self.lo[j] > upper {
            self.lo_owner[j]
        } else if self.hi[j] < v {
            self.hi_owner[j]
        } else {
            CONTROLLER
        }
    }
}

/// Tightens input j's bound on `side` to candidate c (NaN ignored).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn offer(
    lo: &mut [f64],
    hi: &mut [f64],
    lo_owner: &mut [i32],
    hi_owner: &mut [i32],
    j: usize,
    side: Side,
    c: f64,
    k: i32,
) {
    match side {
        Side::Upper if c < hi[j] => {
            hi[j] = c;
            hi_owner[j] = k;
        }
        Side::Lower if c > lo[j] => {
            lo[j] = c;
            lo_owner[j] = k;
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reg(name: &str, side: Side, is_max: bool, limit: f64) -> Regulator {
        Regulator {
            name: name.into(),
            input: 0,
            output: 0,
            limit,
            is_max,
            gain: 0.5,
            side,
        }
    }

    #[test]
    fn the_controller_is_owner_minus_one_as_python_reads_it() {
        // `SimulationResult.limiter` documents −1 for the controller.
        assert_eq!(CONTROLLER, -1);
    }

    #[test]
    fn interpolation_is_linear_inside_and_held_outside() {
        let (xs, ys) = ([1.0, 2.0, 4.0], [10.0, 20.0, 0.0]);
        assert_eq!(interpolate(&xs, &ys, 0.0), 10.0);
        assert_eq!(interpolate(&xs, &ys, 1.5), 15.0);
        assert_eq!(interpolate(&xs, &ys, 3.0), 10.0);
        assert_eq!(interpolate(&xs, &ys, 9.0), 0.0);
    }

    #[test]
    fn min_max_selection_picks_the_tightest_bound_and_lower_wins_a_conflict() {
        // Two upper regulators on z ≤ 1 and z ≤ 2 at z = 0.5: candidates
        // u + 0.25 and u + 0.75; a lower one on z ≥ 0 gives u − 0.25.
        let regs = vec![
            reg("a", Side::Upper, true, 2.0),
            reg("b", Side::Upper, true, 1.0),
            reg("c", Side::Lower, false, 0.0),
        ];
        let mut p = Protection::new(regs, vec![], false, 1, 1).unwrap();
        p.z[0] = 0.5;
        p.update(&[0.1]);
        assert!((p.hi[0] - 0.35).abs() < 1e-15 && (p.lo[0] + 0.15).abs() < 1e-15);
        let mut out = [0.0];
        p.apply(&[1.0], &mut out);
        assert!((out[0] - 0.35).abs() < 1e-15);
        assert_eq!(p.owner(0, 1.0), 1);
        assert_eq!(p.owner(0, 0.0), CONTROLLER);
        assert_eq!(p.owner(0, -1.0), 2);
        // Past the lower limit (z = −1) the lower candidate exceeds the upper ones.
        p.z[0] = -1.0;
        p.update(&[0.0]);
        p.apply(&[0.0], &mut out);
        assert!((out[0] - 0.5).abs() < 1e-15, "{}", out[0]);
        assert_eq!(p.owner(0, 0.0), 2);
    }

    #[test]
    fn the_tightest_bound_wins_in_any_order_and_a_tie_keeps_the_first() {
        // Tightest first: a later, looser candidate must not replace it.
        let regs = vec![
            reg("tight", Side::Upper, true, 1.0),
            reg("loose", Side::Upper, true, 2.0),
            reg("tie", Side::Upper, true, 1.0),
            reg("lo tight", Side::Lower, false, 0.4),
            reg("lo loose", Side::Lower, false, -1.0),
            reg("lo tie", Side::Lower, false, 0.4),
        ];
        let mut p = Protection::new(regs, vec![], false, 1, 1).unwrap();
        p.z[0] = 0.5;
        p.update(&[0.0]);
        // Upper: 0.5·(1 − 0.5) = 0.25; lower on z ≥ 0.4: −0.5·(0.5 − 0.4).
        assert!((p.hi[0] - 0.25).abs() < 1e-15, "{}", p.hi[0]);
        assert!((p.lo[0] + 0.05).abs() < 1e-15, "{}", p.lo[0]);
        assert_eq!(p.owner(0, 1.0), 0);
        assert_eq!(p.owner(0, -1.0), 3);
    }

    #[test]
    fn a_minimum_limit_measures_its_margin_from_the_limit() {
        // z ≥ 2 at z = 1.5: margin −0.5, the lower candidate u + 0.25.
        let mut p = Protection::new(
            vec![reg("min", Side::Lower, false, 2.0)],
            vec![],
            false,
            1,
            1,
        )
        .unwrap();
        p.z[0] = 1.5;
        p.update(&[0.1]);
        assert!((p.lo[0] - 0.35).abs() < 1e-15, "{}", p.lo[0]);
        assert_eq!(p.sides(), ["lower"]);
    }

    #[test]
    fn a_non_finite_output_leaves_its_limiter_out() {
        let regs = vec![
            reg("up", Side::Upper, true, 1.0),
            reg("down", Side::Lower, false, 0.0),
        ];
        let mut p = Protection::new(regs, vec![], false, 1, 1).unwrap();
        p.z[0] = f64::NAN;
        p.update(&[0.0]);
        assert_eq!((p.hi[0], p.lo[0]), (f64::INFINITY, f64::NEG_INFINITY));
        assert_eq!(p.owner(0, 5.0), CONTROLLER);
    }

    #[test]
    fn a_command_exactly_on_a_bound_stays_the_controllers() {
        let regs = vec![
            reg("up", Side::Upper, true, 1.0),
            reg("down", Side::Lower, false, 0.0),
        ];
        let mut p = Protection::new(regs, vec![], false, 1, 1).unwrap();
        p.z[0] = 0.5;
        p.update(&[0.0]);
        // Bounds 0.25 and −0.25: a command on either is not limited.
        assert_eq!(p.owner(0, 0.25), CONTROLLER);
        assert_eq!(p.owner(0, -0.25), CONTROLLER);
        assert_eq!(p.owner(0, 0.3), 0);
        assert_eq!(p.owner(0, -0.3), 1);
    }

    #[test]
    fn schedules_are_numbered_after_the_regulators() {
        let sched = |name: &str, y: f64| Schedule {
            name: name.into(),
            input: 0,
            x_output: 0,
            p_output: None,
            table_x: vec![0.0],
            table_y: vec![y],
            trim: 0.0,
            scale: 1.0,
            side: Side::Upper,
        };
        let regs = vec![
            reg("r0", Side::Upper, true, 10.0),
            reg("r1", Side::Upper, true, 10.0),
        ];
        // Upper bounds: regulators u + 0.5·9.5; schedules 3 then 2.
        let mut p =
            Protection::new(regs, vec![sched("s0", 3.0), sched("s1", 2.0)], false, 1, 1).unwrap();
        p.z[0] = 0.5;
        p.update(&[0.0]);
        assert_eq!(p.hi[0], 2.0);
        assert_eq!(p.owner(0, 9.0), 3);
        assert_eq!(p.names(), ["r0", "r1", "s0", "s1"]);
        assert_eq!(p.sides(), ["upper"; 4]);
    }

    #[test]
    fn a_schedule_bounds_in_physical_units() {
        let s = Schedule {
            name: "accel".into(),
            input: 0,
            x_output: 0,
            p_output: Some(1),
            table_x: vec![0.0, 1.0],
            table_y: vec![1.0, 3.0],
            trim: 2.0,
            scale: 4.0,
            side: Side::Upper,
        };
        let mut p = Protection::new(vec![], vec![s], true, 1, 2).unwrap();
        p.z.copy_from_slice(&[0.5, 3.0]); // table 2 × 3 = 6 physical → (6 − 2)/4 = 1
        p.update(&[0.0]);
        assert!((p.hi[0] - 1.0).abs() < 1e-15);
        assert_eq!(p.owner(0, 2.0), 0);
    }

    #[test]
    fn bad_limiters_are_refused_with_their_name() {
        let mut r = reg("T4", Side::Upper, true, 1.0);
        r.gain = 0.0;
        let e = Protection::new(vec![r], vec![], false, 1, 1).unwrap_err();
        assert!(e.to_string().contains("T4: gain"), "{e}");
        let mut r = reg("T4", Side::Upper, true, 1.0);
        r.output = 3;
        let e = Protection::new(vec![r], vec![], false, 1, 1).unwrap_err();
        assert!(e.to_string().contains("monitored output 3"), "{e}");
    }
}
