"""Peak RSS of a fresh process sweeping N cases of a 20-step mission:

    python benches/sweep_memory.py 1600; python benches/sweep_memory.py 20000
"""
import sys, resource, numpy as np, bomac
n = int(sys.argv[1])
case = bomac.presets.turbofan("slc", t_end=0.02)
g = np.linspace(0.0, 0.02, n)
bomac.sweep(case.plant, case.controller, case.r, case.dt, cases=[{"controller.gamma": float(v)} for v in g], progress=False)
print(n, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "MB")
