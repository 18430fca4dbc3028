"""η (7.4) and the constraint check against hand-made trajectories with known answers."""

import numpy as np
import pytest

from prolong.analysis import check_constraints, efficiency
from prolong.control import SetpointLimits
from prolong.simulation.closed_loop import ClosedLoopResult, PlantMode
from prolong.systems.discretize import Hold

LIMITS = SetpointLimits.symmetric(1.0, 0.1, 0.05)


def _result(x0, *, u=None, du=None, du_k=None, mode=PlantMode.CONTINUOUS, t=None):
    t = np.linspace(0.0, 2.0, x0.size) if t is None else t
    K = 10
    x = np.zeros((x0.size, 5))
    x[:, 0] = x0
    zeros = np.zeros(x0.size)
    return ClosedLoopResult(
        mode=mode,
        hold=Hold.FOH,
        Ts=0.2,
        t=t,
        x=x,
        r=zeros,
        delta_u=zeros if du is None else du,
        u=zeros if u is None else u,
        v=zeros,
        t_k=0.2 * np.arange(K),
        delta_u_k=np.zeros(K) if du_k is None else du_k,
        status=(),
        iterations=np.zeros(K, dtype=int),
        rho_k=np.zeros(K),
        clipped=np.zeros(K, dtype=bool),
    )


def test_efficiency_of_scaled_currents_is_one_minus_the_squared_ratio():
    """x_rec = 0.8 x_nom gives η = 1 - 0.64 whatever the waveform; a whole number of
    periods of sin² averages to A²/2 (trapezoid on a fine grid, discrete: the mean)."""
    t = np.linspace(0.0, 2.0, 4001)
    nom = _result(3.0 * np.sin(2 * np.pi * 2.0 * t), t=t)
    rec = _result(2.4 * np.sin(2 * np.pi * 2.0 * t), t=t)
    assert efficiency(nom, rec, state=0, t_from=0.5) == pytest.approx(0.36, rel=1e-12)
    assert nom.mean_square(0, 0.5) == pytest.approx(4.5, rel=1e-6)
    d = _result(np.array([1.0, 2.0, 3.0]), mode=PlantMode.DISCRETE)
    assert d.mean_square(0) == pytest.approx(14.0 / 3.0)
    assert efficiency(nom, nom, state=0, t_from=0.0) == 0.0


def test_constraint_check_finds_each_violation_and_its_size():
    """Each limit broken on its own by a known amount is reported with that amount; a
    trajectory exactly on the limits is fine."""
    n = 21
    on_limits = _result(np.zeros(n), u=np.full(n, 1.0), du=np.full(n, -0.1))
    assert check_constraints(on_limits, LIMITS, tol=0.0).ok
    cases = {
        "u above": ({"u": np.r_[np.zeros(n - 1), 1.03]}, 0.03),
        "u below": ({"u": np.r_[-1.02, np.zeros(n - 1)]}, 0.02),
        "du": ({"du": np.r_[np.zeros(5), 0.125, np.zeros(n - 6)]}, 0.025),
        "rate": ({"du_k": np.r_[0.0, 0.05, 0.11, np.zeros(7)]}, 0.06),  # 0.11 -> 0: -0.11
    }
    for name, (kw, size) in cases.items():
        rep = check_constraints(_result(np.zeros(n), **kw), LIMITS, tol=1e-12)
        assert not rep.ok, name
        assert rep.violation == pytest.approx(size, abs=1e-12), name
    hot = _result(np.r_[np.zeros(n - 1), 21.5])
    assert check_constraints(hot, LIMITS, state=0, state_limit=20.0).violation == pytest.approx(1.5)
    assert check_constraints(hot, LIMITS).ok  # the state is checked only when asked
