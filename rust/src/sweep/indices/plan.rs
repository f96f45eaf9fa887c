//! What a sweep's indices need to know of the command before the run: its
//! holds, the end of each hold's steady-state window and the direction each
//! command travelled as it arrived at a hold (docs/theory.md, "Indices"; the
//! definitions of `bomac.metrics.tracking_indices`). The command is shared by
//! every case, so this is found once per sweep, and each sample's update is
//! a few branch-free maxima: the samples fall into spans of one kind each,
//! and a case's accumulator moves to the next span at a known sample.

use super::ErrorSignal;
use crate::error::{BomacError, InvalidKind, Result};
use crate::matrix::check_finite;
use crate::simulate::check_command;

/// Default length of a hold's steady-state window, s (`tracking_indices`'s
/// `steady_window`).
pub const DEFAULT_STEADY_WINDOW: f64 = 1.0;

/// Default tolerance within which consecutive command samples are equal
/// (`tracking_indices`'s `tol`).
pub const DEFAULT_HOLD_TOL: f64 = 1e-12;

/// How a sweep measures each case.
#[derive(Clone, Debug, PartialEq)]
pub struct IndexOptions {
    /// Multiplies the error of each tracked output (its physical unit per
    /// normalised unit): MAE, RMSE, IAE and ITAE are in its units.
    pub scale: Vec<f64>,
    /// The value each output's percentages are of, in the units of `scale`,
    /// finite and > 0; None: the scale itself, so a percentage is
    /// 100·|y − r|.
    pub reference: Option<Vec<f64>>,
    pub signal: ErrorSignal,
    /// The steady-state error of a hold is its largest |error| over its last
    /// `steady_window` s (the whole hold if shorter); finite and > 0.
    pub steady_window: f64,
    /// Consecutive command samples within `tol` (every channel, absolute)
    /// belong to one hold; finite and ≥ 0.
    pub tol: f64,
}

impl IndexOptions {
    /// The defaults of `tracking_indices`: percentages of the scale, a 1 s
    /// window, holds to 1e-12.
    pub fn new(scale: &[f64], signal: ErrorSignal) -> Self {
        IndexOptions {
            scale: scale.to_vec(),
            reference: None,
            signal,
            steady_window: DEFAULT_STEADY_WINDOW,
            tol: DEFAULT_HOLD_TOL,
        }
    }
}

/// A run of consecutive samples that the indices treat alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Span {
    /// One past its last sample.
    pub end: usize,
    /// 1 inside a hold's steady-state window, else 0: the weight of the
    /// sample's |error| in the hold's steady-state maximum.
    pub steady: f64,
    /// Whether the span is the last of its hold (its steady-state window
    /// ends here).
    pub closes_hold: bool,
}

/// The per-sample structure of one command for one set of [`IndexOptions`],
/// made once and shared by every case of a sweep over that command.
#[derive(Clone, Debug, PartialEq)]
pub struct IndexPlan {
    pub(crate) ny: usize,
    pub(crate) q: usize,
    pub(crate) samples: usize,
    pub(crate) dt: f64,
    pub(crate) signal: ErrorSignal,
    pub(crate) scale: Vec<f64>,
    /// 100·|scale|/reference per output: a normalised error as a percentage.
    pub(crate) pct: Vec<f64>,
    /// Whether each output has a command whose direction defines its
    /// overshoot (one output per command); else the overshoot is NaN.
    pub(crate) overshoot_defined: bool,
    pub(crate) holds: usize,
    /// The spans in sample order, covering samples 0..samples.
    pub(crate) spans: Vec<Span>,
    /// Per span and output (row-major, `ny` per span): +1 or −1 where the
    /// span lies in a hold that a change of the output's command ended, in
    /// the direction of that change, else 0.
    pub(crate) dirs: Vec<f64>,
}

impl IndexPlan {
    /// The plan of `opts` over the command r ((N+1)·q values, row-major,
    /// t_k = k·dt), for `opts.scale.len()` tracked outputs.
    pub fn new(opts: &IndexOptions, r: &[f64], q: usize, dt: f64) -> Result<Self> {
        let steps = check_command(r, q)?;
        let ny = opts.scale.len();
        check_finite("scale", &opts.scale)?;
        let pct = percentages(&opts.scale, opts.reference.as_deref())?;
        if !(opts.steady_window.is_finite() && opts.steady_window > 0.0) {
            return Err(BomacError::invalid(
                "steady_window",
                InvalidKind::NotPositive {
                    got: opts.steady_window,
                },
            ));
        }
        if !(opts.tol.is_finite() && opts.tol >= 0.0) {
            return Err(BomacError::invalid(
                "tol",
                InvalidKind::Negative { got: opts.tol },
            ));
        }
        if opts.signal == ErrorSignal::Command && ny != q {
            // Custom: the one rule tying the error signal to the sizes.
            return Err(BomacError::invalid(
                "error",
                InvalidKind::custom(format!(
                    "'command' compares the tracked outputs y with r and needs one output per \
                     command, got {ny} outputs and q = {q} commands"
                )),
            ));
        }
        let samples = steps + 1;
        let overshoot_defined = ny == q;
        let mut plan = IndexPlan {
            ny,
            q,
            samples,
            dt,
            signal: opts.signal,
            scale: opts.scale.clone(),
            pct,
            overshoot_defined,
            holds: 0,
            spans: Vec::new(),
            dirs: Vec::new(),
        };
        let zeros = vec![0.0; ny];
        let mut dir = vec![0.0; ny];
        let mut next = 0; // the first sample no span covers yet
        let mut prev_end = 0; // the last sample of the previous hold (or 0)
        for (i0, i1) in holds(r, q, opts.tol) {
            plan.holds += 1;
            if next < i0 {
                plan.push(i0, 0.0, false, &zeros);
            }
            dir.fill(0.0);
            if i0 > 0 && overshoot_defined {
                last_changes(r, q, prev_end..i0, opts.tol, &mut dir);
            }
            let j0 = window_start(i0, i1, dt, opts.steady_window);
            if i0 < j0 {
                plan.push(j0, 0.0, false, &dir);
            }
            plan.push(i1 + 1, 1.0, true, &dir);
            next = i1 + 1;
            prev_end = i1;
        }
        if next < samples {
            plan.push(samples, 0.0, false, &zeros);
        }
        Ok(plan)
    }

    fn push(&mut self, end: usize, steady: f64, closes_hold: bool, dir: &[f64]) {
        self.spans.push(Span {
            end,
            steady,
            closes_hold,
        });
        self.dirs.extend_from_slice(dir);
    }

    /// Tracked outputs the plan is for.
    pub fn outputs(&self) -> usize {
        self.ny
    }

    /// The directions of span `s`, one per output.
    #[inline(always)]
    pub(crate) fn dirs_of(&self, s: usize) -> &[f64] {
        &self.dirs[s * self.ny..(s + 1) * self.ny]
    }

    /// An error unless the plan was made for a run of `steps` steps of `dt`
    /// with `q` commands and `ny` tracked outputs.
    pub(crate) fn check_run(&self, steps: usize, dt: f64, q: usize, ny: usize) -> Result<()> {
        if (self.samples, self.q, self.ny) != (steps + 1, q, ny) {
            let sizes = |samples, commands, outputs| {
                vec![
                    ("samples", samples),
                    ("commands", commands),
                    ("outputs", outputs),
                ]
            };
            return Err(BomacError::invalid(
                "plan",
                InvalidKind::Mismatch {
                    ours: sizes(self.samples, self.q, self.ny),
                    other: "the run",
                    theirs: sizes(steps + 1, q, ny),
                },
            ));
        }
        if self.dt.to_bits() != dt.to_bits() {
            // Custom: an internal invariant (a plan reused for a run of
            // another step), the one check of a step against a step.
            return Err(BomacError::invalid(
                "plan",
                InvalidKind::custom(format!("made for dt = {}, the run has dt = {dt}", self.dt)),
            ));
        }
        Ok(())
    }
}

/// The holds of r, (first, last) sample, inclusive, in order: the maximal
/// runs of at least two samples over which every channel changes by at most
/// `tol` from one sample to the next (`bomac.metrics.hold_segments`).
pub(crate) fn holds(r: &[f64], q: usize, tol: f64) -> Vec<(usize, usize)> {
    let samples = r.len() / q;
    let (rows, next) = (r.chunks_exact(q), r[q..].chunks_exact(q));
    let mut out = Vec::new();
    let mut start = None;
    for (k, (a, b)) in rows.zip(next).enumerate() {
        let same = a.iter().zip(b).all(|(a, b)| (b - a).abs() <= tol);
        match (same, start) {
            (true, None) => start = Some(k),
            (false, Some(a)) => {
                out.push((a, k));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(a) = start {
        out.push((a, samples - 1));
    }
    out
}

/// The first sample of the steady-state window of the hold i0..=i1 at
/// t_k = k·dt: the first with t ≥ t_{i1} − window, with `_steady`'s slack
/// so that rounding in t loses no sample of a window of whole samples.
fn window_start(i0: usize, i1: usize, dt: f64, window: f64) -> usize {
    let t1 = i1 as f64 * dt;
    let slack = 1e-9 * t1.abs().max(1.0);
    let from = t1 - window - slack;
    let at = |j: usize| j as f64 * dt >= from;
    // Near from/dt, then to the first sample at or after `from` (t is increasing).
    let guess = (from / dt).ceil();
    let mut j = if guess > i0 as f64 {
        (guess as usize).min(i1)
    } else {
        i0
    };
    while j > i0 && at(j - 1) {
        j -= 1;
    }
    while !at(j) {
        j += 1;
    }
    j
}

/// 100·|scale|/reference per output (100 without a reference): what turns a
/// normalised |y − r| into a percentage of the output's reference value.
fn percentages(scale: &[f64], reference: Option<&[f64]>) -> Result<Vec<f64>> {
    Ok(match reference {
        None => vec![100.0; scale.len()],
        Some(reference) => {
            if reference.len() != scale.len() {
                return Err(BomacError::invalid(
                    "reference",
                    InvalidKind::Length {
                        expected: scale.len(),
                        got: reference.len(),
                        each: Some("tracked output"),
                    },
                ));
            }
            if let Some((i, &v)) = reference
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && **v > 0.0))
            {
                return Err(BomacError::invalid(
                    "reference",
                    InvalidKind::NotPositive { got: v }.at(format!("output {i}")),
                ));
            }
            // |scale|/reference first: exactly 1, so exactly 100, where the
            // reference is the scale.
            scale
                .iter()
                .zip(reference)
                .map(|(s, rv)| 100.0 * (s.abs() / rv))
                .collect()
        }
    })
}

/// Per channel, the sign of its last change over the samples `span` (the
/// ramp before a hold, `ramp_ends`), into `dir` (left 0 where none exceeds tol).
fn last_changes(r: &[f64], q: usize, span: std::ops::Range<usize>, tol: f64, dir: &mut [f64]) {
    for (ch, d) in dir.iter_mut().enumerate() {
        for k in span.clone().rev() {
            let change = r[(k + 1) * q + ch] - r[k * q + ch];
            if change.abs() > tol {
                *d = if change > 0.0 { 1.0 } else { -1.0 };
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_are_maximal_runs_of_equal_samples() {
        // 0 0 0 1 2 2 3: holds (0, 2) and (4, 5), as hold_segments' example.
        let r = [0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 3.0];
        assert_eq!(holds(&r, 1, 1e-12), vec![(0, 2), (4, 5)]);
        // A hold needs every channel still.
        let r2 = [0.0, 5.0, 0.0, 5.0, 0.0, 6.0, 0.0, 6.0];
        assert_eq!(holds(&r2, 2, 1e-12), vec![(0, 1), (2, 3)]);
        assert_eq!(holds(&[0.0, 1.0, 2.0], 1, 1e-12), vec![]);
        assert_eq!(holds(&[0.0, 1.0, 2.0], 1, 1.0), vec![(0, 2)]);
    }

    #[test]
    fn spans_cover_every_sample_with_each_hold_window_and_ramp_direction() {
        // ramp_ends' example: holds (0, 1), (3, 4), (6, 7); directions
        // [1, 0] arriving at 3 and [-1, 1] arriving at 6.
        let r = [
            0.0, 5.0, 0.0, 5.0, 1.0, 5.0, 2.0, 5.0, 2.0, 5.0, 1.0, 6.0, 0.0, 7.0, 0.0, 7.0,
        ];
        let plan = IndexPlan::new(
            &IndexOptions {
                steady_window: 0.5,
                ..IndexOptions::new(&[1.0, 1.0], ErrorSignal::Command)
            },
            &r,
            2,
            1.0,
        )
        .unwrap();
        assert_eq!(plan.holds, 3);
        let ends: Vec<_> = plan.spans.iter().map(|s| s.end).collect();
        // [0,1) pre-window, [1,2) window; [2,3) ramp; [3,4) [4,5); [5,6) ramp; [6,7) [7,8).
        assert_eq!(ends, vec![1, 2, 3, 4, 5, 6, 7, 8]);
        let steady: Vec<_> = plan.spans.iter().map(|s| s.steady).collect();
        assert_eq!(steady, vec![0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
        let closes: Vec<_> = plan.spans.iter().map(|s| s.closes_hold).collect();
        assert_eq!(
            closes,
            vec![false, true, false, false, true, false, false, true]
        );
        assert_eq!(plan.dirs_of(0), [0.0, 0.0]);
        assert_eq!(plan.dirs_of(2), [0.0, 0.0]);
        assert_eq!(plan.dirs_of(3), [1.0, 0.0]);
        assert_eq!(plan.dirs_of(4), [1.0, 0.0]);
        assert_eq!(plan.dirs_of(7), [-1.0, 1.0]);
    }

    #[test]
    fn a_window_of_whole_samples_keeps_its_first_sample() {
        // A 1 s window at 1 ms over a 3 s hold: 1001 samples, whatever t's rounding.
        let dt = 1e-3;
        assert_eq!(window_start(0, 3000, dt, 1.0), 2000);
        assert_eq!(window_start(500, 800, dt, 1.0), 500);
        // The first sample at or after t_{i1} − window − slack, as a search of every sample finds.
        for (i0, i1, dt, window) in [
            (3, 40, 0.1, 0.35),
            (0, 7, 0.3, 5.0),
            (10, 10_000, 1e-3, 2.5),
            (123, 4567, 7e-4, 0.999_999_999_5),
        ] {
            let t1 = i1 as f64 * dt;
            let from = t1 - window - 1e-9 * t1.max(1.0);
            let want = (i0..=i1).find(|&j| j as f64 * dt >= from).unwrap();
            assert_eq!(
                window_start(i0, i1, dt, window),
                want,
                "{i0} {i1} {dt} {window}"
            );
        }
    }

    #[test]
    fn bad_options_are_refused_by_name() {
        let r = [0.0, 0.0, 1.0];
        let base = IndexOptions::new(&[1.0], ErrorSignal::Command);
        let err = |o: IndexOptions| IndexPlan::new(&o, &r, 1, 0.1).unwrap_err().to_string();
        assert!(err(IndexOptions {
            reference: Some(vec![0.0]),
            ..base.clone()
        })
        .starts_with("reference:"));
        assert!(err(IndexOptions {
            steady_window: f64::NAN,
            ..base.clone()
        })
        .starts_with("steady_window:"));
        assert!(err(IndexOptions {
            tol: -1.0,
            ..base.clone()
        })
        .starts_with("tol:"));
        assert!(
            err(IndexOptions::new(&[f64::INFINITY], ErrorSignal::Command)).starts_with("scale:")
        );
        assert!(err(IndexOptions::new(&[1.0, 1.0], ErrorSignal::Command)).starts_with("error:"));
    }
}
