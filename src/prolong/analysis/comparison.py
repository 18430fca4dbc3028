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

from prolong.analysis.efficiency import check_constraints
from prolong.analysis.limit import LimitFront, LimitPoint, limit_front
from prolong.analysis.reconfiguration import check_objects, json_safe, predict_rul
from prolong.control.constraints import SetpointLimits
from prolong.control.guard import GuardedController
from prolong.control.mpc import SetpointMPC
from prolong.errors import ConfigError
from prolong.prognostics.hazard import pui
from prolong.prognostics.phm import FaultPHM, PrognosticInput, RULPrediction
from prolong.simulation.closed_loop import ClosedLoopResult, run_closed_loop
from prolong.simulation.missions import MissionSetup, one_mission
from prolong.simulation.references import Prefiltered, Reference, scaled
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
DERATE_PRECISION = 1e-4  # the mildest derating that meets, to this in k


@dataclass(frozen=True)
class ComparisonPoint:
    """One run of one method at one knob value.

    Attributes
    ----------
    knob : float
        The method's knob (``k``, ``f_c`` [Hz], ``rho``, the mission [h], the limit's budget
        on the driver's RMS [its unit]).
    tracking_rms : float
        RMS of the tracked state's error against the original command [its unit].
    pui : float or None
        Width of the RUL interval relative to the production loop's, minus 1 ((5.40)).
    t_rul_lb_h, t_rul_ub_h : float
        The RUL bounds if the steady window repeats until failure [h].
    rms_driver : float
        RMS of the fault's driver [its unit].
    max_abs_delta_u : float
        Largest adjustment of the set-point from the original command [set-point unit].
    limits_held : bool
        Table 7.1's limits and the state limits held over the whole run.
    limit_broken : str
        The limit broken most (``du_max``, ``rate_max``, ``|i|``, ...; "" when held).
    rho : float or None
        The MPC's weight at the end (None without an MPC).
    settled : bool or None
        A supervised run: whether its supervisor had stopped moving rho by the end (None
        without a supervisor).
    survival : float or None
        With :class:`MissionCount`: the fraction of the drawn actuators alive at the
        mission's end under this point's policy (None without, and for the limit).
    """

    knob: float
    tracking_rms: float
    pui: float | None
    t_rul_lb_h: float
    t_rul_ub_h: float
    rms_driver: float
    max_abs_delta_u: float
    limits_held: bool
    limit_broken: str = ""
    rho: float | None = None
    settled: bool | None = None
    survival: float | None = None


@dataclass(frozen=True)
class MethodCurve:
    """One method's points, in the order of its knob.

    Attributes
    ----------
    name : str
        ``production``, ``derate``, ``prefilter``, ``fixed_rho``, ``supervised``,
        ``supervised_<law>``, ``limit``.
    knob : str
        What the knob is (``k``, ``cutoff_hz``, ``rho``, ``t_mission_h``,
        ``rms_driver_budget``).
    points : tuple of ComparisonPoint
    marked : int or None
        The point the method is known by: the mildest derating that meets the mission,
        prolong's own mission.
    causal : bool
        False for the limit (it knows the whole command in advance).
    note : str
        What the method is, in a line.
    """

    name: str
    knob: str
    points: tuple[ComparisonPoint, ...]
    marked: int | None = None
    causal: bool = True
    note: str = ""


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
    """

    name: str
    life_ratio: float | None
    tracking_ratio: float | None
    tracking_at_mission: float | None = None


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
        for name, values, ok in (
            ("derate", self.derate, lambda v: 0 < v <= 1),
            ("prefilter_hz", self.prefilter_hz, lambda v: 0 < v < math.inf),
            ("rho", self.rho, lambda v: 0 < v < math.inf),
            ("missions_h", self.missions_h, lambda v: 0 < v < math.inf),
        ):
            bad = [v for v in values if not (isinstance(v, int | float) and ok(float(v)))]
            if bad:
                raise ConfigError(f"Knobs.{name} holds values out of range: {bad}")
        if not (isinstance(self.limit_points, int) and 2 <= self.limit_points <= 100):
            raise ConfigError(f"Knobs.limit_points must be 2..100; got {self.limit_points!r}")


@dataclass(frozen=True, eq=False)
class _Bench:
    """Everything a point's run needs (picklable: the points may run on Dask)."""

    system: System
    reference: Reference
    controller: GuardedController | SetpointMPC
    phm: FaultPHM
    limits: SetpointLimits
    settings: Mapping[str, Any]
    t0: float
    load: tuple[float, ...]
    state_limits: Mapping[str, float]
    initial_damage: float
    supervisors: Mapping[str, Callable[[float], LowLevelSupervisor]]

    def common(self) -> dict[str, Any]:
        return dict(self.settings)

    def run(self, method: str, knob: float) -> tuple[ClosedLoopResult, LowLevelSupervisor | None]:
        """The run of ``method`` at ``knob``, its adjustment taken from the original command,
        and its supervisor (None without one)."""
        s = self.common()
        if method in ("production", "derate", "prefilter"):
            hold = s.pop("hold")
            command = self.command(method, knob, t_end=s["duration"])
            res = run_closed_loop(self.system, command, hold=hold, **s)
            return _from_original(res, self.reference), None
        s.pop("hold")
        if method == "fixed_rho":
            res = run_closed_loop(self.system, self.reference, controller=self.controller.fresh(),
                                  rho=knob, **s)  # fmt: skip
            return res, None
        sup = self.supervisors[method](knob)
        res = run_closed_loop(self.system, self.reference, controller=self.controller.fresh(),
                              rho=1.0, supervisor=sup, **s)  # fmt: skip
        return res, sup

    def command(self, method: str, knob: float, *, t_end: float) -> Reference:
        """The command the production loop follows under ``method`` (the original, derated
        by ``knob``, or pre-filtered at ``knob`` Hz over ``[0, t_end]``)."""
        if method == "derate":
            return scaled(self.reference, knob)
        if method == "prefilter":
            s = self.settings
            dt = s["Ts"] / (s["substeps"] if s["mode"] == "continuous" else 1)
            return Prefiltered(self.reference, knob, t_end + 2 * s["Ts"], dt)
        return self.reference

    def prediction(self, res: ClosedLoopResult) -> RULPrediction:
        return predict_rul(self.phm, self.system.plant, res, self.t0, self.load,
                           self.initial_damage)  # fmt: skip

    def point(
        self, method: str, knob: float, baseline: RULPrediction | None
    ) -> tuple[ComparisonPoint, RULPrediction]:
        """Run ``method`` at ``knob`` and take its figures (PUI against ``baseline``)."""
        res, sup = self.run(method, knob)
        p, pred = self.figures(res, knob, baseline, mpc=method not in ("production", "derate",
                                                                       "prefilter"))  # fmt: skip
        if sup is not None:
            p = dataclasses.replace(p, settled=_settled(sup))
        return p, pred

    def figures(
        self, res: ClosedLoopResult, knob: float, baseline: RULPrediction | None, *, mpc: bool
    ) -> tuple[ComparisonPoint, RULPrediction]:
        j = self.system.index(self.phm.modes[0].driver)
        limits = {self.system.index(n): v for n, v in self.state_limits.items()}
        report = check_constraints(res, self.limits, state=j, state_limits=limits)
        pred = self.prediction(res)
        return (
            ComparisonPoint(
                knob=float(knob),
                tracking_rms=math.sqrt(res.tracking_mean_square(self.t0)),
                pui=_pui(baseline, pred),
                t_rul_lb_h=pred.t_lb_h,
                t_rul_ub_h=pred.t_ub_h,
                rms_driver=math.sqrt(res.mean_square(j, self.t0)),
                max_abs_delta_u=report.max_abs_delta_u,
                limits_held=report.violation <= 0,
                limit_broken="" if report.violation <= 0 else report.worst_limit,
                rho=float(res.rho_k[-1]) if mpc else None,
            ),
            pred,
        )


def _settled(sup: LowLevelSupervisor) -> bool:
    """False when the supervisor's last evaluation still moved rho (by more than 1 % or three
    standard deviations of the random step of (7.10)): the run's figures are then those of
    a loop still adapting."""
    rhos = [h.rho for h in sup.history]
    if len(rhos) < 2 or not sup.history[-1].active:
        return True
    dither = 3.0 * math.sqrt(float(getattr(sup.law, "variance", 0.0)))
    return abs(rhos[-1] - rhos[-2]) <= max(0.01 * abs(rhos[-1]), dither)


def _pui(baseline: RULPrediction | None, pred: RULPrediction) -> float | None:
    if baseline is None:
        return 0.0
    w = baseline.estimate.width
    if not (w > 0 and math.isfinite(w)) or not math.isfinite(pred.estimate.width):
        return None
    return float(pui(baseline.estimate, pred.estimate))


def _from_original(res: ClosedLoopResult, reference: Reference) -> ClosedLoopResult:
    """A run of the production loop on a changed command, re-expressed as the original
    command plus an adjustment (the set-point it was given): its tracking loss and the
    limits on the adjustment are then taken as for the MPC's runs."""
    r = np.asarray(reference(res.t), dtype=float)
    r_k = np.asarray(reference(res.t_k), dtype=float)
    u_k = np.interp(res.t_k, res.t, res.u)
    return dataclasses.replace(res, r=r, delta_u=res.u - r, delta_u_k=u_k - r_k)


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
                "summary": [dataclasses.asdict(s) for s in self.summary],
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


@dataclass(frozen=True, eq=False)
class MissionCount:
    """Counted survival for ``prolong compare --missions``: each causal point's policy run
    through ``missions`` whole missions of the same drawn actuators (the ``index``-th from
    the ``seed``'s ``index``-th child generator, for every point alike), the fraction
    alive at the mission's end.

    Attributes
    ----------
    setup : MissionSetup
        The mission study (:func:`prolong.app.missions.mission_setup`).
    missions : int
        Drawn actuators.
    seed : int
        Their generator's seed.
    law : str
        The law the mission's supervisor follows (``rul_tracking``: prolong mission's);
        the supervised method of another law gets no survival.
    """

    setup: MissionSetup
    missions: int
    seed: int = 0
    law: str = "rul_tracking"

    def __post_init__(self) -> None:
        if not (isinstance(self.missions, int) and 1 <= self.missions <= 100_000):
            raise ConfigError(
                f"missions must be a whole number in [1, 100000]; got {self.missions!r}"
            )


def _mission_of(args: tuple[MissionCount, _Bench, str, float, int]) -> bool:
    """Whether actuator ``i`` survives the mission under ``method`` at ``knob``."""
    count, bench, method, knob, i = args
    setup = count.setup
    T = setup.t_mission_h
    rng = np.random.default_rng(np.random.SeedSequence(count.seed).spawn(i + 1)[i])
    truth = setup.population.draw(rng)
    end = setup.horizon_factor * T
    if method in ("production", "derate", "prefilter"):
        window = setup.window_periods / (getattr(setup.reference, "frequency_hz", None) or 1.0)
        command = bench.command(method, knob, t_end=max(window, bench.settings["duration"]))
        trace = one_mission(dataclasses.replace(setup, reference=command), truth, False, rng,
                            t_end_h=end)  # fmt: skip
    elif method == "fixed_rho":
        trace = one_mission(setup, truth, False, rng, rho=knob, t_end_h=end)
    else:  # the mission's supervisor, for a mission of knob hours, counted at T
        trace = one_mission(dataclasses.replace(setup, t_mission_h=knob), truth, True, rng,
                            t_end_h=max(end, setup.horizon_factor * knob))  # fmt: skip
    return not (trace.failed and trace.t_failure_h <= T)


def _survival(
    curves: list[MethodCurve], count: MissionCount, bench: _Bench, mapper: Any,
    supervisors: Mapping[str, Any],
) -> list[MethodCurve]:  # fmt: skip
    """Each causal point's counted survival at the mission's end (the limit's plan is not a
    policy a mission can run; a supervised method of another law than the mission's gets
    none)."""
    counted = {"production", "derate", "prefilter", "fixed_rho"}
    counted |= {n for n, f in supervisors.items() if getattr(f, "law", None) == count.law}
    tasks = [(count, bench, c.name, p.knob, i) for c in curves if c.name in counted
             for p in c.points for i in range(count.missions)]  # fmt: skip
    alive = iter(list(mapper(_mission_of, tasks)))
    out = []
    for c in curves:
        if c.name not in counted:
            out.append(c)
            continue
        pts = []
        for p in c.points:
            n = sum(next(alive) for _ in range(count.missions))
            pts.append(dataclasses.replace(p, survival=n / count.missions))
        out.append(dataclasses.replace(c, points=tuple(pts)))
    return out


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
    if not supervisors or "supervised" not in supervisors:
        raise ConfigError("compare_methods needs supervisors with a 'supervised' one")
    mpc = controller.mpc if isinstance(controller, GuardedController) else controller
    knobs = knobs or default_knobs(reference)
    loads = tuple(float(v) for v in load) or (0.0,) * system.plant.n_v
    settings: dict[str, Any] = dict(
        duration=float(duration_s), Ts=mpc.model.Ts, mode=mode, load=loads,
        substeps=int(substeps), record_from=record_from_s, hold=hold,
    )  # fmt: skip
    bench = _Bench(
        system=system, reference=reference, controller=controller, phm=phm, limits=mpc.limits,
        settings=settings, t0=float(steady_from_s), load=loads,
        state_limits=dict(state_limits or {}), initial_damage=float(initial_damage),
        supervisors=supervisors,
    )  # fmt: skip
    mapper = map_points or map
    prod, base = bench.point("production", 1.0, None)
    first = [("derate", k) for k in knobs.derate]
    first += [("prefilter", f) for f in knobs.prefilter_hz]
    first += [("fixed_rho", r) for r in sorted({*knobs.rho, *(() if rho is None else (rho,))})]
    total = len(first) + len(supervisors) * (len(knobs.missions_h) or 5) + 1
    done = [0]

    def counted(points: Iterable[ComparisonPoint]) -> list[ComparisonPoint]:
        out = []
        for p in points:
            out.append(p)
            done[0] += 1
            if progress is not None:
                progress(min(done[0], total), total)
        return out

    got = counted(mapper(_run_point, [(bench, m, k, base) for m, k in first]))
    by: dict[str, list[ComparisonPoint]] = {}
    for (m, _), p in zip(first, got, strict=True):
        by.setdefault(m, []).append(p)
    k_needed = _derate_needed(bench, base, t_mission_h, prod)
    if k_needed is not None and all(abs(p.knob - k_needed) > 1e-12 for p in by["derate"]):
        by["derate"].append(bench.point("derate", k_needed, base)[0])
    times = _missions(knobs, t_mission_h, prod, by.get("fixed_rho", []))
    second = [(name, T) for name in supervisors for T in times]
    got = counted(mapper(_run_point, [(bench, m, T, base) for m, T in second]))
    for (m, _), p in zip(second, got, strict=True):
        by.setdefault(m, []).append(p)
    front, why = _front(bench, reference)
    limit_pts = [] if front is None else [
        _limit_point(bench, front, p, base) for p in front.sweep(knobs.limit_points)
        if p.status.value == "optimal"
    ]  # fmt: skip
    curves = [MethodCurve("production", "-", (prod,), note="the production loop alone")]
    curves.append(_curve("derate", "k", by["derate"], "the command scaled by k",
                         mark=k_needed))  # fmt: skip
    if by.get("prefilter"):
        curves.append(_curve("prefilter", "cutoff_hz", by["prefilter"],
                             "the command through a first-order low-pass"))  # fmt: skip
    curves.append(_curve("fixed_rho", "rho", by["fixed_rho"], "the set-point MPC at a fixed rho",
                         mark=rho))  # fmt: skip
    for name in supervisors:
        curves.append(_curve(name, "t_mission_h", by[name],
                             "prolong's supervisor (Fig. 4.5) for a range of missions",
                             mark=t_mission_h))  # fmt: skip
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
    if missions is not None:
        curves = _survival(curves, missions, bench, mapper, supervisors)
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
        verdict=_verdict(summary, prolong, system.unit(system.roles.tracked))
        + _survival_verdict(curves, prolong, missions),
        missions=0 if missions is None else missions.missions,
        warnings=_warnings(curves, below) + ((why,) if why else ()),
    )


def _run_point(args: tuple[_Bench, str, float, RULPrediction]) -> ComparisonPoint:
    bench, method, knob, base = args
    return bench.point(method, knob, base)[0]


def _curve(
    name: str, knob: str, points: list[ComparisonPoint], note: str, mark: float | None = None
) -> MethodCurve:
    pts = tuple(sorted(points, key=lambda p: -p.knob if knob == "k" else p.knob))
    marked = None
    if mark is not None:
        marked = min(range(len(pts)), key=lambda i: abs(pts[i].knob - mark))
    return MethodCurve(name, knob, pts, marked, note=note)


def _derate_needed(
    bench: _Bench, base: RULPrediction, T: float, prod: ComparisonPoint
) -> float | None:
    """The largest ``k`` (the mildest derating) whose t_RUL(lb) meets ``T`` (bisection);
    1 when the production loop meets it, None when even ``k`` near 0 does not."""
    if prod.t_rul_lb_h >= T:
        return 1.0
    lo, hi = 1e-3, 1.0  # lo meets, hi misses
    if bench.point("derate", lo, base)[0].t_rul_lb_h < T:
        return None
    while hi - lo > DERATE_PRECISION:
        mid = 0.5 * (lo + hi)
        if bench.point("derate", mid, base)[0].t_rul_lb_h >= T:
            lo = mid
        else:
            hi = mid
    return lo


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


def _front(bench: _Bench, reference: Reference) -> tuple[LimitFront | None, str]:
    """The limit front, or None and why it is left out (a window one QP cannot take, limits
    no adjustment holds)."""
    try:
        front = _limit_front(bench, reference)
    except ConfigError as exc:
        return None, f"the limit front is left out: {exc}"
    for lam in (0.0, math.inf):
        status = front.solve(lam).status
        if status.value != "optimal":
            return None, (
                f"the limit front is left out: its QP is {status.value} (no adjustment within "
                "[constraints] holds every limit over the period, the state limits included)"
            )
    return front, ""


def _limit_front(bench: _Bench, reference: Reference) -> LimitFront:
    s = bench.settings
    mpc = (
        bench.controller.mpc
        if isinstance(bench.controller, GuardedController)
        else bench.controller
    )
    return limit_front(
        bench.system, reference, bench.limits, driver=bench.phm.modes[0].driver, Ts=s["Ts"],
        t_from=bench.t0, t_to=s["duration"], hold=mpc.model.hold, mode=s["mode"],
        substeps=s["substeps"], load=bench.load, state_limits=bench.state_limits,
    )  # fmt: skip


def _limit_prediction(bench: _Bench, front: LimitFront, p: LimitPoint) -> RULPrediction:
    plant = bench.system.plant
    offset = plant.steady_state_gains()[1] @ np.asarray(bench.load, dtype=float)
    return bench.phm.predict(
        PrognosticInput(
            dt=float(front.t[1] - front.t[0]),
            r=p.r,
            delta_u=p.delta_u,
            x_m=front.states(p),
            steady_offset=offset,
            damage=bench.initial_damage,
        )
    )


def _limit_point(
    bench: _Bench, front: LimitFront, p: LimitPoint, base: RULPrediction
) -> ComparisonPoint:
    pred = _limit_prediction(bench, front, p)
    return ComparisonPoint(
        knob=p.driver_rms,  # the budget on the driver's RMS it is the least tracking loss of
        tracking_rms=p.tracking_rms,
        pui=_pui(base, pred),
        t_rul_lb_h=pred.t_lb_h,
        t_rul_ub_h=pred.t_ub_h,
        rms_driver=p.driver_rms,
        max_abs_delta_u=float(np.abs(p.knots).max(initial=0.0)),
        limits_held=True,
    )


def _summary(
    c: MethodCurve, prolong: ComparisonPoint, bench: _Bench, front: LimitFront | None,
    base: RULPrediction, T: float,
) -> MethodSummary:  # fmt: skip
    P = prolong
    if c.name == "limit" and front is not None:
        at = front.at_tracking_rms(P.tracking_rms)
        life: float | None = _limit_point(bench, front, at, base).t_rul_lb_h
        track = _limit_tracking_at_life(bench, front, P.t_rul_lb_h, base)
        mission = _limit_tracking_at_life(bench, front, T, base)
    else:
        life = _interp(c.points, "tracking_rms", "t_rul_lb_h", P.tracking_rms)
        track = _interp(c.points, "t_rul_lb_h", "tracking_rms", P.t_rul_lb_h)
        mission = _cost(c.points, T)
        if P in c.points:  # prolong's own method: the ratios are 1 by definition
            life, track = P.t_rul_lb_h, P.tracking_rms
    return MethodSummary(
        name=c.name,
        life_ratio=None if life is None else life / P.t_rul_lb_h,
        tracking_ratio=None if track is None or P.tracking_rms == 0 else track / P.tracking_rms,
        tracking_at_mission=mission,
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


def _limit_tracking_at_life(
    bench: _Bench, front: LimitFront, life: float, base: RULPrediction
) -> float | None:
    """The least tracking loss of the front whose t_RUL(lb) reaches ``life`` (bisection on
    the driver budget); None when no point of the front reaches it."""
    free, least = front.solve(0.0), front.solve(math.inf)
    if _limit_point(bench, front, free, base).t_rul_lb_h >= life:
        return free.tracking_rms
    if _limit_point(bench, front, least, base).t_rul_lb_h < life:
        return None
    lo, hi = least.driver_rms, free.driver_rms  # lo reaches the life, hi does not
    best = least
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        p = front.at_driver_rms(mid)
        if _limit_point(bench, front, p, base).t_rul_lb_h >= life:
            lo, best = mid, p
        else:
            hi = mid
        if hi - lo <= 1e-5 * hi:
            break
    return best.tracking_rms


def _below_limit(curves: Sequence[MethodCurve], front: LimitFront) -> tuple[str, ...]:
    """Causal points within the limits whose tracking loss is below the front's at their
    driver RMS by more than :data:`LIMIT_TOLERANCE` (relative)."""
    out = []
    for c in curves:
        if not c.causal:
            continue
        for p in c.points:
            if not p.limits_held:
                continue
            best = front.at_driver_rms(p.rms_driver).tracking_rms
            if p.tracking_rms < best * (1 - LIMIT_TOLERANCE) - 1e-15:
                out.append(
                    f"{c.name} at {c.knob} = {p.knob:.6g}: tracking {p.tracking_rms:.6g} below "
                    f"the limit's {best:.6g} at driver RMS {p.rms_driver:.6g}"
                )
    return tuple(out)


def _verdict(summary: Sequence[MethodSummary], P: ComparisonPoint, unit: str) -> str:
    by = {s.name: s for s in summary}
    parts = []
    d = by.get("derate")
    if d is not None and d.tracking_ratio is not None:
        parts.append(f"at equal life, prolong tracks with {1 / d.tracking_ratio:.0%} of "
                     "derating's loss")  # fmt: skip
    elif d is not None:
        parts.append("derating does not reach prolong's life within the k tried")
    lim = by.get("limit")
    if lim is not None and lim.life_ratio is not None:
        parts.append(f"it reaches {1 / lim.life_ratio:.0%} of the life the limit allows at its "
                     f"tracking loss ({P.tracking_rms:.3g} {unit})".replace(" )", ")"))  # fmt: skip
    costs = [f"{s.name.replace('_', ' ')} {s.tracking_at_mission:.3g} {unit}".rstrip()
             for s in summary if s.name in ("derate", "fixed_rho", "supervised", "limit")
             and s.tracking_at_mission is not None]  # fmt: skip
    if costs:
        parts.append("the least tracking loss that meets the mission: " + ", ".join(costs))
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
    return f"; counted over {count.missions} drawn actuators, alive at the mission's end: " + (
        ", ".join(parts)
    )


def _warnings(curves: Sequence[MethodCurve], below: Sequence[str]) -> tuple[str, ...]:
    out = []
    for c in curves:
        broke = [p for p in c.points if not p.limits_held]
        if broke and c.causal:
            which = sorted({p.limit_broken for p in broke})
            out.append(
                f"{c.name}: {len(broke)} of {len(c.points)} points break a limit "
                f"({', '.join(which)}; first at {c.knob} = {broke[0].knob:.4g}): the limit "
                "front, which holds every limit, does not bound them"
            )
        moving = [p for p in c.points if p.settled is False]
        if moving:
            out.append(
                f"{c.name}: {len(moving)} of {len(c.points)} runs end with rho still changing "
                f"(first at {c.knob} = {moving[0].knob:.6g}): their figures are those of a "
                "loop still adapting; run longer ([simulation] duration_s)"
            )
    out += [f"below the limit front: {b}" for b in below]
    return tuple(out)
