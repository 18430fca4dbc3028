"""The least change that meets the mission, on lives that include the lower tiers' effect.

The redistribution and the mission adaptation (:mod:`prolong.supervision.redistribution`)
are pure functions of a life forecast ``life(i, s)``. A forecast from one run
(:class:`~prolong.supervision.phases.ChannelForecast`) scales that run's windows: exact for
the production loop, but it keeps the low-level supervisor where it was in that run. When
the share a channel is asked for changes, its supervisor engages (or lets go) and buys (or
gives back) life the forecast cannot see: on the two X-38 rudders, the left one's
supervisor had not engaged at the nominal split, and the forecast from that run asked for
a training scale of 0.635 where 0.77 meets the mission.

:class:`SimulatedLives` keeps every channel's simulated runs, each keyed by the demand it
ran at in every phase, and forecasts from the simulated run *nearest* to the demand asked
(in log demand), corrected to equal that run's simulated life exactly. :func:`refine`
then iterates: plan on that forecast, simulate the plan, plan again. The plan's own run is
then the nearest one, so a plan that does not move any more is one whose simulated lives
are what the planner asked for: the least change of the planner (the shares closest to the
nominal split, the largest phase scales) on the simulated lives, up to the planner's
margin. When the iteration does not settle (a supervisor that engages at one share and not
at the next makes life jump), the best plan simulated is kept and the search bisects, on
simulated lives, between it and the nearest plan with less change that missed.

Nothing here assumes life falls with the share: every plan adopted is one that was
simulated, and the bisection is judged on simulated lives only.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.prognostics.phm import FaultPHM
from prolong.supervision.phases import ChannelForecast, mission_life

__all__ = ["REFINE_TOLERANCE", "Plan", "Search", "SimulatedLives", "refine"]

REFINE_TOLERANCE = 0.005  # a plan that still moves by more than this (relative) is refined
_ITERATIONS = 6  # plan -> simulate -> plan rounds before the bisection takes over
_BISECTIONS = 8  # halvings of the segment between the best plan met and one missed
_FAR = 0.05  # a planner that finds no plan stops once its simulated plan misses by more
FORECAST_POINTS = 1000  # grid points of a window a forecast takes (every k-th of the grid)


@dataclass(frozen=True)
class Plan:
    """Shares (sum 1) and phase scales; ``feasible``: the planner expects the mission met."""

    shares: FloatArray
    scales: FloatArray
    feasible: bool = True

    def distance(self, other: Plan) -> float:
        """The largest relative change of a share or a scale from ``other``."""
        a = np.concatenate([self.shares, self.scales])
        b = np.concatenate([other.shares, other.scales])
        return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-12)))


@dataclass(frozen=True)
class _Anchor:
    demands: FloatArray  # (phases,): the demand the run followed in each phase
    runs: tuple[Any, ...]  # its StageRun per phase
    t_lb_h: float
    t_ub_h: float
    forecast: ChannelForecast | None  # None where a phase's demand is 0
    factor: float  # simulated t_RUL(lb) / the forecast's at this very demand


class SimulatedLives:
    """Every channel's simulated runs, and the life forecast between them.

    Parameters
    ----------
    channels : sequence of Channel
        The tiers' channels (normalized effectiveness).
    phases : sequence of MissionPhase
    widest : sequence of float
        The largest share each channel may be given by any plan (its set-point limit at the
        smallest phase scales): the forecasts reach that far.
    run : callable
        ``run(i, k, demand) -> StageRun``: channel ``i`` in phase ``k`` following the
        phase's command times ``demand``.
    """

    def __init__(
        self,
        channels: Sequence[Any],
        phases: Sequence[Any],
        widest: ArrayLike,
        run: Callable[[int, int, float], Any],
    ) -> None:
        self.channels, self.phases = tuple(channels), tuple(phases)
        self._run = run
        self.fractions = [p.phase.fraction for p in self.phases]
        self.widest = np.asarray(widest, dtype=float)
        self.anchors: list[list[_Anchor]] = [[] for _ in self.channels]
        self.simulations = 0  # channel runs (one per channel per phase) made so far

    def demands(self, i: int, share: float, scales: ArrayLike) -> FloatArray:
        """Channel ``i``'s demand in each phase at ``share`` and ``scales``."""
        e = float(self.channels[i].effectiveness)
        return np.array([float(share) / e * float(a) for a in np.asarray(scales, dtype=float)])

    def _anchor(self, i: int, d: FloatArray) -> _Anchor:
        for a in self.anchors[i]:
            if np.array_equal(a.demands, d):
                return a
        c = self.channels[i]
        runs = []
        for k in range(len(self.phases)):
            runs.append(self._run(i, k, float(d[k])))
            self.simulations += 1
        phm: FaultPHM = c.phm
        windows = [r.duty_window("reconfigured") for r in runs]
        lb, ub = mission_life(phm, windows, self.fractions, [1.0] * len(runs), c.initial_damage)
        forecast, factor = None, 1.0
        if np.all(d > 0):
            reach = float(np.max(self.widest[i] / float(c.effectiveness) / d))
            forecast = ChannelForecast(
                phm,
                [r.duty_window(points=FORECAST_POINTS) for r in runs],
                self.fractions,
                c.initial_damage,
                a_max=min(40.0, max(2.0, 1.1 * reach + 0.05)),
            )
            own = forecast.life(np.ones(len(runs)))[0]
            if math.isfinite(lb) and math.isfinite(own) and own > 0 and lb > 0:
                factor = lb / own
        anchor = _Anchor(d.copy(), tuple(runs), float(lb), float(ub), forecast, factor)
        self.anchors[i].append(anchor)
        return anchor

    def simulate(self, plan: Plan) -> tuple[list[list[Any]], list[tuple[float, float]]]:
        """Every channel at ``plan`` (runs already made are reused): the runs
        (``runs[i][p]``) and each channel's simulated ``(t_RUL(lb), t_RUL(ub))`` [h]."""
        runs, lives = [], []
        for i in range(len(self.channels)):
            a = self._anchor(i, self.demands(i, float(plan.shares[i]), plan.scales))
            runs.append(list(a.runs))
            lives.append((a.t_lb_h, a.t_ub_h))
        return runs, lives

    def life(self, scales: ArrayLike) -> Callable[[int, float], float]:
        """``life(i, s)``: channel ``i``'s t_RUL(lb) [h] at share ``s`` and phase ``scales``,
        forecast from its simulated run nearest in log demand (exact at that run)."""

        sigma = np.asarray(scales, dtype=float)
        # per channel: its usable runs, and log(scales / the run's demand) per phase, so a
        # share's distance to each run in log demand is max |log(share / e) + offset|
        near = []
        for i, c in enumerate(self.channels):
            usable = [a for a in self.anchors[i] if a.forecast is not None]
            offsets = (
                np.log(sigma)[None, :] - np.log(np.array([a.demands for a in usable]))
                if usable and np.all(sigma > 0)
                else None
            )
            near.append((usable, offsets, float(c.effectiveness)))

        def at(i: int, share: float) -> float:
            usable, offsets, e = near[i]
            if not usable:  # every run so far had a phase without demand
                return math.inf
            d = float(share) / e * sigma
            if offsets is None or not np.all(d > 0):  # no demand in some phase
                a = usable[0]
                assert a.forecast is not None
                return a.factor * a.forecast.life(np.zeros_like(d))[0]
            k = int(np.argmin(np.max(np.abs(math.log(float(share) / e) + offsets), axis=1)))
            best = usable[k]
            assert best.forecast is not None
            return best.factor * best.forecast.life(d / best.demands)[0]

        return at


@dataclass(frozen=True)
class Search:
    """The outcome of :func:`refine`: the plan adopted and its simulated runs and lives,
    whether it meets the mission, and how many channel runs the search took."""

    plan: Plan
    runs: list[list[Any]]
    lives: list[tuple[float, float]]
    met: bool
    simulations: int
    rounds: int
    bisected: bool


def _margin(lives: Sequence[tuple[float, float]], T: float) -> float:
    return min(lb for lb, _ in lives) / T - 1.0


def refine(
    lives: SimulatedLives,
    propose: Callable[[SimulatedLives], Plan],
    t_mission_h: float,
    less_change: Callable[[Plan, Plan], bool],
    *,
    tolerance: float = REFINE_TOLERANCE,
) -> Search:
    """Plan on the simulated lives, simulate, plan again until the plan settles.

    Parameters
    ----------
    lives : SimulatedLives
        The channels' runs so far (the search adds its own).
    propose : callable
        ``propose(lives) -> Plan``: the planner on ``lives.life`` (an allocation, a
        mission adaptation).
    t_mission_h : float
        The mission every channel's simulated t_RUL(lb) must cover [h].
    less_change : callable
        ``less_change(a, b)``: plan ``a`` changes the mission less than plan ``b``.
    tolerance : float, optional
        A plan that moved by less than this from the last (relative, every share and
        scale) has settled; the bisection stops when the plans it brackets are this close.

    Returns
    -------
    Search
        The plan with the least change among those simulated that meet the mission (or,
        when none does, the one whose weakest channel came closest), its runs and lives.
    """
    start = lives.simulations
    T = float(t_mission_h)

    def met(lv: list[tuple[float, float]]) -> bool:
        return all(lb >= T for lb, _ in lv)

    tried: list[tuple[Plan, list[list[Any]], list[tuple[float, float]]]] = []
    settled, rounds = False, 0
    while rounds < _ITERATIONS and not settled:
        rounds += 1
        plan = propose(lives)
        runs, lv = lives.simulate(plan)
        settled = bool(tried) and plan.distance(tried[-1][0]) <= 0.2 * tolerance
        # met, and a plan of less change within the tolerance missed: bracketed
        settled = settled or (
            met(lv)
            and any(
                not met(t[2]) and less_change(t[0], plan) and t[0].distance(plan) <= tolerance
                for t in tried
            )
        )
        tried.append((plan, runs, lv))
        if rounds >= 2 and not plan.feasible and _margin(lv, T) < -_FAR:
            break  # the planner, re-forecast from its own runs, still finds no plan
    good = [t for t in tried if met(t[2])]
    if not good:  # the plan simulated closest to the mission (its weakest channel's life)
        plan, runs, lv = max(tried, key=lambda t: min(lb for lb, _ in t[2]))
        return Search(plan, runs, lv, False, lives.simulations - start, rounds, False)
    best = good[0]
    for t in good[1:]:
        if not less_change(best[0], t[0]):  # a tie goes to the later (a settled plan)
            best = t
    missed = [t for t in tried if not met(t[2]) and less_change(t[0], best[0])]
    bisected = False
    if missed and not (settled and best is tried[-1]):
        # the iteration did not settle on the best plan: bisect towards the nearest miss
        near = min(missed, key=lambda t: t[0].distance(best[0]))
        lo, hi = best[0], near[0]
        bisected = True
        for _ in range(_BISECTIONS):
            if hi.distance(lo) <= tolerance:
                break
            mid = Plan(
                shares=0.5 * (lo.shares + hi.shares),
                scales=0.5 * (lo.scales + hi.scales),
            )
            runs, lv = lives.simulate(mid)
            if met(lv):
                lo, best = mid, (mid, runs, lv)
            else:
                hi = mid
    plan, runs, lv = best
    return Search(plan, runs, lv, True, lives.simulations - start, rounds, bisected)
