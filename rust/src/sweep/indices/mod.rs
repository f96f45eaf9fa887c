//! The tracking indices of one case and what they need of the command: the
//! per-case result ([`CaseIndices`]), the error signal it measures
//! ([`ErrorSignal`]), the command's holds found once per sweep
//! ([`IndexPlan`], in `plan`), and the running sums of the scalar path
//! (`Accumulator`, an observer of `simulate::run`), whose lane twin is
//! `lanes::run`'s `LaneSums`; both finish through `Totals`.
//!
//! The indices are those of a whole run (`bomac.metrics.tracking_indices`,
//! docs/theory.md "Indices"): MAE, RMSE, IAE (the rectangle sum Σ|e_k|·dt),
//! ITAE (trapezoid), in the units of the scale, and in % of each output's
//! reference value the largest |error|, the largest overshoot past the end
//! of a ramp in the ramp's direction, and the steady-state error (the
//! largest |error| over the last `steady_window` s of a hold), worst over
//! the holds and the last hold's.
//!
//! Below both the sweep's dispatcher (`sweep`) and its SIMD lanes (`lanes`):
//! both import from here, and this module imports neither.

mod plan;

pub use plan::{IndexOptions, IndexPlan, DEFAULT_HOLD_TOL, DEFAULT_STEADY_WINDOW};

use crate::controller::ControlLaw;
use crate::error::{BomacError, InvalidKind, Result};
use crate::plant::PlantModel;
use crate::simulate::{Observer, Sample};

/// How many indices a case has per output.
pub const INDEX_COUNT: usize = 8;

/// The names of the indices, in the order of [`CaseIndices::by_name`]: the
/// names `bomac.metrics.tracking_indices` gives them (this list is theirs,
/// exported to Python).
pub const INDEX_NAMES: [&str; INDEX_COUNT] = [
    "MAE",
    "RMSE",
    "IAE",
    "ITAE",
    "max_dynamic_error_pct",
    "overshoot_pct",
    "steady_state_error_pct",
    "final_steady_state_error_pct",
];

/// What the indices measure per output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorSignal {
    /// y − r, the tracked outputs against the command (needs as many
    /// outputs as commands): the indices of the case's recorded run.
    Command,
    /// y − h(xₘ), the outputs against the reference model's (the holds and
    /// ramp directions are still the command's).
    Reference,
}

impl ErrorSignal {
    /// The signals' names, as the sweep's `error=` takes them (exported).
    pub const NAMES: [&'static str; 2] = ["command", "reference"];

    /// The signal named `name`, "command" or "reference" (the sweep's
    /// `error` argument).
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "command" => Ok(ErrorSignal::Command),
            "reference" => Ok(ErrorSignal::Reference),
            other => Err(BomacError::invalid(
                "error",
                InvalidKind::Choice {
                    allowed: &Self::NAMES,
                    got: other.to_string(),
                },
            )),
        }
    }
}

/// Indices of one case, per output: MAE, RMSE, IAE, ITAE in the units of
/// the scale (IAE and ITAE times s and s²), the rest in % of each output's
/// reference value.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseIndices {
    pub mae: Vec<f64>,
    pub rmse: Vec<f64>,
    /// Σ|e_k|·dt over every step's sample (docs/theory.md, Indices).
    pub iae: Vec<f64>,
    pub itae: Vec<f64>,
    /// 100·max |error| over the run.
    pub max_dynamic_error_pct: Vec<f64>,
    /// 100·max(0, d·error) over every hold that a ramp ended, d the ramp's
    /// direction (±1) on the output's command; NaN when the outputs are not
    /// one per command.
    pub overshoot_pct: Vec<f64>,
    /// The worst hold's steady-state error; NaN if the command has no hold.
    pub steady_state_error_pct: Vec<f64>,
    /// The last hold's steady-state error; NaN if the command has no hold.
    pub final_steady_state_error_pct: Vec<f64>,
    /// (step, t) of a divergence; the indices are then NaN.
    pub diverged: Option<(usize, f64)>,
}

impl CaseIndices {
    /// Every index with its name, in [`INDEX_NAMES`] order.
    pub fn by_name(&self) -> [(&'static str, &[f64]); INDEX_COUNT] {
        let values: [&[f64]; INDEX_COUNT] = [
            &self.mae,
            &self.rmse,
            &self.iae,
            &self.itae,
            &self.max_dynamic_error_pct,
            &self.overshoot_pct,
            &self.steady_state_error_pct,
            &self.final_steady_state_error_pct,
        ];
        std::array::from_fn(|i| (INDEX_NAMES[i], values[i]))
    }

    /// The NaN indices of a case that diverged at `step`, time `t`.
    pub(crate) fn diverged(ny: usize, step: usize, t: f64) -> Self {
        let nan = vec![f64::NAN; ny];
        CaseIndices {
            mae: nan.clone(),
            rmse: nan.clone(),
            iae: nan.clone(),
            itae: nan.clone(),
            max_dynamic_error_pct: nan.clone(),
            overshoot_pct: nan.clone(),
            steady_state_error_pct: nan.clone(),
            final_steady_state_error_pct: nan,
            diverged: Some((step, t)),
        }
    }

    /// The indices of a finished run of `count` samples from each output's
    /// totals (the scalar path's and the lanes' alike).
    pub(crate) fn from_totals(
        plan: &IndexPlan,
        count: usize,
        totals: impl Iterator<Item = Totals>,
    ) -> Self {
        let c = count as f64;
        let ny = plan.ny;
        let mut out = CaseIndices {
            mae: Vec::with_capacity(ny),
            rmse: Vec::with_capacity(ny),
            iae: Vec::with_capacity(ny),
            itae: Vec::with_capacity(ny),
            max_dynamic_error_pct: Vec::with_capacity(ny),
            overshoot_pct: Vec::with_capacity(ny),
            steady_state_error_pct: Vec::with_capacity(ny),
            final_steady_state_error_pct: Vec::with_capacity(ny),
            diverged: None,
        };
        for (s, pct) in totals.zip(&plan.pct) {
            let held = |v: f64| if plan.holds > 0 { pct * v } else { f64::NAN };
            out.mae.push(s.sum_abs / c);
            out.rmse.push((s.sum_sq / c).sqrt());
            out.iae.push(s.sum_abs * plan.dt);
            out.itae.push(s.itae);
            out.max_dynamic_error_pct.push(pct * s.max_dev);
            out.overshoot_pct.push(if plan.overshoot_defined {
                pct * s.overshoot
            } else {
                f64::NAN
            });
            out.steady_state_error_pct.push(held(s.steady_worst));
            out.final_steady_state_error_pct.push(held(s.steady_last));
        }
        out
    }
}

/// One output's sums at the end of a run: |e|, e² and the trapezoid of t|e|
/// in the units of the scale; the largest |y − r|, overshoot d·(y − r) and
/// steady-state |y − r| normalised (a percentage once multiplied by the
/// plan's 100·scale/reference).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Totals {
    pub sum_abs: f64,
    pub sum_sq: f64,
    pub itae: f64,
    pub max_dev: f64,
    pub overshoot: f64,
    pub steady_worst: f64,
    pub steady_last: f64,
}

/// One output's running sums on the scalar path.
#[derive(Clone, Copy, Default)]
struct OutputSums {
    done: Totals,
    /// Largest |y − r| so far in the current hold's steady-state window.
    steady: f64,
    /// t|e| at the previous sample, for the trapezoid.
    prev_tae: f64,
}

/// The running sums of every output, and where the run is in the plan's spans.
pub(crate) struct Accumulator<'a> {
    plan: &'a IndexPlan,
    count: usize,
    sums: Vec<OutputSums>,
    /// The current span, the sample that starts the next, and the span's
    /// steady-state weight.
    span: usize,
    span_end: usize,
    steady: f64,
}

impl<'a> Accumulator<'a> {
    pub(crate) fn new(plan: &'a IndexPlan) -> Self {
        let first = plan.spans[0];
        Accumulator {
            plan,
            count: 0,
            sums: vec![OutputSums::default(); plan.ny],
            span: 0,
            span_end: first.end,
            steady: first.steady,
        }
    }

    /// Leaves the current span for the next (at sample `span_end`).
    #[cold]
    #[inline(never)]
    fn next_span(&mut self) {
        self.close_span();
        self.span += 1;
        let s = self.plan.spans[self.span];
        self.span_end = s.end;
        self.steady = s.steady;
    }

    /// The current span ends: the end of a hold records its steady-state error.
    fn close_span(&mut self) {
        if self.plan.spans[self.span].closes_hold {
            for s in &mut self.sums {
                s.done.steady_worst = s.done.steady_worst.max(s.steady);
                s.done.steady_last = s.steady;
                s.steady = 0.0;
            }
        }
    }

    pub(crate) fn finish(mut self) -> CaseIndices {
        self.close_span();
        CaseIndices::from_totals(self.plan, self.count, self.sums.iter().map(|s| s.done))
    }
}

impl<C: ControlLaw, P: PlantModel> Observer<C, P> for Accumulator<'_> {
    const NEEDS_V: bool = false;
    const NEEDS_MONITORED: bool = false;
    fn observe(&mut self, _law: &C, s: &Sample<'_, P>) {
        if s.k == self.span_end {
            self.next_span();
        }
        let plan = self.plan;
        let dt = plan.dt;
        let w = self.steady;
        let dirs = plan.dirs_of(self.span);
        for (i, acc) in self.sums.iter_mut().enumerate() {
            let target = match plan.signal {
                ErrorSignal::Command => s.r[i],
                ErrorSignal::Reference => s.out_m[i],
            };
            let dev = s.out[i] - target;
            let a = dev.abs();
            // |dev|·|scale| is |dev·scale|, bit for bit.
            let e = a * plan.scale[i].abs();
            let t = &mut acc.done;
            t.sum_abs += e;
            t.sum_sq += e * e;
            t.max_dev = t.max_dev.max(a);
            let over = dirs[i] * dev;
            if over > t.overshoot {
                t.overshoot = over;
            }
            acc.steady = acc.steady.max(w * a);
            let tae = s.t * e;
            if s.k > 0 {
                t.itae += 0.5 * dt * (acc.prev_tae + tae);
            }
            acc.prev_tae = tae;
        }
        self.count += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_signals_parse_by_name_and_refuse_others() {
        assert_eq!(ErrorSignal::parse("command"), Ok(ErrorSignal::Command));
        assert_eq!(ErrorSignal::parse("reference"), Ok(ErrorSignal::Reference));
        let err = ErrorSignal::parse("Command").unwrap_err();
        assert_eq!(
            err.to_string(),
            "error: must be 'command' or 'reference', got \"Command\""
        );
    }
}
