//! The per-call latency distribution of the real-time step in Rust: p50,
//! p99, p99.9 and max over 10⁶ calls of `HeldController::step` (the paper's
//! 2×2 BOMAC law, what `bomac.RealTimeController.step` runs) and of the
//! closed loop's checked step, interleaved in blocks, each call timed alone
//! with `Instant`; the timer's own cost (an empty call) is printed first, to
//! subtract.
//!
//!     cargo bench --features testing --bench realtime_tail -- [--calls 1000000] [--cpu 1]
//!
//! `--cpu` pins the thread to one core (`sched_setaffinity`, Linux), so the
//! scheduler does not move it mid-measurement.

use bomac::closed_loop::Stepper;
use bomac::controller::ReferenceModel;
use bomac::controller::{AdaptiveKind, AnyLaw};
use bomac::realtime::HeldController;
use bomac::testing::turbofan;
use std::hint::black_box;
use std::time::Instant;

/// Pins the calling thread to `cpu`; false if the kernel refused.
#[cfg(target_os = "linux")]
fn pin(cpu: usize) -> bool {
    // cpu_set_t: 1024 bits. Declared here rather than through the libc crate,
    // which the package does not depend on.
    extern "C" {
        fn sched_setaffinity(pid: i32, cpusetsize: usize, mask: *const u64) -> i32;
    }
    let mut mask = [0u64; 16];
    if cpu >= 1024 {
        return false;
    }
    mask[cpu / 64] |= 1 << (cpu % 64);
    // SAFETY: pid 0 is this thread; the mask is a valid cpu_set_t of its size.
    unsafe { sched_setaffinity(0, std::mem::size_of_val(&mask), mask.as_ptr()) == 0 }
}

#[cfg(not(target_os = "linux"))]
fn pin(_cpu: usize) -> bool {
    false
}

fn arg(args: &[String], name: &str) -> Option<usize> {
    let i = args.iter().position(|a| a == name)?;
    args.get(i + 1)?.replace('_', "").parse().ok()
}

fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

/// Times `calls` calls of `f` one by one into `out` (ns).
fn measure(out: &mut Vec<u64>, calls: usize, mut f: impl FnMut()) {
    for _ in 0..calls {
        let t0 = Instant::now();
        f();
        out.push(t0.elapsed().as_nanos() as u64);
    }
}

fn percentile(sorted: &[u64], p: f64) -> u64 {
    let i = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
    sorted[i]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let calls = arg(&args, "--calls").unwrap_or(1_000_000);
    let blocks = arg(&args, "--blocks").unwrap_or(10).max(1);
    let pinned = match arg(&args, "--cpu") {
        Some(cpu) if pin(cpu) => format!("pinned to CPU {cpu}"),
        Some(cpu) => format!("pinning to CPU {cpu} refused"),
        None => "not pinned".into(),
    };

    let (am, bm) = turbofan::reference();
    let law = AnyLaw::Adaptive(turbofan::law(AdaptiveKind::Bomac).expect("paper law"));
    let reference = ReferenceModel::new(&am, &bm).expect("reference model");
    let mut ctrl = HeldController::new(reference, law, &[0.0, 0.0]).expect("controller");
    let mut st =
        Stepper::new(turbofan::closed_loop().expect("loop"), &[0.0, 0.0]).expect("stepper");
    let (x, r) = ([0.01, -0.02], [-0.1, -0.05]);
    let mut v = [0.0; 2];

    let names = [
        "timer alone",
        "HeldController::step",
        "Stepper::step_checked",
    ];
    let mut times: Vec<Vec<u64>> = (0..names.len())
        .map(|_| Vec::with_capacity(calls))
        .collect();
    let mut scratch = Vec::with_capacity(10_000);
    let block = (calls / blocks).max(1);
    let mut run = |k: usize, out: &mut Vec<u64>, n: usize| match k {
        0 => measure(out, n, || {
            black_box(&v);
        }),
        1 => measure(out, n, || {
            let ok = ctrl.step(black_box(&x), black_box(&r), 1e-3, 1e6, &mut v);
            black_box((ok.is_ok(), &v));
        }),
        _ => measure(out, n, || {
            let ok = st.step_checked(black_box(1e-3), [&r, &r, &r], 1e6);
            black_box((ok.is_ok(), &st.y));
        }),
    };
    for k in 0..names.len() {
        scratch.clear();
        run(k, &mut scratch, 10_000); // warm-up
    }
    for _ in 0..blocks {
        for (k, t) in times.iter_mut().enumerate() {
            run(k, t, block);
        }
    }

    println!(
        "CPU: {}; {pinned}; {} calls of each in {blocks} interleaved blocks",
        cpu_name(),
        block * blocks
    );
    println!(
        "{:24} {:>7} {:>7} {:>7} {:>8}  ns   p99/p50 p99.9/p50",
        "step", "p50", "p99", "p99.9", "max"
    );
    for (name, t) in names.iter().zip(times.iter_mut()) {
        t.sort_unstable();
        let (p50, p99, p999) = (
            percentile(t, 50.0),
            percentile(t, 99.0),
            percentile(t, 99.9),
        );
        let max = *t.last().expect("calls > 0");
        println!(
            "{name:24} {p50:7} {p99:7} {p999:7} {max:8}       {:5.2} {:7.2}",
            p99 as f64 / p50.max(1) as f64,
            p999 as f64 / p50.max(1) as f64
        );
    }
}
