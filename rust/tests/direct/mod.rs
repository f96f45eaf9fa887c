//! The sweep's indices computed directly from a recorded run, as
//! `bomac.metrics.tracking_indices` defines them (docs/theory.md, Indices):
//! the holds of r first, then each index over the whole record, one hold at
//! a time. What the sweep's accumulators, which see one sample at a time,
//! are checked against.

#![allow(dead_code)] // each test crate uses part of it

use bomac::closed_loop::{ClosedLoop, Stepper};
use bomac::controller::ControlLaw;
use bomac::plant::PlantModel;
use bomac::simulate::{simulate, RunOptions};
use bomac::sweep::INDEX_COUNT;

/// A command with a step, ramps up and down and holds of both channels
/// (t_k = k·dt, 0 ≤ t ≤ 3.5 s): channel 0 holds 0 to 0.5 s, steps to 0.2,
/// holds, ramps to −0.1 over 1.5–2.5 s and holds; channel 1 ramps to 0.1
/// over 0.5–1 s, holds, steps to −0.05 at 2 s and holds.
pub fn command(dt: f64) -> Vec<f64> {
    let steps = (3.5 / dt).round() as usize;
    let mut r = Vec::with_capacity(2 * (steps + 1));
    for k in 0..=steps {
        let t = k as f64 * dt;
        let r0 = if t < 0.5 {
            0.0
        } else if t <= 1.5 {
            0.2
        } else if t < 2.5 {
            0.2 - 0.3 * (t - 1.5)
        } else {
            -0.1
        };
        let r1 = if t <= 0.5 {
            0.0
        } else if t < 1.0 {
            0.2 * (t - 0.5)
        } else if t < 2.0 {
            0.1
        } else {
            -0.05
        };
        r.push(r0);
        r.push(r1);
    }
    r
}

/// The holds of r (q channels), (first, last) sample inclusive.
fn holds(r: &[f64], q: usize, tol: f64) -> Vec<(usize, usize)> {
    let samples = r.len() / q;
    let still: Vec<bool> = (0..samples - 1)
        .map(|k| (0..q).all(|j| (r[(k + 1) * q + j] - r[k * q + j]).abs() <= tol))
        .collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k < still.len() {
        if still[k] {
            let a = k;
            while k < still.len() && still[k] {
                k += 1;
            }
            out.push((a, k));
        } else {
            k += 1;
        }
    }
    out
}

/// The eight indices per output (in `INDEX_NAMES` order) of the errors
/// y − target of `samples` samples at times t, `ny` outputs, against the
/// command r of q channels: errors times `scale`, percentages of
/// `reference`.
#[allow(clippy::too_many_arguments)]
pub fn indices(
    t: &[f64],
    y: &[f64],
    target: &[f64],
    r: &[f64],
    q: usize,
    scale: &[f64],
    reference: &[f64],
    window: f64,
    tol: f64,
) -> [Vec<f64>; INDEX_COUNT] {
    let ny = scale.len();
    let samples = t.len();
    let dev = |k: usize, i: usize| y[k * ny + i] - target[k * ny + i];
    let segs = holds(r, q, tol);
    let mut out: [Vec<f64>; INDEX_COUNT] = Default::default();
    for i in 0..ny {
        let e: Vec<f64> = (0..samples).map(|k| (dev(k, i) * scale[i]).abs()).collect();
        let pct = |v: f64| 100.0 * v * scale[i].abs() / reference[i];
        let n = samples as f64;
        let dt = (t[samples - 1] - t[0]) / (n - 1.0);
        out[0].push(e.iter().sum::<f64>() / n);
        out[1].push((e.iter().map(|v| v * v).sum::<f64>() / n).sqrt());
        out[2].push(e.iter().sum::<f64>() * dt);
        out[3].push(
            (1..samples)
                .map(|k| 0.5 * (t[k] - t[k - 1]) * (t[k - 1] * e[k - 1] + t[k] * e[k]))
                .sum(),
        );
        let max_dev = (0..samples).map(|k| dev(k, i).abs()).fold(0.0, f64::max);
        out[4].push(pct(max_dev));
        // Overshoot: over each hold a change of r_i ended, the largest
        // excursion past r in the direction of that change.
        let overshoot = if ny == q {
            let mut worst: f64 = 0.0;
            let mut prev_end = 0;
            for &(i0, i1) in &segs {
                if i0 > 0 {
                    let last = (prev_end..i0)
                        .rev()
                        .map(|k| r[(k + 1) * q + i] - r[k * q + i])
                        .find(|c| c.abs() > tol);
                    if let Some(c) = last {
                        let d = c.signum();
                        for k in i0..=i1 {
                            worst = worst.max(d * dev(k, i));
                        }
                    }
                }
                prev_end = i1;
            }
            pct(worst)
        } else {
            f64::NAN
        };
        out[5].push(overshoot);
        // Steady state: per hold, the largest |dev| over its last `window` s.
        let per_hold: Vec<f64> = segs
            .iter()
            .map(|&(i0, i1)| {
                let slack = 1e-9 * t[i1].abs().max(1.0);
                (i0..=i1)
                    .filter(|&k| t[k] >= t[i1] - window - slack)
                    .map(|k| dev(k, i).abs())
                    .fold(0.0, f64::max)
            })
            .collect();
        let (worst, last) = match per_hold.last() {
            Some(&last) => (per_hold.iter().cloned().fold(0.0, f64::max), last),
            None => (f64::NAN, f64::NAN),
        };
        out[6].push(pct(worst));
        out[7].push(pct(last));
    }
    out
}

/// The indices of `cl`'s recorded run over r: y − r (`command`) or y − yₘ.
#[allow(clippy::too_many_arguments)]
pub fn of_run<C: ControlLaw + Clone, P: PlantModel + Clone>(
    cl: &ClosedLoop<C, P>,
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    command: bool,
    scale: &[f64],
    reference: &[f64],
    window: f64,
    tol: f64,
) -> [Vec<f64>; INDEX_COUNT] {
    let q = cl.layout.q;
    let mut st = Stepper::new(cl.clone(), x0).unwrap();
    let out = simulate(&mut st, x0, r, None, opts, 1).unwrap();
    assert!(out.diverged.is_none(), "{:?}", out.diverged);
    let rec = out.recording;
    let target = if command { r } else { &rec.y_m[..] };
    indices(
        &rec.t[..rec.len],
        &rec.y,
        target,
        r,
        q,
        scale,
        reference,
        window,
        tol,
    )
}

/// Whether a and b agree to `rtol` (NaN equals NaN).
pub fn close(a: f64, b: f64, rtol: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= rtol * a.abs().max(b.abs())
}
