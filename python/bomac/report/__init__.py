"""Reproduce the paper's turbofan study: runs, indices, figures and a report.

:func:`reproduce` runs the FTS → idle → FTS mission (section IV of the paper) at every flight
condition, in every scenario, with every controller, and writes to ``out_dir``:

* ``metrics.json`` and ``metrics.csv`` — one row per condition × scenario ×
  controller × output with the keys of :data:`ROW_KEYS`;
* ``figures/*.png`` — the equivalents of the paper's Figs 3–19 and a summary;
* ``report.md`` — what was run, the figures, our indices beside the paper's
  Tables 1–2 and the paper's claims checked against our runs.

A run that diverges (:class:`bomac.SimulationDiverged`) gets NaN indices and
``diverged=True``; the report says when it stopped and goes on.

Our plant is the paper's linear model (47) scaled by flight-condition
similarity, not the paper's nonlinear engine, so the numbers differ from the
paper's; nothing is adjusted to match.

The floor above the library and the turbofan: ``reproduce`` (runs, rows, files),
``sections`` (one function per section of ``report.md``), ``theory`` (Theorem 1,
Remark 5), ``engine`` (the nonlinear engine's sections) and ``format`` (number
and table formatting).
"""

from .reproduce import (
    PAPER_TABLE_KEYS,
    ROW_KEYS,
    STRESS_MISSIONS,
    reproduce,
    write_rows,
)
from .sections import CLAIM_GROUPS, CLAIM_LABELS, claim_checks

__all__ = [
    "PAPER_TABLE_KEYS",
    "ROW_KEYS",
    "STRESS_MISSIONS",
    "CLAIM_GROUPS",
    "CLAIM_LABELS",
    "claim_checks",
    "reproduce",
    "write_rows",
]
