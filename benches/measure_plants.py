"""Speed of the plants beyond the linear one, medians in one run: the paper's
mission with the plant written as a Python FunctionPlant against the same plant
in Rust; the 30 s engine mission from Python; an engine sweep on 1 and 2
workers (repeats interleaved).

    python benches/measure_plants.py
"""

import statistics as st
import time

import numpy as np

import bomac
from bomac.cli.bench import median_time as med

case = bomac.presets.turbofan("slc", scenario="uncertain", t_end=35.0)
p = case.plant
A_eff = p.A + p.B @ p.Lambda @ p.Omega.T
B_eff = p.B @ p.Lambda
fp = bomac.FunctionPlant(lambda t, x, u: A_eff @ x + B_eff @ u, n=2, m=2, M=p.M, eps=p.eps)
lin = med(lambda: bomac.simulate(p, case.controller, case.r, dt=case.dt), 7)
fun = med(lambda: bomac.simulate(fp, case.controller, case.r, dt=case.dt), 3)
steps = len(case.r) - 1
print(
    f"35 s mission: Rust linear {lin * 1e3:.1f} ms ({lin / steps * 1e9:.0f} ns/step), "
    f"FunctionPlant {fun:.2f} s ({fun / steps * 1e6:.1f} us/step), ratio {fun / lin:.0f}x"
)
eng = bomac.presets.turbofan("slc", controller="fixed", plant="nonlinear", t_end=30.0)
te = med(lambda: eng.simulate(), 5)
print(
    f"30 s engine mission at 1 kHz (fixed gains, recorded): {te:.3f} s "
    f"({te / 30000 * 1e6:.2f} us/step incl. recording)"
)
engb = bomac.presets.turbofan("slc", controller="bomac", plant="nonlinear", t_end=30.0)


def run_b():
    """Steps the BOMAC engine run made: the whole mission, or up to its stop."""
    try:
        engb.simulate()
    except bomac.SimulationDiverged as e:
        return e.step
    return len(engb.t) - 1


k = run_b()
tb = med(run_b, 3)
flown = "flies the whole mission" if k == len(engb.t) - 1 else f"stops at step {k}"
print(f"engine mission with BOMAC (recorded): {flown}; {tb / k * 1e6:.2f} us/step")
grid = {"plant.eps": np.linspace(0.06, 0.12, 8)}
r = eng.r


def sw(w):
    return bomac.sweep(
        eng.plant, eng.controller, r, eng.dt, grid=grid, workers=w, progress=False, chunk_size=8
    )


res = sw(2)
print("diverged", res.diverged.tolist())
t1s, t2s = [], []
for _ in range(3):
    t0 = time.perf_counter()
    sw(1)
    t1s.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    sw(2)
    t2s.append(time.perf_counter() - t0)
print(
    f"engine sweep 8 cases x 30 s: 1 worker {st.median(t1s):.2f} s, "
    f"2 workers {st.median(t2s):.2f} s, speed-up {st.median(t1s) / st.median(t2s):.2f} "
    f"(per repeat {[round(a / b, 2) for a, b in zip(t1s, t2s)]})"
)
