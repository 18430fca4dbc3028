"""Constraints of the set-point MPC, Appendix C.3 and Table 7.1.

The decision vector is ``z = [Δu_1 .. Δu_p]``: the set-point adjustments at the
knots ``t_k + j Ts`` that the hold connects (see :mod:`prolong.control.mpc`). Three
kinds of limit apply:

* box on the set-point ``u = r + Δu`` and on ``Δu`` itself (C.9)-(C.12);
* rate of adjustment, relative to the last applied ``Δu`` (C.13), (C.3)-(C.4);
* optionally, limits on predicted states (Table 7.1's motor current).

They are kept as bounds and as double-sided rows for the dual active-set solver
(daqp), and can be stacked into the one-sided ``M z <= c`` of (C.14)-(C.15).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.control import _rules
from prolong.errors import ConfigError

__all__ = ["SetpointLimits", "rate_matrix", "stack_constraints"]


@dataclass(frozen=True, kw_only=True)
class SetpointLimits:
    """Limits on the set-point and its adjustment (Table 7.1), single reference input.

    Angles in the plant's units (radians for the EMA).

    Attributes
    ----------
    u_min, u_max : float
        Lowest and highest set-point ``u = r + Δu`` [plant units; rad for the EMA].
    du_min, du_max : float
        Lowest (<= 0) and highest (>= 0) adjustment ``Δu`` [plant units].
    delta_min, delta_max : float
        Lowest (< 0) and highest (> 0) change of ``Δu`` between samples [plant units per
        sample].

    Raises
    ------
    ConfigError
        If a limit is not finite, ``u_min >= u_max``, the adjustment box excludes 0 or the
        rate limits do not straddle 0.

    Examples
    --------
    >>> limits = SetpointLimits.symmetric(1, 0.1, 0.05)
    >>> limits.du_max, limits.delta_min
    (0.1, -0.05)
    >>> limits.project(0.5, 0.0, 0.0, 0.0)
    0.05
    """

    u_min: float  # lowest set-point u = r + Δu
    u_max: float  # highest set-point
    du_min: float  # lowest adjustment Δu (<= 0)
    du_max: float  # highest adjustment Δu (>= 0)
    delta_min: float  # lowest change of Δu between samples (< 0)
    delta_max: float  # highest change of Δu between samples (> 0)
    _vector: FloatArray = field(init=False, repr=False, compare=False)  # vector(), kept

    def __post_init__(self) -> None:
        for name in ("u_min", "u_max", "du_min", "du_max", "delta_min", "delta_max"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(f"SetpointLimits.{name} must be a finite number; got {v!r}")
        if not self.u_min < self.u_max:
            raise ConfigError(f"need u_min < u_max; got {self.u_min} and {self.u_max}")
        if not self.du_min <= 0.0 <= self.du_max:
            raise ConfigError(
                f"need du_min <= 0 <= du_max (no adjustment must be allowed); got "
                f"{self.du_min} and {self.du_max}"
            )
        if not self.delta_min < 0.0 < self.delta_max:
            raise ConfigError(
                f"need delta_min < 0 < delta_max; got {self.delta_min} and {self.delta_max}"
            )
        object.__setattr__(self, "_vector", self.vector())

    @classmethod
    def from_tracking_error(
        cls,
        *,
        u_min: float,
        u_max: float,
        e_min: float,
        e_max: float,
        e_min_plus: float,
        e_max_plus: float,
        delta_max: float,
    ) -> SetpointLimits:
        """Limits from the nominal and the extended tracking-error bounds, (4.13)-(4.14).

        Relaxing the tracking error from ``[e_min, e_max]`` to ``[e_min+, e_max+]``
        (Assumption 4.7) allows ``Δu_min = e_min+ - e_min`` and ``Δu_max = e_max+ - e_max``.
        """
        if not (e_min_plus <= e_min <= e_max <= e_max_plus):
            raise ConfigError(
                "need e_min+ <= e_min <= e_max <= e_max+ (Assumption 4.7); got "
                f"{e_min_plus}, {e_min}, {e_max}, {e_max_plus}"
            )
        return cls(
            u_min=u_min,
            u_max=u_max,
            du_min=e_min_plus - e_min,
            du_max=e_max_plus - e_max,
            delta_min=-delta_max,
            delta_max=delta_max,
        )

    @classmethod
    def symmetric(cls, u_max: float, du_max: float, delta_max: float) -> SetpointLimits:
        """Limits symmetric about zero, as in Table 7.1."""
        return cls(
            u_min=-u_max,
            u_max=u_max,
            du_min=-du_max,
            du_max=du_max,
            delta_min=-delta_max,
            delta_max=delta_max,
        )

    def vector(self, garbage_tol: float = 0.0) -> FloatArray:
        """The limits as the vector both paths read (:data:`prolong.control._rules.LIMIT_FIELDS`),
        with the tolerance beyond which a solver's first move counts as garbage."""
        return np.array([*(getattr(self, f) for f in _rules.LIMIT_FIELDS[:-1]), garbage_tol])

    def box(self, r_hi: ArrayLike, r_lo: ArrayLike | None = None) -> tuple[FloatArray, FloatArray]:
        """Bounds (C.11)-(C.12) on the adjustments given the reference they add to.

        ``r_hi`` (and ``r_lo``, default ``r_hi``) are the highest and lowest reference
        values the adjustment at each knot is added to; when the hold connects knots
        by straight lines, they are the reference's extremes over the adjacent intervals,
        which keeps ``u`` inside its box between samples too.
        """
        hi = np.asarray(r_hi, dtype=float)
        lo = hi if r_lo is None else np.asarray(r_lo, dtype=float)
        hi, lo = np.broadcast_arrays(hi, lo)
        lb, ub = np.empty(hi.shape), np.empty(hi.shape)
        flat = [np.ascontiguousarray(a).reshape(-1) for a in (hi, lo, lb, ub)]
        _rules.boxes(self._vector, *flat)
        return lb, ub

    def rate(self, du_prev: float, horizon: int) -> tuple[FloatArray, FloatArray]:
        """Bounds (C.3)-(C.4) on ``A_δu z`` given the last applied adjustment."""
        lb = np.full(horizon, self.delta_min)
        ub = np.full(horizon, self.delta_max)
        lb[0] += du_prev
        ub[0] += du_prev
        return lb, ub

    def project(self, value: float, du_prev: float, r_hi: float, r_lo: float) -> float:
        """Closest admissible adjustment to ``value``: rate limit first, then the box.

        If the two conflict (the box moved faster than the rate limit allows), the box
        wins: the set-point limit protects the actuator, the rate limit only smooths.
        """
        return float(_rules.project(value, du_prev, self._vector, r_hi, r_lo))


def rate_matrix(horizon: int) -> FloatArray:
    """``A_δu`` of (C.2): first differences, ``(A_δu z)_j = z_j - z_{j-1}``.

    Parameters
    ----------
    horizon : int
        Prediction horizon ``p``.

    Returns
    -------
    ndarray, shape (p, p)
        Ones on the diagonal, minus ones below it.

    Examples
    --------
    >>> rate_matrix(3)
    array([[ 1.,  0.,  0.],
           [-1.,  1.,  0.],
           [ 0., -1.,  1.]])
    """
    return np.ascontiguousarray(np.eye(horizon) - np.eye(horizon, k=-1))


def stack_constraints(
    lb: FloatArray, ub: FloatArray, A: FloatArray, A_lb: FloatArray, A_ub: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """One-sided form ``M z <= c`` of (C.14)-(C.15).

    From the bounds ``lb <= z <= ub`` and the rows ``A_lb <= A z <= A_ub`` (for the MPC:
    ``A = A_δu`` of (C.2), plus any state rows). Rows with an infinite bound are dropped.

    Parameters
    ----------
    lb, ub : ndarray, shape (n,)
        Bounds on the decisions ``z`` (may be ``±inf``).
    A : ndarray, shape (m, n)
        Constraint rows.
    A_lb, A_ub : ndarray, shape (m,)
        Bounds on ``A z`` (may be ``±inf``).

    Returns
    -------
    M : ndarray, shape (k, n)
        The rows ``[A; -A; I; -I]`` whose bound is finite.
    c : ndarray, shape (k,)
        Their right-hand sides ``[A_ub; -A_lb; ub; -lb]``.

    Examples
    --------
    >>> M, c = stack_constraints(
    ...     np.array([-1.0]), np.array([np.inf]), np.eye(1), np.array([-0.5]), np.array([0.5])
    ... )
    >>> M, c
    (array([[ 1.],
           [-1.],
           [-1.]]), array([0.5, 0.5, 1. ]))
    """
    eye = np.eye(lb.size)
    M = np.vstack([A, -A, eye, -eye])
    c = np.concatenate([A_ub, -A_lb, ub, -lb])
    keep = np.isfinite(c)
    return np.ascontiguousarray(M[keep]), np.ascontiguousarray(c[keep])
