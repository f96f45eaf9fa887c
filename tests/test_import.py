"""``import bomac`` loads none of the heavy optional modules: each is imported
where it is used (benches/import_time.py measures the time)."""

import subprocess
import sys

HEAVY = ("scipy", "matplotlib", "pandas", "cvxpy", "dask", "control", "numba")


def test_import_bomac_loads_no_heavy_module():
    code = f"import sys, bomac; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
