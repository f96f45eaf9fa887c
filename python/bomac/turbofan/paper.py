"""The numbers the paper reports (section IV of the paper), for comparison only.

Nothing in bomac computes or tunes toward these: reports print them beside
our own results, labelled as the paper's.
"""

from __future__ import annotations

__all__ = ["TABLES", "CLAIMS", "DESIGN", "TABLE_RATE_HZ", "TABLE_RECORD_S"]

#: Tables 1–2 of the paper (r/min), SLC mission, under the paper's column
#: names. The "ITAE" column is not a time-weighted integral: it is 30.01 times
#: the MAE in all six rows, which is Σ|e_k|·Δt over mean|e_k| for 3,001 samples
#: at 100 Hz (0–30 s). So it is the IAE of those samples (r/min·s), and MAE and
#: RMSE are means over them (docs/theory.md, "Indices").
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
#: for SLC and for the high-altitude conditions. Its steady-state claims are
#: about settling back at full thrust: the final hold of the mission.
CLAIMS: dict[str, dict[str, list[tuple[str, float, bool]]]] = {
    "slc": {
        "N_f": [
            ("final_steady_state_error_pct", 0.01, False),
            ("max_dynamic_error_pct", 2.0, False),
            ("overshoot_pct", 0.32, False),
        ],
        "N_c": [
            ("final_steady_state_error_pct", 0.01, False),
            ("max_dynamic_error_pct", 1.0, False),
            ("overshoot_pct", 0.15, False),
        ],
    },
    "high-altitude": {
        "N_f": [
            ("final_steady_state_error_pct", 0.01, False),
            ("max_dynamic_error_pct", 3.0, False),
            ("overshoot_pct", 0.4, True),
        ],
        "N_c": [
            ("final_steady_state_error_pct", 0.01, False),
            ("max_dynamic_error_pct", 1.5, True),
            ("overshoot_pct", 0.15, False),
        ],
    },
}

#: The record the paper's Tables 1–2 were computed on: 100 Hz samples, 0–30 s.
TABLE_RATE_HZ = 100.0
TABLE_RECORD_S = 30.0

#: The design matrices the paper prints (section IV), as printed, with the
#: unit of the last printed digit. Its printing is not always rounded
#: (B_P[0, 1] = 6.16848… is printed 6.1684), so a match is "within one unit".
DESIGN: dict[str, tuple[list[list[float]], float]] = {
    "A_P": ([[-20.0, 0.0], [0.0, -20.0]], 1.0),
    "B_P": ([[4.6485, 6.1684], [3.7333, 0.1384]], 1e-4),
    "K_x": ([[-0.232, -9.464], [-1.685, -0.504]], 1e-3),
    "K_r": ([[0.108, 14.975], [5.020, -3.649]], 1e-3),
    "P": ([[0.05, 0.0], [0.0, 0.05]], 1e-2),
    "U": ([[9.25, 0.0], [0.0, 9.25]], 1e-2),
}
