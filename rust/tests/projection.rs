//! The parameter bounds hold at every sample (docs/theory.md, "Projection
//! bound θ_max"): ‖θ‖_F ≤ θ_max for θ ∈ {ΔK_x, ΔK_r, Ω_P, Λ̂ − Λ̂₀} and each
//! sgn(Λ̂₀ᵢᵢ)·Λ̂ᵢᵢ in [λ_min, λ_max], on an adversarial loop where the
//! continuous projection alone overshoots at every step size, on every
//! integration path (whole runs, the step-by-step closed loop, the controller
//! alone); inside the bounds a run is the unbounded run bit for bit.

mod adversarial;

use adversarial::{
    closed_loop, closed_loop_of, command, continuous_only, lambda_diag_range, max_norms, params,
    params_at, ContinuousOnly,
};
use bomac::closed_loop::{ClosedLoop, Stepper};
use bomac::controller::ReferenceModel;
use bomac::controller::{AdaptiveKind, AdaptiveLaw, AnyLaw, ControlLaw};
use bomac::realtime::HeldController;
use bomac::simulate::{simulate, Hold, Recording, RunOptions};
use bomac::BomacError;
use nalgebra::DMatrix;

const THETA_MAX: f64 = 0.9;
const DTS: [f64; 3] = [1e-4, 1e-3, 5e-3];
const T_END: f64 = 3.0;
/// What rounding may add to a norm scaled back onto the sphere.
const ROUNDING: f64 = 1e-12;

fn run<C: ControlLaw>(cl: ClosedLoop<C>, dt: f64, t_end: f64) -> Recording {
    let mut st = Stepper::new(cl, &[0.0, 0.0]).unwrap();
    let out = simulate(
        &mut st,
        &[0.0, 0.0],
        &command(dt, t_end),
        None,
        &RunOptions::new(dt, Hold::Linear),
        1,
    )
    .unwrap();
    assert!(out.diverged.is_none(), "dt {dt}: {:?}", out.diverged);
    out.recording
}

#[test]
fn theta_max_holds_at_every_sample_where_the_continuous_projection_alone_overshoots() {
    for dt in DTS {
        let before = max_norms(&run(continuous_only(0.0, Some(THETA_MAX)), dt, T_END));
        let after = max_norms(&run(closed_loop(0.0, Some(THETA_MAX), None), dt, T_END));
        println!("dt {dt:e}: max ‖ΔK_x‖, ‖ΔK_r‖, ‖Ω_P‖, ‖Λ̂ − I‖ {before:.4?} -> {after:.6?}");
        // The case is adversarial: the rule without the post-step bound
        // leaves the ball at this step size.
        assert!(
            before.iter().any(|n| *n > 1.001 * THETA_MAX),
            "dt {dt}: {before:?}"
        );
        for (name, n) in ["dK_x", "dK_r", "Omega_P", "Lambda_hat - I"]
            .iter()
            .zip(after)
        {
            assert!(n <= THETA_MAX * (1.0 + ROUNDING), "dt {dt}: ‖{name}‖ = {n}");
        }
        // And the bound acts: ΔK_r, Ω_P and Λ̂ − I reach the sphere.
        for n in &after[1..] {
            assert!(*n >= THETA_MAX * (1.0 - 1e-9), "dt {dt}: {after:?}");
        }
    }
}

#[test]
fn lambda_bounds_keep_the_sign_and_size_of_each_diagonal_entry() {
    let bounds = (0.25, 1.6);
    // A ball of 3 keeps the run bounded but lets Λ̂ᵢᵢ reach −2.
    let wide = 3.0;
    for dt in DTS {
        let free = run(closed_loop(0.0, Some(wide), None), dt, T_END);
        let (free_lo, _) = lambda_diag_range(&free);
        // Without the bound an entry of Λ̂ changes sign: that input's control
        // direction is reversed.
        assert!(free_lo < 0.0, "dt {dt}: min Λ̂ᵢᵢ {free_lo}");
        for theta_max in [wide, THETA_MAX] {
            let rec = run(closed_loop(0.0, Some(theta_max), Some(bounds)), dt, T_END);
            let (lo, hi) = lambda_diag_range(&rec);
            println!(
                "dt {dt:e}, θ_max {theta_max}: Λ̂ᵢᵢ in [{lo}, {hi}] (without lambda_bounds: min {free_lo:.4})"
            );
            assert!(bounds.0 <= lo && hi <= bounds.1, "dt {dt}: [{lo}, {hi}]");
            assert_eq!(lo, bounds.0, "dt {dt}: the lower bound acts");
            let n = max_norms(&rec);
            assert!(
                n.iter().all(|n| *n <= theta_max * (1.0 + ROUNDING)),
                "{n:?}"
            );
        }
    }
}

/// Every recorded array of two runs, bit for bit.
fn assert_same_bits(a: &Recording, b: &Recording, what: &str) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (name, x, y) in [
        ("x", &a.x, &b.x),
        ("u", &a.u, &b.u),
        ("v", &a.v, &b.v),
        ("x_m", &a.x_m, &b.x_m),
        ("x_hat", &a.x_hat, &b.x_hat),
        ("dk_x", &a.dk_x, &b.dk_x),
        ("dk_r", &a.dk_r, &b.dk_r),
        ("omega_p", &a.omega_p, &b.omega_p),
        ("lambda_hat", &a.lambda_hat, &b.lambda_hat),
    ] {
        assert_eq!(bits(x), bits(y), "{what}: {name}");
    }
}

#[test]
fn a_run_that_never_reaches_the_bounds_is_the_run_without_them_bit_for_bit() {
    for dt in [1e-3, 5e-3] {
        let free = run(closed_loop(0.0, None, None), dt, T_END);
        let far = run(closed_loop(0.0, Some(1e3), None), dt, T_END);
        assert!(max_norms(&free).iter().all(|n| *n < 1e3));
        assert_same_bits(&free, &far, "theta_max = 1e3");
        // The ball θ_max = 0.05 acts and bounds (0.01, 10) on Λ̂ never do:
        // at rates 0.01 times as high no RK4 stage takes Λ̂ far from I.
        let ball = run(
            closed_loop_of(&params_at(0.0, 0.01, Some(0.05), None), AnyLaw::Adaptive),
            dt,
            1.0,
        );
        let both = run(
            closed_loop_of(
                &params_at(0.0, 0.01, Some(0.05), Some((0.01, 10.0))),
                AnyLaw::Adaptive,
            ),
            dt,
            1.0,
        );
        assert!(
            max_norms(&ball)[1] >= 0.05 * (1.0 - 1e-9),
            "{:?}",
            max_norms(&ball)
        );
        let (lo, hi) = lambda_diag_range(&ball);
        assert!(0.5 < lo && hi < 2.0, "[{lo}, {hi}]");
        assert_same_bits(&ball, &both, "lambda_bounds (0.01, 10)");
    }
}

/// The θ norms and Λ̂'s diagonal in controller state `c` are within bounds.
fn assert_within(law: &AnyLaw, c: &[f64], bounds: (f64, f64), what: &str) {
    let a = law.adaptive_view(c).unwrap();
    let norm = |v: &[f64], off: &[f64]| {
        v.iter()
            .zip(off)
            .map(|(x, o)| (x - o) * (x - o))
            .sum::<f64>()
            .sqrt()
    };
    let zero = [0.0; 4];
    for (name, n) in [
        ("dK_x", norm(a.dk_x, &zero)),
        ("dK_r", norm(a.dk_r, &zero)),
        ("Omega_P", norm(a.omega_p, &zero)),
        ("Lambda_hat - I", norm(a.lambda_hat, &[1.0, 0.0, 0.0, 1.0])),
    ] {
        assert!(n <= THETA_MAX * (1.0 + ROUNDING), "{what}: ‖{name}‖ = {n}");
    }
    for d in [a.lambda_hat[0], a.lambda_hat[3]] {
        assert!(bounds.0 <= d && d <= bounds.1, "{what}: Λ̂ᵢᵢ = {d}");
    }
}

#[test]
fn the_step_by_step_closed_loop_and_the_controller_alone_keep_the_bounds() {
    let (dt, bounds) = (1e-3, (0.25, 1.6));
    let r = command(dt, T_END);
    // The step-by-step closed loop (the real-time ClosedLoop).
    let cl = closed_loop(0.0, Some(THETA_MAX), Some(bounds));
    let mut st = Stepper::new(cl, &[0.0, 0.0]).unwrap();
    let mut xs = Vec::new();
    for k in 0..r.len() / 2 - 1 {
        let rk = &r[2 * k..2 * k + 2];
        st.step_checked(dt, [rk, rk, rk], 1e6).unwrap();
        let l = st.cl.layout;
        assert_within(
            &st.cl.law,
            &st.y[l.c..l.len],
            bounds,
            &format!("ClosedLoop step {k}"),
        );
        xs.push([st.y[0], st.y[1]]);
    }
    // The controller alone, driven by those measurements and the command,
    // and by the same measurements three times larger.
    let p = params(0.0, Some(THETA_MAX), Some(bounds));
    let reference = ReferenceModel::new(&p.am, &(DMatrix::identity(2, 2) * 4.0)).unwrap();
    for gain in [1.0, 3.0] {
        let law = AnyLaw::Adaptive(AdaptiveLaw::new(&p).unwrap());
        let mut held = HeldController::new(reference.clone(), law, &[0.0, 0.0]).unwrap();
        // The same without the post-step bounds: it leaves the ball.
        let unbounded =
            ContinuousOnly(AdaptiveLaw::new(&params(0.0, Some(THETA_MAX), None)).unwrap());
        let mut loose = HeldController::new(reference.clone(), unbounded, &[0.0, 0.0]).unwrap();
        let mut loose_max = 0.0f64;
        let mut v = [0.0; 2];
        for (k, x) in xs.iter().enumerate() {
            let x = [gain * x[0], gain * x[1]];
            let rk = &r[2 * k..2 * k + 2];
            let ok = held.step(&x, rk, dt, 1e6, &mut v).unwrap();
            assert!(ok.is_ok(), "held step {k}: {ok:?}");
            assert_within(
                &held.parts.law,
                &held.y[2..],
                bounds,
                &format!("controller alone, x × {gain}, step {k}"),
            );
            loose.step(&x, rk, dt, 1e6, &mut v).unwrap().unwrap();
            let a = loose.parts.law.adaptive_view(&loose.y[2..]).unwrap();
            let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            loose_max = loose_max.max(norm(a.dk_r)).max(norm(a.omega_p));
        }
        println!("controller alone, x × {gain}: max ‖ΔK_r‖, ‖Ω_P‖ without the post-step bound {loose_max:.4}");
        assert!(loose_max > 1.001 * THETA_MAX, "x × {gain}: {loose_max}");
    }
}

#[test]
fn bound_states_scales_onto_the_ball_and_clamps_with_the_sign_of_lambda_hat0() {
    let mut p = params(0.0, Some(1.0), Some((0.5, 2.0)));
    p.lambda_hat0 = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    let law = AdaptiveLaw::new(&p).unwrap();
    // [x̂ (2), ΔK_x (2×2), ΔK_r (2×2), Ω_P (2×2), Λ̂ (2×2)]
    let inside: Vec<f64> = [
        [0.3, -0.2].as_slice(),
        &[0.5, 0.5, -0.5, 0.1],
        &[0.1, 0.0, 0.0, 0.0],
        &[0.0, 0.0, 0.0, 0.999],
        &[1.5, 0.4, -0.3, -0.6],
    ]
    .concat();
    let mut c = inside.clone();
    law.bound_states(&mut c);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&c), bits(&inside), "inside every bound: untouched");

    let mut c: Vec<f64> = [
        [0.3, -0.2].as_slice(),
        &[3.0, 4.0, 0.0, 0.0],
        &[0.1, 0.0, 0.0, 0.0],
        &[0.0, 0.0, 0.0, 2.0],
        &[1.2, 0.3, -0.1, 0.2],
    ]
    .concat();
    let before = c.clone();
    law.bound_states(&mut c);
    assert_eq!(&c[..2], &before[..2], "x̂ untouched");
    for (got, want) in c[2..6].iter().zip([0.6, 0.8, 0.0, 0.0]) {
        assert!((got - want).abs() < 1e-15, "{:?}", &c[2..6]);
    }
    assert_eq!(
        bits(&c[6..10]),
        bits(&before[6..10]),
        "ΔK_r inside: untouched"
    );
    assert_eq!(&c[10..14], &[0.0, 0.0, 0.0, 1.0]); // 2·(1/2), exact
                                                   // Λ̂ − Λ̂₀ = [0.2, 0.3; −0.1, 1.2] scaled to norm 1, then Λ̂₂₂ (sign −1)
                                                   // clamped into [−2, −0.5]; Λ̂₁₁ = 1.16 stays, off-diagonals scaled only.
    let k = 1.0 / 1.58f64.sqrt();
    let lam = &c[14..];
    assert!((lam[0] - (1.0 + 0.2 * k)).abs() < 1e-15, "{lam:?}");
    assert!((lam[1] - 0.3 * k).abs() < 1e-15, "{lam:?}");
    assert!((lam[2] + 0.1 * k).abs() < 1e-15, "{lam:?}");
    assert_eq!(lam[3], -0.5, "{lam:?}");
    // And a Λ̂₁₁ too large, a Λ̂₂₂ of the wrong size, no ball.
    let mut p = params(0.0, None, Some((0.5, 2.0)));
    p.lambda_hat0 = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    let law = AdaptiveLaw::new(&p).unwrap();
    let mut c = vec![0.0; 14];
    c.extend_from_slice(&[3.0, 7.0, -7.0, -3.0]);
    law.bound_states(&mut c);
    assert_eq!(&c[14..], &[2.0, 7.0, -7.0, -2.0]);
}

#[test]
fn bad_lambda_bounds_are_refused_naming_them() {
    let refused = |p: &bomac::controller::AdaptiveParams| match AdaptiveLaw::new(p) {
        Err(BomacError::InvalidArgument { name, kind }) => {
            assert_eq!(name, "lambda_bounds", "{kind}");
            kind.to_string()
        }
        other => panic!("expected an InvalidArgument, got {other:?}"),
    };
    for b in [
        (0.0, 1.0),
        (-1.0, 1.0),
        (1.0, 0.5),
        (0.5, 0.5),
        (f64::NAN, 1.0),
        (0.5, f64::INFINITY),
    ] {
        let msg = refused(&params(0.0, None, Some(b)));
        assert!(msg.contains("0 < lam_min < lam_max"), "{b:?}: {msg}");
    }
    // Λ̂₀ must lie within them.
    let msg = refused(&params(0.0, None, Some((1.5, 2.0))));
    assert!(msg.contains("Lambda_hat0[0, 0] = 1"), "{msg}");
    // Only BOMAC estimates Λ̂.
    for kind in [AdaptiveKind::Ocm, AdaptiveKind::Mrac] {
        let mut p = params(0.0, None, Some((0.5, 2.0)));
        p.kind = kind;
        let msg = refused(&p);
        assert!(msg.contains("only BOMAC estimates"), "{msg}");
    }
    // A negative Λ̂₀ᵢᵢ is bounded with its sign.
    let mut p = params(0.0, None, Some((0.5, 2.0)));
    p.lambda_hat0 = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    assert!(AdaptiveLaw::new(&p).is_ok());
}
