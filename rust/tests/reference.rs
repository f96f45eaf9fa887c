//! The core against trajectories of the independent NumPy reference.
//!
//! `rust/tests/fixtures/*.txt` are written by `tests/support/make_rust_fixtures.py`
//! from `tests/support/reference_numpy.py` (the law (43), the predictor (25), the
//! plant (1) with its slow actuator (2), RK4, and the extensions: actuator
//! limits, projection, seeded sensor noise, input disturbance, LTI
//! controllers). Each fixture holds the inputs of one run and the reference's
//! x, u, v, x_m, x̂, ΔK_x, ΔK_r, Ω_P, Λ̂ at every tenth step; the core must
//! reproduce them to 1e-12, so a change to the law fails `cargo test` alone.
//!
//! The format is deliberately trivial (no dependency): `s key text` or
//! `m key rows cols v v ...` (row-major) per line, `#` comments.

use bomac::closed_loop::{ClosedLoop, Stepper};
use bomac::controller::ReferenceModel;
use bomac::controller::{AdaptiveKind, AdaptiveLaw, AdaptiveParams, AnyLaw, StateSpaceLaw};
use bomac::plant::{Limits, Plant, PlantParams, SensorNoise};
use bomac::simulate::{simulate, Hold, Recording, RunOptions};
use nalgebra::DMatrix;
use std::collections::HashMap;
use std::path::PathBuf;

/// Both sides take the same RK4 steps in float64 and differ only in the order
/// of sums (the core folds Ω* into A and B into BΛ once): measured ≤ 1e-15
/// relative on every fixture. 1e-12 leaves a thousandfold margin for other
/// platforms' libm and FMA, and is far below any change to the law (≥ 1e-9).
const TOL: f64 = 1e-12;

/// Every fixture the generator writes; `all_fixtures_are_tested` keeps this
/// list and the directory in step.
const FIXTURES: &[&str] = &[
    "bomac_paper_linear",
    "bomac_paper_zero",
    "ocm_paper_linear",
    "mrac_paper_zero",
    "bomac_paper_limits_disturbance",
    "bomac_n3m2q2_limits_coupled_zero",
    "bomac_n3m2q2_projection",
    "bomac_n3m3q1_projection",
    "bomac_n3m2q2_lambda_bounds",
    "bomac_n3m2q2_noise_zero",
    "ocm_n3m1q2_linear",
    "mrac_n4m2q3_projection_zero",
    "statespace_n3m2q2_limits",
];

struct Fixture {
    name: String,
    strings: HashMap<String, String>,
    mats: HashMap<String, DMatrix<f64>>,
}

fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("rust/tests/fixtures")
}

impl Fixture {
    fn load(name: &str) -> Fixture {
        let path = fixtures_dir().join(format!("{name}.txt"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!(
                "{}: {e} (run tests/support/make_rust_fixtures.py)",
                path.display()
            )
        });
        let mut strings = HashMap::new();
        let mut mats = HashMap::new();
        for (no, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let mut it = line.split_whitespace();
            let tag = it.next().unwrap();
            let key = it
                .next()
                .unwrap_or_else(|| panic!("{name}:{no}: no key"))
                .to_string();
            match tag {
                "s" => {
                    strings.insert(key, it.collect::<Vec<_>>().join(" "));
                }
                "m" => {
                    let rows: usize = it.next().unwrap().parse().unwrap();
                    let cols: usize = it.next().unwrap().parse().unwrap();
                    let vals: Vec<f64> = it
                        .map(|v| {
                            v.parse()
                                .unwrap_or_else(|e| panic!("{name}:{no}: {v}: {e}"))
                        })
                        .collect();
                    assert_eq!(vals.len(), rows * cols, "{name}:{no}: {key}");
                    mats.insert(key, DMatrix::from_row_slice(rows, cols, &vals));
                }
                other => panic!("{name}:{no}: unknown tag {other}"),
            }
        }
        Fixture {
            name: name.to_string(),
            strings,
            mats,
        }
    }

    fn mat(&self, key: &str) -> DMatrix<f64> {
        self.opt(key)
            .unwrap_or_else(|| panic!("{}: missing {key}", self.name))
    }

    fn opt(&self, key: &str) -> Option<DMatrix<f64>> {
        self.mats.get(key).cloned()
    }

    fn scalar(&self, key: &str) -> f64 {
        self.mat(key)[(0, 0)]
    }

    fn vec(&self, key: &str) -> Vec<f64> {
        self.mat(key).iter().copied().collect()
    }

    /// Row-major flattening (DMatrix iterates column-major).
    fn rows(&self, key: &str) -> Vec<f64> {
        self.mat(key).transpose().iter().copied().collect()
    }

    fn string(&self, key: &str) -> &str {
        self.strings
            .get(key)
            .unwrap_or_else(|| panic!("{}: missing {key}", self.name))
    }

    fn plant(&self) -> Plant {
        let mut p = PlantParams::ideal(
            self.mat("plant_a"),
            self.mat("plant_b"),
            self.mat("plant_m"),
            self.scalar("plant_eps"),
        );
        p.omega = self.opt("plant_omega");
        p.lambda = self.opt("plant_lambda");
        if self.mats.contains_key("u_min") {
            p.limits = Some(Limits {
                u_min: self.vec("u_min"),
                u_max: self.vec("u_max"),
                rate: self.vec("u_rate"),
            });
        }
        if self.mats.contains_key("noise_std") {
            p.noise = Some(SensorNoise {
                std: self.vec("noise_std"),
                seed: self.string("noise_seed").parse().unwrap(),
            });
        }
        Plant::new(&p).unwrap()
    }

    fn law(&self) -> AnyLaw {
        let kind = match self.string("kind") {
            "statespace" => {
                let n = self.mat("am").nrows();
                let q = self.mat("bm").ncols();
                return AnyLaw::StateSpace(
                    StateSpaceLaw::new(
                        &self.mat("ss_a"),
                        &self.mat("ss_b"),
                        &self.mat("ss_c"),
                        &self.mat("ss_d"),
                        n,
                        q,
                    )
                    .unwrap(),
                );
            }
            "bomac" => AdaptiveKind::Bomac,
            "ocm" => AdaptiveKind::Ocm,
            "mrac" => AdaptiveKind::Mrac,
            other => panic!("{}: unknown kind {other}", self.name),
        };
        AnyLaw::Adaptive(AdaptiveLaw::new(&self.adaptive_params(kind)).unwrap())
    }

    fn adaptive_params(&self, kind: AdaptiveKind) -> AdaptiveParams {
        AdaptiveParams {
            kind,
            am: self.mat("am"),
            a_c: self.mat("a_c"),
            b_c: self.mat("b_c"),
            eps_c: self.scalar("eps_c"),
            k_x: self.mat("k_x"),
            k_r: self.mat("k_r"),
            p: self.mat("p"),
            u: self.mat("u"),
            gamma_x: self.mat("gamma_x"),
            gamma_r: self.mat("gamma_r"),
            gamma_omega: self.mat("gamma_omega"),
            gamma_lambda: self.mat("gamma_lambda"),
            gamma: self.scalar("gamma"),
            kappa: self.scalar("kappa"),
            lambda_hat0: self.mat("lambda_hat0"),
            theta_max: self.opt("theta_max").map(|t| t[(0, 0)]),
            lambda_bounds: self.opt("lambda_bounds").map(|b| (b[(0, 0)], b[(0, 1)])),
        }
    }
}

/// max |a − b| / max(1, max |b|), b the reference.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    let scale = b.iter().fold(1.0f64, |m, y| m.max(y.abs()));
    diff / scale
}

fn check(name: &str) {
    let f = Fixture::load(name);
    compare(&f, &run(&f, f.law()));
}

/// The fixture's run with `law` in place of its own.
fn run(f: &Fixture, law: AnyLaw) -> Recording {
    let reference = ReferenceModel::new(&f.mat("am"), &f.mat("bm")).unwrap();
    let cl = ClosedLoop::new(f.plant(), reference, law).unwrap();
    let x0 = f.vec("x0");
    let hold = Hold::parse(f.string("hold")).unwrap();
    let every = f.scalar("record_every") as usize;
    let d = f.opt("d").map(|_| f.rows("d"));
    let mut st = Stepper::new(cl, &x0).unwrap();
    let out = simulate(
        &mut st,
        &x0,
        &f.rows("r"),
        d.as_deref(),
        &RunOptions::new(f.scalar("dt"), hold),
        every,
    )
    .unwrap();
    assert!(out.diverged.is_none(), "{}: {:?}", f.name, out.diverged);
    out.recording
}

/// `rec` against the fixture's reference trajectories, to [`TOL`].
fn compare(f: &Fixture, rec: &Recording) {
    let name = &f.name;
    let samples = f.mat("expected_x").nrows();
    assert_eq!(rec.len, samples, "{name}: sample count");
    let got: [(&str, &[f64]); 9] = [
        ("x", &rec.x),
        ("u", &rec.u),
        ("v", &rec.v),
        ("x_m", &rec.x_m),
        ("x_hat", &rec.x_hat),
        ("dk_x", &rec.dk_x),
        ("dk_r", &rec.dk_r),
        ("omega_p", &rec.omega_p),
        ("lambda_hat", &rec.lambda_hat),
    ];
    let mut bad = Vec::new();
    for (key, values) in got {
        let want = f.rows(&format!("expected_{key}"));
        let err = rel_err(&values[..want.len()], &want);
        // NaN-safe: a NaN error fails too.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(err <= TOL) {
            bad.push(format!("{key}: {err:.3e}"));
        }
    }
    assert!(
        bad.is_empty(),
        "{name}: differs from the reference: {}",
        bad.join(", ")
    );
    // The run did something worth comparing.
    assert!(
        rec.x.iter().any(|v| v.abs() > 1e-3),
        "{name}: x stayed at 0"
    );
}

#[test]
fn bomac_paper_case_linear_hold_with_uncertainty_and_lambda_hat0() {
    check("bomac_paper_linear");
}

#[test]
fn bomac_paper_case_zero_hold() {
    check("bomac_paper_zero");
}

#[test]
fn ocm_paper_case_with_gamma() {
    check("ocm_paper_linear");
}

#[test]
fn mrac_paper_case_zero_hold_with_gamma() {
    check("mrac_paper_zero");
}

#[test]
fn bomac_position_and_rate_limits_with_input_disturbance() {
    check("bomac_paper_limits_disturbance");
}

#[test]
fn bomac_position_limits_of_a_coupled_actuator_zero_hold() {
    check("bomac_n3m2q2_limits_coupled_zero");
}

#[test]
fn bomac_projection_on_the_bound_and_back_inside_non_square() {
    check("bomac_n3m2q2_projection");
}

/// m = 3, q = 1: the projection of Λ̂ − Λ̂₀ over all nine entries, and a
/// single command (every other fixture has m ≤ 2 or q ≥ 2).
#[test]
fn bomac_projection_of_a_three_by_three_lambda_hat_single_command() {
    check("bomac_n3m3q1_projection");
}

/// Λ̂₂₂ held at λ_min (it would change sign) and Λ̂₁₁ at λ_max by
/// `lambda_bounds`, beside the θ_max ball on ΔK_r, Ω_P and Λ̂ − Λ̂₀.
#[test]
fn bomac_lambda_bounds_and_ball_act_together() {
    check("bomac_n3m2q2_lambda_bounds");
}

#[test]
fn bomac_seeded_sensor_noise_non_square_zero_hold() {
    check("bomac_n3m2q2_noise_zero");
}

#[test]
fn ocm_single_input_three_states() {
    check("ocm_n3m1q2_linear");
}

#[test]
fn mrac_projection_four_states_three_commands() {
    check("mrac_n4m2q3_projection_zero");
}

#[test]
fn state_space_controller_with_limits() {
    check("statespace_n3m2q2_limits");
}

#[test]
fn a_law_given_its_gamma_and_kappa_by_with_scalars_is_the_law_new_builds() {
    for (name, kind) in [
        ("bomac_paper_linear", AdaptiveKind::Bomac),
        ("ocm_paper_linear", AdaptiveKind::Ocm),
        ("mrac_paper_zero", AdaptiveKind::Mrac),
    ] {
        let f = Fixture::load(name);
        let p = f.adaptive_params(kind);
        let own = run(&f, AnyLaw::Adaptive(AdaptiveLaw::new(&p).unwrap()));
        // Built for other γ, κ, then given the fixture's: the reference's run.
        let other = AdaptiveLaw::new(&AdaptiveParams {
            gamma: 3.0 * p.gamma + 0.01,
            kappa: 2.0 * p.kappa + 0.01,
            ..p.clone()
        })
        .unwrap();
        let changed = other.with_scalars(Some(p.gamma), Some(p.kappa)).unwrap();
        let rec = run(&f, AnyLaw::Adaptive(changed));
        compare(&f, &rec);
        // And bit for bit the law `new` builds, as is a law changed by nothing.
        let kept = run(
            &f,
            AnyLaw::Adaptive(
                AdaptiveLaw::new(&p)
                    .unwrap()
                    .with_scalars(None, None)
                    .unwrap(),
            ),
        );
        for r in [&rec, &kept] {
            assert_eq!(
                (&r.x, &r.v, &r.dk_x, &r.omega_p, &r.lambda_hat),
                (&own.x, &own.v, &own.dk_x, &own.omega_p, &own.lambda_hat),
                "{name}"
            );
        }
    }
}

#[test]
fn all_fixtures_are_tested() {
    let mut found: Vec<String> = std::fs::read_dir(fixtures_dir())
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().into_string().unwrap();
            name.strip_suffix(".txt").map(str::to_string)
        })
        .collect();
    found.sort();
    let mut listed: Vec<String> = FIXTURES.iter().map(|s| s.to_string()).collect();
    listed.sort();
    assert_eq!(found, listed);
}

/// A valid adaptive parameter set of size (2, 2, 2) with γ, κ given.
fn params(gamma: f64, kappa: f64) -> AdaptiveParams {
    let i2 = DMatrix::<f64>::identity(2, 2);
    AdaptiveParams {
        kind: AdaptiveKind::Bomac,
        am: &i2 * -10.0,
        a_c: &i2 * -20.0,
        b_c: i2.clone(),
        eps_c: 0.1,
        k_x: i2.clone(),
        k_r: i2.clone(),
        p: i2.clone(),
        u: i2.clone(),
        gamma_x: i2.clone(),
        gamma_r: i2.clone(),
        gamma_omega: i2.clone(),
        gamma_lambda: i2.clone(),
        gamma,
        kappa,
        lambda_hat0: i2.clone(),
        theta_max: None,
        lambda_bounds: None,
    }
}

#[test]
fn adaptive_law_rejects_negative_or_non_finite_gamma_and_kappa() {
    assert!(AdaptiveLaw::new(&params(0.0, 0.0)).is_ok());
    for (gamma, kappa, name) in [
        (-1e-9, 0.0, "gamma"),
        (f64::NAN, 0.0, "gamma"),
        (0.0, -1e-9, "kappa"),
        (0.0, f64::NAN, "kappa"),
        (0.0, f64::INFINITY, "kappa"),
    ] {
        let err = AdaptiveLaw::new(&params(gamma, kappa))
            .err()
            .unwrap_or_else(|| panic!("gamma = {gamma}, kappa = {kappa} accepted"));
        assert!(err.to_string().starts_with(name), "{err}");
        // The same check when a built law is given new values.
        let err = AdaptiveLaw::new(&params(0.0, 0.0))
            .unwrap()
            .with_scalars(Some(gamma), Some(kappa))
            .err()
            .unwrap_or_else(|| panic!("with_scalars({gamma}, {kappa}) accepted"));
        assert!(err.to_string().starts_with(name), "{err}");
    }
}
