"""The set-point MPC of a system, from weights and limits given by state name.

``Q`` of (7.6)-(7.7) is diagonal: ``Q_ii = w_i / x_i²`` with ``w_i`` the weight of state
``i`` and ``x_i`` its normalizing value (its limit unless another is given), so that each
weighted state at its limit costs its weight; ``R = 1 / Δu_max²`` (7.7). With one weighted
state (the EMA's motor current) this is (7.7) exactly; with several it normalizes each
state by its own limit (Bryson's rule) rather than the whole vector by
``x_max' Q' x_max``, so that adding a state does not rescale the others. ``R`` is
:func:`prolong.control.weights.normalized_weights`' ``R`` for one input, ``1 / Δu_max²``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from prolong.control.constraints import SetpointLimits
from prolong.control.mpc import SetpointMPC, SolverFactory
from prolong.errors import ConfigError
from prolong.systems.discretize import Hold, discretize
from prolong.systems.roles import System

__all__ = ["diagonal_weights", "setpoint_mpc"]


def diagonal_weights(
    system: System,
    weights: Mapping[str, float],
    normalize: Mapping[str, float],
    du_max: float,
) -> tuple[np.ndarray, float]:
    """``(Q, R)`` of (7.7) from per-state weights and normalizing values.

    Raises
    ------
    ConfigError
        If no state has a positive weight, or a weight names a state that does not exist.
    """
    n = system.plant.n_x
    Q = np.zeros((n, n))
    for name, w in weights.items():
        j = system.index(name)
        x = float(normalize.get(name, 1.0))
        with np.errstate(all="ignore"):
            q = float(w) / (x * x) if x * x > 0 else np.inf
        if w > 0 and not (np.isfinite(q) and q > 0):
            raise ConfigError(
                f"the weight of {name!r} over its normalizing value {x!r} squared is not a "
                f"finite positive number ({q!r}): see [mpc.weights], [mpc.normalize] and "
                "[constraints.state_max]"
            )
        Q[j, j] = q
    if not np.any(np.diag(Q) > 0):
        raise ConfigError("the MPC weights give no state a positive weight ([mpc.weights])")
    du2 = float(du_max) * float(du_max)
    R = 1.0 / du2 if du2 > 0 else np.inf
    if not (np.isfinite(R) and R > 0):
        raise ConfigError(
            f"1 / du_max² is not a finite positive weight for du_max = {du_max!r} ([constraints])"
        )
    return Q, R


def setpoint_mpc(
    system: System,
    *,
    Ts: float,
    horizon: int,
    hold: str | Hold,
    limits: SetpointLimits,
    weights: Mapping[str, float],
    normalize: Mapping[str, float] | None = None,
    state_max: Mapping[str, float] | None = None,
    enforce_state_limits: bool = True,
    cost: str = "samples",
    solver_factory: SolverFactory | None = None,
) -> SetpointMPC:
    """The set-point MPC of ``system`` (Ch. 6): weights (7.7) by state name, the limits of
    Table 7.1, and ``|x_i| <= state_max[i]`` as soft state rows when enforced.

    ``normalize`` gives the normalizing value of a state in (7.7) (default: its
    ``state_max``, else 1 in the state's unit).
    """
    limits_by_state = dict(state_max or {})
    norms = {**limits_by_state, **dict(normalize or {})}
    Q, R = diagonal_weights(system, weights, norms, limits.du_max)
    rows = None
    if enforce_state_limits and limits_by_state:
        n = system.plant.n_x
        lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        for name, lim in limits_by_state.items():
            j = system.index(name)
            lo[j], hi[j] = -float(lim), float(lim)
        rows = (lo, hi)
    return SetpointMPC(
        discretize(system.plant, Ts, hold),
        horizon,
        Q,
        R,
        limits,
        state_limits=rows,
        cost=cost,
        solver_factory=solver_factory,
    )
