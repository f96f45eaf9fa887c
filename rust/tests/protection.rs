//! Limit protection in the closed loop: a regulator holds its limit when the
//! controller drives against it, protection that never acts changes nothing
//! (hedged or not), and the protected engine step allocates nothing.

use bomac::closed_loop::Stepper;
use bomac::controller::AnyLaw;
use bomac::engine::gas::FlightCondition;
use bomac::engine::params::{EngineParams, Health};
use bomac::engine::plant::{EnginePlant, N_MONITORED};
use bomac::plant::{PlantModel, Protection, Regulator, Side};
use bomac::testing::turbofan;

mod common;

/// Index of T₄ in the engine's monitored outputs.
const T4: usize = 0;

fn engine_loop(protection: Option<Protection>) -> Stepper<AnyLaw, EnginePlant> {
    let engine = EnginePlant::new(
        EngineParams::calibrated(),
        FlightCondition::SLS,
        Health::default(),
    )
    .unwrap();
    let mut cl = turbofan::bomac_flying(engine).unwrap();
    cl.plant.set_protection(protection).unwrap();
    Stepper::new(cl, &[0.0, 0.0]).unwrap()
}

fn t4_limit(limit: f64, hedge: bool) -> Protection {
    let reg = Regulator {
        name: "T4 max".into(),
        input: 0,
        output: T4,
        limit,
        is_max: true,
        gain: 2e-3,
        side: Side::Upper,
    };
    Protection::new(vec![reg], vec![], hedge, 2, N_MONITORED).unwrap()
}

/// T₄ after `steps` steps at command r, and the largest T₄ on the way.
fn fly(st: &mut Stepper<AnyLaw, EnginePlant>, r: [f64; 2], steps: usize) -> (f64, f64) {
    let mut z = [0.0; N_MONITORED];
    let mut peak = f64::NEG_INFINITY;
    for _ in 0..steps {
        st.step(1e-3, [&r, &r, &r]);
        assert!(st.check(1e6).is_ok(), "{:?}", st.take_plant_failure());
        let l = st.cl.layout;
        let (x, u) = (st.y[l.x..l.u].to_vec(), st.y[l.u..l.xm].to_vec());
        st.cl.plant.dynamics.monitored(&x, &u, &mut z);
        peak = peak.max(z[T4]);
    }
    (z[T4], peak)
}

#[test]
fn a_t4_regulator_holds_its_limit_when_the_controller_asks_for_more() {
    // 3 % more fan speed than full thrust needs more T₄ than trim + 20 K.
    let mut free = engine_loop(None);
    let mut z = [0.0; N_MONITORED];
    free.cl
        .plant
        .dynamics
        .monitored(&[0.0; 2], &[0.0; 2], &mut z);
    let limit = z[T4] + 20.0;
    let r = [0.03, 0.03];
    let (_, free_peak) = fly(&mut free, r, 6000);
    assert!(
        free_peak > limit + 20.0,
        "unprotected T4 peak {free_peak} vs limit {limit}"
    );

    let mut held = engine_loop(Some(t4_limit(limit, true)));
    let (end, peak) = fly(&mut held, r, 6000);
    // Held within 1 K at the end (the regulator integrates through the
    // actuator), and never more than 10 K over on the way.
    assert!((end - limit).abs() < 1.0, "T4 {end} vs limit {limit}");
    assert!(peak < limit + 10.0, "T4 peak {peak} vs limit {limit}");
}

#[test]
fn protection_that_never_acts_changes_nothing_bit_for_bit() {
    let r = [-0.05, -0.03];
    let mut plain = engine_loop(None);
    let mut idle_limit = engine_loop(Some(t4_limit(5000.0, false)));
    let mut hedged = engine_loop(Some(t4_limit(5000.0, true)));
    for _ in 0..2000 {
        plain.step(1e-3, [&r, &r, &r]);
        idle_limit.step(1e-3, [&r, &r, &r]);
        hedged.step(1e-3, [&r, &r, &r]);
    }
    assert_eq!(plain.y, idle_limit.y);
    assert_eq!(plain.y, hedged.y);
}

#[test]
fn the_protected_engine_step_allocates_nothing() {
    let mut st = engine_loop(Some(t4_limit(1750.0, true)));
    let r = [0.02, 0.02];
    st.step(1e-3, [&r, &r, &r]); // the Newton's first Jacobian is built here
    let allocated = common::allocations_in(|| {
        for _ in 0..500 {
            st.step(1e-3, [&r, &r, &r]);
        }
    });
    assert_eq!(allocated, 0, "the protected step allocated");
}

#[test]
fn a_plant_refuses_protection_built_for_other_sizes() {
    let mut plant = turbofan::plant(None).unwrap();
    // The linear plant has no monitored outputs.
    let p = Protection::new(vec![], vec![], true, 2, 3).unwrap();
    let e = plant.set_protection(Some(p)).unwrap_err();
    assert!(e.to_string().contains("monitored outputs"), "{e}");
    assert_eq!(plant.dynamics.n_monitored(), 0);
}
