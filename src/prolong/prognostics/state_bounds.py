"""Long-term state prediction with uncertainty, §5.4-5.5.1.

* Theorem 5.4 (5.27): with a matched model, the change of the state caused by an
  adjustment is the model's response to that adjustment alone,
  ``Δx̂(t) = e^{A(t-t0)} Δx0 + ∫ e^{A(t-τ)} B_r Δu(τ) dτ`` (linearity).
* Claim 5.1 (5.31)-(5.32): with a modeling error ``|e_m|`` the actual change lies in
  ``[Δx̂ - |e_m|, Δx̂ + |e_m|]``.
* (5.33)-(5.34): the worst-case state ``x_ub`` takes, element by element, whichever of
  ``x_m + Δx_ub`` and ``x_m + Δx_lb`` is larger in magnitude, the best case ``x_lb`` the
  smaller; by Assumption 4.11 they give ``t*_RUL(lb)`` and ``t*_RUL(ub)`` (5.35)-(5.36).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.systems.discretize import simulate
from prolong.systems.linear import LinearPlant

__all__ = ["adjustment_bounds", "boundary_states", "state_adjustment"]


def state_adjustment(
    plant: LinearPlant, t: ArrayLike, delta_u: ArrayLike, dx0: ArrayLike | None = None
) -> FloatArray:
    """Δx̂ of (5.27) on the grid ``t`` for the adjustment samples ``delta_u`` (linear between)."""
    return simulate(plant, t, delta_u, None, x0=dx0, hold="foh")


def adjustment_bounds(dx_hat: ArrayLike, e_m: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """(5.32): ``(Δx_lb, Δx_ub) = (Δx̂ - |e_m|, Δx̂ + |e_m|)``."""
    d = np.asarray(dx_hat, dtype=float)
    e = np.abs(np.asarray(e_m, dtype=float))
    return d - e, d + e


def boundary_states(
    x_m: ArrayLike, dx_lb: ArrayLike, dx_ub: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """(5.33)-(5.34): worst-case ``x_ub`` and best-case ``x_lb``, element-wise by magnitude."""
    x = np.asarray(x_m, dtype=float)
    hi = x + np.asarray(dx_ub, dtype=float)
    lo = x + np.asarray(dx_lb, dtype=float)
    bigger = np.abs(hi) >= np.abs(lo)
    return np.where(bigger, hi, lo), np.where(bigger, lo, hi)
