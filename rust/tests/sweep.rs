//! Sweeps: on-the-fly indices equal those computed from the recorded run;
//! thread count does not change results.

mod direct;

use bomac::simulate::{Hold, RunOptions};
use bomac::sweep::{
    run_case, run_cases, CaseIndices, ErrorSignal, IndexOptions, IndexPlan, INDEX_COUNT,
    INDEX_NAMES,
};
use bomac::testing::turbofan;

/// `run_case` of the paper's loop over r against the direct computation, every index.
fn assert_equals_direct(r: &[f64], dt: f64, index: &IndexOptions) -> CaseIndices {
    let cl = turbofan::closed_loop().unwrap();
    let opts = RunOptions::new(dt, Hold::Linear);
    let plan = IndexPlan::new(index, r, 2, dt).unwrap();
    let got = run_case(&cl, &[0.0, 0.0], r, &opts, &plan).unwrap();
    assert!(got.diverged.is_none());
    let reference = index.reference.clone().unwrap_or(index.scale.clone());
    let want = direct::of_run(
        &cl,
        &[0.0, 0.0],
        r,
        &opts,
        index.signal == ErrorSignal::Command,
        &index.scale,
        &reference,
        index.steady_window,
        index.tol,
    );
    for ((name, g), w) in got.by_name().iter().zip(&want) {
        for i in 0..2 {
            assert!(
                direct::close(g[i], w[i], 1e-12),
                "{name}[{i}]: sweep {:e}, direct {:e}",
                g[i],
                w[i]
            );
        }
    }
    got
}

#[test]
fn every_index_equals_the_direct_computation_on_steps_ramps_and_holds() {
    let dt = 1e-3;
    let r = direct::command(dt);
    let scale = [10065.0, 12832.0];
    let got = assert_equals_direct(&r, dt, &IndexOptions::new(&scale, ErrorSignal::Command));
    // Every index is at work: both outputs overshoot, and every hold has a
    // steady-state error.
    assert!(got.overshoot_pct.iter().all(|v| *v > 0.0), "{got:?}");
    for (w, f) in got
        .steady_state_error_pct
        .iter()
        .zip(&got.final_steady_state_error_pct)
    {
        assert!(0.0 < *f && f <= w, "{got:?}");
    }
    // Percentages of other reference values, a window longer than a hold,
    // and the errors against the reference model.
    assert_equals_direct(
        &r,
        dt,
        &IndexOptions {
            reference: Some(vec![9000.0, 15000.0]),
            steady_window: 1.2,
            ..IndexOptions::new(&scale, ErrorSignal::Reference)
        },
    );
    // The paper's mission (ramps, no step), and a tolerance above its ramps'
    // changes per step, so that the whole mission is one hold.
    let mission = turbofan::mission(dt, 3.5);
    assert_equals_direct(
        &mission,
        dt,
        &IndexOptions::new(&scale, ErrorSignal::Command),
    );
    assert_equals_direct(
        &mission,
        dt,
        &IndexOptions {
            tol: 1e-3,
            ..IndexOptions::new(&[1.0, 1.0], ErrorSignal::Command)
        },
    );
}

#[test]
fn the_indices_are_the_named_ones_and_those_of_a_command_without_a_hold_are_nan() {
    assert_eq!(INDEX_NAMES.len(), INDEX_COUNT);
    assert_eq!(INDEX_NAMES[4], "max_dynamic_error_pct");
    // A ramp from start to end: no hold, so no steady state, and no overshoot.
    let dt = 1e-3;
    let r: Vec<f64> = (0..=500)
        .flat_map(|k| [1e-3 * k as f64, -5e-4 * k as f64])
        .collect();
    let cl = turbofan::closed_loop().unwrap();
    let plan = IndexPlan::new(
        &IndexOptions::new(&[1.0, 1.0], ErrorSignal::Command),
        &r,
        2,
        dt,
    )
    .unwrap();
    let got = run_case(
        &cl,
        &[0.0, 0.0],
        &r,
        &RunOptions::new(dt, Hold::Linear),
        &plan,
    )
    .unwrap();
    assert!(got.steady_state_error_pct.iter().all(|v| v.is_nan()));
    assert!(got.final_steady_state_error_pct.iter().all(|v| v.is_nan()));
    assert_eq!(got.overshoot_pct, vec![0.0, 0.0]);
    assert!(got.max_dynamic_error_pct.iter().all(|v| *v > 0.0));
}

#[test]
fn a_plan_made_for_another_run_is_refused() {
    let dt = 1e-3;
    let r = direct::command(dt);
    let cl = turbofan::closed_loop().unwrap();
    let index = IndexOptions::new(&[1.0, 1.0], ErrorSignal::Command);
    let plan = IndexPlan::new(&index, &r, 2, dt).unwrap();
    let short = &r[..r.len() - 2];
    for (r, dt, says) in [
        (short, dt, "plan: has samples = 3501"),
        (&r[..], 2e-3, "plan: made for dt = 0.001"),
    ] {
        let err = run_case(
            &cl,
            &[0.0, 0.0],
            r,
            &RunOptions::new(dt, Hold::Linear),
            &plan,
        )
        .unwrap_err()
        .to_string();
        assert!(err.starts_with(says), "{err}");
    }
    // A scale of the wrong length, or a bad reference, is refused by name.
    let cases = vec![cl];
    let opts = RunOptions::new(dt, Hold::Linear);
    let err = |index: &IndexOptions| {
        run_cases(&cases, &[0.0, 0.0], &r, &opts, index, 1)
            .unwrap_err()
            .to_string()
    };
    assert!(err(&IndexOptions::new(&[1.0], ErrorSignal::Command)).starts_with("scale:"));
    assert!(err(&IndexOptions {
        reference: Some(vec![1.0, -1.0]),
        ..index.clone()
    })
    .starts_with("reference:"));
}

#[test]
fn thread_count_does_not_change_results() {
    let dt = 2e-3;
    let r = turbofan::mission(dt, 3.5);
    let cases: Vec<_> = (0..6).map(|_| turbofan::closed_loop().unwrap()).collect();
    let opts = RunOptions::new(dt, Hold::Linear);
    let index = IndexOptions::new(&[1.0, 1.0], ErrorSignal::Command);
    let with = |workers| run_cases(&cases, &[0.0, 0.0], &r, &opts, &index, workers).unwrap();
    assert_eq!(with(1), with(2));
}
