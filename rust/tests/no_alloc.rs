//! The step loop must not allocate: a counting global allocator checks it.

use bomac::closed_loop::Stepper;
use bomac::turbofan;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread, so allocations of the test harness's other threads don't count.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn ten_thousand_steps_allocate_nothing() {
    let cl = turbofan::closed_loop().unwrap();
    let mut st = Stepper::new(cl, &[0.0, 0.0]).unwrap();
    let r = [-0.1, -0.05];
    let before = ALLOCS.with(|c| c.get());
    for _ in 0..10_000 {
        st.step(1e-3, [&r, &r, &r]);
    }
    let after = ALLOCS.with(|c| c.get());
    assert_eq!(after - before, 0, "the step loop allocated");
    assert!(st.y.iter().all(|v| v.is_finite()));
}
