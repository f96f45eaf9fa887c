"""The 30 s engine mission at 1 kHz from Python with the paper's BOMAC, with
and without the engine's default limit protection: medians of 7 interleaved
repeats in one warm process (trims cached, extension loaded), and their ratio.

    python benches/engine_mission.py
"""

import statistics
import time

import bomac


def main() -> None:
    cases = {
        p: bomac.presets.turbofan("slc", plant="nonlinear", protection=p) for p in (True, False)
    }
    for case in cases.values():
        case.simulate(record_every=10)  # warm-up
    times: dict[bool, list[float]] = {True: [], False: []}
    for _ in range(7):
        for protected, case in cases.items():
            t0 = time.perf_counter()
            case.simulate()
            times[protected].append(time.perf_counter() - t0)
    for protected in (True, False):
        t = times[protected]
        label = "protected" if protected else "unprotected"
        print(f"{label}: median {statistics.median(t):.3f} s (min {min(t):.3f}, max {max(t):.3f})")
    ratio = statistics.median(a / b for a, b in zip(times[True], times[False]))
    print(f"protected / unprotected: median ratio {ratio:.2f}")


if __name__ == "__main__":
    main()
