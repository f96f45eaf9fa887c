//! Core tests: the paper's design numbers, the closed loop against exact
//! facts, fixed-size vs dynamic paths, convergence order, errors.

use approx::assert_abs_diff_eq;
use bomac::closed_loop::{ClosedLoop, Stepper};
use bomac::controller::ReferenceModel;
use bomac::controller::{AdaptiveKind, AdaptiveLaw, AdaptiveParams, AnyLaw, StateSpaceLaw};
use bomac::dims::Dynamic;
use bomac::error::BomacError;
use bomac::plant::{Plant, PlantParams};
use bomac::simulate::{simulate, Hold, RunOptions, RunOutcome};
use bomac::testing::turbofan;
use nalgebra::DMatrix;

fn paper_design() -> turbofan::Design {
    let (am, bm) = turbofan::reference();
    turbofan::design(
        &turbofan::a(),
        &turbofan::b(),
        &(DMatrix::identity(2, 2) * -20.0),
        turbofan::EPS,
        &am,
        &bm,
        &(DMatrix::identity(2, 2) * 10.0),
        &(DMatrix::identity(2, 2) * 1850.0),
    )
    .unwrap()
}

/// `simulate` from x0 = 0 with the linear hold and no disturbance.
fn from_rest(
    st: &mut Stepper<AnyLaw>,
    r: &[f64],
    dt: f64,
    record_every: usize,
) -> bomac::Result<RunOutcome> {
    simulate(
        st,
        &[0.0, 0.0],
        r,
        None,
        &RunOptions::new(dt, Hold::Linear),
        record_every,
    )
}

#[test]
fn design_reproduces_the_papers_printed_numbers() {
    let d = paper_design();
    // section IV of the paper: within one unit of the last printed digit.
    let close = |got: &DMatrix<f64>, want: &[f64], unit: f64| {
        let want = DMatrix::from_row_slice(2, 2, want);
        for (g, w) in got.iter().zip(want.iter()) {
            assert!((g - w).abs() <= unit, "{got} vs {want}");
        }
    };
    close(&d.a_p, &[-20.0, 0.0, 0.0, -20.0], 1e-4);
    close(&d.b_p, &[4.6485, 6.1684, 3.7333, 0.1384], 1e-4);
    close(&d.k_x, &[-0.232, -9.464, -1.685, -0.504], 1e-3);
    close(&d.k_r, &[0.108, 14.975, 5.020, -3.649], 1e-3);
    close(&d.p, &[0.05, 0.0, 0.0, 0.05], 1e-12);
    close(&d.u, &[9.25, 0.0, 0.0, 9.25], 1e-12);
}

#[test]
fn lyapunov_solution_satisfies_its_equation() {
    let f = DMatrix::from_row_slice(3, 3, &[-2.0, 1.0, 0.0, 0.0, -3.0, 0.5, 0.2, 0.0, -1.0]);
    let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.1, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0, 3.0]);
    let x = turbofan::lyapunov(&f, &q).unwrap();
    let resid = f.transpose() * &x + &x * &f + &q;
    assert!(resid.amax() < 1e-12, "{resid}");
}

fn run_mission(
    cl: ClosedLoop<AnyLaw>,
    dt: f64,
    t_end: f64,
    hold: Hold,
) -> bomac::simulate::RunOutcome {
    let r = turbofan::mission(dt, t_end);
    let x0 = [0.0, 0.0];
    let mut st = Stepper::new(cl, &x0).unwrap();
    simulate(&mut st, &x0, &r, None, &RunOptions::new(dt, hold), 1).unwrap()
}

#[test]
fn paper_mission_tracks_the_reference_model() {
    let out = run_mission(turbofan::closed_loop().unwrap(), 1e-3, 35.0, Hold::Linear);
    assert!(out.diverged.is_none());
    let rec = out.recording;
    assert_eq!(rec.len, 35001);
    // At idle (t = 15 s) and back at FTS (t = 35 s) x has settled on r.
    let at = |k: usize| [rec.x[2 * k], rec.x[2 * k + 1]];
    let idle = at(15000);
    assert_abs_diff_eq!(idle[0], -0.30, epsilon = 1e-3);
    assert_abs_diff_eq!(idle[1], -0.15, epsilon = 1e-3);
    let end = at(35000);
    assert_abs_diff_eq!(end[0], 0.0, epsilon = 1e-3);
    assert_abs_diff_eq!(end[1], 0.0, epsilon = 1e-3);
    // Reference-model tracking error stays within a few % of design speed.
    let emax = rec.e.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(emax < 0.05, "max |e| = {emax}");
}

#[test]
fn exact_matching_without_uncertainty_keeps_adaptation_quiet_at_rest() {
    // r = 0, x0 = 0: every signal is identically zero, so every derivative is 0.
    let dt = 1e-3;
    let r = vec![0.0; 2 * 1001];
    let mut st = Stepper::new(turbofan::closed_loop().unwrap(), &[0.0, 0.0]).unwrap();
    let out = from_rest(&mut st, &r, dt, 1).unwrap();
    assert!(out.recording.x.iter().all(|v| *v == 0.0));
    assert!(out.recording.dk_x.iter().all(|v| *v == 0.0));
}

#[test]
fn fixed_size_and_dynamic_paths_are_bit_identical() {
    let r = turbofan::mission(1e-3, 3.5);
    let cl = turbofan::closed_loop().unwrap();
    let mut a = Stepper::new(cl.clone(), &[0.01, -0.02]).unwrap();
    let mut b = Stepper::new(cl, &[0.01, -0.02]).unwrap();
    let dyn_dims = Dynamic { n: 2, m: 2, q: 2 };
    let mut mid = [0.0; 2];
    for k in 0..3500 {
        let (r0, r1) = (&r[2 * k..2 * k + 2], &r[2 * k + 2..2 * k + 4]);
        mid[0] = 0.5 * (r0[0] + r1[0]);
        mid[1] = 0.5 * (r0[1] + r1[1]);
        a.step(1e-3, [r0, &mid, r1]);
        b.step_with(dyn_dims, 1e-3, [r0, &mid, r1]);
    }
    assert_eq!(a.y, b.y);
}

#[test]
fn every_fixed_size_is_bit_identical_to_the_dynamic_path() {
    use bomac::dims::FIXED_SIZES;
    for (n, m, q) in FIXED_SIZES {
        let cl = bomac::testing::synthetic::closed_loop(n, m, q).unwrap();
        let x0: Vec<f64> = (0..n).map(|i| 0.01 * (i as f64 + 1.0)).collect();
        let mut fixed = Stepper::new(cl.clone(), &x0).unwrap();
        let mut dynamic = Stepper::new(cl, &x0).unwrap();
        let d = Dynamic { n, m, q };
        for k in 0..500 {
            let r: Vec<f64> = (0..q).map(|j| (0.01 * k as f64 + j as f64).sin()).collect();
            fixed.step(1e-3, [&r, &r, &r]);
            dynamic.step_with(d, 1e-3, [&r, &r, &r]);
        }
        assert!(fixed.y.iter().all(|v| v.is_finite()), "{:?}", (n, m, q));
        assert!(
            fixed.y.iter().any(|v| v.abs() > 1e-3),
            "{:?} did nothing",
            (n, m, q)
        );
        assert_eq!(fixed.y, dynamic.y, "sizes {:?}", (n, m, q));
    }
}

/// Final state for step dt over 1 s on a command that is piecewise linear
/// between knots every 0.01 s (a sine and a cosine sampled there). Every dt
/// tested divides 0.01, so the linear hold reproduces the same input exactly
/// at each dt and only the integration error changes with dt; sampling a
/// true sine at each dt would add an O(dt²) interpolation error instead.
fn smooth_final_state(dt: f64) -> Vec<f64> {
    let steps = (1.0 / dt).round() as usize;
    let knot = 0.01;
    let f = |t: f64| [-0.2 * (3.0 * t).sin(), 0.1 * (1.0 - (2.0 * t).cos())];
    let mut r = Vec::new();
    for k in 0..=steps {
        let t = k as f64 * dt;
        let i = ((t / knot) + 1e-9).floor();
        let (t0, t1) = (i * knot, (i + 1.0) * knot);
        let th = (t - t0) / knot;
        let (a, b) = (f(t0), f(t1));
        r.push(a[0] + th * (b[0] - a[0]));
        r.push(a[1] + th * (b[1] - a[1]));
    }
    let mut st = Stepper::new(turbofan::closed_loop().unwrap(), &[0.0, 0.0]).unwrap();
    from_rest(&mut st, &r, dt, 1).unwrap();
    st.y.clone()
}

#[test]
fn rk4_on_the_closed_loop_is_fourth_order() {
    // dt ≤ 1.25 ms is in the asymptotic range for the paper's gains (the
    // adaptive loop is stiff: at 10 ms the ratio is still far from 16).
    let fine = smooth_final_state(1.0 / 25600.0);
    let err = |dt: f64| {
        smooth_final_state(dt)
            .iter()
            .zip(&fine)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f64, f64::max)
    };
    let (e1, e2) = (err(1.0 / 800.0), err(1.0 / 1600.0));
    let ratio = e1 / e2;
    assert!(
        (12.0..20.0).contains(&ratio),
        "ratio {ratio}, errors {e1:e} {e2:e}"
    );
}

#[test]
fn fixed_gain_state_space_equals_adaptive_law_with_zero_rates() {
    // With all adaptation rates 0, the adaptive law reduces to v = K_x x + K_r r,
    // which is the state-space law with D_c = [K_r K_x] and no states.
    let d = paper_design();
    let (am, bm) = turbofan::reference();
    let z = DMatrix::zeros(2, 2);
    let quiet = AdaptiveLaw::new(&AdaptiveParams {
        kind: AdaptiveKind::Bomac,
        am: am.clone(),
        a_c: d.a_p.clone(),
        b_c: d.b_p.clone(),
        eps_c: turbofan::EPS,
        k_x: d.k_x.clone(),
        k_r: d.k_r.clone(),
        p: d.p.clone(),
        u: d.u.clone(),
        gamma_x: z.clone(),
        gamma_r: z.clone(),
        gamma_omega: z.clone(),
        gamma_lambda: z.clone(),
        gamma: 0.005,
        kappa: 0.005,
        lambda_hat0: DMatrix::identity(2, 2),
        theta_max: None,
        lambda_bounds: None,
    })
    .unwrap();
    let mut d_c = DMatrix::zeros(2, 4);
    d_c.view_mut((0, 0), (2, 2)).copy_from(&d.k_r);
    d_c.view_mut((0, 2), (2, 2)).copy_from(&d.k_x);
    let ss = StateSpaceLaw::new(
        &DMatrix::zeros(0, 0),
        &DMatrix::zeros(0, 4),
        &DMatrix::zeros(2, 0),
        &d_c,
        2,
        2,
    )
    .unwrap();
    let make = |law: AnyLaw| {
        ClosedLoop::new(
            turbofan::plant(None).unwrap(),
            ReferenceModel::new(&am, &bm).unwrap(),
            law,
        )
        .unwrap()
    };
    let a = run_mission(make(AnyLaw::Adaptive(quiet)), 1e-3, 3.5, Hold::Zero).recording;
    let b = run_mission(make(AnyLaw::StateSpace(ss)), 1e-3, 3.5, Hold::Zero).recording;
    for (x, y) in a.x.iter().zip(&b.x) {
        assert_abs_diff_eq!(x, y, epsilon = 1e-12);
    }
    for (x, y) in a.v.iter().zip(&b.v) {
        assert_abs_diff_eq!(x, y, epsilon = 1e-12);
    }
}

#[test]
fn unstable_loop_reports_divergence_with_time_and_keeps_partial_result() {
    // An unstable plant with the controller's feedback sign flipped blows up.
    let (am, bm) = turbofan::reference();
    let plant = Plant::new(&PlantParams {
        a: turbofan::a() * -1.0 + DMatrix::identity(2, 2) * 5.0,
        b: turbofan::b() * -1.0,
        m: DMatrix::identity(2, 2) * -20.0,
        eps: turbofan::EPS,
        omega: None,
        lambda: None,
        c: None,
        limits: None,
        noise: None,
    })
    .unwrap();
    let cl = ClosedLoop::new(
        plant,
        ReferenceModel::new(&am, &bm).unwrap(),
        AnyLaw::Adaptive(turbofan::law(AdaptiveKind::Bomac).unwrap()),
    )
    .unwrap();
    let out = run_mission(cl, 1e-3, 35.0, Hold::Linear);
    match out.diverged {
        Some(BomacError::Diverged { step, t, .. }) => {
            assert!(step > 0 && step < 35000);
            assert_abs_diff_eq!(t, step as f64 * 1e-3, epsilon = 1e-12);
            // Every sample before the divergence was kept, and is finite.
            assert_eq!(out.recording.len, step);
            assert!(out.recording.x[..2 * step].iter().all(|v| v.is_finite()));
        }
        other => panic!("expected divergence, got {other:?}"),
    }
}

#[test]
fn bad_shapes_are_errors_naming_the_argument() {
    let bad = Plant::new(&PlantParams {
        a: DMatrix::zeros(2, 3),
        b: turbofan::b(),
        m: DMatrix::identity(2, 2),
        eps: 0.1,
        omega: None,
        lambda: None,
        c: None,
        limits: None,
        noise: None,
    });
    assert!(matches!(bad, Err(BomacError::InvalidArgument { ref name, .. }) if name == "A"));
    let bad_eps = Plant::new(&PlantParams {
        a: turbofan::a(),
        b: turbofan::b(),
        m: DMatrix::identity(2, 2),
        eps: -1.0,
        omega: None,
        lambda: None,
        c: None,
        limits: None,
        noise: None,
    });
    assert!(matches!(bad_eps, Err(BomacError::InvalidArgument { ref name, .. }) if name == "eps"));
    let mut st = Stepper::new(turbofan::closed_loop().unwrap(), &[0.0, 0.0]).unwrap();
    let short = simulate(
        &mut st,
        &[0.0, 0.0],
        &[0.0, 0.0],
        None,
        &RunOptions::new(1e-3, Hold::Linear),
        1,
    );
    assert!(matches!(short, Err(BomacError::InvalidArgument { ref name, .. }) if name == "r"));
    let nan = simulate(
        &mut st,
        &[f64::NAN, 0.0],
        &[0.0; 4],
        None,
        &RunOptions::new(1e-3, Hold::Linear),
        1,
    );
    assert!(matches!(nan, Err(BomacError::InvalidArgument { ref name, .. }) if name == "x0"));
    let zero_dt = from_rest(&mut st, &[0.0; 4], 0.0, 1);
    assert!(matches!(zero_dt, Err(BomacError::InvalidArgument { ref name, .. }) if name == "dt"));
}

#[test]
fn record_every_decimates() {
    let r = turbofan::mission(1e-3, 1.0);
    let mut st = Stepper::new(turbofan::closed_loop().unwrap(), &[0.0, 0.0]).unwrap();
    let full = from_rest(&mut st, &r, 1e-3, 1).unwrap();
    let dec = from_rest(&mut st, &r, 1e-3, 10).unwrap();
    assert_eq!(dec.recording.len, 101);
    for i in 0..101 {
        assert_eq!(dec.recording.x[2 * i], full.recording.x[2 * i * 10]);
        assert_eq!(dec.recording.t[i], full.recording.t[i * 10]);
    }
}

#[test]
fn a_recording_too_large_to_allocate_is_an_error_not_an_abort() {
    use bomac::simulate::{RecordSizes, Recorder};
    let sizes = RecordSizes {
        n: 2,
        m: 2,
        q: 2,
        ny: 2,
        nz: 0,
    };
    // 2⁶⁰ samples: the byte count overflows, or the reservation fails.
    let err = Recorder::new(sizes, 1usize << 60, 1).err();
    assert!(
        matches!(err, Some(BomacError::InvalidArgument { ref name, ref kind })
                 if name == "record_every" && kind.kind_name() == "too_large"
                    && kind.to_string().contains("GiB")),
        "{err:?}"
    );
    assert!(Recorder::new(sizes, 1000, 1).is_ok());
}

#[test]
fn step_by_step_objects_undo_a_diverged_step() {
    let mut rt = turbofan::held_controller().unwrap();
    let r = [-0.1, -0.05];
    let mut v = [0.0; 2];
    for _ in 0..5 {
        rt.step(&[0.0, 0.0], &r, 1e-3, 10.0, &mut v)
            .unwrap()
            .unwrap();
    }
    let good = rt.y.clone();
    let out = rt.step(&[100.0, 100.0], &r, 1e-3, 10.0, &mut v).unwrap();
    assert!(out.is_err(), "a wild measurement must trip the bound");
    assert_eq!(rt.y, good);

    let mut st = Stepper::new(turbofan::closed_loop().unwrap(), &[0.0, 0.0]).unwrap();
    st.step_checked(1e-3, [&r, &r, &r], 1e6).unwrap();
    let good = st.y.clone();
    // Λ̂ ≈ I is part of the state, so a bound of 0.5 fails at once.
    assert!(st.step_checked(1e-3, [&r, &r, &r], 0.5).is_err());
    assert_eq!(st.y, good);
}

#[test]
fn with_dims_has_a_compile_time_arm_for_every_listed_size() {
    use bomac::dims::{Dims, FIXED_SIZES};
    fn fixed<D: Dims>(_: D) -> bool {
        D::FIXED
    }
    for (n, m, q) in FIXED_SIZES {
        assert!(
            bomac::with_dims!((n, m, q), d => fixed(d)),
            "{:?}",
            (n, m, q)
        );
    }
    for (n, m, q) in [(4usize, 3usize, 3usize), (5, 1, 1), (2, 2, 1)] {
        assert!(
            !bomac::with_dims!((n, m, q), d => fixed(d)),
            "{:?}",
            (n, m, q)
        );
    }
}

#[test]
fn an_undone_step_with_sensor_noise_retries_identically() {
    use bomac::plant::SensorNoise;
    let (am, bm) = turbofan::reference();
    let noisy = Plant::new(&PlantParams {
        noise: Some(SensorNoise {
            std: vec![0.01, 0.02],
            seed: 7,
        }),
        ..PlantParams::ideal(
            turbofan::a(),
            turbofan::b(),
            DMatrix::identity(2, 2) * -20.0,
            0.1,
        )
    })
    .unwrap();
    let law = AnyLaw::Adaptive(turbofan::law(AdaptiveKind::Bomac).unwrap());
    let cl = ClosedLoop::new(noisy, ReferenceModel::new(&am, &bm).unwrap(), law).unwrap();
    let r = [-0.1, -0.05];
    let mut retried = Stepper::new(cl.clone(), &[0.0, 0.0]).unwrap();
    let mut straight = Stepper::new(cl, &[0.0, 0.0]).unwrap();
    for _ in 0..3 {
        retried.step_checked(1e-3, [&r, &r, &r], 1e6).unwrap();
        straight.step_checked(1e-3, [&r, &r, &r], 1e6).unwrap();
    }
    // Λ̂ ≈ I trips a bound of 0.5: the step is undone, noise draws included.
    assert!(retried.step_checked(1e-3, [&r, &r, &r], 0.5).is_err());
    for _ in 0..3 {
        retried.step_checked(1e-3, [&r, &r, &r], 1e6).unwrap();
        straight.step_checked(1e-3, [&r, &r, &r], 1e6).unwrap();
    }
    assert_eq!(retried.y, straight.y);
}

/// ẏ = 4t³: RK4's stages are Simpson's rule on [t, t + h], exact for a cubic,
/// so y(1) = 1 up to round-off. Checks the time each stage is evaluated at
/// (start, middle, middle, end), which a time-invariant model cannot see but a
/// time-varying plant (`FunctionPlant`'s f(t, x, u)) does.
#[test]
fn rk4_evaluates_its_stages_at_the_start_middle_and_end_of_the_step() {
    use bomac::rk4::{OdeSystem, Rk4};
    struct Quartic;
    impl OdeSystem for Quartic {
        fn deriv(&mut self, t: f64, _input: &[f64], _y: &[f64], dy: &mut [f64]) {
            dy[0] = 4.0 * t * t * t;
        }
    }
    let mut rk = Rk4::new(1);
    let mut y = [0.0];
    let none: [f64; 0] = [];
    let h = 0.125; // exact in binary: the 8 step times carry no rounding
    for k in 0..8 {
        rk.step(&mut Quartic, k as f64 * h, &mut y, h, [&none, &none, &none]);
    }
    // A stage at a wrong time (t − h/2, t·h/2, t·h, ...) misses by ≥ 1e-2.
    assert_abs_diff_eq!(y[0], 1.0, epsilon = 1e-14);
}

#[test]
fn the_real_time_step_is_rk4_of_the_held_law_and_its_paths_agree() {
    // The step written out here from the law's parts (the command recomputed
    // at every stage) against HeldController::step, which takes the first
    // stage's command from the one it returns: the same bits; and the
    // fixed-size path against the dynamic one, also to the bit.
    use bomac::controller::{ControlLaw, LawSignals};
    use bomac::realtime::HeldController;
    use bomac::rk4::{OdeSystem, Rk4};
    struct Written<'a> {
        am: &'a DMatrix<f64>,
        bm: &'a DMatrix<f64>,
        law: &'a mut AnyLaw,
        x: &'a [f64],
        v: Vec<f64>,
    }
    impl OdeSystem for Written<'_> {
        fn deriv(&mut self, _t: f64, r: &[f64], y: &[f64], dy: &mut [f64]) {
            let d = Dynamic { n: 2, m: 2, q: 2 };
            let (xm, c) = y.split_at(2);
            let (dxm, dc) = dy.split_at_mut(2);
            self.law.control(d, self.x, r, c, &mut self.v);
            // ẋₘ = Aₘxₘ + Bₘr, each product summed from 0 as the core does.
            for (i, dxi) in dxm.iter_mut().enumerate() {
                let row =
                    |a: &DMatrix<f64>, u: &[f64]| (0..2).fold(0.0, |s, j| s + a[(i, j)] * u[j]);
                *dxi = row(self.am, xm);
                *dxi += row(self.bm, r);
            }
            let s = LawSignals {
                x: self.x,
                xm,
                r,
                v: &self.v,
            };
            self.law.derivative(d, s, c, dc);
        }
    }
    let (am, bm) = turbofan::reference();
    let reference = ReferenceModel::new(&am, &bm).unwrap();
    let mut law = AnyLaw::Adaptive(turbofan::law(AdaptiveKind::Bomac).unwrap());
    let mut fixed = HeldController::new(reference.clone(), law.clone(), &[0.0, 0.0]).unwrap();
    let mut dynamic = fixed.clone();
    let mut y = fixed.y.clone();
    let mut rk4 = Rk4::new(y.len());
    let d = Dynamic { n: 2, m: 2, q: 2 };
    let (mut v_fixed, mut v_dynamic, mut v_written) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    for k in 0..500 {
        let s = (k as f64 * 0.05).sin();
        let (x, r) = ([0.02 * s, -0.01 * s], [-0.1 * s, -0.05]);
        law.control(d, &x, &r, &y[2..], &mut v_written);
        let mut sys = Written {
            am: &am,
            bm: &bm,
            law: &mut law,
            x: &x,
            v: vec![0.0; 2],
        };
        rk4.step(&mut sys, 0.0, &mut y, 1e-3, [&r, &r, &r]);
        law.bound_states(&mut y[2..]);
        fixed
            .step(&x, &r, 1e-3, 1e6, &mut v_fixed)
            .unwrap()
            .unwrap();
        dynamic
            .step_with(d, &x, &r, 1e-3, 1e6, &mut v_dynamic)
            .unwrap()
            .unwrap();
        assert_eq!(v_fixed, v_written, "step {k}: v");
        assert_eq!(fixed.y, y, "step {k}: state");
        assert_eq!(
            (v_dynamic, &dynamic.y),
            (v_fixed, &fixed.y),
            "step {k}: paths"
        );
    }
    // Sizes that are not the controller's are refused, naming them.
    let wrong = Dynamic { n: 2, m: 2, q: 1 };
    let err = fixed.step_with(wrong, &[0.0; 2], &[0.0], 1e-3, 1e6, &mut v_fixed);
    assert!(
        matches!(err, Err(BomacError::InvalidArgument { ref name, .. }) if name == "d"),
        "{err:?}"
    );
    let err = fixed.step(&[0.0; 2], &[0.0; 2], 1e-3, 1e6, &mut [0.0; 3]);
    assert!(
        matches!(err, Err(BomacError::InvalidArgument { ref name, .. }) if name == "v"),
        "{err:?}"
    );
}
