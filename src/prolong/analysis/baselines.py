"""The runs of ``prolong compare``'s methods (:mod:`prolong.analysis.comparison`): one
point per run of a method at a knob value, taken as ``prolong run`` takes its figures; the
mildest derating that meets the mission; the limit front's points with their life; each
point's policy counted over whole missions.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong.analysis.efficiency import check_constraints
from prolong.analysis.limit import LimitFront, LimitPoint, limit_front
from prolong.analysis.reconfiguration import predict_rul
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
    "ComparisonPoint",
    "MethodBench",
    "MethodCurve",
    "MissionCount",
    "count_survival",
    "derate_needed",
    "front_or_why",
    "limit_point",
    "limit_tracking_at_life",
    "run_point",
]

PRODUCTION_LOOP = ("production", "derate", "prefilter")  # the methods that change the command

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
        The ``[constraints]`` key of the limit broken most (``du_max``, ``rate_max``,
        ``setpoint_max``, ``state_max i``, ...; "" when held).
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


@dataclass(frozen=True, eq=False)
class MethodBench:
    """Everything a method's run needs, and the run itself (:meth:`point`): the plant, the
    original command, the guarded MPC, the PHM, the limits and the runs' settings, the
    supervisor factories (picklable: the points may run on Dask)."""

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
        if method in PRODUCTION_LOOP:
            hold = s.pop("hold")
            command = self.command(method, knob, t_end=s["duration"])
            res = run_closed_loop(self.system, command, hold=hold, **s)
            return from_original(res, self.reference), None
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
        p, pred = self.figures(res, knob, baseline, mpc=method not in PRODUCTION_LOOP)
        if sup is not None:
            p = dataclasses.replace(p, settled=settled(sup))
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
                pui=relative_width(baseline, pred),
                t_rul_lb_h=pred.t_lb_h,
                t_rul_ub_h=pred.t_ub_h,
                rms_driver=math.sqrt(res.mean_square(j, self.t0)),
                max_abs_delta_u=report.max_abs_delta_u,
                limits_held=report.violation <= 0,
                limit_broken="" if report.violation <= 0 else _key(report.worst_limit),
                rho=float(res.rho_k[-1]) if mpc else None,
            ),
            pred,
        )


_KEYS = {"u_max": "setpoint_max", "u_min": "setpoint_max", "du_max": "du_max",
         "du_min": "du_max", "rate_max": "rate_max", "rate_min": "rate_max"}  # fmt: skip


def _key(limit: str) -> str:
    """A limit of :func:`check_constraints` by the scenario key that sets it (``|i|``:
    ``state_max i``)."""
    return _KEYS.get(limit, f"state_max {limit.strip('|')}")


def settled(sup: LowLevelSupervisor) -> bool:
    """False when the supervisor's last evaluation still moved rho (by more than 1 % or three
    standard deviations of the random step of (7.10)): the run's figures are then those of
    a loop still adapting."""
    rhos = [h.rho for h in sup.history]
    if len(rhos) < 2 or not sup.history[-1].active:
        return True
    dither = 3.0 * math.sqrt(float(getattr(sup.law, "variance", 0.0)))
    return abs(rhos[-1] - rhos[-2]) <= max(0.01 * abs(rhos[-1]), dither)


def relative_width(baseline: RULPrediction | None, pred: RULPrediction) -> float | None:
    if baseline is None:
        return 0.0
    w = baseline.estimate.width
    if not (w > 0 and math.isfinite(w)) or not math.isfinite(pred.estimate.width):
        return None
    return float(pui(baseline.estimate, pred.estimate))


def from_original(res: ClosedLoopResult, reference: Reference) -> ClosedLoopResult:
    """A run of the production loop on a changed command, re-expressed as the original
    command plus an adjustment (the set-point it was given): its tracking loss and the
    limits on the adjustment are then taken as for the MPC's runs."""
    r = np.asarray(reference(res.t), dtype=float)
    r_k = np.asarray(reference(res.t_k), dtype=float)
    u_k = np.interp(res.t_k, res.t, res.u)
    return dataclasses.replace(res, r=r, delta_u=res.u - r, delta_u_k=u_k - r_k)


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


def mission_survives(args: tuple[MissionCount, MethodBench, str, float, int]) -> bool:
    """Whether actuator ``i`` survives the mission under ``method`` at ``knob``."""
    count, bench, method, knob, i = args
    setup = count.setup
    T = setup.t_mission_h
    # the seed's i-th child (what default_rng(seed).spawn(n)[i] is), without spawning i + 1
    rng = np.random.default_rng(np.random.SeedSequence(count.seed, spawn_key=(i,)))
    truth = setup.population.draw(rng)
    end = setup.horizon_factor * T
    if method in PRODUCTION_LOOP:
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


def count_survival(
    curves: list[MethodCurve], count: MissionCount, bench: MethodBench, mapper: Any,
    supervisors: Mapping[str, Any],
) -> list[MethodCurve]:  # fmt: skip
    """Each causal point's counted survival at the mission's end (the limit's plan is not a
    policy a mission can run; a supervised method of another law than the mission's gets
    none)."""
    counted = {*PRODUCTION_LOOP, "fixed_rho"}
    counted |= {n for n, f in supervisors.items() if getattr(f, "law", None) == count.law}
    tasks = [(count, bench, c.name, p.knob, i) for c in curves if c.name in counted
             for p in c.points for i in range(count.missions)]  # fmt: skip
    alive = iter(list(mapper(mission_survives, tasks)))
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


def run_point(args: tuple[MethodBench, str, float, RULPrediction]) -> ComparisonPoint:
    bench, method, knob, base = args
    return bench.point(method, knob, base)[0]


def derate_needed(
    bench: MethodBench, base: RULPrediction, T: float, prod: ComparisonPoint,
    tried: list[ComparisonPoint] | None = None,
) -> float | None:  # fmt: skip
    """The largest ``k`` (the mildest derating) whose t_RUL(lb) meets ``T``: 1 when the
    production loop meets it; else bisection from the largest ``k`` that meets among those
    ``tried`` (then 1/2, 1/4, ..., 1/1024), to the next larger one, which misses (life need
    not grow steadily as ``k`` falls: a load or a spring makes the driver least at some
    ``k`` inside (0, 1)); None when none meets."""
    if prod.t_rul_lb_h >= T:
        return 1.0
    seen = {1.0: False, **{p.knob: p.t_rul_lb_h >= T for p in tried or ()}}
    lo = max((k for k, ok in seen.items() if ok), default=None)
    k = 0.5
    while lo is None and k >= 1e-3:
        if bench.point("derate", k, base)[0].t_rul_lb_h >= T:
            lo = k
        seen[k] = lo is not None
        k /= 2
    if lo is None:
        return None
    hi = min(k for k, ok in seen.items() if not ok and k > lo)  # lo meets, hi misses
    while hi - lo > DERATE_PRECISION:
        mid = 0.5 * (lo + hi)
        if bench.point("derate", mid, base)[0].t_rul_lb_h >= T:
            lo = mid
        else:
            hi = mid
    return lo


def front_or_why(bench: MethodBench, reference: Reference) -> tuple[LimitFront | None, str]:
    """The limit front, or None and why it is left out (a window one QP cannot take, limits
    no adjustment holds)."""
    modes = bench.phm.modes
    if len(modes) > 1:
        return None, (
            f"the limit front is left out: it weighs one driver, and the PHM has {len(modes)} "
            f"fault modes ({', '.join(m.driver for m in modes)}: the life is the first to fail)"
        )
    try:
        front = limit_front_of(bench, reference)
    except ConfigError as exc:
        return None, f"the limit front is left out: {exc}"
    for lam in (0.0, math.inf):
        status = front.solve(lam).status
        if status.value != "optimal":
            return None, (
                f"the limit front is left out: its QP ended {status.value} (no adjustment within "
                "[constraints] holds every limit over the period, the state limits included)"
            )
    return front, ""


def limit_front_of(bench: MethodBench, reference: Reference) -> LimitFront:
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


def limit_prediction(bench: MethodBench, front: LimitFront, p: LimitPoint) -> RULPrediction:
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


def limit_point(
    bench: MethodBench, front: LimitFront, p: LimitPoint, base: RULPrediction
) -> ComparisonPoint:
    pred = limit_prediction(bench, front, p)
    return ComparisonPoint(
        knob=p.driver_rms,  # the budget on the driver's RMS it is the least tracking loss of
        tracking_rms=p.tracking_rms,
        pui=relative_width(base, pred),
        t_rul_lb_h=pred.t_lb_h,
        t_rul_ub_h=pred.t_ub_h,
        rms_driver=p.driver_rms,
        max_abs_delta_u=float(np.abs(p.knots).max(initial=0.0)),
        limits_held=True,
    )


def limit_tracking_at_life(
    bench: MethodBench, front: LimitFront, life: float, base: RULPrediction
) -> float | None:
    """The least tracking loss of the front whose t_RUL(lb) reaches ``life`` (bisection on
    the driver budget); None when no point of the front reaches it."""
    free, least = front.solve(0.0), front.solve(math.inf)
    if limit_point(bench, front, free, base).t_rul_lb_h >= life:
        return free.tracking_rms
    if limit_point(bench, front, least, base).t_rul_lb_h < life:
        return None
    lo, hi = least.driver_rms, free.driver_rms  # lo reaches the life, hi does not
    best = least
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        p = front.at_driver_rms(mid)
        if limit_point(bench, front, p, base).t_rul_lb_h >= life:
            lo, best = mid, p
        else:
            hi = mid
        if hi - lo <= 1e-5 * hi:
            break
    return best.tracking_rms
