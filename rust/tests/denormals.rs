//! A loop that decays toward 0 never carries subnormal floats (they would
//! make every later step 10–20× slower on x86): runs flush them to zero.

use bomac::closed_loop::Stepper;
use bomac::simulate::{run, Hold, Observer, RunOptions, Sample};
use bomac::testing::turbofan;

/// Counts subnormal entries of the whole closed-loop state over a run.
struct Subnormals(usize);

impl<C> Observer<C> for Subnormals {
    const NEEDS_V: bool = false;
    fn observe(&mut self, _law: &C, s: &Sample<'_>) {
        self.0 += s.y.iter().filter(|v| v.is_subnormal()).count();
    }
}

#[test]
fn a_long_decay_at_zero_command_holds_no_subnormal_state() {
    let cl = turbofan::closed_loop().unwrap();
    let mut st = Stepper::new(cl, &[0.01, 0.01]).unwrap();
    // 400 s at 1 ms: the errors decay like e^(−t/τ) far below 1e-308.
    let steps = 400_000;
    let r = vec![0.0; 2 * (steps + 1)];
    let mut seen = Subnormals(0);
    run(
        &mut st,
        &r,
        None,
        &RunOptions::new(1e-3, Hold::Zero),
        &mut seen,
    )
    .unwrap();
    let zeros = st.y.iter().filter(|v| **v == 0.0).count();
    assert_eq!(seen.0, 0, "subnormal entries seen during the run");
    assert!(zeros > 0, "the decay reached zero: {:?}", st.y);
}
