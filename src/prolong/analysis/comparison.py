"""Is reconfiguration worth it? prolong's set-point MPC against what an engineer would
otherwise do to make a degrading actuator last, and against the limit (``prolong compare``).

Each method runs the same duty with the same plant, limits and PHM over its own knob,
and each run gives one point: the tracking loss (RMS of the tracked state's error
against the *original* command over the steady window) against the life (the PHM's
t_RUL(lb) and t_RUL(ub) if the steady window repeats until failure).

``production``
    The production loop alone (one point).
``derate``
    The command scaled by ``k`` in (0, 1]; the mildest ``k`` that meets the mission is
    found by bisection and marked.
``prefilter``
    The command through a first-order low-pass of cutoff ``f_c`` (started at rest on the
    command's first value).
``fixed_rho``
    The set-point MPC at a fixed ``rho`` (no supervisor).
``supervised`` (and the other law)
    prolong: the supervisor of Fig. 4.5 for a range of mission times, each settling at its
    own ``rho``; the point at the scenario's own mission is prolong's.
``limit``
    The best trade-off any set-point adjustment within the same limits can reach with full
    knowledge of the command and the plant (:mod:`prolong.analysis.limit`); every causal
    point within the limits lies on or above it, which :attr:`Comparison.below_limit`
    checks.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong.analysis.baselines import (
    ComparisonPoint,
    MethodBench,
    MethodCurve,
    MissionCount,
    count_survival,
    derate_needed,
    front_or_why,
    limit_point,
    limit_tracking_at_life,
    run_point,
)
from prolong.analysis.limit import LimitFront
from prolong.analysis.reconfiguration import check_objects, check_run, json_safe
from prolong.control.guard import GuardedController
from prolong.control.mpc import SetpointMPC
from prolong.errors import ConfigError
from prolong.prognostics.phm import FaultPHM, RULPrediction
from prolong.simulation.references import Reference
from prolong.supervision.supervisor import LowLevelSupervisor
from prolong.systems.roles import System

__all__ = [
    "Comparison",
    "ComparisonPoint",
    "Knobs",
    "MethodCurve",
    "MethodSummary",
    "MissionCount",
    "compare_methods",
]

LIMIT_TOLERANCE = 1e-3  # relative: a causal point may sit this far below the front


@dataclass(frozen=True)
class MethodSummary:
    """Where one method stands against prolong's point.

    Attributes
    ----------
    name : str
    life_ratio : float or None
        Its t_RUL(lb) at prolong's tracking loss, over prolong's (None: its curve does not
        reach that loss).
    tracking_ratio : float or None
        Its tracking loss at prolong's t_RUL(lb), over prolong's (None: it does not reach
        that life).
    tracking_at_mission : float or None
        Its tracking loss where its t_RUL(lb) reaches the mission: what meeting the mission
        costs with this method [the tracked state's unit] (None: it does not reach it).
    within_limits : tuple of bool
        For each of the three figures (life, tracking, cost), whether it comes from points
        that hold Table 7.1's and the state limits (False: it reads a stretch of the curve
        that breaks one).
    """

    name: str
    life_ratio: float | None
    tracking_ratio: float | None
    tracking_at_mission: float | None = None
    within_limits: tuple[bool, bool, bool] = (True, True, True)


@dataclass(frozen=True)
class Knobs:
    """The values each method is run at (:func:`default_knobs` picks them from a first
    look at the plant).

    Attributes
    ----------
    derate : tuple of float
        ``k`` in (0, 1].
    prefilter_hz : tuple of float
        Cutoffs > 0 [Hz].
    rho : tuple of float
        Fixed weights > 0.
    missions_h : tuple of float
        Mission times for the supervised methods [h] (the scenario's own is added).
    limit_points : int
        Points of the limit front.
    """

    derate: tuple[float, ...]
    prefilter_hz: tuple[float, ...]
    rho: tuple[float, ...]
    missions_h: tuple[float, ...] = ()
    limit_points: int = 9

    def __post_init__(self) -> None:
        for name, ok, needed in (
            ("derate", lambda v: 0 < v <= 1, True),
            ("prefilter_hz", lambda v: 0 < v < math.inf, False),
            ("rho", lambda v: 0 < v < math.inf, True),
            ("missions_h", lambda v: 0 < v < math.inf, False),
        ):
            values = getattr(self, name)
            if isinstance(values, str | bytes) or not isinstance(values, Sequence):
                raise ConfigError(f"Knobs.{name} must be a sequence of numbers; got {values!r}")
            real = [isinstance(v, int | float | np.integer | np.floating)
                    and not isinstance(v, bool) for v in values]  # fmt: skip
            if not all(real):
                raise ConfigError(f"Knobs.{name} must hold numbers; got {list(values)!r}")
            bad = [float(v) for v in values if not ok(float(v))]
            if bad:
                raise ConfigError(f"Knobs.{name} holds values out of range: {bad}")
            if needed and not values:
                raise ConfigError(f"Knobs.{name} needs at least one value")
            object.__setattr__(self, name, tuple(float(v) for v in values))
        if isinstance(self.limit_points, bool) or not (
            isinstance(self.limit_points, int) and 2 <= self.limit_points <= 100
        ):
            raise ConfigError(f"Knobs.limit_points must be 2..100; got {self.limit_points!r}")


def _interp(points: Sequence[ComparisonPoint], x: str, y: str, at: float) -> float | None:
    """``y`` at ``x = at`` along a method's points (linear between the two neighbours that
    bracket it, in the order of ``x``); None where no pair brackets it."""
    pts = sorted(((getattr(p, x), getattr(p, y)) for p in points), key=lambda q: q[0])
    for (x0, y0), (x1, y1) in itertools.pairwise(pts):
        if x0 <= at <= x1 and all(map(math.isfinite, (x0, y0, x1, y1))):
            if x1 == x0:
                return float(max(y0, y1))
            return float(y0 + (y1 - y0) * (at - x0) / (x1 - x0))
    for xv, yv in pts:
        if xv == at:
            return float(yv)
    return None


@dataclass(frozen=True, eq=False)
class Comparison:
    """Every method's curve, prolong's point and where the others stand against it.

    Attributes
    ----------
    methods : tuple of MethodCurve
    prolong : ComparisonPoint
        prolong as configured: the supervised point at the mission (or the MPC at its fixed
        rho, :attr:`prolong_method` ``"fixed_rho"``).
    prolong_method : str
        The method prolong's point belongs to.
    t_mission_h : float
    summary : tuple of MethodSummary
        Each method against prolong's point (its own method's ratios are 1), and what
        meeting the mission costs with it.
    below_limit : tuple of str
        Causal points within the limits that sit below the limit front by more than
        :attr:`limit_tolerance` (none, if the front is right).
    limit_tolerance : float
    tracked, driver : str
        The tracked state and the fault's driver.
    units : mapping of str to str
        Their units (``tracked``, ``driver``, ``setpoint``).
    derate_needed : float or None
        The mildest derating ``k`` that meets the mission (None: none does within (0, 1]).
    verdict : str
        One line: where prolong stands against derating and the limit (and, counted over
        missions, how many of the drawn actuators each marked point keeps alive).
    warnings : tuple of str
    missions : int
        Drawn actuators each causal point's survival is counted over (0: not counted).
    """

    methods: tuple[MethodCurve, ...]
    prolong: ComparisonPoint
    prolong_method: str
    t_mission_h: float
    summary: tuple[MethodSummary, ...]
    below_limit: tuple[str, ...]
    limit_tolerance: float
    tracked: str
    driver: str
    units: Mapping[str, str]
    derate_needed: float | None
    verdict: str
    warnings: tuple[str, ...] = ()
    missions: int = 0

    def method(self, name: str) -> MethodCurve:
        """The curve of method ``name``."""
        for m in self.methods:
            if m.name == name:
                return m
        raise ConfigError(f"no method {name!r}; methods: {', '.join(m.name for m in self.methods)}")

    def to_json(self) -> dict[str, Any]:
        """``methods`` (each with ``name``, ``knob``, ``points``), ``summary``, the
        verdict: JSON-ready (an infinite life is null)."""
        from prolong._version import SCHEMA_VERSION

        return json_safe(
            {
                "schema_version": SCHEMA_VERSION,
                "t_mission_h": self.t_mission_h,
                "tracked": self.tracked,
                "driver": self.driver,
                "units": dict(self.units),
                "methods": [
                    {
                        "name": m.name,
                        "knob": m.knob,
                        "causal": m.causal,
                        "marked": m.marked,
                        "note": m.note,
                        "points": [dataclasses.asdict(p) for p in m.points],
                    }
                    for m in self.methods
                ],
                "prolong": {"method": self.prolong_method, **dataclasses.asdict(self.prolong)},
                "summary": [
                    {**dataclasses.asdict(s), "within_limits": list(s.within_limits)}
                    for s in self.summary
                ],
                "derate_needed": self.derate_needed,
                "below_limit": list(self.below_limit),
                "limit_tolerance": self.limit_tolerance,
                "verdict": self.verdict,
                "warnings": list(self.warnings),
                "missions": self.missions,
            }
        )

    def plot(self) -> Any:
        """Life against tracking loss, a curve per method, the mission as a line, the region
        beyond the limit shaded (:func:`prolong.plotting.plot_front`)."""
        from prolong.plotting.compare import plot_front

        return plot_front(self)


def default_knobs(reference: Reference, rho_range: tuple[float, float] = (1.0, 1.0e5)) -> Knobs:
    """Knob values for a first comparison: ``k`` from 1 down to 0.7, cutoffs from 8 to 0.5
    times the command's highest frequency, ``rho`` at half decades over ``rho_range``."""
    f = float(reference.max_frequency_hz)
    cut = tuple(float(v) for v in f * np.geomspace(8.0, 0.5, 7)) if 0 < f < math.inf else ()
    lo, hi = (float(v) for v in rho_range)
    decades = max(1, round(2 * math.log10(hi / lo)))
    rhos = tuple(float(v) for v in np.geomspace(lo, hi, min(decades, 12) + 1))
    return Knobs(derate=(1.0, 0.98, 0.96, 0.94, 0.92, 0.9, 0.85, 0.8, 0.7), prefilter_hz=cut,
                 rho=rhos)  # fmt: skip


def compare_methods(
    system: System,
    reference: Reference,
    controller: GuardedController | SetpointMPC,
    phm: FaultPHM,
    *,
    t_mission_h: float,
    duration_s: float,
    steady_from_s: float,
    supervisors: Mapping[str, Callable[[float], LowLevelSupervisor]],
    knobs: Knobs | None = None,
    rho: float | None = None,
    load: Sequence[float] = (),
    mode: str = "continuous",
    substeps: int = 100,
    hold: str | None = None,
    record_from_s: float | None = None,
    state_limits: Mapping[str, float] | None = None,
    initial_damage: float = 0.0,
    map_points: Callable[[Callable[..., Any], Iterable[Any]], Iterable[Any]] | None = None,
    progress: Callable[[int, int], None] | None = None,
    missions: MissionCount | None = None,
) -> Comparison:
    """Run every method on the same duty and limits and place prolong among them.

    Parameters
    ----------
    system, reference, controller, phm
        As for :func:`~prolong.analysis.reconfiguration.compare_reconfiguration`.
    t_mission_h, duration_s, steady_from_s, load, mode, substeps, hold, record_from_s
        Likewise: every run is the one ``prolong run`` makes.
    supervisors : mapping of str to callable
        Method name -> ``make(t_mission_h) -> LowLevelSupervisor`` (``"supervised"`` and
        the other law's).
    rho : float or None
        prolong's own configuration: None, the ``supervised`` point at ``t_mission_h``;
        a number, the MPC at that fixed ``rho`` (a scenario without a supervisor).
    knobs : Knobs, optional
        The values each method runs at (:func:`default_knobs` without).
    state_limits : mapping of str to float, optional
        ``|x_name| <= limit``: checked on every run, held by the limit front.
    initial_damage : float
        The life fraction consumed before the run.
    map_points : callable, optional
        ``map``-like: runs the points (``map_points(fn, args)``); the builtin ``map``
        without (a Dask client's ``map`` and ``gather`` in ``prolong compare
        --workers``).
    progress : callable, optional
        ``progress(done, total)`` as the methods' runs finish (the limit's solves are not
        counted).
    missions : MissionCount, optional
        Also count each causal point's survival over whole missions of the same drawn
        actuators (``survival`` of every point; None without).

    Returns
    -------
    Comparison

    Raises
    ------
    ConfigError
        Objects that do not belong together, no supervisor, a limit front that cannot be
        set up (a window too long for one QP).
    """
    check_objects(system, controller, phm, None, t_mission_h, reference)
    if not isinstance(supervisors, Mapping) or "supervised" not in supervisors:
        raise ConfigError(
            "compare_methods needs supervisors: a mapping of method name to a factory "
            "make(t_mission_h) -> LowLevelSupervisor, with a 'supervised' one"
        )
    for name, make in supervisors.items():
        if not callable(make):
            raise ConfigError(f"supervisors[{name!r}] must be callable; got {type(make).__name__}")
        check_objects(system, controller, phm, make(float(t_mission_h)), t_mission_h)
    if rho is not None and not (
        isinstance(rho, int | float | np.floating) and not isinstance(rho, bool)
        and math.isfinite(rho) and rho > 0
    ):  # fmt: skip
        raise ConfigError(f"rho (prolong's fixed weight) must be a finite number > 0; got {rho!r}")
    if missions is not None and not isinstance(missions, MissionCount):
        raise ConfigError(f"missions must be a MissionCount; got {type(missions).__name__}")
    if knobs is not None and not isinstance(knobs, Knobs):
        raise ConfigError(f"knobs must be a Knobs; got {type(knobs).__name__}")
    mpc = controller.mpc if isinstance(controller, GuardedController) else controller
    knobs = knobs or default_knobs(reference)
    duration, t0, _, _, damage, record_from, hold_, loads = check_run(
        system.plant, duration_s=duration_s, steady_from_s=steady_from_s,
        t_mission_h=t_mission_h, rho=1.0, initial_damage=initial_damage,
        record_from_s=record_from_s, state_limits=state_limits, hold=hold,
        substeps=substeps, load=load,
    )  # fmt: skip
    settings: dict[str, Any] = dict(
        duration=duration, Ts=mpc.model.Ts, mode=mode, load=loads,
        substeps=int(substeps), record_from=record_from, hold=hold_,
    )  # fmt: skip
    bench = MethodBench(
        system=system, reference=reference, controller=controller, phm=phm, limits=mpc.limits,
        settings=settings, t0=t0, load=loads, state_limits=dict(state_limits or {}),
        initial_damage=damage, supervisors=supervisors,
    )  # fmt: skip
    mapper = map_points or map
    by, base, k_needed = _causal_points(bench, knobs, rho, t_mission_h, mapper, progress)
    front, why = front_or_why(bench, reference)
    limit_pts = [] if front is None else [
        limit_point(bench, front, p, base) for p in front.sweep(knobs.limit_points)
        if p.status.value == "optimal"
    ]  # fmt: skip
    curves = _curves(by, limit_pts, k_needed, rho, t_mission_h)
    if missions is not None:
        curves = count_survival(curves, missions, bench, mapper, supervisors)
    own = "supervised" if rho is None else "fixed_rho"
    mine = curves[[c.name for c in curves].index(own)]
    prolong = mine.points[mine.marked or 0]
    summary = tuple(_summary(c, prolong, bench, front, base, t_mission_h) for c in curves)
    below = () if front is None else _below_limit(curves, front)
    return Comparison(
        methods=tuple(curves),
        prolong=prolong,
        prolong_method=own,
        t_mission_h=float(t_mission_h),
        summary=summary,
        below_limit=below,
        limit_tolerance=LIMIT_TOLERANCE,
        tracked=system.roles.tracked,
        driver=phm.modes[0].driver,
        units={
            "tracked": system.unit(system.roles.tracked),
            "driver": system.unit(phm.modes[0].driver),
            "setpoint": system.setpoint_unit,
        },
        derate_needed=k_needed,
        verdict=_verdict(
            summary, curves, prolong, system.unit(system.roles.tracked), float(t_mission_h), below
        )
        + _survival_verdict(curves, prolong, missions),
        missions=0 if missions is None else missions.missions,
        warnings=_warnings(curves, below) + ((why,) if why else ()),
    )


def _causal_points(
    bench: MethodBench, knobs: Knobs, rho: float | None, T: float, mapper: Any,
    progress: Callable[[int, int], None] | None,
) -> tuple[dict[str, list[ComparisonPoint]], RULPrediction, float | None]:  # fmt: skip
    """Every causal method's points by method (the production loop's first), the production
    loop's prediction (the PUI's baseline), the mildest derating that meets ``T``."""
    prod, base = bench.point("production", 1.0, None)
    first = [("derate", k) for k in knobs.derate]
    first += [("prefilter", f) for f in knobs.prefilter_hz]
    first += [("fixed_rho", r) for r in sorted({*knobs.rho, *(() if rho is None else (rho,))})]
    total = len(first) + len(bench.supervisors) * (len(knobs.missions_h) or 5) + 1
    by: dict[str, list[ComparisonPoint]] = {"production": [prod]}

    def run(tasks: list[tuple[str, float]]) -> None:
        for (m, _), p in zip(tasks, mapper(run_point, [(bench, m, k, base) for m, k in tasks]),
                             strict=True):  # fmt: skip
            by.setdefault(m, []).append(p)
            if progress is not None:
                progress(min(sum(map(len, by.values())), total), total)

    run(first)
    k_needed = derate_needed(bench, base, T, prod, by["derate"])
    if k_needed is not None and all(abs(p.knob - k_needed) > 1e-12 for p in by["derate"]):
        by["derate"].append(bench.point("derate", k_needed, base)[0])
    times = _missions(knobs, T, prod, by.get("fixed_rho", []))
    run([(name, t) for name in bench.supervisors for t in times])
    return by, base, k_needed


def _curves(
    by: Mapping[str, list[ComparisonPoint]], limit_pts: list[ComparisonPoint],
    k_needed: float | None, rho: float | None, T: float,
) -> list[MethodCurve]:  # fmt: skip
    """The methods' curves in the order of docs/compare.md, each with its marked point."""
    curves = [MethodCurve("production", "-", tuple(by["production"]),
                          note="the production loop alone")]  # fmt: skip
    curves.append(_curve("derate", "k", by["derate"], "the command scaled by k", mark=k_needed))
    if by.get("prefilter"):
        curves.append(_curve("prefilter", "cutoff_hz", by["prefilter"],
                             "the command through a first-order low-pass"))  # fmt: skip
    curves.append(_curve("fixed_rho", "rho", by["fixed_rho"], "the set-point MPC at a fixed rho",
                         mark=rho))  # fmt: skip
    for name in by:
        if name.startswith("supervised"):
            curves.append(_curve(name, "t_mission_h", by[name],
                                 "prolong's supervisor (Fig. 4.5) for a range of missions",
                                 mark=T))  # fmt: skip
    if limit_pts:
        curves.append(
            MethodCurve(
                "limit",
                "rms_driver_budget",
                tuple(limit_pts),
                causal=False,
                note="the best any adjustment within the limits can do, knowing the "
                "command and the plant",
            )
        )
    return curves


def _curve(
    name: str, knob: str, points: list[ComparisonPoint], note: str, mark: float | None = None
) -> MethodCurve:
    pts = tuple(sorted(points, key=lambda p: -p.knob if knob == "k" else p.knob))
    marked = None
    if mark is not None:
        marked = min(range(len(pts)), key=lambda i: abs(pts[i].knob - mark))
    return MethodCurve(name, knob, pts, marked, note=note)


def _missions(
    knobs: Knobs, T: float, prod: ComparisonPoint, fixed: Sequence[ComparisonPoint]
) -> tuple[float, ...]:
    """The supervised methods' missions: the given ones, else five between the production
    loop's t_RUL(lb) and the longest the fixed-rho MPC reached; and the scenario's own."""
    given = tuple(knobs.missions_h)
    if not given:
        top = max((p.t_rul_lb_h for p in fixed if math.isfinite(p.t_rul_lb_h)), default=T)
        lo = prod.t_rul_lb_h
        hi = max(top, T)
        given = tuple(float(v) for v in lo + (hi - lo) * np.array([0.1, 0.3, 0.5, 0.7, 0.9]))
    return tuple(sorted({*given, float(T)}))


def _summary(
    c: MethodCurve, prolong: ComparisonPoint, bench: MethodBench, front: LimitFront | None,
    base: RULPrediction, T: float,
) -> MethodSummary:  # fmt: skip
    P = prolong
    if c.name == "limit" and front is not None:
        at = front.at_tracking_rms(P.tracking_rms)
        life: float | None = limit_point(bench, front, at, base).t_rul_lb_h
        track = limit_tracking_at_life(bench, front, P.t_rul_lb_h, base)
        mission = limit_tracking_at_life(bench, front, T, base)
        held = (True, True, True)
    else:
        life, track, mission = _figures_at(c.points, P, T)
        # each the same from the points within the limits only: equal when it comes from
        # such points (else it reads a stretch of the curve that breaks a limit)
        only = _figures_at([p for p in c.points if p.limits_held], P, T)
        held = (life == only[0], track == only[1], mission == only[2])
        if P in c.points:  # prolong's own method: the ratios are 1 by definition
            life, track = P.t_rul_lb_h, P.tracking_rms
    return MethodSummary(
        name=c.name,
        life_ratio=None if life is None else life / P.t_rul_lb_h,
        tracking_ratio=None if track is None or P.tracking_rms == 0 else track / P.tracking_rms,
        tracking_at_mission=mission,
        within_limits=held,
    )


def _figures_at(
    points: Sequence[ComparisonPoint], P: ComparisonPoint, T: float
) -> tuple[float | None, float | None, float | None]:
    """A method's life at prolong's tracking loss, tracking loss at prolong's life, and its
    cost at the mission ``T``."""
    return (
        _interp(points, "tracking_rms", "t_rul_lb_h", P.tracking_rms),
        _interp(points, "t_rul_lb_h", "tracking_rms", P.t_rul_lb_h),
        _cost(points, T),
    )


def _cost(points: Sequence[ComparisonPoint], T: float) -> float | None:
    """The least tracking loss at which a method's t_RUL(lb) reaches ``T``: where its curve
    crosses ``T`` (linear between the two points that bracket it), else its least tracking
    loss among points that meet; None when none does."""
    meets = [p.tracking_rms for p in points if p.t_rul_lb_h >= T]
    at = _interp(points, "t_rul_lb_h", "tracking_rms", T)
    if at is not None:
        meets.append(at)
    return min(meets) if meets else None


def _below_limit(curves: Sequence[MethodCurve], front: LimitFront) -> tuple[str, ...]:
    """Causal points within the limits beyond the front: a tracking loss below the front's
    at their driver RMS by more than :data:`LIMIT_TOLERANCE` (relative), or a driver RMS
    below the least any periodic adjustment within the limits gives (the run has not
    settled into the duty's orbit: a drift, a transient)."""
    least = front.solve(math.inf).driver_rms
    out = []
    for c in curves:
        if not c.causal:
            continue
        for p in c.points:
            if not p.limits_held:
                continue
            where = f"{c.name}" + ("" if c.knob == "-" else f" at {c.knob} = {p.knob:.6g}")
            if p.rms_driver < least * (1 - LIMIT_TOLERANCE):
                out.append(
                    f"{where}: driver RMS {p.rms_driver:.6g} below the least the limits allow "
                    f"on the duty's orbit ({least:.6g}): the run has not settled into it"
                )
                continue
            best = front.at_driver_rms(p.rms_driver).tracking_rms
            if p.tracking_rms < best * (1 - LIMIT_TOLERANCE) - 1e-15:
                out.append(
                    f"{where}: tracking {p.tracking_rms:.6g} below the limit's {best:.6g} at "
                    f"driver RMS {p.rms_driver:.6g}"
                )
    return tuple(out)


def _verdict(
    summary: Sequence[MethodSummary], curves: Sequence[MethodCurve], P: ComparisonPoint,
    unit: str, T: float, below: Sequence[str],
) -> str:  # fmt: skip
    """The verdict line (docs/compare.md "What it says")."""
    by = {s.name: s for s in summary}
    derate = {c.name: c for c in curves}.get("derate")
    u = f" {unit}" if unit else ""
    parts = []
    if P.t_rul_lb_h < T:
        parts.append(f"prolong's point misses the mission ({P.t_rul_lb_h:,.0f} h of {T:,.0f} h)")
    d = by.get("derate")
    if d is not None and d.tracking_ratio is not None:
        parts.append(f"at equal life, prolong tracks with {1 / d.tracking_ratio:.0%} of "
                     "derating's loss")  # fmt: skip
    elif derate is not None and all(p.t_rul_lb_h > P.t_rul_lb_h for p in derate.points):
        parts.append("derating keeps more life than prolong's point at every k tried (k = 1 "
                     "is the production loop alone)")  # fmt: skip
    elif derate is not None:
        parts.append("derating does not reach prolong's life within the k tried")
    lim = by.get("limit")
    if lim is not None and lim.life_ratio is not None:
        parts.append(f"it reaches {1 / lim.life_ratio:.0%} of the life the limit allows at its "
                     f"tracking loss ({P.tracking_rms:.3g}{u})")  # fmt: skip
    costs = [f"{s.name.replace('_', ' ')} {s.tracking_at_mission:.3g}{u}"
             for s in summary if s.name != "production" and s.name != "prefilter"
             and s.tracking_at_mission is not None]  # fmt: skip
    if costs:
        parts.append("the least tracking loss that meets the mission: " + ", ".join(costs))
    if below:
        parts.append(f"{len(below)} causal point(s) lie beyond the limit front (below_limit)")
    return "; ".join(parts) if parts else "no method reaches prolong's point to compare with"


def _survival_verdict(
    curves: Sequence[MethodCurve], P: ComparisonPoint, count: MissionCount | None
) -> str:
    """ "; counted over N drawn actuators, alive at the mission's end: ..." (the production
    loop, the mildest derating that meets, prolong's point)."""
    if count is None:
        return ""
    parts = []
    for c in curves:
        if c.name == "production" or (c.name == "derate" and c.marked is not None):
            p = c.points[0 if c.marked is None else c.marked]
            if p.survival is not None:
                label = "production" if c.name == "production" else f"derate k = {p.knob:.3f}"
                parts.append(f"{label} {p.survival:.0%}")
    if P.survival is not None:
        parts.append(f"prolong {P.survival:.0%}")
    else:  # prolong's law is not the mission's: the mission's supervisor at the mission
        for c in curves:
            if c.name.startswith("supervised") and c.marked is not None:
                p = c.points[c.marked]
                if p.survival is not None:
                    parts.append(f"prolong's mission supervisor ({count.law}) {p.survival:.0%}")
                    break
    if not parts:
        return ""
    n = count.missions
    return f"; counted over {n} drawn actuator{'s' * (n != 1)}, alive at the mission's end: " + (
        ", ".join(parts)
    )


def _warnings(curves: Sequence[MethodCurve], below: Sequence[str]) -> tuple[str, ...]:
    out = []
    for c in curves:
        broke = [p for p in c.points if not p.limits_held]
        if broke and c.causal:
            which = sorted({p.limit_broken for p in broke})
            first = "" if c.knob == "-" else f"; first at {c.knob} = {broke[0].knob:.4g}"
            out.append(
                f"{c.name}: {len(broke)} of {len(c.points)} points break a limit "
                f"([constraints] {', '.join(which)}{first}): the limit front, which holds "
                "every limit, does not bound them"
            )
        moving = [p for p in c.points if p.settled is False]
        if moving:
            out.append(
                f"{c.name}: {len(moving)} of {len(c.points)} runs end with rho still changing "
                f"(first at {c.knob} = {moving[0].knob:.6g}): their figures are those of a "
                "loop still adapting; run longer ([simulation] duration_s)"
            )
    if "prefilter" not in {c.name for c in curves}:
        out.append("prefilter: not run (the command has no frequency to set cutoffs from; "
                   "Knobs.prefilter_hz gives them)")  # fmt: skip
    out += [f"below the limit front: {b}" for b in below]
    return tuple(out)
