"""Builders of the tests' own plants, designs and clusters that more than one
test file uses: each is defined once here, so the files that share a case
share its numbers."""

from __future__ import annotations

import contextlib

import numpy as np

import bomac


def m_below_n_case():
    """A random design of n = 3 states, m = 2 inputs (M = −20, ε = 0.1) and an Ω*:
    (A, B, Am, Bm, design, Ω*)."""
    rng = np.random.default_rng(3)
    A3 = -3 * np.eye(3) + 0.3 * rng.normal(size=(3, 3))
    B3 = rng.normal(size=(3, 2))
    Am, Bm = bomac.reference_model(A3, B3, np.eye(2, 3), poles=[-4, -5, -6])
    d = bomac.design(A=A3, B=B3, M=-20.0, eps=0.1, Am=Am, Bm=Bm, Q=1.0, W=1.0)
    Om = 0.1 * rng.normal(size=(3, 2))
    return A3, B3, Am, Bm, d, Om


@contextlib.contextmanager
def local_cluster(n_workers):
    """A Dask client of a cluster of ``n_workers`` processes on this machine,
    one thread each, no dashboard (needs the ``distributed`` extra)."""
    import distributed

    with (
        distributed.LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def pass_through(m=2):
    """v = r: a ``StateSpaceController`` with no states whose output is the
    command itself, straight to the ``m`` actuators (no feedback; Am = −I,
    Bm = I, q = n = m)."""
    return bomac.StateSpaceController(
        A_c=np.zeros((0, 0)),
        B_c=np.zeros((0, 2 * m)),
        C_c=np.zeros((m, 0)),
        D_c=np.hstack([np.eye(m), np.zeros((m, m))]),
        Am=-np.eye(m),
        Bm=np.eye(m),
    )


def engine_design():
    """The engine's design point (Ma 0, sea level, design fan speed, nozzle at
    its design area): the trim whose N_f, N_c and W_f the idle's fractions
    are of."""
    return bomac.engine.trim(0.0, 0.0, N_f=bomac.engine.DESIGN_N_F, A_8=1.0)


def plant_3x2x2():
    """3 states, 2 inputs, 2 tracked outputs (the first and third state)."""
    A = np.array([[-2.0, 1.0, 0.0], [0.5, -3.0, 1.0], [0.0, 0.4, -1.5]])
    B = np.array([[1.0, 0.0], [0.2, 0.5], [0.0, 1.0]])
    C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return A, B, C


def plant_4x1x1():
    """4 states, 1 input, 1 output: a chain of lags."""
    A = np.array(
        [[-1.0, 0.0, 0.0, 0.0], [1.0, -2.0, 0.0, 0.0], [0.0, 1.0, -3.0, 0.0], [0.0, 0.0, 1.0, -4.0]]
    )
    B = np.array([[1.0], [0.0], [0.0], [0.0]])
    C = np.array([[0.0, 0.0, 0.0, 1.0]])
    return A, B, C


#: The tests' own tank: 4 states, 2 inputs, 2 tracked outputs (the first and
#: third state).
TANK_A = np.array([[-1.0, 0.5, 0, 0], [0, -2.0, 0.3, 0], [0, 0, -1.5, 0.4], [0.1, 0, 0, -3.0]])
TANK_B = np.array([[1.0, 0.0], [0.2, 0.5], [0.0, 1.0], [0.3, 0.2]])
TANK_C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])


def tank_reference_model():
    """(Am, Bm) of the tank from ``bomac.reference_model``, poles −3 … −6."""
    return bomac.reference_model(TANK_A, TANK_B, TANK_C, poles=[-3.0, -4.0, -5.0, -6.0])


def tank_plant(**kw):
    """The tank behind its slow actuator (M = −20, ε = 0.3); ``kw`` changes
    those or adds any other ``bomac.Plant`` argument (names, units, Λ, ...)."""
    return bomac.Plant(**{**dict(A=TANK_A, B=TANK_B, M=-20.0, eps=0.3, C=TANK_C), **kw})


def tank_design(**kw):
    """The design arguments of BOMAL (or OCM, MRAC) on the tank: M = −20,
    ε = 0.3, Q = 10, W = 100, rates 20, 20, 20, 10, γ = κ = 0.01; ``kw``
    changes any of them."""
    Am, Bm = tank_reference_model()
    args = dict(A=TANK_A, B=TANK_B, M=-20.0, eps=0.3, Am=Am, Bm=Bm, Q=10.0, W=100.0,
                Gamma_x=20.0, Gamma_r=20.0, Gamma_Omega=20.0, Gamma_Lambda=10.0,
                gamma=0.01, kappa=0.01)  # fmt: skip
    return {**args, **kw}


def raw_zero_input_loop():
    """A raw-core plant with one state and no input, and a state-space law of
    no state for it: the smallest pair the core accepts (m = 0)."""
    from bomac import _core

    plant = _core.PlantCore(
        a=-np.eye(1), b=np.zeros((1, 0)), actuator=_core.ActuatorCore(np.zeros((0, 0)), 1.0)
    )
    law = _core.LawCore.state_space(
        a_c=np.zeros((0, 0)),
        b_c=np.zeros((0, 2)),
        c_c=np.zeros((0, 0)),
        d_c=np.zeros((0, 2)),
        am=-np.eye(1),
        bm=np.eye(1),
    )
    return plant, law
