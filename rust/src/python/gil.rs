//! How Rust enters Python from the threads that run its loops: fairly to
//! Python's main thread, and never once the interpreter shuts down.
//!
//! **Fairness.** Workers that call a Python function at every stage take and
//! release the GIL thousands of times a second. CPython hands the GIL on
//! only to a thread that has waited a switch interval with no switch at
//! all, so a main thread waiting for it (to run its Ctrl-C handler, or a
//! sweep's signal watcher) could wait seconds while the workers pass it
//! among themselves. So every [`PERIOD`] the workers other than the main
//! thread close a gate: none takes the GIL again until all have left it and
//! [`PAUSE`] has passed with the GIL free of them (or [`MAX_CLOSED`] at the
//! most), and whoever else waits for it takes it then. That costs the
//! workers about PAUSE/PERIOD (2.5 %) of their GIL time.
//!
//! **Shutdown.** Once it has begun, Rust never enters Python again from a
//! thread other than the one shutting it down.
//!
//! A thread that takes the GIL while the interpreter finalises is ended by
//! CPython with `pthread_exit`, whose unwinding aborts the process when it
//! meets Rust's panic guards ("FATAL: exception not rethrown"); after
//! finalisation, pyo3 panics ("The Python interpreter is not initialized").
//! Either can hit a run in a daemon thread at program exit. So `_core`
//! registers an `atexit` hook, which runs before finalisation starts: it
//! raises [`EXITING`] and waits (GIL released, at most [`EXIT_WAIT`]) for the
//! Python calls Rust has in flight to return. After it:
//!
//! - [`attach`] refuses to enter Python (a callback plant then fails, and a
//!   run's interrupt check says stop);
//! - [`detached`] does not return into Python: the thread parks until the
//!   process exits, as CPython itself does with daemon threads.
//!
//! The thread that runs the hook (the main thread) goes on as usual.

use pyo3::prelude::*;
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering::SeqCst};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Raised by the `atexit` hook.
static EXITING: AtomicBool = AtomicBool::new(false);
/// The thread that ran the hook: it finalises the interpreter, and may use it.
static EXIT_THREAD: OnceLock<std::thread::ThreadId> = OnceLock::new();
/// Threads inside a Python call made from Rust ([`attach`]) or returning
/// into Python from [`detached`].
static IN_PYTHON: AtomicUsize = AtomicUsize::new(0);
/// How long the hook waits for those calls (a callback that never returns
/// must not hold the exit forever).
const EXIT_WAIT: Duration = Duration::from_secs(2);

thread_local! {
    /// This thread's entries in [`IN_PYTHON`] (nested: a callback that runs a
    /// simulation that calls back).
    static DEPTH: Cell<usize> = const { Cell::new(0) };
}

/// Registers the hook (at import of `_core`).
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let hook = wrap_pyfunction!(at_exit, m)?;
    m.py().import("atexit")?.call_method1("register", (hook,))?;
    Ok(())
}

/// The `atexit` hook (see the module documentation).
#[pyfunction]
#[pyo3(name = "_at_exit")]
fn at_exit(py: Python<'_>) {
    let _ = EXIT_THREAD.set(std::thread::current().id());
    EXITING.store(true, SeqCst);
    py.detach(|| {
        let start = Instant::now();
        while IN_PYTHON.load(SeqCst) > 0 && start.elapsed() < EXIT_WAIT {
            std::thread::sleep(Duration::from_millis(1));
        }
    });
}

/// Whether this thread must keep out of Python: the interpreter is shutting
/// down (or gone) and this is not the thread shutting it down.
pub(crate) fn refused() -> bool {
    // SAFETY: Py_IsInitialized may be called at any time, without the GIL.
    let gone = unsafe { pyo3::ffi::Py_IsInitialized() } == 0;
    gone || (EXITING.load(SeqCst) && EXIT_THREAD.get() != Some(&std::thread::current().id()))
}

/// Counts this thread into [`IN_PYTHON`], then checks [`refused`] (in that
/// order: the hook raises the flag and then reads the count, so one of the
/// two sees the other). `false`: refused, and counted out again.
fn enter() -> bool {
    IN_PYTHON.fetch_add(1, SeqCst);
    if refused() {
        IN_PYTHON.fetch_sub(1, SeqCst);
        return false;
    }
    DEPTH.with(|d| d.set(d.get() + 1));
    true
}

fn leave() {
    DEPTH.with(|d| d.set(d.get() - 1));
    IN_PYTHON.fetch_sub(1, SeqCst);
}

/// `Python::attach(f)`, or None when the interpreter is shutting down.
/// Outside the main thread, waits at the fairness gate first (unless it is
/// inside a Python call already: a callback that runs a simulation).
pub(crate) fn attach<R>(f: impl for<'py> FnOnce(Python<'py>) -> R) -> Option<R> {
    let worker = !super::errors::is_main_thread() && DEPTH.with(|d| d.get()) == 0;
    if worker {
        gate::pass();
    }
    if !enter() {
        return None;
    }
    struct Leave(bool);
    impl Drop for Leave {
        fn drop(&mut self) {
            if self.0 {
                gate::left();
            }
            leave();
        }
    }
    if worker {
        gate::entered();
    }
    let _leave = Leave(worker);
    Some(Python::attach(f))
}

/// Time between two gates.
const PERIOD: Duration = Duration::from_millis(20);
/// How long the GIL is left free of the workers at a gate.
const PAUSE: Duration = Duration::from_micros(500);
/// The longest a gate stays closed (a Python call that holds the GIL for
/// long must not stop the other workers longer).
const MAX_CLOSED: Duration = Duration::from_millis(5);

/// The fairness gate (see the module documentation). Times are nanoseconds
/// since [`gate::origin`], offset by one so that 0 means "none".
mod gate {
    use super::{Duration, Instant, OnceLock, MAX_CLOSED, PAUSE, PERIOD};
    use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering::SeqCst};

    /// Workers inside a Python call.
    static HOLDERS: AtomicUsize = AtomicUsize::new(0);
    /// When the gate closed (0: open).
    static CLOSED: AtomicU64 = AtomicU64::new(0);
    /// Since when no worker has held the GIL while the gate is closed (0: not yet).
    static FREE_SINCE: AtomicU64 = AtomicU64::new(0);
    /// When the next gate closes.
    static NEXT: AtomicU64 = AtomicU64::new(0);

    fn origin() -> Instant {
        static ORIGIN: OnceLock<Instant> = OnceLock::new();
        *ORIGIN.get_or_init(Instant::now)
    }

    fn now() -> u64 {
        origin().elapsed().as_nanos() as u64 + 1
    }

    fn nanos(d: Duration) -> u64 {
        d.as_nanos() as u64
    }

    fn open(now: u64) {
        NEXT.store(now + nanos(PERIOD), SeqCst);
        CLOSED.store(0, SeqCst);
    }

    /// Returns when this worker may take the GIL.
    pub(super) fn pass() {
        loop {
            let t = now();
            let closed = CLOSED.load(SeqCst);
            if closed == 0 {
                let next = NEXT.load(SeqCst);
                if next == 0 {
                    let _ = NEXT.compare_exchange(0, t + nanos(PERIOD), SeqCst, SeqCst);
                    return;
                }
                if t < next || CLOSED.compare_exchange(0, t, SeqCst, SeqCst).is_err() {
                    return;
                }
                FREE_SINCE.store(0, SeqCst);
                continue;
            }
            if t.saturating_sub(closed) >= nanos(MAX_CLOSED) {
                open(t);
                return;
            }
            if HOLDERS.load(SeqCst) == 0 {
                let free = FREE_SINCE.load(SeqCst);
                if free == 0 {
                    let _ = FREE_SINCE.compare_exchange(0, t, SeqCst, SeqCst);
                } else if t.saturating_sub(free) >= nanos(PAUSE) {
                    open(t);
                    return;
                }
            }
            std::thread::sleep(Duration::from_micros(50));
        }
    }

    pub(super) fn entered() {
        HOLDERS.fetch_add(1, SeqCst);
        // A worker that passed before the gate closed: the pause starts again.
        if CLOSED.load(SeqCst) != 0 {
            FREE_SINCE.store(0, SeqCst);
        }
    }

    pub(super) fn left() {
        HOLDERS.fetch_sub(1, SeqCst);
    }
}

/// Runs `f` without the GIL (`py.detach`), then returns into Python, unless
/// the interpreter has begun shutting down meanwhile: then this thread parks
/// for good, as CPython parks its own threads at exit, rather than be ended
/// inside Rust.
pub(crate) fn detached<T: Send, F: Send + FnOnce() -> T>(py: Python<'_>, f: F) -> T {
    let out = py.detach(move || {
        let out = f();
        if !enter() {
            park_for_good();
        }
        out
    });
    // Back in Python, holding the GIL: no longer on the way in.
    leave();
    out
}

/// Parks this thread until the process exits, first counting out whatever
/// Python calls it was inside (so the hook does not wait for them).
fn park_for_good() -> ! {
    let depth = DEPTH.with(|d| d.replace(0));
    IN_PYTHON.fetch_sub(depth, SeqCst);
    loop {
        std::thread::park();
    }
}
