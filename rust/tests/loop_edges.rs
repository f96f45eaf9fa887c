//! The closed loop and plant at their edges, against exact facts: the time
//! the stepper passes to a time-varying plant (also across an undone step),
//! a plant's own failure reason, the actuator limit flags recomputed from the
//! recorded u and v, an input disturbance without limits, y = C x, tracked
//! outputs that become non-finite, the interrupt's poll period, and the
//! argument checks of limits, noise and the reference model.

use approx::assert_abs_diff_eq;
use bomac::closed_loop::{ClosedLoop, Stepper};
use bomac::controller::{AdaptiveKind, AnyLaw, ReferenceModel, StateSpaceLaw};
use bomac::error::BomacError;
use bomac::plant::{ActuatorParams, Limits, Plant, PlantModel, PlantParams, SensorNoise};
use bomac::simulate::{simulate, Hold, RunOptions};
use bomac::testing::turbofan;
use nalgebra::DMatrix;

/// ẋ = 4t³ whatever x and u (n = m = q = 1); with `fail_above`, NaN and a
/// reason once t passes it.
struct Quartic {
    fail_above: f64,
    failed: bool,
}

impl PlantModel for Quartic {
    fn sizes(&self) -> (usize, usize, usize) {
        (1, 1, 1)
    }
    fn derivative(&mut self, t: f64, _x: &[f64], _u: &[f64], dx: &mut [f64]) {
        if t > self.fail_above {
            self.failed = true;
            dx[0] = f64::NAN;
        } else {
            dx[0] = 4.0 * t * t * t;
        }
    }
    fn outputs(&mut self, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = x[0];
    }
    fn take_failure(&mut self) -> Option<String> {
        std::mem::take(&mut self.failed).then(|| "quartic gave up".to_string())
    }
}

/// v = 0: a static state-space law with a zero gain, sizes (n, m, q).
fn zero_law(n: usize, m: usize, q: usize) -> AnyLaw {
    AnyLaw::StateSpace(
        StateSpaceLaw::new(
            &DMatrix::zeros(0, 0),
            &DMatrix::zeros(0, q + n),
            &DMatrix::zeros(m, 0),
            &DMatrix::zeros(m, q + n),
            n,
            q,
        )
        .unwrap(),
    )
}

fn scalar_reference() -> ReferenceModel {
    ReferenceModel::new(
        &DMatrix::from_element(1, 1, -1.0),
        &DMatrix::from_element(1, 1, 1.0),
    )
    .unwrap()
}

fn quartic_stepper(fail_above: f64) -> Stepper<AnyLaw, Quartic> {
    let plant = Plant::with_dynamics(
        Quartic {
            fail_above,
            failed: false,
        },
        &ActuatorParams::new(DMatrix::from_element(1, 1, -1.0), 1.0),
    )
    .unwrap();
    let cl = ClosedLoop::new(plant, scalar_reference(), zero_law(1, 1, 1)).unwrap();
    Stepper::new(cl, &[0.0]).unwrap()
}

/// RK4 integrates 4t³ exactly (Simpson's rule), so x(1) = 1 when step k is
/// taken from t = k·h; h = 1/8 keeps every time exact in binary.
#[test]
fn the_stepper_passes_each_steps_start_time_to_the_plant() {
    let mut st = quartic_stepper(f64::INFINITY);
    let r = [0.0];
    for _ in 0..8 {
        st.step(0.125, [&r, &r, &r]);
    }
    assert_abs_diff_eq!(st.y[0], 1.0, epsilon = 1e-14);
}

#[test]
fn an_undone_step_leaves_the_time_where_it_was() {
    let mut st = quartic_stepper(f64::INFINITY);
    let r = [0.0];
    for _ in 0..4 {
        st.step_checked(0.125, [&r, &r, &r], 1e6).unwrap();
    }
    // x(0.5) = 1/16 trips a bound of 0.01 at once: the step is undone
    let err = st.step_checked(0.125, [&r, &r, &r], 0.01).unwrap_err();
    assert!(
        err.starts_with("|state| = ") && err.ends_with("exceeded the divergence bound 1.000e-2"),
        "{err}"
    );
    assert_abs_diff_eq!(st.y[0], 0.0625, epsilon = 1e-15);
    for _ in 0..4 {
        st.step_checked(0.125, [&r, &r, &r], 1e6).unwrap();
    }
    assert_abs_diff_eq!(st.y[0], 1.0, epsilon = 1e-14);
}

#[test]
fn a_failed_plant_evaluation_reports_the_plants_reason() {
    let mut st = quartic_stepper(0.3);
    let r = [0.0];
    st.step_checked(0.125, [&r, &r, &r], 1e6).unwrap();
    st.step_checked(0.125, [&r, &r, &r], 1e6).unwrap();
    let err = st.step_checked(0.125, [&r, &r, &r], 1e6).unwrap_err();
    assert_eq!(err, "quartic gave up");
    // without a reason from the plant, the state check says what is wrong
    let mut plain = Stepper::new(turbofan::closed_loop().unwrap(), &[0.0, 0.0]).unwrap();
    let r2 = [0.0, 0.0];
    plain.y[0] = f64::NAN;
    assert_eq!(
        plain.step_checked(1e-3, [&r2, &r2, &r2], 1e6).unwrap_err(),
        "the state became non-finite"
    );
}

/// The paper's plant with tight position and rate limits, driven hard.
fn limited_run() -> (bomac::simulate::Recording, Limits, DMatrix<f64>) {
    let limits = Limits {
        u_min: vec![-0.05, -0.2],
        u_max: vec![0.05, 0.2],
        rate: vec![f64::INFINITY, 0.05],
    };
    let m = DMatrix::identity(2, 2) * -20.0;
    let plant = Plant::new(&PlantParams {
        limits: Some(limits.clone()),
        ..PlantParams::ideal(turbofan::a(), turbofan::b(), m.clone(), turbofan::EPS)
    })
    .unwrap();
    let (am, bm) = turbofan::reference();
    let law = AnyLaw::Adaptive(turbofan::law(AdaptiveKind::Bomac).unwrap());
    let cl = ClosedLoop::new(plant, ReferenceModel::new(&am, &bm).unwrap(), law).unwrap();
    // up to +30 %, +15 % from 1 to 3 s, down to -30 %, -15 % from 5 to 9 s
    let level = |t: f64| (0.5 * (t - 1.0)).clamp(0.0, 1.0) - 0.5 * (t - 5.0).clamp(0.0, 4.0);
    let r: Vec<f64> = (0..=11000)
        .flat_map(|k| {
            let s = level(k as f64 * 1e-3);
            [0.3 * s, 0.15 * s]
        })
        .collect();
    let mut st = Stepper::new(cl, &[0.0, 0.0]).unwrap();
    let out = simulate(
        &mut st,
        &[0.0, 0.0],
        &r,
        None,
        &RunOptions::new(1e-3, Hold::Linear),
        1,
    )
    .unwrap();
    assert!(out.diverged.is_none());
    (out.recording, limits, m * turbofan::EPS)
}

#[test]
fn limit_flags_are_the_position_and_rate_limits_recomputed_from_u_and_v() {
    let (rec, lim, act) = limited_run();
    let mut counts = [0usize; 4];
    for k in 0..rec.len {
        let u = &rec.u[2 * k..2 * k + 2];
        let v = &rec.v[2 * k..2 * k + 2];
        for i in 0..2 {
            let at = u[i] >= lim.u_max[i] || u[i] <= lim.u_min[i];
            let raw = act[(i, 0)] * (u[0] - v[0]) + act[(i, 1)] * (u[1] - v[1]);
            let rate = raw.abs() > lim.rate[i];
            assert_eq!(
                rec.u_at_limit[2 * k + i],
                at,
                "position, sample {k}, channel {i}"
            );
            assert_eq!(
                rec.u_rate_limited[2 * k + i],
                rate,
                "rate, sample {k}, channel {i}"
            );
            counts[usize::from(at) + 2 * usize::from(rate)] += 1;
        }
    }
    // free, at a bound only, rate limited only, and both: each occurs
    assert!(counts.iter().all(|c| *c > 0), "{counts:?}");
    // the run rests on a lower and an upper bound
    let hit = |i: usize, b: f64| rec.u.iter().skip(i).step_by(2).any(|u| *u == b);
    let hits = [hit(0, -0.05), hit(0, 0.05), hit(1, -0.2), hit(1, 0.2)];
    assert!((hits[0] || hits[2]) && (hits[1] || hits[3]), "{hits:?}");
}

#[test]
fn without_limits_the_plant_sees_u_plus_the_disturbance() {
    // ẋ = x·0 + 2(u + d) with v = 0, so u stays 0 and x(t) = 2·d·t exactly
    let plant = Plant::new(&PlantParams::ideal(
        DMatrix::from_element(1, 1, 0.0),
        DMatrix::from_element(1, 1, 2.0),
        DMatrix::from_element(1, 1, -1.0),
        1.0,
    ))
    .unwrap();
    let cl = ClosedLoop::new(plant, scalar_reference(), zero_law(1, 1, 1)).unwrap();
    let mut st = Stepper::new(cl, &[0.0]).unwrap();
    let (r, d) = (vec![0.0; 9], vec![0.25; 9]);
    let out = simulate(
        &mut st,
        &[0.0],
        &r,
        Some(&d),
        &RunOptions::new(0.125, Hold::Zero),
        1,
    )
    .unwrap();
    for k in 0..9 {
        assert_abs_diff_eq!(out.recording.x[k], 0.5 * 0.125 * k as f64, epsilon = 1e-15);
        assert_eq!(out.recording.u[k], 0.0);
    }
}

#[test]
fn the_recorded_outputs_are_c_times_x() {
    let c = DMatrix::from_row_slice(1, 2, &[0.5, -2.0]);
    let ideal = PlantParams::ideal(
        turbofan::a(),
        turbofan::b(),
        DMatrix::identity(2, 2) * -20.0,
        turbofan::EPS,
    );
    let plant = Plant::new(&PlantParams {
        c: Some(c),
        ..ideal.clone()
    })
    .unwrap();
    assert_eq!(plant.q(), 1);
    // Without C every state is a tracked output.
    let plain = Plant::new(&ideal).unwrap();
    assert_eq!(plain.q(), 2);
    let (am, bm) = turbofan::reference();
    let law = AnyLaw::Adaptive(turbofan::law(AdaptiveKind::Bomac).unwrap());
    let cl = ClosedLoop::new(plant, ReferenceModel::new(&am, &bm).unwrap(), law).unwrap();
    let x0 = [0.03, -0.01];
    let mut st = Stepper::new(cl, &x0).unwrap();
    let r = turbofan::mission(1e-3, 0.2);
    let rec = simulate(
        &mut st,
        &x0,
        &r,
        None,
        &RunOptions::new(1e-3, Hold::Linear),
        1,
    )
    .unwrap()
    .recording;
    assert_eq!((rec.ny, rec.y.len()), (1, rec.len));
    for k in 0..rec.len {
        let want = 0.5 * rec.x[2 * k] - 2.0 * rec.x[2 * k + 1];
        assert_abs_diff_eq!(rec.y[k], want, epsilon = 1e-15);
    }
    assert!(rec.y[0] != 0.0);
}

fn name_of<T: std::fmt::Debug>(r: bomac::error::Result<T>) -> String {
    match r {
        Err(BomacError::InvalidArgument { name, .. }) => name,
        other => panic!("expected an argument error, got {other:?}"),
    }
}

#[test]
fn bad_limits_and_noise_name_their_argument() {
    let ok = Limits {
        u_min: vec![-1.0, -1.0],
        u_max: vec![1.0, 1.0],
        rate: vec![1.0, f64::INFINITY],
    };
    let with = |limits: Option<Limits>, noise: Option<SensorNoise>| {
        Plant::new(&PlantParams {
            limits,
            noise,
            ..PlantParams::ideal(
                turbofan::a(),
                turbofan::b(),
                DMatrix::identity(2, 2) * -20.0,
                0.1,
            )
        })
    };
    assert!(with(Some(ok.clone()), None).is_ok());
    let cases = [
        (
            Limits {
                u_min: vec![-1.0],
                ..ok.clone()
            },
            "u_min",
        ),
        (
            Limits {
                u_max: vec![1.0, f64::NAN],
                ..ok.clone()
            },
            "u_max",
        ),
        (
            Limits {
                u_min: vec![-1.0, 1.0],
                ..ok.clone()
            },
            "u_min",
        ),
        (
            Limits {
                rate: vec![1.0, 0.0],
                ..ok.clone()
            },
            "u_rate",
        ),
    ];
    for (limits, name) in cases {
        assert_eq!(
            name_of(with(Some(limits.clone()), None)),
            name,
            "{limits:?}"
        );
    }
    let noise = |std: Vec<f64>| Some(SensorNoise { std, seed: 1 });
    assert!(with(None, noise(vec![0.0, 0.1])).is_ok());
    for std in [
        vec![0.1],
        vec![0.1, -0.1],
        vec![f64::NAN, 0.1],
        vec![f64::INFINITY, 0.1],
    ] {
        assert_eq!(
            name_of(with(None, noise(std.clone()))),
            "noise_std",
            "{std:?}"
        );
    }
}

#[test]
fn a_reference_model_of_other_sizes_is_refused() {
    let (am, bm) = turbofan::reference();
    let law = || AnyLaw::Adaptive(turbofan::law(AdaptiveKind::Bomac).unwrap());
    let plant = || turbofan::plant(None).unwrap();
    assert!(ClosedLoop::new(plant(), ReferenceModel::new(&am, &bm).unwrap(), law()).is_ok());
    let wrong_q = ReferenceModel::new(&am, &bm.columns(0, 1).into_owned()).unwrap();
    let big = DMatrix::identity(3, 3) * -1.0;
    let wrong_n = ReferenceModel::new(&big, &DMatrix::zeros(3, 2)).unwrap();
    for reference in [wrong_q, wrong_n] {
        assert_eq!(
            name_of(ClosedLoop::new(plant(), reference, law())),
            "reference model"
        );
    }
}

/// ẋ = 1, and y = x until x passes `nan_above`, NaN after.
#[derive(Clone)]
struct NanOutputs {
    nan_above: f64,
}

impl PlantModel for NanOutputs {
    fn sizes(&self) -> (usize, usize, usize) {
        (1, 1, 1)
    }
    fn derivative(&mut self, _t: f64, _x: &[f64], _u: &[f64], dx: &mut [f64]) {
        dx[0] = 1.0;
    }
    fn outputs(&mut self, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = if x[0] > self.nan_above {
            f64::NAN
        } else {
            x[0]
        };
    }
}

fn nan_outputs_loop(nan_above: f64) -> ClosedLoop<AnyLaw, NanOutputs> {
    let plant = Plant::with_dynamics(
        NanOutputs { nan_above },
        &ActuatorParams::new(DMatrix::from_element(1, 1, -1.0), 1.0),
    )
    .unwrap();
    ClosedLoop::new(plant, scalar_reference(), zero_law(1, 1, 1)).unwrap()
}

#[test]
fn non_finite_tracked_outputs_stop_a_run_as_a_non_finite_state_does() {
    let mut st = Stepper::new(nan_outputs_loop(0.35), &[0.0]).unwrap();
    let r = vec![0.0; 11];
    let out = simulate(
        &mut st,
        &[0.0],
        &r,
        None,
        &RunOptions::new(0.125, Hold::Zero),
        1,
    )
    .unwrap();
    match out.diverged {
        Some(BomacError::Diverged { step, reason, .. }) => {
            // x = 0.375 at step 3 is the first past 0.35
            assert_eq!(step, 3);
            assert_eq!(reason, "the tracked outputs y became non-finite");
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
    assert_eq!(out.recording.len, 3, "samples 0, 1, 2: the last good one");
    assert!(out.recording.y.iter().take(3).all(|v| v.is_finite()));
}

#[test]
fn the_interrupt_is_polled_every_poll_every_steps() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Arc;
    let polls = Arc::new(AtomicUsize::new(0));
    let seen = polls.clone();
    let mut opts = RunOptions::new(0.125, Hold::Zero);
    opts.interrupt = Some(Arc::new(move || seen.fetch_add(1, Ordering::Relaxed) == 4));
    opts.poll_every = 1;
    let mut st = Stepper::new(nan_outputs_loop(f64::INFINITY), &[0.0]).unwrap();
    let r = vec![0.0; 101];
    let err = simulate(&mut st, &[0.0], &r, None, &opts, 1).err();
    // Polled before each step: the fifth poll (before step k = 4) stops it.
    assert_eq!(err, Some(BomacError::Interrupted { step: 4, t: 0.5 }));
}
