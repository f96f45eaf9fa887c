//! The step loop must not allocate: a counting global allocator checks it.

use bomac::closed_loop::Stepper;
use bomac::testing::turbofan;

mod common;

#[test]
fn ten_thousand_steps_allocate_nothing() {
    let cl = turbofan::closed_loop().unwrap();
    let mut st = Stepper::new(cl, &[0.0, 0.0]).unwrap();
    let r = [-0.1, -0.05];
    let allocated = common::allocations_in(|| {
        for _ in 0..10_000 {
            st.step(1e-3, [&r, &r, &r]);
        }
        // The checked step of the step-by-step ClosedLoop (only a divergence,
        // which writes its message, allocates).
        for _ in 0..1_000 {
            st.step_checked(1e-3, [&r, &r, &r], 1e6).unwrap();
        }
    });
    assert_eq!(allocated, 0, "the step loop allocated");
    assert!(st.y.iter().all(|v| v.is_finite()));
}

#[test]
fn dynamic_size_path_allocates_nothing_either() {
    use bomac::dims::Dynamic;
    let cl = turbofan::closed_loop().unwrap();
    let mut st = Stepper::new(cl, &[0.0, 0.0]).unwrap();
    let r = [-0.1, -0.05];
    let d = Dynamic { n: 2, m: 2, q: 2 };
    let allocated = common::allocations_in(|| {
        for _ in 0..10_000 {
            st.step_with(d, 1e-3, [&r, &r, &r]);
        }
    });
    assert_eq!(allocated, 0, "the dynamic-size step allocated");
    assert!(st.y.iter().all(|v| v.is_finite()));
}

#[test]
fn real_time_controller_step_allocates_nothing() {
    let mut rt = turbofan::held_controller().unwrap();
    let (x, r) = ([0.01, -0.02], [-0.1, -0.05]);
    let mut v = [0.0; 2];
    let allocated = common::allocations_in(|| {
        for _ in 0..10_000 {
            rt.step(&x, &r, 1e-3, 1e6, &mut v).unwrap().unwrap();
        }
    });
    assert_eq!(allocated, 0, "RealTimeController's step allocated");
    assert!(v.iter().all(|v| v.is_finite()) && v.iter().any(|v| *v != 0.0));
}

#[test]
fn the_real_time_step_allocates_nothing_at_any_size_on_either_path() {
    // The whole per-call path of `RealTimeController.step` below the
    // argument conversion: the size checks, the finite checks, the undo copy,
    // the RK4 step, the law's bounds and the divergence check; at the paper's
    // size on the fixed and the dynamic path, at other fixed sizes and at one
    // without a fixed path (5, 2, 3), over steps whose state moves (x and r
    // change every call).
    use bomac::dims::Dynamic;
    use bomac::realtime::HeldController;
    for (n, m, q) in [(2, 2, 2), (3, 2, 2), (4, 4, 4), (5, 2, 3)] {
        let cl = bomac::testing::synthetic::closed_loop(n, m, q).unwrap();
        let mut rt = HeldController::new(cl.reference, cl.law, &vec![0.0; n]).unwrap();
        let (mut x, mut r, mut v) = (vec![0.0; n], vec![0.0; q], vec![0.0; m]);
        let d = Dynamic { n, m, q };
        let allocated = common::allocations_in(|| {
            for k in 0..2_000 {
                let s = (k as f64 * 1e-2).sin();
                x.iter_mut()
                    .enumerate()
                    .for_each(|(i, xi)| *xi = 0.01 * s * (i + 1) as f64);
                r.iter_mut().for_each(|ri| *ri = -0.1 * s);
                rt.step(&x, &r, 1e-3, 1e6, &mut v).unwrap().unwrap();
                rt.step_with(d, &x, &r, 1e-3, 1e6, &mut v).unwrap().unwrap();
            }
        });
        assert_eq!(
            allocated,
            0,
            "the real-time step allocated at {:?}",
            (n, m, q)
        );
        assert!(v.iter().all(|v| v.is_finite()) && v.iter().any(|v| *v != 0.0));
    }
}

#[test]
fn the_engine_in_the_closed_loop_allocates_nothing_per_step() {
    use bomac::engine::gas::FlightCondition;
    use bomac::engine::params::{EngineParams, Health};
    use bomac::engine::plant::EnginePlant;
    use bomac::plant::AnyPlant;

    let engine = EnginePlant::new(
        EngineParams::calibrated(),
        FlightCondition::SLS,
        Health::default(),
    )
    .unwrap();
    // Boxed behind AnyPlant, as the Python bindings fly it.
    let cl = turbofan::bomac_flying(AnyPlant::Model(Box::new(engine))).unwrap();
    let mut st = Stepper::new(cl, &[0.0, 0.0]).unwrap();
    let r = [-0.02, -0.01];
    for _ in 0..100 {
        st.step(1e-3, [&r, &r, &r]); // the solver's warm start settles
    }
    let allocated = common::allocations_in(|| {
        for _ in 0..1_000 {
            st.step_checked(1e-3, [&r, &r, &r], 1e6).unwrap();
        }
    });
    assert_eq!(allocated, 0, "the engine's closed-loop step allocated");
}

#[test]
fn a_sweep_case_allocates_nothing_per_step_on_either_path() {
    // The indices' accumulators (every index, the command's holds read from
    // the plan made once per sweep): a run of twice the steps, on the scalar
    // path and in a lane group, allocates what the shorter one does.
    use bomac::simulate::{Hold, RunOptions};
    use bomac::sweep::lanes::{self, Work};
    use bomac::sweep::{run_case, ErrorSignal, IndexOptions, IndexPlan};
    let isa = lanes::Isa::best();
    let cases: Vec<_> = (0..isa.width())
        .map(|_| turbofan::closed_loop().unwrap())
        .collect();
    let (key, group) = match &lanes::plan(&cases, isa.width())[..] {
        [Work::Lanes(key, group)] => (*key, group.clone()),
        other => panic!("expected one lane group, got {other:?}"),
    };
    let index = IndexOptions::new(&[10065.0, 12832.0], ErrorSignal::Command);
    let count = |t_end: f64| {
        let dt = 1e-3;
        let r = turbofan::mission(dt, t_end);
        let plan = IndexPlan::new(&index, &r, 2, dt).unwrap();
        let opts = RunOptions::new(dt, Hold::Linear);
        let scalar = common::allocations_in(|| {
            run_case(&cases[0], &[0.0, 0.0], &r, &opts, &plan).unwrap();
        });
        let lanes = common::allocations_in(|| {
            lanes::run_group_on(isa, &cases, key, &group, &[0.0, 0.0], &r, &opts, &plan).unwrap();
        });
        (scalar, lanes)
    };
    assert_eq!(count(3.0), count(6.0), "a sweep case allocated per step");
}
