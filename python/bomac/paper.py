"""The numbers the paper reports (section IV of the paper), for comparison only.

Nothing in bomac computes or tunes toward these: reports print them beside
our own results, labelled as the paper's.
"""

from __future__ import annotations

__all__ = ["TABLES", "CLAIMS"]

#: Tables 1–2 of the paper (r/min; ITAE in r/min·s²), SLC mission.
TABLES: dict[str, dict[str, dict[str, float]]] = {
    "N_f": {
        "bomac": {"MAE": 29.96, "RMSE": 58.98, "ITAE": 898.95},
        "lmi-ogsc": {"MAE": 113.51, "RMSE": 172.58, "ITAE": 3406.31},
        "mu-synthesis": {"MAE": 114.82, "RMSE": 189.43, "ITAE": 3445.84},
    },
    "N_c": {
        "bomac": {"MAE": 25.44, "RMSE": 44.44, "ITAE": 763.36},
        "lmi-ogsc": {"MAE": 80.59, "RMSE": 126.66, "ITAE": 2418.37},
        "mu-synthesis": {"MAE": 118.84, "RMSE": 187.64, "ITAE": 3566.36},
    },
}

#: The paper's claims for BOMAC: (index, bound in %, inclusive?) per output,
#: for SLC and for the high-altitude conditions.
CLAIMS: dict[str, dict[str, list[tuple[str, float, bool]]]] = {
    "slc": {
        "N_f": [("steady_state_error_pct", 0.01, False), ("max_dynamic_error_pct", 2.0, False),
                ("overshoot_pct", 0.32, False)],
        "N_c": [("steady_state_error_pct", 0.01, False), ("max_dynamic_error_pct", 1.0, False),
                ("overshoot_pct", 0.15, False)],
    },
    "high-altitude": {
        "N_f": [("steady_state_error_pct", 0.01, False), ("max_dynamic_error_pct", 3.0, False),
                ("overshoot_pct", 0.4, True)],
        "N_c": [("steady_state_error_pct", 0.01, False), ("max_dynamic_error_pct", 1.5, True),
                ("overshoot_pct", 0.15, False)],
    },
}
