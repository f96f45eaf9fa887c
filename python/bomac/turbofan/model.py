"""The paper's turbofan model (its section IV, (47)-(50)) and the flight
conditions it is flown at: data only, below the presets and the baselines
that are designed on it."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["TURBOFAN", "CONDITIONS"]

#: The paper's numbers (its section IV, (47)-(50)).
TURBOFAN: dict[str, Any] = dict(
    A=np.array([[-6.5499, 5.5686], [0.1298, -3.7204]]),
    B=np.array([[0.4829, 1.9816], [0.6643, -0.01428]]),
    eps=0.1,
    M=-20.0 * np.eye(2),
    Am=-10.0 * np.eye(2),
    Bm=10.0 * np.eye(2),
    Q=10.0 * np.eye(2),
    W=1850.0 * np.eye(2),
    Gamma_x=100.0 * np.eye(2),
    Gamma_r=100.0 * np.eye(2),
    Gamma_Omega=np.diag([1000.0, 50.0]),
    Gamma_Lambda=np.diag([45.0, 673.0]),
    gamma=0.005,
    kappa=0.005,
)

#: Flight conditions (name → Mach, altitude m); ours, after the paper's SLC and
#: high-altitude cases.
CONDITIONS: dict[str, tuple[float, float]] = {
    "slc": (0.0, 0.0),
    "ma0.5-h5": (0.5, 5000.0),
    "ma1.0-h10": (1.0, 10000.0),
}
