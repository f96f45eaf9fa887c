//! The lane path of sweeps (several cases per SIMD lane group) against the
//! scalar path, case by case: every index to 1e-12 relative, the divergence
//! step and time exactly, for every adaptive law, case counts that are not
//! multiples of the lane width, cases diverging mid-run, and the parameter
//! bounds put back after each step.
//!
//! The lane kernel performs each case's scalar operations in the scalar
//! order; its baseline build rounds as the scalar path does (bit-identical
//! indices), its AVX2 and AVX-512 builds fuse a·b + c, which changes the last
//! bits: hence 1e-12 relative. Every comparison runs on every build this CPU
//! has at both lane widths (`run_cases_at`, `run_group_at`: the width-8
//! kernel is tested without AVX-512 too); a lane's bits depend on neither.

mod adversarial;

use bomac::closed_loop::ClosedLoop;
use bomac::controller::ReferenceModel;
use bomac::controller::{AdaptiveKind, AdaptiveLaw, AdaptiveParams, AnyLaw, StateSpaceLaw};
use bomac::plant::{Limits, Plant, PlantParams, SensorNoise};
use bomac::simulate::{Hold, RunOptions};
use bomac::sweep::lanes::{self, Isa, Work, NARROW, WIDE, WIDTHS};
use bomac::sweep::{
    run_case, run_cases, run_cases_at, CaseIndices, ErrorSignal, IndexOptions, IndexPlan,
};
use bomac::testing::turbofan;
use bomac::BomacError;
use nalgebra::DMatrix;

mod direct;

/// What a test case adds to the plain loop.
#[derive(Clone, Copy, Default)]
struct Extras {
    limits: bool,
    projection: bool,
    /// Rows of an output matrix C (None: y = x).
    c_rows: Option<usize>,
    /// Added to the plant's A diagonal (positive: less stable).
    shift: f64,
}

fn mat(r: usize, c: usize, f: impl Fn(usize, usize) -> f64) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, f)
}

fn diag(k: usize, v: f64) -> DMatrix<f64> {
    DMatrix::identity(k, k) * v
}

/// A synthetic (n, m, q) loop (as `bomac::testing::synthetic`) in which every law
/// and plant parameter moves with `s` ∈ [0, 1].
fn synthetic(
    kind: AdaptiveKind,
    n: usize,
    m: usize,
    q: usize,
    s: f64,
    x: Extras,
) -> ClosedLoop<AnyLaw> {
    let am = mat(n, n, |i, j| {
        if i == j {
            -3.0 - i as f64
        } else {
            0.2 * (i as f64 - j as f64)
        }
    });
    let bm = mat(n, q, |i, j| 1.0 + 0.1 * (i + 2 * j) as f64);
    let b = mat(n, m, |i, j| {
        if i == j {
            1.5
        } else {
            0.3 - 0.05 * (i * m + j) as f64
        }
    });
    let a = mat(n, n, |i, j| {
        if i == j {
            -2.0
        } else {
            0.1 * ((i + j) % 3) as f64
        }
    });
    let (a_c, b_c, eps_c) = match kind {
        AdaptiveKind::Mrac => (a.clone(), b.clone(), 1.0),
        _ => (&a * 0.9, &b * 1.1, 0.1),
    };
    let law = AdaptiveLaw::new(&AdaptiveParams {
        kind,
        am: am.clone(),
        a_c,
        b_c,
        eps_c,
        k_x: mat(m, n, |i, j| 0.2 - 0.1 * (i + j) as f64 + 0.05 * s),
        k_r: mat(m, q, |i, j| 0.5 + 0.1 * (i * q + j) as f64 - 0.1 * s),
        p: diag(n, 0.05 * (1.0 + s)),
        u: diag(n, 2.0 - s),
        gamma_x: diag(n, 10.0 + 20.0 * s),
        gamma_r: diag(q, 10.0 - 5.0 * s),
        gamma_omega: diag(n, 20.0 * (1.0 + s)),
        gamma_lambda: diag(m, 5.0 + s),
        gamma: 0.01 * (1.0 + 3.0 * s),
        kappa: 0.02 * (1.0 - 0.5 * s),
        lambda_hat0: diag(m, 1.0 + 0.1 * s),
        theta_max: x.projection.then_some(0.05 + 0.2 * s),
        lambda_bounds: None,
    })
    .unwrap();
    let limits = x.limits.then(|| Limits {
        u_min: (0..m).map(|i| -0.2 - 0.05 * i as f64 - 0.1 * s).collect(),
        u_max: (0..m).map(|i| 0.15 + 0.05 * i as f64).collect(),
        rate: (0..m).map(|i| 0.5 + 0.3 * i as f64 + s).collect(),
    });
    let plant = Plant::new(&PlantParams {
        omega: Some(mat(n, m, |i, j| 0.05 * (1 + i + j) as f64 * (1.0 + s))),
        lambda: Some(mat(m, m, |i, j| if i == j { 0.8 - 0.2 * s } else { 0.05 })),
        c: x.c_rows.map(|k| {
            mat(k, n, |i, j| {
                if i == j {
                    1.0
                } else {
                    0.3 * (i + 1) as f64 - 0.1 * j as f64
                }
            })
        }),
        limits,
        ..PlantParams::ideal(
            &a + diag(n, x.shift),
            b,
            diag(m, -20.0 + 5.0 * s),
            0.1 * (1.0 - 0.4 * s),
        )
    })
    .unwrap();
    ClosedLoop::new(
        plant,
        ReferenceModel::new(&am, &bm).unwrap(),
        AnyLaw::Adaptive(law),
    )
    .unwrap()
}

/// The paper's 2×2 loop with γ, κ and the plant's Ω* varied by `s`.
fn paper(kind: AdaptiveKind, s: f64) -> ClosedLoop<AnyLaw> {
    let (am, bm) = turbofan::reference();
    let m = diag(2, -20.0);
    let d = turbofan::design(
        &turbofan::a(),
        &turbofan::b(),
        &m,
        turbofan::EPS,
        &am,
        &bm,
        &diag(2, 10.0),
        &diag(2, 1850.0),
    )
    .unwrap();
    let (a_c, b_c, eps_c) = match kind {
        AdaptiveKind::Mrac => (turbofan::a(), turbofan::b(), 1.0),
        _ => (d.a_p, d.b_p, turbofan::EPS),
    };
    let law = AdaptiveLaw::new(&AdaptiveParams {
        kind,
        am: am.clone(),
        a_c,
        b_c,
        eps_c,
        k_x: d.k_x,
        k_r: d.k_r,
        p: d.p,
        u: d.u,
        gamma_x: diag(2, 100.0),
        gamma_r: diag(2, 100.0),
        gamma_omega: DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1000.0, 50.0])),
        gamma_lambda: DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![45.0, 673.0])),
        gamma: 0.0005 + 0.02 * s,
        kappa: 0.02 - 0.0195 * s,
        lambda_hat0: diag(2, 1.0),
        theta_max: None,
        lambda_bounds: None,
    })
    .unwrap();
    let omega = mat(2, 2, |i, j| 0.3 * s * if i == j { 1.0 } else { -0.5 });
    ClosedLoop::new(
        turbofan::plant(Some(omega)).unwrap(),
        ReferenceModel::new(&am, &bm).unwrap(),
        AnyLaw::Adaptive(law),
    )
    .unwrap()
}

const KINDS: [AdaptiveKind; 3] = [AdaptiveKind::Bomac, AdaptiveKind::Ocm, AdaptiveKind::Mrac];

fn close(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

/// Every (build, width) this CPU runs the lane kernel at: each available
/// build at each of [`WIDTHS`], the baseline first.
fn every_build() -> Vec<(Isa, usize)> {
    let isas = Isa::ALL.into_iter().filter(|i| i.available());
    isas.flat_map(|i| WIDTHS.map(|w| (i, w))).collect()
}

/// The lane runs of every (build, width) against each other: the FMA builds
/// agree bit for bit at every width, and the baseline's bits do not depend
/// on the width either.
fn assert_builds_agree(runs: &[((Isa, usize), Vec<CaseIndices>)]) {
    let of = |fused: bool| {
        runs.iter()
            .filter(move |((i, _), _)| (*i != Isa::Baseline) == fused)
    };
    for fused in [false, true] {
        let mut them = of(fused);
        let Some((first, want)) = them.next() else {
            continue;
        };
        for (build, got) in them {
            let (g, w): (Vec<_>, Vec<_>) = (
                got.iter().map(bits).collect(),
                want.iter().map(bits).collect(),
            );
            assert_eq!(g, w, "{build:?} against {first:?}");
        }
    }
}

/// run_cases_at (lanes) on every (build, width) against run_case (scalar)
/// case by case: the baseline bit for bit, the FMA builds to 1e-12; and
/// run_cases (the chosen build) equal to its own build's run. Returns
/// run_cases's indices.
fn assert_lanes_equal_scalar(
    cases: &[ClosedLoop<AnyLaw>],
    opts: &RunOptions,
    signal: ErrorSignal,
    x0: &[f64],
    r: &[f64],
) -> Vec<CaseIndices> {
    let ny = bomac::plant::PlantModel::q(&cases[0].plant.dynamics);
    let scale: Vec<f64> = (0..ny).map(|i| 1.0 + 10.0 * i as f64).collect();
    // Percentages of values other than the scale.
    let index = IndexOptions {
        reference: Some((0..ny).map(|i| 0.5 + 20.0 * i as f64).collect()),
        ..IndexOptions::new(&scale, signal)
    };
    let q = cases[0].layout.q;
    let plan = IndexPlan::new(&index, r, q, opts.dt).unwrap();
    let want: Vec<_> = cases
        .iter()
        .map(|cl| run_case(cl, x0, r, opts, &plan).unwrap())
        .collect();
    let mut runs = Vec::new();
    for (isa, width) in every_build() {
        let lanes = run_cases_at(cases, x0, r, opts, &index, 2, isa, width).unwrap();
        for (i, (got, want)) in lanes.iter().zip(&want).enumerate() {
            let at = format!("case {i}, {isa:?} at {width} lanes");
            assert_eq!(
                got.diverged, want.diverged,
                "{at}: divergence step and time"
            );
            if isa == Isa::Baseline {
                assert_eq!(bits(got), bits(want), "{at}: the scalar path's bits");
            }
            for ((name, g), (_, w)) in got.by_name().into_iter().zip(want.by_name()) {
                assert_eq!(g.len(), w.len());
                for (a, b) in g.iter().zip(w) {
                    assert!(close(*a, *b), "{at} {name}: lanes {a:e}, scalar {b:e}");
                }
            }
        }
        runs.push(((isa, width), lanes));
    }
    assert_builds_agree(&runs);
    let chosen = Isa::chosen().unwrap();
    let lanes = run_cases(cases, x0, r, opts, &index, 2).unwrap();
    let own = runs
        .iter()
        .find(|(b, _)| *b == (chosen, chosen.width()))
        .unwrap();
    let (g, w): (Vec<_>, Vec<_>) = (
        lanes.iter().map(bits).collect(),
        own.1.iter().map(bits).collect(),
    );
    assert_eq!(g, w, "run_cases against its build {chosen:?}");
    lanes
}

/// Every case of `cases` goes through the lanes (none runs alone), at either width.
fn assert_all_in_lanes<C: bomac::controller::ControlLaw, P: bomac::plant::PlantModel>(
    cases: &[ClosedLoop<C, P>],
) {
    for width in WIDTHS {
        for w in lanes::plan(cases, width) {
            assert!(matches!(w, Work::Lanes(..)), "{w:?} runs alone");
        }
    }
}

#[test]
fn paper_loop_lanes_equal_scalar_for_every_law() {
    let dt = 1e-3;
    let r = turbofan::mission(dt, 1.5);
    // 7 cases: one full group of 4 and one of 3.
    for kind in KINDS {
        let cases: Vec<_> = (0..7).map(|i| paper(kind, i as f64 / 6.0)).collect();
        assert_all_in_lanes(&cases);
        for (hold, signal) in [
            (Hold::Linear, ErrorSignal::Command),
            (Hold::Zero, ErrorSignal::Reference),
        ] {
            let res = assert_lanes_equal_scalar(
                &cases,
                &RunOptions::new(dt, hold),
                signal,
                &[0.0, 0.0],
                &r,
            );
            assert!(res.iter().all(|c| c.diverged.is_none() && c.mae[0] > 0.0));
        }
    }
}

#[test]
fn lanes_equal_the_direct_computation_of_every_index() {
    // A command with a step, ramps and holds; percentages of values other
    // than the scale; both error signals; one group of lanes per law.
    let dt = 1e-3;
    let r = direct::command(dt);
    let opts = RunOptions::new(dt, Hold::Linear);
    let reference = [9000.0, 15000.0];
    // Every (build, width) once, the laws in turn (each law on at least one).
    for ((isa, width), kind) in every_build().into_iter().zip(KINDS.into_iter().cycle()) {
        // One full group at the width.
        let cases: Vec<_> = (0..width)
            .map(|i| paper(kind, i as f64 / (width - 1) as f64))
            .collect();
        assert_all_in_lanes(&cases);
        for signal in [ErrorSignal::Command, ErrorSignal::Reference] {
            let index = IndexOptions {
                reference: Some(reference.to_vec()),
                ..IndexOptions::new(&[10065.0, 12832.0], signal)
            };
            let got = run_cases_at(&cases, &[0.0, 0.0], &r, &opts, &index, 1, isa, width).unwrap();
            for (i, (cl, got)) in cases.iter().zip(&got).enumerate() {
                let want = direct::of_run(
                    cl,
                    &[0.0, 0.0],
                    &r,
                    &opts,
                    signal == ErrorSignal::Command,
                    &index.scale,
                    &reference,
                    index.steady_window,
                    index.tol,
                );
                for ((name, g), w) in got.by_name().iter().zip(&want) {
                    for (a, b) in g.iter().zip(w) {
                        assert!(
                            direct::close(*a, *b, 1e-12),
                            "{kind:?} {signal:?} {isa:?} at {width}, case {i} {name}: lanes {a:e}, direct {b:e}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn other_sizes_limits_projection_and_output_matrix() {
    let dt = 2e-3;
    let steps = 400;
    let r_of = |q: usize| -> Vec<f64> {
        (0..=steps)
            .flat_map(|k| (0..q).map(move |j| 0.3 * ((k as f64 * dt) * (1.0 + j as f64)).sin()))
            .collect()
    };
    let extras = [
        Extras::default(),
        Extras {
            limits: true,
            ..Extras::default()
        },
        Extras {
            projection: true,
            ..Extras::default()
        },
        Extras {
            c_rows: Some(2),
            limits: true,
            projection: true,
            ..Extras::default()
        },
    ];
    for (n, m, q) in bomac::sweep::lanes::LANE_SIZES {
        for kind in KINDS {
            for x in extras {
                let ny = x.c_rows.unwrap_or(n);
                let signal = if ny == q {
                    ErrorSignal::Command
                } else {
                    ErrorSignal::Reference
                };
                // 6 cases: groups of 4 and 2 (or one of 6 at 8 lanes).
                let cases: Vec<_> = (0..6)
                    .map(|i| synthetic(kind, n, m, q, i as f64 / 5.0, x))
                    .collect();
                assert_all_in_lanes(&cases);
                let x0: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
                assert_lanes_equal_scalar(
                    &cases,
                    &RunOptions::new(dt, Hold::Linear),
                    signal,
                    &x0,
                    &r_of(q),
                );
            }
        }
    }
}

#[test]
fn a_case_diverging_mid_run_leaves_its_lane_alone() {
    let dt = 2e-3;
    let r = turbofan::mission(dt, 3.0);
    for kind in KINDS {
        // An unstable plant in some lanes of each group (5 cases: 4 + 1 alone,
        // 9: 4 + 4 + 1; at 8 lanes 5, and 8 + 1); the bound is low enough to
        // be crossed mid-run.
        for count in [5, 9] {
            let cases: Vec<_> = (0..count)
                .map(|i| {
                    let shift = if i % 3 == 1 { 20.0 + i as f64 } else { 0.0 };
                    synthetic(
                        kind,
                        2,
                        2,
                        2,
                        i as f64 / 8.0,
                        Extras {
                            shift,
                            ..Extras::default()
                        },
                    )
                })
                .collect();
            let mut opts = RunOptions::new(dt, Hold::Linear);
            opts.divergence_bound = 1e3;
            let res =
                assert_lanes_equal_scalar(&cases, &opts, ErrorSignal::Command, &[0.0, 0.0], &r);
            let steps = r.len() / 2 - 1;
            for (i, c) in res.iter().enumerate() {
                match c.diverged {
                    Some((step, t)) => {
                        assert!(i % 3 == 1, "case {i} should not diverge");
                        assert!(1 < step && step < steps, "case {i} diverged at step {step}");
                        assert_eq!(t, step as f64 * dt);
                        assert!(c.mae.iter().all(|v| v.is_nan()));
                    }
                    None => assert!(i % 3 != 1, "case {i} should diverge"),
                }
            }
        }
    }
}

#[test]
fn cases_the_lanes_do_not_cover_run_alone() {
    let base = || synthetic(AdaptiveKind::Bomac, 2, 2, 2, 0.5, Extras::default());
    let noisy = {
        let c = synthetic(AdaptiveKind::Bomac, 2, 2, 2, 0.5, Extras::default());
        let plant = Plant::new(&PlantParams {
            noise: Some(SensorNoise {
                std: vec![1e-3, 0.0],
                seed: 7,
            }),
            ..PlantParams::ideal(turbofan::a(), turbofan::b(), diag(2, -20.0), 0.1)
        })
        .unwrap();
        ClosedLoop::new(plant, c.reference.clone(), c.law.clone()).unwrap()
    };
    let fixed_gain = {
        let c = base();
        let ss = StateSpaceLaw::new(
            &DMatrix::zeros(0, 0),
            &DMatrix::zeros(0, 4),
            &DMatrix::zeros(2, 0),
            &mat(2, 4, |i, j| 0.1 * (i + j) as f64),
            2,
            2,
        )
        .unwrap();
        ClosedLoop::new(c.plant.clone(), c.reference.clone(), AnyLaw::StateSpace(ss)).unwrap()
    };
    // Five lane-able cases among the others: one group of 4, the fifth in a
    // group of its own (at 8 lanes one group of 5); a 3×2×2 loop has no lane kernel.
    let big = synthetic(AdaptiveKind::Mrac, 3, 2, 2, 0.0, Extras::default());
    assert!(lanes::lane_key(&big).is_none());
    let cases = vec![base(), noisy, base(), fixed_gain, base(), base(), base()];
    let key = lanes::lane_key(&cases[0]).unwrap();
    for (width, groups) in [
        (NARROW, vec![vec![0, 2, 4, 5], vec![6]]),
        (WIDE, vec![vec![0, 2, 4, 5, 6]]),
    ] {
        let plan = lanes::plan(&cases, width);
        assert_eq!(
            plan.iter().filter(|w| matches!(w, Work::Alone(_))).count(),
            2,
            "{plan:?}"
        );
        for g in groups {
            assert!(plan.contains(&Work::Lanes(key, g)), "{width}: {plan:?}");
        }
    }
    let r = turbofan::mission(1e-3, 1.0);
    assert_lanes_equal_scalar(
        &cases,
        &RunOptions::new(1e-3, Hold::Linear),
        ErrorSignal::Command,
        &[0.0, 0.0],
        &r,
    );
}

#[test]
fn cases_of_different_structure_form_separate_groups() {
    let with = |x: Extras, s: f64| synthetic(AdaptiveKind::Bomac, 2, 2, 2, s, x);
    let lim = Extras {
        limits: true,
        ..Extras::default()
    };
    for width in WIDTHS {
        let cases: Vec<_> = (0..2 * width)
            .map(|i| {
                with(
                    if i % 2 == 0 { lim } else { Extras::default() },
                    i as f64 / 16.0,
                )
            })
            .collect();
        let plan = lanes::plan(&cases, width);
        assert_eq!(plan.len(), 2, "{plan:?}");
        let evens: Vec<usize> = (0..width).map(|i| 2 * i).collect();
        let odds: Vec<usize> = evens.iter().map(|i| i + 1).collect();
        assert!(plan.contains(&Work::Lanes(lanes::lane_key(&cases[0]).unwrap(), evens)));
        assert!(plan.contains(&Work::Lanes(lanes::lane_key(&cases[1]).unwrap(), odds)));
    }
}

/// NARROW paper loops of BOMAC (s = i/4), one group of lanes.
fn paper_bomac_lane() -> Vec<ClosedLoop<AnyLaw>> {
    (0..NARROW)
        .map(|i| paper(AdaptiveKind::Bomac, i as f64 / 4.0))
        .collect()
}

/// The errors of run_cases (lanes, one worker) and of run_case on `cases[0]`
/// (scalar), scale 1 and the command error signal; both runs must fail.
fn errors_on_both_paths(
    cases: &[ClosedLoop<AnyLaw>],
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
) -> (BomacError, BomacError) {
    let index = IndexOptions::new(&[1.0, 1.0], ErrorSignal::Command);
    let lanes = run_cases(cases, x0, r, opts, &index, 1).unwrap_err();
    let plan = IndexPlan::new(&index, r, 2, opts.dt).unwrap();
    let alone = run_case(&cases[0], x0, r, opts, &plan).unwrap_err();
    (lanes, alone)
}

#[test]
fn lanes_poll_the_interrupt_as_the_scalar_path() {
    fn stop() -> bool {
        true
    }
    let cases = paper_bomac_lane();
    assert_all_in_lanes(&cases);
    let r = turbofan::mission(1e-3, 5.0);
    let mut opts = RunOptions::new(1e-3, Hold::Linear);
    opts.interrupt = Some(std::sync::Arc::new(stop));
    let (err, alone) = errors_on_both_paths(&cases, &[0.0, 0.0], &r, &opts);
    match (err, alone) {
        (BomacError::Interrupted { step, t }, BomacError::Interrupted { step: s1, t: t1 }) => {
            assert_eq!((step, t), (s1, t1));
            assert_eq!(step, bomac::simulate::INTERRUPT_POLL_STEPS - 1);
        }
        other => panic!("expected two interrupts, got {other:?}"),
    }
}

#[test]
fn bad_x0_is_the_same_error_on_both_paths() {
    let cases = paper_bomac_lane();
    let r = turbofan::mission(1e-3, 0.1);
    let opts = RunOptions::new(1e-3, Hold::Linear);
    let (lanes, alone) = errors_on_both_paths(&cases, &[0.0, f64::NAN], &r, &opts);
    assert_eq!(lanes.to_string(), alone.to_string());
    assert!(lanes.to_string().contains("x0"));
}

/// A CaseIndices as bits, for exact comparison (NaN included).
fn bits(c: &CaseIndices) -> Vec<u64> {
    c.by_name()
        .iter()
        .flat_map(|(_, v)| v.iter().map(|x| x.to_bits()))
        .collect()
}

#[test]
fn kernel_builds_agree_the_baseline_bit_for_bit_with_the_scalar_path() {
    let dt = 2e-3;
    let r: Vec<f64> = (0..=300)
        .flat_map(|k| {
            [
                0.3 * (k as f64 * dt).sin(),
                -0.2 * (2.0 * k as f64 * dt).cos(),
            ]
        })
        .collect();
    let opts = RunOptions::new(dt, Hold::Linear);
    let plan = IndexPlan::new(
        &IndexOptions::new(&[1.0, 2.0], ErrorSignal::Command),
        &r,
        2,
        dt,
    )
    .unwrap();
    let all = Extras {
        limits: true,
        projection: true,
        ..Extras::default()
    };
    let available: Vec<_> = Isa::ALL.into_iter().filter(|i| i.available()).collect();
    assert_eq!(available[0], Isa::Baseline);
    assert!(Isa::best().available());
    for kind in KINDS {
        for x in [Extras::default(), all] {
            let mut runs = Vec::new();
            for width in WIDTHS {
                let cases: Vec<_> = (0..width)
                    .map(|i| synthetic(kind, 2, 2, 2, i as f64 / WIDE as f64, x))
                    .collect();
                let (key, group) = match &lanes::plan(&cases, width)[..] {
                    [Work::Lanes(key, group)] => (*key, group.clone()),
                    other => panic!("expected one lane group, got {other:?}"),
                };
                let run = |isa| {
                    let (x0, opts) = (&[0.1, 0.0], &opts);
                    lanes::run_group_at(isa, width, &cases, key, &group, x0, &r, opts, &plan)
                        .unwrap()
                };
                // The baseline is unfused: the scalar path's bits, case by case.
                let base = run(Isa::Baseline);
                for (i, got) in base.iter().enumerate() {
                    let alone = run_case(&cases[i], &[0.1, 0.0], &r, &opts, &plan);
                    let at = format!("baseline lane {i} of {width}, {kind:?}");
                    assert_eq!(bits(got), bits(&alone.unwrap()), "{at}");
                    assert!(got.mae.iter().all(|&x| x > 0.0));
                }
                // The FMA builds: within 1e-12 of the baseline.
                for &isa in &available[1..] {
                    let got = run(isa);
                    for (g, b) in got.iter().zip(&base) {
                        for (x, y) in bits(g).into_iter().zip(bits(b)) {
                            let (x, y) = (f64::from_bits(x), f64::from_bits(y));
                            let at = format!("{isa:?} at {width}, {kind:?}");
                            assert!(close(x, y), "{at}: {x:e} against the baseline's {y:e}");
                        }
                    }
                    // The first 4 cases are the same at both widths.
                    runs.push(((isa, width), got[..NARROW].to_vec()));
                }
                runs.push(((Isa::Baseline, width), base[..NARROW].to_vec()));
            }
            // The FMA builds equal each other, and the baseline itself, at either width.
            assert_builds_agree(&runs);
        }
    }
    let cases = paper_bomac_lane();
    let key = lanes::lane_key(&cases[0]).unwrap();
    let (x0, r0) = (&[0.0, 0.0], &r);
    for isa in Isa::ALL.into_iter().filter(|i| !i.available()) {
        let err = lanes::run_group_on(isa, &cases, key, &[0], x0, r0, &opts, &plan);
        assert!(
            matches!(err, Err(BomacError::InvalidArgument { .. })),
            "{isa:?}: {err:?}"
        );
    }
    // A width no build is compiled at.
    let err = lanes::run_group_at(Isa::Baseline, 3, &cases, key, &[0], x0, r0, &opts, &plan);
    match err {
        Err(BomacError::InvalidArgument { ref name, .. }) => assert_eq!(name, "width"),
        other => panic!("width 3: {other:?}"),
    }
}

#[test]
fn a_malformed_lane_group_is_refused_not_a_panic() {
    let dt = 2e-3;
    let r = vec![0.0; 2 * 11];
    let opts = RunOptions::new(dt, Hold::Linear);
    let plan = IndexPlan::new(
        &IndexOptions::new(&[1.0, 1.0], ErrorSignal::Command),
        &r,
        2,
        dt,
    )
    .unwrap();
    let mut cases = paper_bomac_lane();
    // A case of another lane key: MRAC's law beside BOMAC's.
    cases.push(paper(AdaptiveKind::Mrac, 0.0));
    let key = lanes::lane_key(&cases[0]).unwrap();
    let l = NARROW;
    assert_ne!(lanes::lane_key(&cases[l]), Some(key));
    for width in WIDTHS {
        let too_many: Vec<usize> = (0..=width).map(|i| i % l).collect();
        for group in [vec![], too_many, vec![l + 3], vec![0, l]] {
            let (isa, x0) = (Isa::Baseline, &[0.0, 0.0]);
            let err = lanes::run_group_at(isa, width, &cases, key, &group, x0, &r, &opts, &plan);
            match err {
                Err(BomacError::InvalidArgument { ref name, .. }) => assert_eq!(name, "group"),
                other => panic!("group {group:?} at {width}: {other:?}"),
            }
        }
    }
}

#[test]
fn a_kernel_build_is_chosen_by_name_and_a_bad_name_is_refused() {
    assert_eq!(Isa::from_name("auto").unwrap(), Isa::best());
    assert_eq!(Isa::from_name("").unwrap(), Isa::best());
    assert_eq!(Isa::from_name("baseline").unwrap(), Isa::Baseline);
    for (name, isa) in [("avx2", Isa::Avx2), ("avx512", Isa::Avx512)] {
        match Isa::from_name(name) {
            Ok(got) => assert!(got == isa && isa.available(), "{name}: {got:?}"),
            Err(e) => {
                assert!(!isa.available(), "{name}: {e}");
                assert!(e
                    .to_string()
                    .starts_with("BOMAC_SIMD: this CPU does not run"));
            }
        }
    }
    let e = Isa::from_name("AVX2").unwrap_err();
    assert!(e
        .to_string()
        .starts_with("BOMAC_SIMD: must be 'auto', 'baseline', 'avx2' or 'avx512'"));
}

/// The parameter bounds after each step, per lane: on the adversarial loop
/// (where the continuous projection alone leaves the θ_max ball and Λ̂
/// changes sign), θ_max alone, θ_max with Λ̂ bounds, and Λ̂ bounds inside a
/// wide ball, three lane keys. The lanes equal the scalar path (the baseline
/// build bit for bit), and differ from the rule without the post-step bound.
#[test]
fn lanes_put_the_parameters_back_inside_their_bounds_after_each_step_as_the_scalar_path() {
    let dt = 1e-3;
    let r = adversarial::command(dt, 3.0);
    let x0 = [0.0, 0.0];
    let opts = RunOptions::new(dt, Hold::Linear);
    let lam = Some((0.25, 1.6));
    let mut cases = Vec::new();
    for (count, theta_max, bounds) in [(5, 0.9, None), (5, 0.9, lam), (3, 3.0, lam)] {
        for i in 0..count {
            cases.push(adversarial::closed_loop(
                i as f64 / 4.0,
                Some(theta_max),
                bounds,
            ));
        }
    }
    assert_all_in_lanes(&cases);
    let res = assert_lanes_equal_scalar(&cases, &opts, ErrorSignal::Command, &x0, &r);
    assert!(res.iter().all(|c| c.diverged.is_none()));
    // The bounds act: without the post-step bound the first case leaves the
    // ball, and its indices differ.
    let loose = adversarial::continuous_only(0.0, Some(0.9));
    let mut st = bomac::closed_loop::Stepper::new(loose.clone(), &x0).unwrap();
    let rec = bomac::simulate::simulate(&mut st, &x0, &r, None, &opts, 1)
        .unwrap()
        .recording;
    let n = adversarial::max_norms(&rec);
    assert!(n.iter().any(|n| *n > 1.001 * 0.9), "{n:?}");
    let scale = [1.0, 11.0];
    let index = IndexOptions::new(&scale, ErrorSignal::Command);
    let plan = IndexPlan::new(&index, &r, loose.layout.q, opts.dt).unwrap();
    let loose = run_case(&loose, &x0, &r, &opts, &plan).unwrap();
    assert!((loose.mae[0] - res[0].mae[0]).abs() > 1e-6 * res[0].mae[0]);
    // The baseline build at either width: each lane the scalar path's bits.
    for width in WIDTHS {
        for w in lanes::plan(&cases, width) {
            let Work::Lanes(key, group) = w else {
                panic!("{w:?} runs alone")
            };
            let (isa, x0) = (Isa::Baseline, &x0);
            let got =
                lanes::run_group_at(isa, width, &cases, key, &group, x0, &r, &opts, &plan).unwrap();
            for (g, &i) in got.iter().zip(&group) {
                let alone = run_case(&cases[i], x0, &r, &opts, &plan).unwrap();
                let at = format!("baseline lane of case {i} at {width}, {key:?}");
                assert_eq!(bits(g), bits(&alone), "{at}");
            }
        }
    }
}
