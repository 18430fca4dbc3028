"""Mid-level control redistribution (§4.2.2) and high-level mission adaptation (§4.2.3).

Several actuators (channels) produce one effect: ``E = Σ_i e_i u_i`` with ``e_i`` the
channel's effectiveness (``Σ e_i = 1``, so that every channel following the command ``r``
gives ``E = r``). The redistribution chooses shares ``s_i`` (``Σ s_i = 1``): channel ``i``
follows ``r_i = (s_i / e_i) r``, so ``Σ e_i r_i = r`` whatever the shares, and the nominal
split is ``s_i = e_i``. Each channel's life falls as its share grows; :func:`allocate`
takes that as a function ``life(i, s)`` [h] and

* when shares exist that give every channel ``t_RUL(lb) >= t_mission`` within its limits,
  returns the one closest (Euclidean) to the nominal split: each channel's share is capped
  at the largest it can carry for the mission, and the rest is spread evenly over the
  channels below their caps (the projection of the nominal split onto the capped simplex);
* otherwise returns the shares that maximize the smallest relative margin
  ``t_RUL(lb) / t_mission - 1`` (equal margins where the limits allow).

:func:`adapt_mission` is the tier above: it scales the demand of the lowest-priority
phases first, by the least amount that lets :func:`allocate` meet the mission, never a
phase below its ``min_scale``; if even that fails the mission is infeasible, and by how
many hours is returned.

Both are pure functions of a life forecast, so they cost a handful of PHM predictions;
the hierarchy (:mod:`prolong.app.hierarchy`) confirms every decision by simulation.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.errors import ConfigError
from prolong.supervision.phases import Phase

__all__ = ["Allocation", "MissionPlan", "adapt_mission", "allocate", "project_shares"]

Life = Callable[[int, float], float]  # life(channel, share) -> t_RUL(lb) [h]
_BISECT = 48  # halvings: shares to ~1e-14 of their range


@dataclass(frozen=True)
class Allocation:
    """Shares per channel (sum 1), whether every channel meets the mission with them,
    each channel's forecast ``t_RUL(lb)`` [h], and the largest share each could carry."""

    shares: FloatArray
    feasible: bool
    t_rul_lb_h: FloatArray
    capacity: FloatArray
    min_margin: float  # the smallest t_RUL(lb) / t_mission - 1


_TABLE = 65  # shares at which a channel's life is tabulated per allocation
_SCALE_TOL = 1e-8  # a phase scale is bisected to this (the tiers judge plans to 0.5 %)


class _Tabulated:
    """A channel's life at :data:`_TABLE` shares in ``[0, cap]`` (life falls with the
    share): brackets for the bisections, so each costs a few evaluations, not ~50."""

    def __init__(self, life: Life, i: int, cap: float) -> None:
        self.life, self.i, self.cap = life, i, cap
        self.s = np.linspace(0.0, cap, _TABLE)
        self.t = np.array([life(i, float(x)) for x in self.s])

    def largest(self, target: float, exact: bool = True) -> float:
        """The largest share in ``[0, cap]`` whose life is at least ``target``; -1 if even
        no share leaves that much. ``exact``: bisect inside the bracket (else interpolate)."""
        ok = self.t >= target
        if ok[-1]:
            return self.cap
        if not ok[0]:
            return -1.0
        k = int(np.argmin(ok)) - 1  # last share that still leaves target (t falls)
        lo, hi = float(self.s[k]), float(self.s[k + 1])
        if not exact:
            t0, t1 = self.t[k], self.t[k + 1]
            w = 0.0 if not np.isfinite(t0) or t0 == t1 else (t0 - target) / (t0 - t1)
            return lo + min(max(w, 0.0), 1.0) * (hi - lo)
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if self.life(self.i, mid) >= target:
                lo = mid
            else:
                hi = mid
        return lo


def project_shares(nominal: FloatArray, caps: FloatArray) -> FloatArray:
    """The point of ``{Σ s = 1, 0 <= s <= caps}`` closest to ``nominal`` (which sums to 1):
    ``s_i = min(caps_i, nominal_i + τ)`` with ``τ >= 0`` found by bisection."""
    if caps.sum() < 1.0:
        raise ConfigError("the caps cannot carry the whole command")
    lo, hi = 0.0, 1.0
    for _ in range(_BISECT + 12):
        tau = 0.5 * (lo + hi)
        if np.minimum(caps, nominal + tau).sum() >= 1.0:
            hi = tau
        else:
            lo = tau
    s = np.minimum(caps, nominal + hi)
    return s / s.sum()


def allocate(
    life: Life,
    effectiveness: ArrayLike,
    limit_shares: ArrayLike,
    t_mission_h: float,
) -> Allocation:
    """The shares of the command (see the module).

    Parameters
    ----------
    life : callable
        ``life(i, s)``: channel ``i``'s ``t_RUL(lb)`` [h] with share ``s``; non-increasing in
        ``s``.
    effectiveness : sequence of float
        ``e_i``, summing to 1: the nominal split.
    limit_shares : sequence of float
        The largest share each channel's set-point limits allow (its reference
        ``(s / e_i) r`` inside Table 7.1's box).
    t_mission_h : float
    """
    e = np.asarray(effectiveness, dtype=float)
    lim = np.asarray(limit_shares, dtype=float)
    n = e.size
    if n < 1 or lim.shape != (n,) or abs(e.sum() - 1.0) > 1e-9 or np.any(e <= 0):
        raise ConfigError("effectiveness must be positive and sum to 1, one per channel")
    if lim.sum() < 1.0 - 1e-12:
        raise ConfigError(
            "the channels' set-point limits cannot carry the command together "
            f"(their shares sum to {lim.sum():.4g} < 1)"
        )
    tables = [_Tabulated(life, i, float(min(lim[i], 1.0))) for i in range(n)]
    caps = np.array([tb.largest(t_mission_h) for tb in tables])
    if np.all(caps >= 0) and caps.sum() >= 1.0:
        shares = project_shares(e, np.maximum(caps, 0.0))
        feasible = True
    else:
        shares = _max_min_margin(tables, t_mission_h)
        feasible = False
    t = np.array([life(i, float(shares[i])) for i in range(n)])
    feasible = feasible and bool(np.all(t >= t_mission_h * (1.0 - 1e-9)))
    return Allocation(
        shares=shares,
        feasible=feasible,
        t_rul_lb_h=t,
        capacity=np.maximum(caps, 0.0),
        min_margin=float(np.min(t) / t_mission_h - 1.0),
    )


def _max_min_margin(tables: Sequence[_Tabulated], t_mission_h: float) -> FloatArray:
    """Shares that maximize the smallest relative margin: bisection on the margin ``m``;
    each channel takes the largest share that keeps ``m`` (0 if none does), and the shares
    must carry the command (interpolated in the tables while bisecting, exact at the end)."""
    lo = min(float(tb.t[-1]) for tb in tables) / t_mission_h - 1.0  # all at their caps
    # the shares sum to 1, so some channel carries at least 1/n: the smallest margin is at
    # most the best life at 1/n (not the life at share 0, which for a fault that does not
    # age without its driver is 1e300 and would leave the bisection there)
    n = len(tables)
    at_fair = [tb.life(tb.i, 1.0 / n) for tb in tables if tb.cap >= 1.0 / n]
    hi = max(at_fair, default=max(float(tb.t[0]) for tb in tables)) / t_mission_h - 1.0
    if not math.isfinite(hi) or hi > 1e6:
        hi = max(lo, 0.0) + 1e6
    hi = max(hi, lo)

    def caps(m: float, exact: bool) -> FloatArray:
        target = (1.0 + m) * t_mission_h
        return np.array([max(tb.largest(target, exact), 0.0) for tb in tables])

    floor = lo  # every channel at its cap: feasible by construction
    for _ in range(_BISECT):
        m = 0.5 * (lo + hi)
        if caps(m, exact=False).sum() >= 1.0:
            lo = m
        else:
            hi = m
    best = caps(lo, exact=True)
    if best.sum() < 1.0:  # the interpolation was optimistic: bisect on the exact lives
        good, bad = floor, lo
        best = caps(good, exact=True)
        for _ in range(30):
            m = 0.5 * (good + bad)
            trial = caps(m, exact=True)
            if trial.sum() >= 1.0:
                good, best = m, trial
            else:
                bad = m
    return best / best.sum()


@dataclass(frozen=True)
class MissionPlan:
    """The phases' scales, the allocation they allow, and the shortfall [h] when even the
    smallest scales miss the mission (0 when feasible)."""

    scales: FloatArray
    allocation: Allocation
    feasible: bool
    shortfall_h: float


def adapt_mission(
    phases: Sequence[Phase],
    plan: Callable[[FloatArray], Allocation],
    t_mission_h: float,
) -> MissionPlan:
    """Scale the lowest-priority phases first, by the least amount that lets ``plan``
    (the redistribution at given phase scales) meet the mission.

    Priorities are taken from the largest number up; within one priority all phases
    share one scale ``σ`` (each clipped at its own ``min_scale``), the largest ``σ`` in
    ``[min_scale, 1]`` that is feasible (bisection); a priority that cannot make it even at
    its ``min_scale`` stays there and the next one is scaled. If nothing helps, the mission
    is infeasible: the scales are all at ``min_scale`` and ``shortfall_h`` is how much the
    weakest channel's ``t_RUL(lb)`` falls short.
    """
    scales: FloatArray = np.ones(len(phases))
    first = plan(scales)
    if first.feasible:
        return MissionPlan(scales, first, True, 0.0)
    for prio in sorted({p.priority for p in phases}, reverse=True):
        group = [k for k, p in enumerate(phases) if p.priority == prio]
        floor = min(phases[k].min_scale for k in group)

        def at(sigma: float, group: list[int] = group, base: FloatArray = scales) -> FloatArray:
            s = base.copy()
            for k in group:
                s[k] = max(phases[k].min_scale, sigma)
            return s

        low = plan(at(floor))
        if not low.feasible:
            scales = at(floor)
            continue
        lo, hi = floor, 1.0  # lo feasible, hi not
        while hi - lo > _SCALE_TOL:
            mid = 0.5 * (lo + hi)
            if plan(at(mid)).feasible:
                lo = mid
            else:
                hi = mid
        scales = at(lo)
        return MissionPlan(scales, plan(scales), True, 0.0)
    final = plan(scales)
    short = max(0.0, t_mission_h - float(np.min(final.t_rul_lb_h)))
    return MissionPlan(scales, final, False, short)
