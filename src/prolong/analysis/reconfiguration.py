"""The nominal loop against the reconfigured one, for any plant and fault (Ch. 4-5, §7.3).

:func:`compare_reconfiguration` runs the production loop alone (Δu ≡ 0) and the same loop
with the set-point MPC in front of it (at a fixed ρ, or adapted by a supervisor, Fig. 4.5),
on the same reference and load, and takes over the steady part of both runs: η of (7.4),
the driver's RMS and peak, the use of every limit of Table 7.1, the tracking error, and the
RUL before and after with the metrics of §5.5.2 (Δt_RUL, ε_RUL, RLI, PUI). It takes
objects, not a scenario file: a scenario (``prolong run``) is one way to build them
(:func:`prolong.app.runner.run_scenario`).

:func:`predict_rul` is the prognostic input (4.16) of a run's steady part, repeated until
failure, through a :class:`~prolong.prognostics.phm.FaultPHM`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from prolong.analysis.efficiency import (
    ConstraintReport,
    check_constraints,
    efficiency,
    eta_undefined,
)
from prolong.control.guard import GuardedController
from prolong.control.mpc import SetpointMPC
from prolong.errors import ConfigError
from prolong.prognostics.hazard import RULEstimate, delta_t_rul, pui, rli
from prolong.prognostics.phm import FaultPHM, PrognosticInput, RULPrediction
from prolong.simulation.closed_loop import ClosedLoopResult, run_closed_loop
from prolong.simulation.references import Reference, nyquist_bound_hz
from prolong.supervision.phases import DutyWindow
from prolong.supervision.supervisor import (
    LowLevelSupervisor,
    SupervisorDecision,
    SupervisorRecord,
)
from prolong.systems.discretize import Hold
from prolong.systems.linear import LinearPlant
from prolong.systems.roles import System

__all__ = [
    "ModeMetrics",
    "PrognosticMetrics",
    "Reconfiguration",
    "ReconfigurationMetrics",
    "check_run",
    "compare_reconfiguration",
    "json_safe",
    "predict_rul",
    "stage_runner",
]


@dataclass(frozen=True)
class ReconfigurationMetrics:
    """Control figures of merit of a comparison, in the plant's units (the driver is the
    first fault mode's, the tracking error the tracked state's)."""

    eta: float | None  # η of (7.4); None when undefined (Reconfiguration.undefined says why)
    rms_driver_nominal: float
    rms_driver_reconfigured: float
    max_abs_driver_nominal: float
    max_abs_driver_reconfigured: float
    max_abs_delta_u: float
    max_abs_delta_u_step: float
    max_abs_u: float
    tracking_error_max: float
    tracking_error_max_nominal: float
    constraint_violation: float
    nyquist_bound_hz: float
    rho_final: float
    saturated: bool  # the reconfigured loop clipped its set-point or exceeded a limit


@dataclass(frozen=True)
class ModeMetrics:
    """One fault mode: its driver's RMS and its RUL bounds before and after [h]."""

    name: str
    driver: str
    rms_driver_nominal: float
    rms_driver_reconfigured: float
    t_rul_lb_nominal_h: float
    t_rul_ub_nominal_h: float
    t_rul_lb_reconfigured_h: float
    t_rul_ub_reconfigured_h: float


@dataclass(frozen=True)
class PrognosticMetrics:
    """RUL before and after reconfiguration (hours), with the metrics of §5.5.2."""

    t_mission_h: float
    t_rul_lb_nominal_h: float
    t_rul_ub_nominal_h: float
    t_rul_lb_reconfigured_h: float
    t_rul_ub_reconfigured_h: float
    delta_t_rul_h: float
    eps_rul_nominal_h: float
    eps_rul_reconfigured_h: float
    rli: float | None  # None when t_RUL(lb) is 0 or infinite (undefined)
    pui: float | None  # None when eps_RUL is 0 or infinite (no uncertainty: undefined)
    driver_error_bound: float
    mission_met: bool
    mission_met_nominal: bool


@dataclass(frozen=True, eq=False)
class Reconfiguration:
    """Both runs of a comparison, their metrics and RUL predictions.

    Attributes
    ----------
    nominal, reconfigured : ClosedLoopResult
        The production loop alone, and with the set-point MPC.
    metrics : ReconfigurationMetrics
    prognostics : PrognosticMetrics
    modes : tuple of ModeMetrics
        One per fault mode of the PHM.
    rul_nominal, rul_reconfigured : RULPrediction
    constraints : ConstraintReport
        The reconfigured loop against every limit, at every step.
    supervisor_history, supervisor_decisions : tuple
        The supervisor's records and decisions (empty at a fixed ρ).
    steady_from_s : float
        Start of the steady window the figures are taken over [s].
    undefined : mapping
        Metric name -> why it is undefined (``eta``, ``rli``, ``pui``).
    saturation : str
        How the reconfigured loop saturated ("" when it did not).
    warnings : tuple of str
        What the numbers alone do not say (most steps fell back, a limit exceeded, ...).

    Examples
    --------
    See ``docs/api.md``: ``compare_reconfiguration(...)`` returns one; ``out.level``,
    ``out.metrics.eta``, ``out.prognostics.t_rul_lb_reconfigured_h``, ``out.to_json()``.
    """

    nominal: ClosedLoopResult
    reconfigured: ClosedLoopResult
    metrics: ReconfigurationMetrics
    prognostics: PrognosticMetrics
    modes: tuple[ModeMetrics, ...]
    rul_nominal: RULPrediction
    rul_reconfigured: RULPrediction
    constraints: ConstraintReport
    supervisor_history: tuple[SupervisorRecord, ...] = ()
    supervisor_decisions: tuple[SupervisorDecision, ...] = ()
    steady_from_s: float = 0.0
    undefined: Mapping[str, str] = field(default_factory=dict)
    saturation: str = ""
    warnings: tuple[str, ...] = ()
    steady_offset: tuple[float, ...] = ()  # the states' steady part the load explains

    def duty_window(self, loop: str = "reconfigured", points: int | None = None) -> DutyWindow:
        """The steady window of one loop (``"reconfigured"`` or ``"nominal"``) as the PHM
        takes it (the prognostic input (4.16)), for forecasts over other demands
        (:mod:`prolong.supervision.phases`); with ``points``, every k-th grid point so that
        at most that many remain."""
        res = self.reconfigured if loop == "reconfigured" else self.nominal
        keep = np.flatnonzero(res.t >= self.steady_from_s - 1e-12)
        stride = 1 if points is None else max(1, -(-keep.size // int(points)))
        keep = keep[::stride]
        n = res.x.shape[1]
        offset = np.asarray(self.steady_offset, dtype=float) if self.steady_offset else None
        return DutyWindow(
            dt=float(res.t[1] - res.t[0]) * stride,
            r=res.r[keep],
            delta_u=res.delta_u[keep],
            x=res.x[keep],
            steady_offset=np.zeros(n) if offset is None else offset,
        )

    def to_xarray(self) -> Any:
        """Both runs as one CF-style ``xarray.Dataset`` along a ``loop`` dimension
        (``"nominal"``, ``"reconfigured"``), each variable with its units and long name
        (:meth:`~prolong.simulation.closed_loop.ClosedLoopResult.to_xarray`)."""
        import xarray as xr

        runs = [self.nominal.to_xarray(), self.reconfigured.to_xarray()]
        return xr.concat(runs, dim="loop", join="outer").assign_coords(
            loop=["nominal", "reconfigured"]
        )

    def to_pandas(self) -> Any:
        """Both runs as one ``pandas.DataFrame`` indexed by time [s], its columns
        ``(loop, signal)``; ``df.attrs["units"]`` holds the units."""
        import pandas as pd

        runs = {"nominal": self.nominal.to_pandas(), "reconfigured": self.reconfigured.to_pandas()}
        out = pd.concat(runs, axis=1, names=["loop", "signal"])
        out.attrs["units"] = dict(runs["reconfigured"].attrs.get("units", {}))
        return out

    def plot(self) -> Any:
        """Fig. 7.5's three panels: the tracked state and the set-point, the adjustment,
        the first fault's driver, nominal and reconfigured
        (:func:`prolong.plotting.plot_reconfiguration`)."""
        from prolong.plotting.closed_loop import plot_reconfiguration

        return plot_reconfiguration(self.nominal, self.reconfigured, driver=self.modes[0].driver)

    @property
    def level(self) -> str:
        """``"none"`` (the nominal loop meets the mission), ``"reconfiguration"`` (the
        reconfigured one does) or ``"infeasible"`` (neither)."""
        if self.prognostics.mission_met_nominal:
            return "none"
        return "reconfiguration" if self.prognostics.mission_met else "infeasible"

    def to_json(self) -> dict[str, Any]:
        """The metrics, the RUL metrics, each fault mode, the step statuses, the supervisor's
        records, the level, warnings and undefined metrics: JSON-ready (an infinite life is
        null). The same keys for every plant.

        Examples
        --------
        >>> sorted(k for k in Reconfiguration.__dataclass_fields__)[:3]
        ['constraints', 'metrics', 'modes']
        """
        from prolong._version import SCHEMA_VERSION

        return json_safe({"schema_version": SCHEMA_VERSION, **self.figures(), **self.records()})

    def figures(self) -> dict[str, Any]:
        """The metrics and the RUL metrics as one flat mapping of plain numbers (JSON order)."""
        flat: dict[str, Any] = {**asdict(self.metrics), **asdict(self.prognostics)}
        return {k: (v if isinstance(v, bool) or v is None else float(v)) for k, v in flat.items()}

    def records(self) -> dict[str, Any]:
        """Everything else of :meth:`to_json`: fault modes, statuses, supervisor, level, ..."""
        return {
            "fault_modes": [asdict(m) for m in self.modes],
            "status_counts": self.reconfigured.status_counts(),
            "hold": self.reconfigured.hold.value,
            "plant_mode": self.reconfigured.mode.value,
            "supervisor": [asdict(h) for h in self.supervisor_history],
            "supervisor_decisions": [asdict(d) for d in self.supervisor_decisions],
            "level": self.level,
            "warnings": list(self.warnings),
            "undefined": dict(self.undefined),
            "saturation": self.saturation,
        }


def json_safe(obj: Any) -> Any:
    """JSON has no infinity or NaN: such numbers (an infinite life) become null."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    return obj


def predict_rul(
    phm: FaultPHM,
    plant: LinearPlant,
    result: ClosedLoopResult,
    t_from: float,
    load: float | Sequence[float] | np.ndarray,
    damage: float = 0.0,
) -> RULPrediction:
    """RUL if the steady part of ``result`` repeats until failure.

    Parameters
    ----------
    phm : FaultPHM
        The fault modes and their error bound.
    plant : LinearPlant
        The plant of the run (its steady-state gain from the disturbances gives the offset).
    result : ClosedLoopResult
        A run of the plant.
    t_from : float
        Start of the steady part [s].
    load : float or sequence of float
        The constant disturbances, one per disturbance of the plant.
    damage : float, optional
        The life fraction already consumed.

    Returns
    -------
    RULPrediction
        The bounds (t_RUL(lb), t_RUL(ub)) of the first mode to fail, and each mode's.

    Examples
    --------
    The X-38's production loop at its default duty, with the error bound of (7.12) from
    σ = 0.2014 (§7.5): the t_RUL(lb) of the default run's nominal loop.

    >>> import numpy as np
    >>> from prolong.plants.ema import ema_system
    >>> from prolong.prognostics import FaultPHM, arrhenius_preset, error_bound
    >>> from prolong.simulation import Sine, run_closed_loop
    >>> system = ema_system()
    >>> run = run_closed_loop(system, Sine(np.radians(60), 2.0), duration=2.0, Ts=0.02)
    >>> winding = arrhenius_preset("dissertation_table_7_3", driver="i_m")
    >>> phm = FaultPHM(modes=(winding,), state_names=system.plant.state_names,
    ...                error=error_bound(0.2014, 0.025))
    >>> f"{predict_rul(phm, system.plant, run, 1.0, [0.0]).t_lb_h:,.0f} h"
    '4,399 h'
    """
    keep = result.t >= t_from - 1e-12
    dt = float(result.t[1] - result.t[0])
    offset = plant.steady_state_gains()[1] @ np.atleast_1d(np.asarray(load, dtype=float))
    return phm.predict(
        PrognosticInput(
            dt=dt,
            r=result.r[keep],
            delta_u=result.delta_u[keep],
            x_m=result.x[keep],
            steady_offset=offset,
            damage=damage,
        )
    )


def compare_reconfiguration(
    system: System,
    reference: Reference,
    controller: GuardedController | SetpointMPC,
    phm: FaultPHM,
    *,
    t_mission_h: float,
    duration_s: float,
    steady_from_s: float = 0.0,
    rho: float = 1.0,
    supervisor: LowLevelSupervisor | None = None,
    load: Sequence[float] = (),
    mode: str = "continuous",
    substeps: int = 100,
    hold: str | Hold | None = None,
    record_from_s: float | None = None,
    state_limits: Mapping[str, float] | None = None,
    initial_damage: float = 0.0,
) -> Reconfiguration:
    """The production loop alone against the loop with the set-point MPC.

    Parameters
    ----------
    system : System
        The plant with its production controller and roles (tracked state, drivers).
    reference : Reference
        The set-point both loops follow.
    controller : GuardedController or SetpointMPC
        The set-point MPC, guarded (the product's loop) or bare; its sample time is the
        runs'.
    phm : FaultPHM
        The fault modes; the first one's driver is the one η and the RMS figures are of.
    t_mission_h : float
        The mission the RUL lower bound must cover [h].
    duration_s : float
        Length of both runs [s].
    steady_from_s : float, optional
        Start of the steady window the figures are taken over [s].
    rho : float, optional
        The MPC's weight, fixed; with a supervisor it is not used (the supervisor starts at
        its own ``rho0``).
    supervisor : LowLevelSupervisor, optional
        Adapts ρ until the predicted RUL covers the mission (Fig. 4.5); fixed ρ without.
    load : sequence of float, optional
        Constant disturbances, one per disturbance of the plant (zeros when empty).
    mode : {"continuous", "discrete"}
        The plant between samples: the continuous plant on a fine grid, or its own
        discretization.
    substeps : int, optional
        Fine-grid points per sample.
    hold : {"zoh", "foh"}, optional
        The hold of the set-point between samples (the controller's by default).
    record_from_s : float, optional
        Keep the fine grid from this time on only (a long run).
    state_limits : mapping of str to float, optional
        ``|x_name| <= limit`` to check (and the driver's scale of η).
    initial_damage : float, optional
        The life fraction consumed before the run.

    Returns
    -------
    Reconfiguration

    Raises
    ------
    ConfigError
        Objects that do not belong together (a PHM or a controller whose states are not the
        plant's, in its order; a supervisor that has run before or has another
        mission), a load of the wrong length, a number that is not one or out of range
        (duration, steady window, record start, mission, ρ, initial damage, state limits),
        a hold that is not one, a run whose states or figures overflow.

    Examples
    --------
    See ``docs/api.md``: a DC motor from a python-control ``StateSpace``, compared in a
    few lines.
    """
    check_objects(system, controller, phm, supervisor, t_mission_h, reference)
    plant = system.plant
    mpc = controller.mpc if isinstance(controller, GuardedController) else controller
    limits = mpc.limits
    driver = phm.modes[0].driver
    j = system.index(driver)
    duration_s, steady_from_s, t_mission_h, rho, initial_damage, record_from_s, hold, loads = (
        check_run(plant, duration_s=duration_s, steady_from_s=steady_from_s,
                  t_mission_h=t_mission_h, rho=rho, initial_damage=initial_damage,
                  record_from_s=record_from_s, state_limits=state_limits, hold=hold,
                  substeps=substeps, load=load)
    )  # fmt: skip
    common: dict[str, Any] = dict(
        duration=duration_s,
        Ts=mpc.model.Ts,
        mode=mode,
        load=loads,
        substeps=substeps,
        record_from=record_from_s,
    )
    nominal = run_closed_loop(system, reference, hold=hold, **common)
    if not np.all(np.isfinite(nominal.x)):
        raise ConfigError(
            "the nominal loop's states overflow (not finite) during the run: check the scale "
            "of the plant ([plant] A, B_r, B_v) against the reference and the load "
            "([reference], [load])"
        )
    reconf = run_closed_loop(
        system, reference, controller=controller, rho=rho, supervisor=supervisor, **common
    )
    warnings = _fallback_warning(reconf)
    t0 = steady_from_s
    limits_by_index = {system.index(n): v for n, v in (state_limits or {}).items()}
    report = check_constraints(reconf, limits, state=j, state_limits=limits_by_index)
    if report.violation > 0:
        unit = system.unit(report.worst_limit.strip("|")) or system.setpoint_unit
        warnings.append(
            f"the limit {report.worst_limit} of [constraints] was exceeded by "
            f"{report.violation:.3g} {unit}".rstrip()
        )
    undefined: dict[str, str] = {}
    why = eta_undefined(
        nominal,
        reconf,
        state=j,
        t_from=t0,
        scale=(state_limits or {}).get(driver),
        unit=system.unit(driver),
    )
    if why:
        undefined["eta"] = why
    saturation = _saturation(reconf, report, t0)
    k = system.tracked_index
    metrics = ReconfigurationMetrics(
        eta=None if why else efficiency(nominal, reconf, state=j, t_from=t0),
        rms_driver_nominal=math.sqrt(nominal.mean_square(j, t0)),
        rms_driver_reconfigured=math.sqrt(reconf.mean_square(j, t0)),
        max_abs_driver_nominal=nominal.max_abs(j),
        max_abs_driver_reconfigured=reconf.max_abs(j),
        max_abs_delta_u=report.max_abs_delta_u,
        max_abs_delta_u_step=report.max_abs_delta_u_step,
        max_abs_u=report.max_abs_u,
        tracking_error_max=reconf.max_abs_error(k),
        tracking_error_max_nominal=nominal.max_abs_error(k),
        constraint_violation=report.violation,
        nyquist_bound_hz=nyquist_bound_hz(mpc.model.Ts),
        rho_final=float(reconf.rho_k[-1]),
        saturated=bool(saturation),
    )
    bad = [k for k, v in asdict(metrics).items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        raise ConfigError(
            f"the run's {', '.join(bad)} overflow (not finite): check the scale of the plant "
            "([plant] A, B_r, B_v) against the reference and the load ([reference], [load])"
        )
    before = predict_rul(phm, plant, nominal, t0, np.array(loads), initial_damage)
    after = predict_rul(phm, plant, reconf, t0, np.array(loads), initial_damage)
    prog = PrognosticMetrics(
        t_mission_h=t_mission_h,
        t_rul_lb_nominal_h=before.t_lb_h,
        t_rul_ub_nominal_h=before.t_ub_h,
        t_rul_lb_reconfigured_h=after.t_lb_h,
        t_rul_ub_reconfigured_h=after.t_ub_h,
        delta_t_rul_h=delta_t_rul(before.estimate, after.estimate),
        eps_rul_nominal_h=before.estimate.width,
        eps_rul_reconfigured_h=after.estimate.width,
        rli=_defined(rli, before, after, undefined, "RLI", "the nominal t_RUL(lb)"),
        pui=_defined(pui, before, after, undefined, "PUI", "the nominal width eps_RUL"),
        driver_error_bound=phm.error,
        mission_met=after.t_lb_h >= t_mission_h,
        mission_met_nominal=before.t_lb_h >= t_mission_h,
    )
    modes = tuple(
        ModeMetrics(
            name=b.name,
            driver=b.driver,
            rms_driver_nominal=math.sqrt(nominal.mean_square(b.driver, t0)),
            rms_driver_reconfigured=math.sqrt(reconf.mean_square(b.driver, t0)),
            t_rul_lb_nominal_h=b.estimate.t_lb,
            t_rul_ub_nominal_h=b.estimate.t_ub,
            t_rul_lb_reconfigured_h=a.estimate.t_lb,
            t_rul_ub_reconfigured_h=a.estimate.t_ub,
        )
        for b, a in zip(before.modes, after.modes, strict=True)
    )
    if reconf.unrecorded is not None:
        warnings.append(
            "the run was streamed in blocks (it is long): its fine grid, hence the "
            f"time series and the plots of states and delta_u, starts at t = "
            f"{reconf.unrecorded.t_end:g} s; every sample's delta_u, rho and status, and "
            "every limit's check, cover the whole run"
        )
    warnings += _undefined_warnings(undefined, saturation, metrics.eta)
    return Reconfiguration(
        nominal=nominal,
        reconfigured=reconf,
        metrics=metrics,
        prognostics=prog,
        modes=modes,
        rul_nominal=before,
        rul_reconfigured=after,
        constraints=report,
        supervisor_history=tuple(supervisor.history) if supervisor is not None else (),
        supervisor_decisions=tuple(supervisor.decisions) if supervisor is not None else (),
        steady_from_s=t0,
        undefined=undefined,
        saturation=saturation,
        warnings=tuple(warnings),
        steady_offset=tuple(
            float(v) for v in plant.steady_state_gains()[1] @ np.asarray(loads, dtype=float)
        ),
    )


@dataclass(frozen=True, eq=False)
class StageRunner:
    """One channel's stages for the tiers, made by :func:`stage_runner`: calling it runs
    one stage; ``system`` and ``phm`` are the channel's (the tiers check its PHM against
    them)."""

    system: System
    controller: GuardedController | SetpointMPC
    phm: FaultPHM
    settings: Mapping[str, Any]
    supervisor: Callable[[], LowLevelSupervisor] | None = None

    def __call__(self, phase: int, demand: float, reference: Reference) -> Reconfiguration:
        """Compare the loop on ``reference`` (a fresh controller, a new supervisor)."""
        return compare_reconfiguration(
            self.system,
            reference,
            self.controller.fresh(),
            self.phm,
            supervisor=None if self.supervisor is None else self.supervisor(),
            **self.settings,
        )


def stage_runner(
    system: System,
    controller: GuardedController | SetpointMPC,
    phm: FaultPHM,
    *,
    t_mission_h: float,
    duration_s: float,
    steady_from_s: float = 0.0,
    supervisor: Callable[[], LowLevelSupervisor] | None = None,
    rho: float = 1.0,
    load: Sequence[float] = (),
    mode: str = "continuous",
    substeps: int = 100,
    hold: str | Hold | None = None,
    state_limits: Mapping[str, float] | None = None,
    initial_damage: float = 0.0,
) -> StageRunner:
    """One channel's stages for the tiers (:func:`prolong.supervision.tiers.run_tiers`):
    ``run(phase, demand, reference)`` compares the loop on ``reference`` with a fresh copy
    of ``controller`` and a new supervisor from ``supervisor()`` (fixed ``rho`` without).

    Parameters
    ----------
    system, controller, phm
        The channel's plant, set-point MPC and PHM (as for :func:`compare_reconfiguration`).
    t_mission_h, duration_s, steady_from_s, rho, load, mode, substeps, hold
        As for :func:`compare_reconfiguration`; ``duration_s`` is one stage.
    state_limits, initial_damage
        Likewise.
    supervisor : callable, optional
        Makes the channel's low-level supervisor for a stage (each stage starts afresh).

    Returns
    -------
    StageRunner
        ``run(phase: int, demand: float, reference: Reference) -> Reconfiguration``.

    Raises
    ------
    ConfigError
        Objects that do not belong together, a supervisor factory that is not callable.

    Examples
    --------
    See ``docs/api.md``: two DC motors share one command, each channel's ``run`` made
    here, then ``prolong.supervision.run_tiers``.
    """
    check_objects(system, controller, phm, None, t_mission_h)
    if supervisor is not None and not callable(supervisor):
        raise ConfigError(
            "supervisor must be a callable that makes a LowLevelSupervisor for each stage; "
            f"got {type(supervisor).__name__}"
        )
    settings = {
        "t_mission_h": t_mission_h,
        "duration_s": duration_s,
        "steady_from_s": steady_from_s,
        "rho": rho,
        "load": load,
        "mode": mode,
        "substeps": substeps,
        "hold": hold,
        "record_from_s": steady_from_s,
        "state_limits": state_limits,
        "initial_damage": initial_damage,
    }
    return StageRunner(system, controller, phm, settings, supervisor)


def check_run(
    plant: LinearPlant,
    *,
    duration_s: float,
    steady_from_s: float,
    t_mission_h: float,
    rho: float,
    initial_damage: float,
    record_from_s: float | None,
    state_limits: Mapping[str, float] | None,
    hold: str | Hold | None,
    substeps: int,
    load: Sequence[float],
) -> tuple[float, float, float, float, float, float | None, Hold | None, tuple[float, ...]]:
    """The run conditions of a comparison, checked (a ConfigError naming the one that is
    not a number or is out of range) and as floats: ``duration_s, steady_from_s,
    t_mission_h, rho, initial_damage, record_from_s, hold, loads`` (the loads one per
    disturbance of ``plant``, zeros when ``load`` is empty)."""
    duration_s, steady_from_s, t_mission_h, rho, initial_damage = (
        _number(name, v)
        for name, v in (
            ("duration_s", duration_s),
            ("steady_from_s", steady_from_s),
            ("t_mission_h", t_mission_h),
            ("rho", rho),
            ("initial_damage", initial_damage),
        )
    )
    if not (rho >= 0 and math.isfinite(rho)):
        raise ConfigError(f"rho must be a finite number >= 0; got {rho!r}")
    if not (0.0 <= initial_damage < 1.0):
        raise ConfigError(
            f"initial_damage (the life fraction already consumed) must lie in [0, 1); got "
            f"{initial_damage!r}"
        )
    if record_from_s is not None:
        record_from_s = _number("record_from_s", record_from_s)
        if not (0.0 <= record_from_s <= steady_from_s):
            raise ConfigError(
                f"record_from_s must lie in [0, steady_from_s = {steady_from_s:g}] (the figures "
                f"are taken from steady_from_s on); got {record_from_s!r}"
            )
    for name, value in (state_limits or {}).items():
        limit = _number(f"state_limits[{name!r}]", value)
        if not (limit > 0 and math.isfinite(limit)):
            raise ConfigError(f"state_limits[{name!r}] must be a finite number > 0; got {value!r}")
    if hold is not None:
        try:
            hold = Hold(hold)
        except ValueError:
            raise ConfigError(f"hold must be 'zoh' or 'foh'; got {hold!r}") from None
    if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer):
        raise ConfigError(f"substeps must be a whole number >= 1; got {substeps!r}")
    try:
        loads = tuple(float(v) for v in load) or (0.0,) * plant.n_v
    except (TypeError, ValueError):
        raise ConfigError(
            f"load must be a sequence of numbers, one per disturbance; got {load!r}"
        ) from None
    if len(loads) != plant.n_v:
        names = ", ".join(plant.disturbance_names) or "none"
        raise ConfigError(
            f"load has {len(loads)} value(s); the plant has {plant.n_v} disturbance(s) ({names})"
        )
    if not all(math.isfinite(v) for v in loads):
        raise ConfigError(f"load must be finite; got {loads}")
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ConfigError(f"duration_s must be a positive number of seconds; got {duration_s!r}")
    if not (math.isfinite(steady_from_s) and 0.0 <= steady_from_s < duration_s):
        raise ConfigError(
            f"steady_from_s must lie in [0, duration_s = {duration_s:g}); got {steady_from_s!r}"
        )
    if not (t_mission_h >= 0 and math.isfinite(t_mission_h)):
        raise ConfigError(
            f"t_mission_h must be a non-negative number of hours; got {t_mission_h!r}"
        )
    return duration_s, steady_from_s, t_mission_h, rho, initial_damage, record_from_s, hold, loads


def _number(name: str, value: object) -> float:
    """``value`` as a float, or a ConfigError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ConfigError(f"{name} must be a number; got {value!r}")
    return float(value)


def check_objects(
    system: System,
    controller: object,
    phm: FaultPHM,
    supervisor: LowLevelSupervisor | None,
    t_mission_h: float,
    reference: object = None,
) -> None:
    """The objects of a comparison belong together: the PHM's and the controller's states are
    the plant's, in its order (the controller's matrices may be a model's, not the plant's);
    a supervisor is fresh and has the comparison's mission; a reference (when given) is one
    (callable, with ``max_frequency_hz``). A ConfigError naming the object otherwise."""
    if reference is not None and not (
        callable(reference) and hasattr(reference, "max_frequency_hz")
    ):
        raise ConfigError(
            "reference must be a prolong.simulation Reference (Sine, Ramp, Aperiodic, "
            f"Tabulated, ...); got {type(reference).__name__}"
        )
    if not isinstance(system, System):
        raise ConfigError(f"system must be a prolong.systems.System; got {type(system).__name__}")
    if not isinstance(controller, GuardedController | SetpointMPC):
        raise ConfigError(
            "controller must be a SetpointMPC or a GuardedController; got "
            f"{type(controller).__name__}"
        )
    if not isinstance(phm, FaultPHM):
        raise ConfigError(f"phm must be a FaultPHM; got {type(phm).__name__}")
    states = system.plant.state_names
    if tuple(phm.state_names) != tuple(states):
        raise ConfigError(
            f"the PHM's states ({', '.join(phm.state_names)}) are not the plant's, in its order "
            f"({', '.join(states)}): it would read the wrong columns"
        )
    mpc = controller.mpc if isinstance(controller, GuardedController) else controller
    model = mpc.model.plant  # its matrices may differ: a model of the plant (§5.3's unmatched case)
    if tuple(model.state_names) != tuple(states):
        raise ConfigError(
            f"the controller's model has the states ({', '.join(model.state_names)}), the plant "
            f"({', '.join(states)}): build it with setpoint_mpc(system, ...)"
        )
    if supervisor is not None:
        if not isinstance(supervisor, LowLevelSupervisor):
            raise ConfigError(
                f"supervisor must be a LowLevelSupervisor; got {type(supervisor).__name__}"
            )
        if supervisor.history:
            raise ConfigError(
                "the supervisor has run before (it keeps its rho and records): give each "
                "comparison a fresh one"
            )
        if supervisor.t_mission_h != t_mission_h:
            raise ConfigError(
                f"the supervisor's mission ({supervisor.t_mission_h:g} h) is not the "
                f"comparison's (t_mission_h = {t_mission_h!r} h)"
            )


def _fallback_warning(result: ClosedLoopResult) -> list[str]:
    """Most steps fell back: the MPC hardly acted, and the figures say little about it."""
    counts = result.status_counts()
    fallen = sum(v for k, v in counts.items() if k.startswith("fallback"))
    steps = len(result.status)
    if steps and fallen > 0.5 * steps:
        top = max((k for k in counts if k.startswith("fallback")), key=lambda k: counts[k])
        return [
            f"{fallen} of {steps} MPC steps fell back to the production loop alone (most: "
            f"{top}): see [safety], [plant] plausible_range and [mpc] rho"
        ]
    return []


def _defined(
    metric: Callable[[RULEstimate, RULEstimate], float],
    before: RULPrediction,
    after: RULPrediction,
    undefined: dict[str, str],
    name: str,
    what: str,
) -> float | None:
    """A relative metric of §5.5.2, or None (its reason in ``undefined``) when its base is
    0 or infinite."""
    try:
        return float(metric(before.estimate, after.estimate))
    except ConfigError:
        undefined[name.lower()] = f"{what} is 0 or infinite, nothing to divide by"
        return None


_SHOWN = {"eta": "eta", "rli": "RLI", "pui": "PUI"}


def _undefined_warnings(
    undefined: Mapping[str, str], saturation: str, eta: float | None
) -> list[str]:
    out = [f"{_SHOWN[k]} is undefined: {v}" for k, v in undefined.items()]
    if saturation and eta is not None:
        out.append(
            f"the reconfigured loop saturates ({saturation}): eta = {eta:.3g} and the life "
            "gained count what the limits cut off, not only the MPC's adjustment"
        )
    return out


def _saturation(reconf: ClosedLoopResult, report: ConstraintReport, t0: float) -> str:
    """How the reconfigured loop saturated over the steady part, or "" (issue 15): its
    figures then count what the limits cut off, not only the MPC's adjustment."""
    steady = reconf.t_k >= t0 - 1e-12
    parts = []
    clipped = int(np.count_nonzero(reconf.clipped[steady]))
    if clipped:
        parts.append(
            f"the set-point was clipped to its limits in {clipped} of "
            f"{int(steady.sum())} steady samples"
        )
    if report.violation > 0:
        parts.append(f"the limit {report.worst_limit} was exceeded by {report.violation:.3g}")
    return "; ".join(parts)
