//! Sweeps: on-the-fly indices equal those of the recorded run; thread count
//! does not change results.

use bomac::closed_loop::Stepper;
use bomac::simulate::RunOptions;
use bomac::simulate::{simulate, Hold};
use bomac::sweep::{run_case, run_cases, ErrorSignal};
use bomac::turbofan;

#[test]
fn indices_equal_those_of_the_recorded_trajectory() {
    let dt = 1e-3;
    let r = turbofan::mission(dt, 3.5);
    let cl = turbofan::closed_loop().unwrap();
    let opts = RunOptions::new(dt, Hold::Linear);
    let scale = [10065.0, 12832.0];
    let got = run_case(&cl, &[0.0, 0.0], &r, &opts, &scale, ErrorSignal::Command).unwrap();
    let mut st = Stepper::new(cl, &[0.0, 0.0]).unwrap();
    let rec = simulate(&mut st, &[0.0, 0.0], &r, None, &opts, 1)
        .unwrap()
        .recording;
    for i in 0..2 {
        let e: Vec<f64> = (0..rec.len)
            .map(|k| ((rec.x[2 * k + i] - r[2 * k + i]) * scale[i]).abs())
            .collect();
        let mae = e.iter().sum::<f64>() / e.len() as f64;
        let itae: f64 = (1..rec.len)
            .map(|k| 0.5 * dt * (rec.t[k - 1] * e[k - 1] + rec.t[k] * e[k]))
            .sum();
        approx::assert_relative_eq!(got.mae[i], mae, max_relative = 1e-12);
        approx::assert_relative_eq!(got.itae[i], itae, max_relative = 1e-12);
        // IAE: the rectangle sum Σ|e_k|·dt over every sample, = MAE·(N+1)·dt.
        let iae = mae * e.len() as f64 * dt;
        approx::assert_relative_eq!(got.iae[i], iae, max_relative = 1e-12);
        let max = e.iter().cloned().fold(0.0, f64::max);
        assert_eq!(got.max_abs[i], max);
    }
}

#[test]
fn thread_count_does_not_change_results() {
    let dt = 2e-3;
    let r = turbofan::mission(dt, 3.5);
    let cases: Vec<_> = (0..6).map(|_| turbofan::closed_loop().unwrap()).collect();
    let opts = RunOptions::new(dt, Hold::Linear);
    let scale = [1.0, 1.0];
    let with = |workers| {
        run_cases(
            &cases,
            &[0.0, 0.0],
            &r,
            &opts,
            &scale,
            ErrorSignal::Command,
            workers,
        )
        .unwrap()
    };
    assert_eq!(with(1), with(2));
}
