"""Failure, probability of failure and RUL, Definitions 2.5-2.10; RLI and PUI (5.39-5.40).

Two kinds of prediction are supported:

* **samples** of fault trajectories ``L[s, n]`` on a time grid ``t[n]`` (Monte Carlo,
  particle filters). The failure threshold is uncertain, uniformly distributed
  over the hazard zone ``[H_lb, H_ub]``, so the probability that trajectory ``s``
  has failed by ``t`` is ``clip((L_s(t) - H_lb) / (H_ub - H_lb), 0, 1)`` and
  ``p_failure(t)`` (the cumulative probability of failure) is its sample mean.
  ``t_RUL(lb)`` is the first time it reaches ``beta`` (2.3) and ``t_RUL(ub)`` the
  first time it reaches ``1 - beta``, so that ``[t_RUL(lb), t_RUL(ub)]`` holds a
  fraction ``CL = 1 - 2 beta`` (2.6) of the failure-time distribution.

  (2.4) prints ``p_failure <= 1 - beta``, which the first instant after ``t_0``
  already satisfies; the reading above is the one that makes (2.5)-(2.6) hold.
* **deterministic bounds**: a worst-case (fastest) and a best-case (slowest)
  trajectory, as §5.5 and §7.7 use. ``t_RUL(lb)`` is when the worst case enters
  the hazard zone (reaches ``H_lb``) and ``t_RUL(ub)`` when the best case leaves it
  (reaches ``H_ub``), Fig. 5.2.

Times are in the units of ``t``; a threshold never reached gives ``inf`` and the
status ``BEYOND_HORIZON``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.errors import ConfigError, ShapeError

__all__ = [
    "HazardZone",
    "RULEstimate",
    "RULStatus",
    "confidence_level",
    "crossing_time",
    "delta_t_rul",
    "failure_probability",
    "pui",
    "rli",
    "rul_from_bounds",
    "rul_from_samples",
]


@dataclass(frozen=True)
class HazardZone:
    """The hazard zone ``[H_lb, H_ub]`` of Definition 2.7 (fault-dimension units).

    ``lower == upper`` is allowed: a sharp failure threshold.

    Attributes
    ----------
    lower : float
        ``H_lb``, where the hazard zone begins [fault-dimension units].
    upper : float
        ``H_ub``, where it ends (``>= lower``) [fault-dimension units].

    Raises
    ------
    ConfigError
        If a bound is not finite or ``upper < lower``.

    Examples
    --------
    >>> HazardZone(1.0, 1.2).lower
    1.0
    """

    lower: float
    upper: float

    def __post_init__(self) -> None:
        lo, hi = float(self.lower), float(self.upper)
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ConfigError(
                f"hazard zone bounds must be finite; got [{self.lower}, {self.upper}]"
            )
        if hi < lo:
            raise ConfigError(f"hazard zone needs H_lb <= H_ub; got [{self.lower}, {self.upper}]")


class RULStatus(StrEnum):
    """Outcome of a RUL computation.

    Attributes
    ----------
    OK : str
        ``"ok"``: both bounds are reached within the time grid.
    BEYOND_HORIZON : str
        ``"beyond_horizon"``: a bound is not reached within the time grid (it is ``inf``).

    Examples
    --------
    >>> RULStatus("ok") is RULStatus.OK
    True
    """

    OK = "ok"
    BEYOND_HORIZON = "beyond_horizon"  # a bound is not reached within the time grid


@dataclass(frozen=True)
class RULEstimate:
    """RUL with its confidence bounds.

    Attributes
    ----------
    t_lb, t_ub : float
        ``t_RUL(lb)`` (2.3) and ``t_RUL(ub)`` (2.4), in the units of the time grid
        (``inf`` when not reached).
    beta : float
        Type-II error; ``confidence_level = 1 - 2 beta`` (2.6). ``nan`` for bounds.
    status : RULStatus
        ``BEYOND_HORIZON`` when ``t_ub`` is not reached within the time grid.

    Examples
    --------
    >>> est = RULEstimate(t_lb=4.0, t_ub=8.0, beta=0.025, status=RULStatus.OK)
    >>> est.width, est.confidence_level
    (4.0, 0.95)
    """

    t_lb: float
    t_ub: float
    beta: float
    status: RULStatus

    @property
    def width(self) -> float:
        """Confidence-interval width ``eps_RUL = t_ub - t_lb`` (2.7)."""
        return self.t_ub - self.t_lb

    @property
    def confidence_level(self) -> float:
        """``CL = 1 - 2 beta`` (2.6)."""
        return confidence_level(self.beta)


def confidence_level(beta: float) -> float:
    """CL of (2.6) for type-II error ``beta``.

    Parameters
    ----------
    beta : float
        Type-II error, in (0, 0.5).

    Returns
    -------
    float
        The confidence level ``CL = 1 - 2 beta``.

    Raises
    ------
    ConfigError
        If ``beta`` is not in (0, 0.5).

    Examples
    --------
    >>> confidence_level(0.025)
    0.95
    """
    return 1.0 - 2.0 * _check_beta(beta)


def _check_beta(beta: float) -> float:
    b = float(beta)
    if not 0.0 < b < 0.5:
        raise ConfigError(f"beta must lie in (0, 0.5) so that CL = 1 - 2 beta > 0; got {beta!r}")
    return b


def _grid(t: ArrayLike, L: ArrayLike) -> tuple[FloatArray, FloatArray]:
    t_arr = np.asarray(t, dtype=float)
    L_arr = np.asarray(L, dtype=float)
    if t_arr.ndim != 1 or t_arr.size < 2:
        raise ShapeError(f"t has shape {t_arr.shape}; expected (N,) with N >= 2")
    if np.any(np.diff(t_arr) <= 0):
        raise ConfigError("t must be strictly increasing")
    if L_arr.shape[-1] != t_arr.size:
        raise ShapeError(f"L has shape {L_arr.shape}; expected (..., {t_arr.size}) to match t")
    return t_arr, L_arr


def crossing_time(t: ArrayLike, y: ArrayLike, level: float) -> FloatArray:
    """First time each trajectory ``y[..., n]`` reaches ``level``, linearly interpolated.

    Returns ``inf`` where the level is never reached, ``t[0]`` where it starts above it.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing time grid (any time unit).
    y : array_like, shape (..., N)
        One trajectory or a stack of them, sampled on ``t``.
    level : float
        The level to reach, in the units of ``y``.

    Returns
    -------
    ndarray, shape (...)
        The first crossing time of each trajectory, in the units of ``t``.

    Raises
    ------
    ShapeError
        If ``t`` is not 1-D with at least two samples or ``y`` does not match it.
    ConfigError
        If ``t`` is not strictly increasing.

    Examples
    --------
    >>> crossing_time([0.0, 1.0, 2.0], [[0.0, 1.0, 2.0], [0.0, 0.0, 0.0]], 0.5)
    array([0.5, inf])
    """
    t_arr, y_arr = _grid(t, y)
    above = y_arr >= level
    first = np.argmax(above, axis=-1)
    hit = np.any(above, axis=-1)
    k = np.clip(first, 1, t_arr.size - 1)
    y0 = np.take_along_axis(y_arr, (k - 1)[..., None], -1)[..., 0]
    y1 = np.take_along_axis(y_arr, k[..., None], -1)[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(y1 > y0, (level - y0) / (y1 - y0), 1.0)
    tc = t_arr[k - 1] + np.clip(frac, 0.0, 1.0) * (t_arr[k] - t_arr[k - 1])
    tc = np.where(first == 0, t_arr[0], tc)
    return np.asarray(np.where(hit, tc, np.inf))


def failure_probability(L: ArrayLike, zone: HazardZone) -> tuple[FloatArray, FloatArray]:
    """Probabilities of failure over samples ``L`` of shape (S, N).

    Parameters
    ----------
    L : array_like, shape (S, N) or (N,)
        Fault trajectories, one per row [fault-dimension units].
    zone : HazardZone
        The hazard zone over which the failure threshold is uniform.

    Returns
    -------
    cumulative : ndarray, shape (N,)
        Probability that failure has occurred by each time (threshold uniform on the zone).
    in_zone : ndarray, shape (N,)
        (2.2) literally: the fraction of samples with ``H_lb <= L(t) <= H_ub``.

    Raises
    ------
    ShapeError
        If ``L`` has more than two dimensions.

    Examples
    --------
    >>> failure_probability([[0.0, 1.1, 2.0]], HazardZone(1.0, 1.2))
    (array([0. , 0.5, 1. ]), array([0., 1., 0.]))
    """
    L_arr = np.atleast_2d(np.asarray(L, dtype=float))
    if L_arr.ndim != 2:
        raise ShapeError(f"L has shape {L_arr.shape}; expected (S, N)")
    lo, hi = float(zone.lower), float(zone.upper)
    if hi > lo:
        frac = np.clip((L_arr - lo) / (hi - lo), 0.0, 1.0)
    else:
        frac = (L_arr >= lo).astype(float)
    in_zone = ((L_arr >= lo) & (L_arr <= hi)).mean(axis=0)
    return frac.mean(axis=0), in_zone


def rul_from_samples(
    t: ArrayLike, L: ArrayLike, zone: HazardZone, beta: float = 0.025
) -> RULEstimate:
    """RUL bounds (2.3)-(2.4) from Monte Carlo fault trajectories ``L`` (S, N) on grid ``t``.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing time grid (any time unit).
    L : array_like, shape (S, N)
        Sampled fault trajectories [fault-dimension units].
    zone : HazardZone
        The hazard zone of the fault.
    beta : float
        Type-II error, in (0, 0.5); the interval holds ``CL = 1 - 2 beta`` (2.6).

    Returns
    -------
    RULEstimate
        ``t_RUL(lb)`` and ``t_RUL(ub)`` in the units of ``t``.

    Raises
    ------
    ConfigError
        If ``beta`` is not in (0, 0.5) or ``t`` is not strictly increasing.
    ShapeError
        If ``t`` and ``L`` do not match.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 20.0, 21)
    >>> est = rul_from_samples(t, np.outer([0.1, 0.15, 0.2], t), HazardZone(1.0, 1.2), beta=0.1)
    >>> round(est.t_lb, 6), round(est.t_ub, 6), est.status
    (5.3, 11.4, <RULStatus.OK: 'ok'>)
    """
    b = _check_beta(beta)
    t_arr, L_arr = _grid(t, np.atleast_2d(L))
    cumulative, _ = failure_probability(L_arr, zone)
    lb = float(crossing_time(t_arr, cumulative, b))
    ub = float(crossing_time(t_arr, cumulative, 1.0 - b))
    status = RULStatus.OK if math.isfinite(ub) else RULStatus.BEYOND_HORIZON
    return RULEstimate(t_lb=lb, t_ub=ub, beta=b, status=status)


def rul_from_bounds(
    t: ArrayLike, L_worst: ArrayLike, L_best: ArrayLike, zone: HazardZone
) -> RULEstimate:
    """RUL bounds from a worst-case and a best-case fault trajectory (§5.5.1, Fig. 5.2).

    ``t_lb``: the worst case (fastest growth) reaches ``H_lb``; ``t_ub``: the best case
    reaches ``H_ub``.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing time grid (any time unit).
    L_worst, L_best : array_like, shape (N,)
        The fastest- and the slowest-growing fault trajectory [fault-dimension units].
    zone : HazardZone
        The hazard zone of the fault.

    Returns
    -------
    RULEstimate
        The bounds in the units of ``t``; ``beta`` is ``nan``.

    Raises
    ------
    ShapeError
        If a trajectory is not 1-D or does not match ``t``.
    ConfigError
        If ``t`` is not strictly increasing or ``L_worst`` grows slower than ``L_best``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 20.0, 21)
    >>> est = rul_from_bounds(t, 0.2 * t, 0.1 * t, HazardZone(1.0, 1.2))
    >>> round(est.t_lb, 6), round(est.t_ub, 6)
    (5.0, 12.0)
    """
    t_arr, worst = _grid(t, L_worst)
    _, best = _grid(t_arr, L_best)
    if worst.ndim != 1 or best.ndim != 1:
        raise ShapeError("L_worst and L_best must be single trajectories of shape (N,)")
    lb = float(crossing_time(t_arr, worst, zone.lower))
    ub = float(crossing_time(t_arr, best, zone.upper))
    if lb > ub:
        raise ConfigError("L_worst grows slower than L_best: swap the two trajectories")
    status = RULStatus.OK if math.isfinite(ub) else RULStatus.BEYOND_HORIZON
    return RULEstimate(t_lb=lb, t_ub=ub, beta=math.nan, status=status)


def delta_t_rul(before: RULEstimate, after: RULEstimate) -> float:
    """RUL gained by reconfiguration, ``t*_RUL(lb) - t_RUL(lb)`` (5.37).

    Parameters
    ----------
    before, after : RULEstimate
        The RUL without and with the reconfiguration.

    Returns
    -------
    float
        The gain in ``t_RUL(lb)``, in the units of the estimates.

    Examples
    --------
    >>> before = RULEstimate(4.0, 8.0, 0.025, RULStatus.OK)
    >>> delta_t_rul(before, RULEstimate(5.0, 11.0, 0.025, RULStatus.OK))
    1.0
    """
    return after.t_lb - before.t_lb


def rli(before: RULEstimate, after: RULEstimate) -> float:
    """Remaining life increase (5.39): ``(t*_RUL(lb) - t_RUL(lb)) / t_RUL(lb)``.

    Parameters
    ----------
    before, after : RULEstimate
        The RUL without and with the reconfiguration.

    Returns
    -------
    float
        The relative increase of ``t_RUL(lb)`` (dimensionless).

    Raises
    ------
    ConfigError
        If ``before.t_lb`` is not finite and positive.

    Examples
    --------
    >>> before = RULEstimate(4.0, 8.0, 0.025, RULStatus.OK)
    >>> rli(before, RULEstimate(5.0, 11.0, 0.025, RULStatus.OK))
    0.25
    """
    if not before.t_lb > 0 or not math.isfinite(before.t_lb):
        raise ConfigError(f"RLI needs a finite, positive t_RUL(lb); got {before.t_lb}")
    return (after.t_lb - before.t_lb) / before.t_lb


def pui(before: RULEstimate, after: RULEstimate) -> float:
    """Prediction uncertainty increase (5.40): ``(eps*_RUL - eps_RUL) / eps_RUL``.

    Parameters
    ----------
    before, after : RULEstimate
        The RUL without and with the reconfiguration.

    Returns
    -------
    float
        The relative increase of the confidence-interval width (dimensionless).

    Raises
    ------
    ConfigError
        If ``before.width`` is not finite and positive.

    Examples
    --------
    >>> before = RULEstimate(4.0, 8.0, 0.025, RULStatus.OK)
    >>> pui(before, RULEstimate(5.0, 11.0, 0.025, RULStatus.OK))
    0.5
    """
    if not before.width > 0 or not math.isfinite(before.width):
        raise ConfigError(f"PUI needs a finite, positive eps_RUL; got {before.width}")
    return (after.width - before.width) / before.width
