//! The step loop must not allocate: a counting global allocator checks it.

use bomac::closed_loop::Stepper;
use bomac::turbofan;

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
    use bomac::controller::{AdaptiveKind, AnyLaw};
    use bomac::plant::ReferenceModel;
    use bomac::realtime::HeldController;
    let (am, bm) = turbofan::reference();
    let law = AnyLaw::Adaptive(turbofan::law(AdaptiveKind::Bomac).unwrap());
    let mut rt =
        HeldController::new(ReferenceModel::new(&am, &bm).unwrap(), law, &[0.0, 0.0]).unwrap();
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
