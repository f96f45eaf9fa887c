"""The turbofan's signals (section IV of the paper): names, units and the
design values that normalise them. Shared by the linear presets and the
nonlinear engine, below both.

The linear turbofan (47) is normalised by the full-thrust design values about
the full-thrust trim, so its signals have trim = scale = the design value:
physical = design·(1 + x). The nonlinear engine declares its own trims
(:class:`bomac.engine.EnginePlant`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "DESIGN_X",
    "DESIGN_U",
    "OUTPUT_NAMES",
    "INPUT_NAMES",
    "OUTPUT_UNITS",
    "INPUT_UNITS",
    "SIGNALS",
]

#: Design values (trim at full thrust): N_f, N_c in rpm; W_f in kg/s, A_8 in m².
DESIGN_X = np.array([10065.0, 12832.0])
DESIGN_U = np.array([1.144, 0.298058])
OUTPUT_NAMES = ("N_f", "N_c")
INPUT_NAMES = ("W_f", "A_8")
OUTPUT_UNITS = ("rpm", "rpm")
INPUT_UNITS = ("kg/s", "m²")

#: The linear turbofan's signal names, units, scales and trims (trim = scale
#: = the full-thrust design value), as :class:`~bomac.Plant` keywords.
SIGNALS: dict[str, Any] = dict(
    output_names=OUTPUT_NAMES,
    output_units=OUTPUT_UNITS,
    output_scale=tuple(DESIGN_X),
    output_trim=tuple(DESIGN_X),
    input_names=INPUT_NAMES,
    input_units=INPUT_UNITS,
    input_scale=tuple(DESIGN_U),
    input_trim=tuple(DESIGN_U),
)
