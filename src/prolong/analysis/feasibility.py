"""The answers of the design flow of Fig. 7.1 as results: the set-point's reach of each
fault's driver, the authority the limits leave, and what η at ρ high buys against what the
mission needs (:class:`Feasibility`); η and RLI over a map of sines (:class:`FeasibilityMap`).

:func:`assess_feasibility` answers the three questions of §7.1 for objects (a system, a
reference, the set-point MPC, the PHM and the :class:`RunConditions` of the runs); a scenario
file calls it through :func:`prolong.app.feasibility.feasibility`.

(a) *System model and evaluation* — is the system RUL stabilizable (Definitions 4.1-4.3)?
    RUL controllable: the set-point reaches each fault's driver, measured as the gain from
    the set-point to the driver over the reference's band and the driver change the
    authority ``du_max`` can buy (not only a rank test); RUL observable: each driver is
    measured (prolong measures every state, §7.5) and the fault's inputs are known.
(b) *Constraints and operating conditions* — the authority the limits leave: ``du_max``
    against the reference's amplitude, ``rate_max`` against its slope per sample.
(c) *RUL feasibility* — η at ρ high (7.4) from a short fixed-ρ run, the largest Δt_RUL and
    RLI it buys against the extension the mission needs. The verdict is taken on the loop
    as it will run when the caller gives it (``supervised``: the scenario's supervisor law,
    its duration and grid; :func:`prolong.app.feasibility.feasibility` does), else on the
    short ρ-high run; when it misses, the smallest ``du_max`` that meets under the same
    law (an expansion then a bisection on those runs, each candidate a 4-significant-digit
    number, so the figure reported is one that was run and met), or the statement that
    none within the set-point limits does.

Every run is on the fine grid the conditions give (``prolong run``'s own); the ρ-high runs
are short (a few periods of a sine after the plant settles).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prolong._validation import finite_real
from prolong.analysis.reconfiguration import (
    Reconfiguration,
    check_objects,
    compare_reconfiguration,
)
from prolong.analysis.uncertainty import current_frequency_response
from prolong.control.guard import GuardedController
from prolong.control.mpc import SetpointMPC
from prolong.errors import ConfigError
from prolong.prognostics.phm import FaultPHM
from prolong.simulation.references import Reference, Sine
from prolong.systems.roles import System

__all__ = [
    "MAX_SHORT_S",
    "RHO_HIGH",
    "DriverReach",
    "Feasibility",
    "FeasibilityMap",
    "RunConditions",
    "assess_feasibility",
    "finite_or_none",
    "rho_high_run",
    "round_up",
]

RHO_HIGH = 1.0e5  # "rho high" of §7.1.3: the MPC's whole authority on the fault's driver
MAX_SHORT_S = 120.0  # longest simulated time of one short run [s]
MIN_TOLERANCE = 1e-3  # du_max_needed's finest relative precision (4 significant digits)
_GROWTH = 1.25  # du_max_needed: bisected in log du_max down to a bracket of this ratio


@dataclass(frozen=True, kw_only=True)
class RunConditions:
    """How the short runs of the feasibility flow are made: the mission and the conditions
    of :func:`~prolong.analysis.reconfiguration.compare_reconfiguration`.

    ``duration_s`` and ``steady_from_s`` are the run of a reference without a period (a
    sine's short run is a few of its periods after the plant settles instead).

    Attributes
    ----------
    t_mission_h : float
        The mission the RUL lower bound must cover [h].
    duration_s, steady_from_s : float
        A run of a reference without a period and the start of its steady window [s].
    load : sequence of float
        Constant disturbances, one per disturbance of the plant (in their units).
    mode : {"continuous", "discrete"}
        The plant between samples.
    substeps : int
        Fine-grid points per sample (every run of the flow uses them).
    hold : {"zoh", "foh"}, optional
        The set-point's hold (the controller's by default).
    state_limits : mapping of str to float, optional
        ``|x_name| <= limit``, checked in each run.
    initial_damage : float
        Life fraction consumed before the runs, in [0, 1).
    measured : sequence of str, optional
        The states the loop's sensors measure (``[sensors] measured``); all by default.
        RUL observability (Definition 4.2) is judged from them.

    Examples
    --------
    >>> RunConditions(t_mission_h=4700.0).substeps
    100
    """

    t_mission_h: float  # the mission the RUL lower bound must cover [h]
    duration_s: float = 5.0  # a run of a reference without a period [s]
    steady_from_s: float = 1.0  # start of its steady window [s]
    load: Sequence[float] = ()  # constant disturbances, one per disturbance of the plant
    mode: str = "continuous"  # the plant between samples: "continuous" or "discrete"
    substeps: int = 100  # fine-grid points per sample (every run of the flow uses them)
    hold: str | None = None  # the set-point's hold, "zoh" or "foh" (the controller's)
    state_limits: Mapping[str, float] | None = None  # |x_name| <= limit, checked
    initial_damage: float = 0.0  # life fraction consumed before the runs
    measured: Sequence[str] | None = None  # the states the sensors measure (None: all)

    def __post_init__(self) -> None:
        for name in ("t_mission_h", "duration_s"):
            v = getattr(self, name)
            if not (finite_real(v) and float(v) > 0.0):
                raise ConfigError(
                    f"RunConditions.{name} must be a finite number > 0; got {v!r:.40}"
                )
        t0 = self.steady_from_s
        if not (finite_real(t0) and 0.0 <= float(t0) < float(self.duration_s)):
            raise ConfigError(
                f"RunConditions.steady_from_s must lie in [0, duration_s = {self.duration_s!r}); "
                f"got {t0!r:.40}"
            )
        n = self.substeps
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 1 <= n <= 100_000:
            raise ConfigError(
                f"RunConditions.substeps must be a whole number in [1, 1e5]; got {n!r:.40}"
            )
        if self.mode not in ("continuous", "discrete"):
            raise ConfigError(
                f"RunConditions.mode must be 'continuous' or 'discrete'; got {self.mode!r:.40}"
            )
        if isinstance(self.load, str | bytes) or not all(
            finite_real(v) for v in np.atleast_1d(np.asarray(self.load, dtype=object))
        ):
            raise ConfigError(
                f"RunConditions.load must be a sequence of finite numbers; got {self.load!r:.60}"
            )
        d = self.initial_damage
        if not (finite_real(d) and 0.0 <= float(d) < 1.0):
            raise ConfigError(f"RunConditions.initial_damage must lie in [0, 1); got {d!r:.40}")
        m = self.measured
        if m is not None:
            try:
                names = tuple(m) if not isinstance(m, str | bytes) else None
            except TypeError:
                names = None
            if (
                names is None
                or not names
                or not all(isinstance(x, str) for x in names)
                or len(set(names)) != len(names)
            ):
                raise ConfigError(
                    f"RunConditions.measured must list distinct state names; got {m!r:.60}"
                )
            object.__setattr__(self, "measured", names)


def _held(law: str) -> str:
    return "at fixed rho high" if law == "rho high" else f"under the {law} law"


def finite_or_none(v: float) -> float | None:
    """JSON has no infinity: an infinite life is null."""
    return v if math.isfinite(v) else None


@dataclass(frozen=True)
class DriverReach:
    """How strongly the set-point reaches one fault's driver over the reference's band."""

    fault: str
    driver: str
    gain: float  # largest |G_driver(j 2 pi f)| over the reference's band [driver / set-point unit]
    driver_change: float  # gain * du_max: what the authority can move the driver by
    structurally_reachable: bool  # some Markov parameter c_d A^k B_r is non-zero
    measured: bool  # a sensor reads the driver
    observable: bool = True  # measured, or reconstructible from the measured states
    observed_from: tuple[str, ...] = ()  # the measured states it is reconstructed from

    @property
    def controllable(self) -> bool:
        """Definition 4.1: the set-point moves the driver (structurally and measurably)."""
        return self.structurally_reachable and self.gain > 0.0


@dataclass(frozen=True)
class Feasibility:
    """The answers of Fig. 7.1 (times in hours).

    Attributes
    ----------
    rul_controllable, rul_observable, rul_stabilizable : bool
        Definitions 4.1-4.3.
    observability : str
        Why the RUL is observable or not (Definition 4.2): how each driver is known, the
        fault's other inputs, and the initial damage.
    reach : tuple of DriverReach
        The set-point's reach of each fault's driver.
    du_authority, rate_authority : float or None
        ``du_max`` over the reference's amplitude and ``rate_max`` over its largest change
        per sample (None for a reference that does not move).
    eta_high : float
        η of (7.4) at ρ high.
    t_rul_lb_nominal_h, t_rul_lb_high_h : float
        t_RUL(lb) of the production loop and at ρ high [h].
    delta_t_rul_max_h, required_delta_t_rul_h : float
        The life ρ high buys and the life the mission needs beyond the nominal [h].
    rli_max : float or None
        RLI at ρ high.
    feasible : bool
        The run under ``law`` meets the mission (or the production loop does).
    reason : str
        Why, in one sentence.
    du_max_needed : float or None
        The smallest ``du_max`` (to 4 significant digits, within the tolerance) whose run
        under ``law`` meets the mission (set-point unit), when the given one does not and
        one within the set-point limit does; a run at it was made and met.
    law : str
        What the verdict and ``du_max_needed`` hold for: the scenario's supervisor law
        (``"inflection"``, ...), ``"rho high"`` (fixed ρ = :data:`RHO_HIGH`).
    t_rul_lb_law_h : float
        t_RUL(lb) of the run under ``law`` at the given ``du_max`` [h].
    du_max : float
        The given ``du_max`` (set-point unit).
    setpoint_unit : str
    notes : tuple of str
        What the numbers alone do not say.

    Examples
    --------
    See ``docs/api.md``: ``assess_feasibility(...)`` returns one; ``docs/feasibility.md``
    explains each answer.
    """

    rul_controllable: bool
    rul_observable: bool
    rul_stabilizable: bool
    reach: tuple[DriverReach, ...]
    du_authority: float | None  # du_max / reference amplitude (None: the reference is constant)
    rate_authority: float | None  # rate_max / largest reference change per sample
    eta_high: float
    t_rul_lb_nominal_h: float
    t_rul_lb_high_h: float
    delta_t_rul_max_h: float
    rli_max: float | None
    required_delta_t_rul_h: float
    feasible: bool
    reason: str
    du_max_needed: float | None
    du_max: float
    setpoint_unit: str
    law: str = "rho high"
    t_rul_lb_law_h: float = math.nan
    observability: str = ""
    notes: tuple[str, ...] = field(default=())

    @property
    def held(self) -> str:
        """What the verdict holds for, in words: "at fixed rho high", "under the X law"."""
        return _held(self.law)

    def to_json(self) -> dict[str, Any]:
        """JSON-ready keys (``du_max_needed`` null when no authority suffices or none is
        needed)."""
        from prolong._version import SCHEMA_VERSION

        fin = finite_or_none
        return {
            "schema_version": SCHEMA_VERSION,
            "rul_controllable": self.rul_controllable,
            "rul_observable": self.rul_observable,
            "rul_stabilizable": self.rul_stabilizable,
            "observability": self.observability,
            "reach": [
                {
                    "fault": r.fault,
                    "driver": r.driver,
                    "gain": r.gain,
                    "driver_change": r.driver_change,
                    "controllable": r.controllable,
                    "measured": r.measured,
                    "observable": r.observable,
                }
                for r in self.reach
            ],
            "du_authority": self.du_authority,
            "rate_authority": self.rate_authority,
            "eta_high": fin(self.eta_high),
            "t_rul_lb_nominal_h": fin(self.t_rul_lb_nominal_h),
            "t_rul_lb_high_h": fin(self.t_rul_lb_high_h),
            "delta_t_rul_max_h": fin(self.delta_t_rul_max_h),
            "rli_max": self.rli_max,
            "required_delta_t_rul_h": fin(self.required_delta_t_rul_h),
            "feasible": self.feasible,
            "reason": self.reason,
            "du_max_needed": self.du_max_needed,
            "du_max": self.du_max,
            "setpoint_unit": self.setpoint_unit,
            "law": self.law,
            "t_rul_lb_law_h": fin(self.t_rul_lb_law_h),
            "notes": list(self.notes),
        }


@dataclass(frozen=True, eq=False)
class FeasibilityMap:
    """η at ρ high and RLI over reference frequency x amplitude; where the mission is met."""

    frequency_hz: np.ndarray
    amplitude: np.ndarray
    eta_high: np.ndarray  # (F, A)
    rli: np.ndarray
    mission_met: np.ndarray
    setpoint_unit: str

    def plot(self) -> Any:
        """Fig. 7.1's map as a matplotlib figure (:func:`prolong.plotting.plot_feasibility_map`)."""
        from prolong.plotting.feasibility import plot_feasibility_map

        return plot_feasibility_map(self)


# ---------------------------------------------------------------------------- the flow
def assess_feasibility(
    system: System,
    reference: Reference,
    controller: GuardedController | SetpointMPC,
    phm: FaultPHM,
    conditions: RunConditions,
    *,
    tolerance: float = 0.02,
    notes: Sequence[str] = (),
    supervised: Callable[[float], Reconfiguration] | None = None,
    law: str | None = None,
) -> Feasibility:
    """Answer Fig. 7.1's three questions (see the module docstring) for these objects.

    Parameters
    ----------
    system : System
        The plant with its production loop and roles.
    reference : Reference
        The duty the mission repeats.
    controller : GuardedController or SetpointMPC
        The set-point MPC and its limits (Table 7.1); its sample time is the runs'.
    phm : FaultPHM
        The fault modes and the RUL bounds.
    conditions : RunConditions
        The mission and how the short runs are made.
    tolerance : float, optional
        Relative precision of ``du_max_needed``.
    notes : sequence of str, optional
        Notes of the caller's to keep with the answer (a scenario's warnings).
    supervised : callable, optional
        ``supervised(du_max) -> Reconfiguration``: the loop as it will run (its supervisor
        law, duration and grid) with ``du_max`` in place of the controller's. When given,
        the verdict and ``du_max_needed`` are that run's; else the short ρ-high run's.
    law : str, optional
        The name of what ``supervised`` runs (``"inflection"``); required with it.

    Returns
    -------
    Feasibility
        The answers; ``du_max_needed`` the smallest ``du_max`` whose run under ``law``
        meets the mission, when the given one does not and one within the set-point
        limits does.

    Raises
    ------
    ConfigError
        A sine whose period is too long for a short run (:data:`MAX_SHORT_S`), objects that
        do not belong together, a tolerance outside (0, 1).

    Examples
    --------
    See ``docs/api.md``: a DC motor from a python-control ``StateSpace``.
    """
    if not (finite_real(tolerance) and MIN_TOLERANCE <= float(tolerance) < 1.0):
        raise ConfigError(
            f"tolerance must lie in [{MIN_TOLERANCE:g}, 1) (relative, of du_max_needed); got "
            f"{tolerance!r:.40}"
        )
    if not isinstance(conditions, RunConditions):
        raise ConfigError(f"conditions must be RunConditions; got {type(conditions).__name__}")
    if isinstance(notes, str) or not all(isinstance(n, str) for n in notes):
        raise ConfigError("notes must be a sequence of texts")
    if supervised is not None and not callable(supervised):
        raise ConfigError(f"supervised must be callable; got {type(supervised).__name__}")
    if (supervised is None) != (law is None) or (
        law is not None and not (isinstance(law, str) and law.strip())
    ):
        raise ConfigError(
            "supervised and law go together: the run and the (non-empty) name of its law"
        )
    check_objects(system, controller, phm, None, conditions.t_mission_h, reference)
    mpc = controller.mpc if isinstance(controller, GuardedController) else controller
    limits = mpc.limits
    reach = _reach(system, reference, phm, mpc.model.Ts, conditions, limits.du_max)
    controllable = all(r.controllable for r in reach)
    observable = all(r.observable for r in reach)
    observability = _observability(reach, system, conditions)
    du_auth, rate_auth = _authority(reference, mpc.model.Ts, conditions, limits)
    mission = float(conditions.t_mission_h)
    high = rho_high_run(system, reference, controller, phm, conditions)
    g = high.prognostics
    required = max(0.0, mission - g.t_rul_lb_nominal_h)

    def run_at(d: float | None) -> Reconfiguration:
        if supervised is None:
            return (
                high
                if d is None
                else rho_high_run(system, reference, controller, phm, conditions, du_max=d)
            )
        out = supervised(limits.du_max if d is None else d)
        if not isinstance(out, Reconfiguration):
            raise ConfigError(f"supervised must return a Reconfiguration; got {type(out).__name__}")
        life = out.prognostics.t_rul_lb_reconfigured_h
        if not (isinstance(life, int | float) and life >= 0.0):  # NaN fails too
            raise ConfigError(
                f"supervised returned a run whose t_RUL(lb) is {life!r}: a life is a number >= 0"
            )
        return out

    name = "rho high" if law is None else law
    held = _held(name)
    from prolong.simulation.labels import SignalLabels

    sp, sp_unit = SignalLabels.for_system(system).setpoint()

    def shown(v: float) -> str:  # a set-point figure in the unit people read it in
        return f"{round_up(v * sp):.4g} {sp_unit}"

    needed: float | None = None
    t_law = math.nan
    if g.mission_met_nominal:
        feasible = True
        reason = "the production loop alone meets the mission: no reconfiguration is needed"
        if not controllable:
            reason += " (and none could help: not RUL controllable)"
        if not observable:
            reason += " (though nothing measured could confirm it: not RUL observable)"
    elif not controllable:
        bad = ", ".join(r.driver for r in reach if not r.controllable)
        reason = f"not RUL controllable: the set-point cannot move {bad} (Definition 4.1)"
        feasible = False
    elif not observable:
        reason = f"not RUL observable: {observability}"
        feasible = False
    else:
        t_law = run_at(None).prognostics.t_rul_lb_reconfigured_h
        feasible = t_law >= mission
        bought = f"rho high buys {g.delta_t_rul_h:,.0f} h of the {required:,.0f} h needed"
        under = "" if supervised is None else f"; the run {held} reaches {t_law:,.0f} h"
        if feasible:
            reason = f"{bought}{under}"
        else:
            needed = _du_needed(
                lambda d: run_at(d).prognostics.t_rul_lb_reconfigured_h >= mission,
                limits.du_max,
                limits.u_max,
                tolerance,
            )
            if needed is None:
                reason = (
                    f"{bought}{under}, and no du_max up to setpoint_max = "
                    f"{shown(limits.u_max)} suffices {held} (with rate_max = "
                    f"{shown(limits.delta_max)} per sample)"
                )
            else:
                reason = f"{bought}{under}; du_max = {shown(needed)} meets it {held}"
    own = [w for w in high.warnings if "is undefined" not in w]
    if not math.isfinite(g.t_rul_lb_nominal_h):
        own.append(
            "the fault never progresses under this duty (t_RUL infinite without "
            "reconfiguration, so eta and the life bought are undefined): check its driver, "
            "its inputs and its constants"
        )
    return Feasibility(
        rul_controllable=controllable,
        rul_observable=observable,
        rul_stabilizable=controllable and observable,
        reach=reach,
        du_authority=du_auth,
        rate_authority=rate_auth,
        eta_high=np.nan if high.metrics.eta is None else high.metrics.eta,
        t_rul_lb_nominal_h=g.t_rul_lb_nominal_h,
        t_rul_lb_high_h=g.t_rul_lb_reconfigured_h,
        delta_t_rul_max_h=g.delta_t_rul_h,
        rli_max=g.rli,
        required_delta_t_rul_h=required,
        feasible=bool(feasible),
        reason=reason,
        du_max_needed=needed,
        du_max=limits.du_max,
        setpoint_unit=system.setpoint_unit,
        law=name,
        t_rul_lb_law_h=t_law,
        observability=observability,
        notes=tuple(dict.fromkeys([*notes, *own])),
    )


def rho_high_run(
    system: System,
    reference: Reference,
    controller: GuardedController | SetpointMPC,
    phm: FaultPHM,
    conditions: RunConditions,
    *,
    rho: float = RHO_HIGH,
    du_max: float | None = None,
    periods: int = 3,
) -> Reconfiguration:
    """One short fixed-ρ comparison (a fresh copy of ``controller``, ``du_max`` in place of
    its own when given). A sine: a few of its periods after the plant settles (at most
    :data:`MAX_SHORT_S`, with one period when three do not fit); any other reference: the
    run of ``conditions``, on its fine grid.

    Parameters
    ----------
    system, reference, controller, phm, conditions
        As for :func:`assess_feasibility`; ``controller`` itself is left as it was.
    rho : float, optional
        The MPC's fixed weight (:data:`RHO_HIGH` by default).
    du_max : float, optional
        A ``|Δu|`` limit to try instead of the controller's (set-point unit, > 0).
    periods : int, optional
        Periods of a sine in the steady window (a positive integer).

    Returns
    -------
    Reconfiguration
        The short comparison.

    Raises
    ------
    ConfigError
        A sine whose period is too long for a short run, ``du_max`` or ``periods`` that is
        not one, objects that do not belong together.

    Examples
    --------
    See ``docs/api.md``: a recommended ``du_max`` tried, and 5 % less.
    """
    if du_max is not None and not (finite_real(du_max) and float(du_max) > 0.0):
        raise ConfigError(f"du_max must be a finite number > 0; got {du_max!r:.40}")
    if isinstance(periods, bool) or not isinstance(periods, int) or periods < 1:
        raise ConfigError(f"periods must be a whole number >= 1; got {periods!r:.40}")
    if not isinstance(conditions, RunConditions):
        raise ConfigError(f"conditions must be RunConditions; got {type(conditions).__name__}")
    check_objects(system, controller, phm, None, conditions.t_mission_h, reference)
    c = controller.fresh()
    if du_max is not None:
        mpc = c.mpc if isinstance(c, GuardedController) else c
        mpc.set_limits(dataclasses.replace(mpc.limits, du_min=-du_max, du_max=du_max))
    duration, steady = float(conditions.duration_s), float(conditions.steady_from_s)
    if isinstance(reference, Sine):
        period = 1.0 / float(reference.frequency_hz)
        settle = min(max(period, 5.0 * _slowest_time_constant(system)), MAX_SHORT_S / 2)
        n = periods if settle + periods * period <= MAX_SHORT_S else 1
        if settle + n * period > MAX_SHORT_S:
            raise ConfigError(
                f"one period of the {1 / period:g} Hz reference ({period:g} s) is too long for "
                f"a short run (at most {MAX_SHORT_S:g} s)"
            )
        duration, steady = settle + n * period, settle
    return compare_reconfiguration(
        system,
        reference,
        c,
        phm,
        t_mission_h=conditions.t_mission_h,
        duration_s=duration,
        steady_from_s=steady,
        rho=rho,
        load=conditions.load,
        mode=conditions.mode,
        substeps=int(conditions.substeps),
        hold=conditions.hold,
        record_from_s=steady,
        state_limits=conditions.state_limits,
        initial_damage=conditions.initial_damage,
    )


def _slowest_time_constant(system: System) -> float:
    lam = np.linalg.eigvals(system.plant.A)
    return float(1.0 / np.min(np.abs(lam.real)))


def band_hz(reference: Reference, Ts: float, duration_s: float) -> np.ndarray:
    """The reference's frequencies: a sine's own; else a log grid from one cycle per run
    to the reference's highest frequency (or the aliasing bound (6.8) when it has none)."""
    if isinstance(reference, Sine):
        return np.array([float(reference.frequency_hz)])
    f_ub = 0.5 / Ts
    top = float(reference.max_frequency_hz)
    top = top if 0.0 < top < math.inf else f_ub
    low = min(1.0 / duration_s, 0.5 * top)
    return np.geomspace(low, min(top, f_ub), 24)


def _reach(
    system: System,
    reference: Reference,
    phm: FaultPHM,
    Ts: float,
    conditions: RunConditions,
    du_max: float,
) -> tuple[DriverReach, ...]:
    plant = system.plant
    band = band_hz(reference, Ts, conditions.duration_s)
    names = plant.state_names
    given = names if conditions.measured is None else tuple(conditions.measured)
    unknown = [m for m in given if m not in names]
    if unknown:
        raise ConfigError(
            f"RunConditions.measured names {', '.join(map(repr, unknown))}, not states of the "
            f"plant ({', '.join(names)})"
        )
    rows = [names.index(m) for m in given]
    out = []
    for fault in phm.modes:
        j = system.index(fault.driver)
        moved = plant.reaches(j)
        gain = float(np.abs(current_frequency_response(plant.A, plant.B_r, band, j)).max())
        gain = gain if moved else 0.0
        seen = plant.observes(j, rows)
        out.append(
            DriverReach(
                fault.name,
                fault.driver,
                gain,
                gain * du_max,
                moved,
                j in rows,
                seen,
                tuple(given) if seen and j not in rows else (),
            )
        )
    return tuple(out)


def _observability(reach: Sequence[DriverReach], system: System, conditions: RunConditions) -> str:
    """Definition 4.2 in words: how each driver is known (measured, reconstructed by the
    observer (5.12) from the measured states, or not at all), the fault's other inputs
    (constants of its model), the initial damage (declared), and what the loop's observer
    and ``prolong mission`` need beyond the definition."""
    plant = system.plant
    names = plant.state_names
    given = names if conditions.measured is None else tuple(conditions.measured)
    rows = [names.index(m) for m in given]
    parts = []
    for r in reach:
        if r.measured:
            parts.append(f"{r.driver} is measured")
        elif r.observable:
            parts.append(
                f"{r.driver} is not measured but is observable from "
                f"{', '.join(r.observed_from)} (the observer (5.12) reconstructs it; "
                "prolong mission's PHM reads the driver itself, so a mission needs it measured)"
            )
        else:
            measured = (
                "every state" if conditions.measured is None else ", ".join(conditions.measured)
            )
            parts.append(
                f"{r.driver} is neither measured nor observable from {measured}: no measured "
                "state depends on it, or only so weakly that the rank test of (A, C_m) on "
                f"the balanced realization cannot tell it apart, so {r.fault}'s damage rate "
                "cannot be determined (Definition 4.2); measure it or a state it drives"
            )
    if all(r.observable for r in reach):
        parts.append(
            "the fault's other inputs are constants of its model, and the initial damage "
            f"is declared (L0 = {float(conditions.initial_damage):g}), so t_RUL is determined "
            "from the driver's history"
        )
    hidden = plant.hidden_states(rows)
    if hidden:
        parts.append(
            f"the states {', '.join(hidden)} are not observable from {', '.join(given)}: the "
            "loop's observer (5.12) cannot be placed on this plant (prolong mission refuses it)"
        )
    return "; ".join(parts)


def _authority(
    reference: Reference, Ts: float, conditions: RunConditions, limits: Any
) -> tuple[float | None, float | None]:
    """``du_max`` over the reference's amplitude and ``rate_max`` over its largest change
    per sample (None where the reference does not move)."""
    if isinstance(reference, Sine):
        amplitude = float(reference.amplitude)
        step = amplitude * 2.0 * math.pi * float(reference.frequency_hz) * Ts
    else:
        dur = float(conditions.duration_s)
        t = np.linspace(0.0, dur, max(2001, int(min(dur / Ts, 1e6)) + 1))
        r = reference(t)
        amplitude = 0.5 * float(np.ptp(r))
        step = float(np.max(np.abs(np.diff(r)) / np.diff(t))) * Ts
    du = limits.du_max / amplitude if amplitude > 0 else None
    rate = limits.delta_max / step if step > 0 else None
    return du, rate


def round_up(x: float, digits: int = 4) -> float:
    """``x`` rounded up to ``digits`` significant digits (a figure that prints as run)."""
    if x <= 0.0:
        return x
    q = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return float(f"{math.ceil(x / q - 1e-9) * q:.{digits + 2}g}")


def _du_needed(
    meets: Callable[[float], bool], given: float, top: float, tolerance: float
) -> float | None:
    """The smallest ``du_max`` in (given, top] that ``meets``, to ``tolerance`` (relative):
    a bisection in log ``du_max`` between ``given`` (which misses) and ``top`` until the
    bracket is within :data:`_GROWTH`, then in ``du_max``; every candidate is a
    4-significant-digit number, so the figure returned is one a run was made at and met
    (a few runs whatever the ratio of ``top`` to ``given``). None when even ``top``
    misses."""
    if not meets(top):
        return None
    lo, hi = float(given), float(top)
    while hi > _GROWTH * lo:
        mid = round_up(math.sqrt(lo * hi))
        if not lo < mid < hi:
            break
        lo, hi = (lo, mid) if meets(mid) else (mid, hi)
    while hi - lo > tolerance * hi:
        mid = round_up(0.5 * (lo + hi))
        if not lo < mid < hi:
            break
        lo, hi = (lo, mid) if meets(mid) else (mid, hi)
    return hi
