"""One builder: a scenario's configuration becomes the objects it describes (:func:`build`).

The CLI, ``prolong run`` (:func:`~prolong.app.runner.run_scenario`), the feasibility flow,
the missions and the tiers all build through it: the system and its fault modes (built
when the scenario is read), the reference, Table 7.1's limits, the guarded set-point MPC,
the PHM, the adaptation law and a fresh supervisor, the sensors, the constant load, and
what the settings earn as warnings before anything runs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from prolong.analysis.reconfiguration import Reconfiguration, compare_reconfiguration
from prolong.app.config import SupervisorSettings
from prolong.app.loop import Scenario, as_given, window_samples
from prolong.app.schema import where
from prolong.app.systems import plant_spec
from prolong.control.builder import setpoint_mpc
from prolong.control.constraints import SetpointLimits
from prolong.control.guard import GuardConfig, GuardedController
from prolong.errors import ConfigError
from prolong.prognostics.faults import FaultModel
from prolong.prognostics.phm import FaultPHM, error_bound
from prolong.simulation.references import (
    Aperiodic,
    Prefiltered,
    Ramp,
    Reference,
    Sine,
    Tabulated,
    nyquist_bound_hz,
    scaled,
)
from prolong.simulation.sensors import Sensors
from prolong.supervision.adaptation import AdaptationLaw, InflectionSearch, RULTracking
from prolong.supervision.supervisor import AdjustmentAuthority, LowLevelSupervisor
from prolong.systems.roles import System

__all__ = [
    "Built",
    "build",
    "build_controller",
    "build_law",
    "build_limits",
    "build_phm",
    "build_reference",
    "command_of",
    "loads",
    "phm_error",
    "scenario_warnings",
    "sensors_of",
]

DEG = math.pi / 180.0


@dataclass(frozen=True, eq=False)
class Built:
    """The objects a scenario describes (:func:`build`), ready to run.

    Attributes
    ----------
    scenario : Scenario
        What they were built from.
    reference : Reference
        The command, in the plant's units, times ``[reference] scale`` and the demand.
    controller : GuardedController
        The guarded set-point MPC (Ch. 6 and the guard of docs/safety.md).
    limits : SetpointLimits
        Table 7.1's limits of ``[constraints]``.
    phm : FaultPHM
        The PHM module: the fault modes, the error bound (7.12), the bound rule.
    load : tuple of float
        ``[load]``: one constant per disturbance, in the plant's order.
    steady_from_s : float
        Start of the steady window (moved to hold whole periods of a sine).
    period, horizon : int or None
        The supervisor's samples between evaluations and of duty per evaluation (None
        with ``[supervisor] law = "off"``).
    warnings : tuple of str
        What the settings earn before anything runs.
    """

    scenario: Scenario
    reference: Reference
    controller: GuardedController
    limits: SetpointLimits
    phm: FaultPHM
    load: tuple[float, ...]
    steady_from_s: float
    period: int | None
    horizon: int | None
    warnings: tuple[str, ...]

    @property
    def system(self) -> System:
        """The plant with its roles."""
        return self.scenario.system

    @property
    def faults(self) -> tuple[FaultModel, ...]:
        """The fault modes."""
        return self.scenario.faults

    @cached_property
    def sensors(self) -> Sensors:
        """``[sensors]`` (:func:`sensors_of`)."""
        return sensors_of(self.scenario)

    def compare(self) -> Reconfiguration:
        """The nominal and the reconfigured loop as the scenario runs them:
        :func:`~prolong.analysis.reconfiguration.compare_reconfiguration` with every run
        condition the scenario sets (``[mpc] rho``, the duration, the steady window from
        :attr:`steady_from_s`, the fine grid kept from ``[simulation] steady_from_s``, the
        plant's mode and substeps, the hold, the state limits, the initial damage, the
        load) and a fresh :meth:`supervisor`.

        Returns
        -------
        Reconfiguration
            What :func:`~prolong.app.runner.run_scenario` reports, without the scenario's
            warnings.
        """
        return compare_reconfiguration(
            self.system,
            self.reference,
            self.controller,
            self.phm,
            rho=self.scenario.config.mpc.rho,
            supervisor=self.supervisor(),
            **self.run_conditions(),
        )

    def run_conditions(self) -> dict[str, Any]:
        """The conditions every run of the scenario is made under, as keywords of
        :func:`~prolong.analysis.reconfiguration.compare_reconfiguration` (and of
        :func:`~prolong.analysis.comparison.compare_methods`): the mission, the duration,
        the steady window, the load, the plant's mode, substeps and hold, the fine grid kept,
        the state limits, the initial damage."""
        s = self.scenario
        c = s.config
        return dict(
            t_mission_h=c.mission.t_mission_h,
            duration_s=c.simulation.duration_s,
            steady_from_s=self.steady_from_s,
            load=self.load,  # constant, one per disturbance
            mode=c.plant.mode,
            substeps=c.plant.substeps,
            hold=s.hold,
            # a long run keeps the fine grid of its steady part only (the figures use it)
            record_from_s=c.simulation.steady_from_s,
            state_limits=dict(c.constraints.state_max),
            initial_damage=c.prognostics.initial_damage,
        )

    def supervisor(
        self, *, law: str | None = None, t_mission_h: float | None = None
    ) -> LowLevelSupervisor | None:
        """A new supervisor of Fig. 4.5 (it keeps a history: one per run), or None with
        ``[supervisor] law = "off"``; ``law`` and ``t_mission_h``, when given, replace the
        scenario's (``prolong compare`` runs both laws over a range of missions)."""
        s, sup = self.scenario, self.scenario.config.supervisor
        law = law or sup.law
        if law == "off":
            return None
        period, horizon = self.period, self.horizon
        if period is None or horizon is None:  # the scenario's own law is off
            period = _supervisor_period(s, self.reference, [])
            horizon = _supervisor_horizon(s, self.reference, period)
        return LowLevelSupervisor(
            law=build_law(sup, law),
            phm=self.phm,
            t_mission_h=s.config.mission.t_mission_h if t_mission_h is None else t_mission_h,
            period=period,
            horizon=horizon,
            rho0=sup.rho0,
            cost_state=s.system.index(s.driver),
            rng=np.random.default_rng(sup.seed),
            margin=sup.margin,
            patience=sup.patience,
            phm_input=sup.phm_input,
            damage=s.config.prognostics.initial_damage,
            # e+ of (4.14) adopted and widened by the supervisor (none to widen at 1)
            authority=None
            if sup.du_start == 1.0
            else AdjustmentAuthority(limits=self.limits, start=sup.du_start, growth=sup.du_growth),
        )


def build(s: Scenario, *, reference: Reference | None = None) -> Built:
    """The objects of scenario ``s``.

    Parameters
    ----------
    s : Scenario
        A scenario read by :func:`~prolong.app.scenario.load_scenario` (or
        :func:`~prolong.app.scenario.parse_scenario`).
    reference : Reference, optional
        Replaces the scenario's own command (the tiers pass a phase's command scaled by a
        channel's share).

    Returns
    -------
    Built
        Its reference, guarded controller, limits, PHM, load, supervisor settings and
        warnings (the system and the fault modes are the scenario's).
    """
    if not isinstance(s, Scenario):
        raise ConfigError(
            f"build takes a Scenario (prolong.app.load_scenario); got {type(s).__name__}"
        )
    if s.hierarchy is not None:
        raise ConfigError(
            "this scenario has [[channels]] or [[mission.phases]]: build one of its loops "
            "(scenario.hierarchy.loops[i][k]) or run the tiers (prolong.app.hierarchy)"
        )
    if reference is not None and not callable(reference):
        raise ConfigError(
            f"build(reference=...) takes a prolong.simulation.references.Reference; got "
            f"{type(reference).__name__}"
        )
    reference = build_reference(s) if reference is None else reference
    values = _check_command(s, reference)
    _check_noise(s)  # by every command, not only those that build the sensors
    warnings = scenario_warnings(s, reference, values)
    controller, limits, unscaled = build_controller(s)
    if unscaled:
        warnings.append(
            f"the MPC weighs {', '.join(unscaled)} without [constraints.state_max] or "
            "[mpc.normalize]: Q normalizes by 1 in the state's unit, so the weight depends on it"
        )
    period = horizon = None
    if s.config.supervisor.law != "off":
        period = _supervisor_period(s, reference, warnings)
        horizon = _supervisor_horizon(s, reference, period)
        warnings += _horizon_warnings(s, reference, horizon)
    warnings += _reach_warnings(s)
    t0 = _steady_start(s, reference, warnings)
    return Built(
        scenario=s,
        reference=reference,
        controller=controller,
        limits=limits,
        phm=build_phm(s),
        load=loads(s),
        steady_from_s=t0,
        period=period,
        horizon=horizon,
        warnings=tuple(warnings),
    )


def build_reference(
    s: Scenario, demand: float = 1.0, *, command: Reference | None = None
) -> Reference:
    """The reference of ``[reference]`` in the plant's units, times ``[reference] scale``
    and ``demand`` (a channel's share of a phase's command, say), through ``[reference]
    prefilter_hz`` when given; ``command`` is :func:`command_of` ``(s)`` when it was built
    already (a table read once)."""
    base = command_of(s) if command is None else command
    out = scaled(base, float(demand) * float(s.config.reference.scale))
    f = s.config.reference.prefilter_hz
    if f is None:
        return out
    c = s.config
    dt = c.mpc.Ts / (c.plant.substeps if c.plant.mode == "continuous" else 1)
    return Prefiltered(out, f, c.simulation.duration_s + (c.mpc.horizon + 2) * c.mpc.Ts, dt)


def command_of(s: Scenario) -> Reference:
    """``[reference]`` as a reference in the plant's units, before its ``scale`` (a CSV
    table is read here)."""
    return _reference(s)


def _reference(s: Scenario) -> Reference:
    ref = s.config.reference
    if ref.kind == "sine":
        return Sine(
            amplitude=_given(ref.amplitude),
            frequency_hz=ref.frequency_hz,
            phase=ref.phase_deg * DEG,
            offset=ref.offset,
        )
    if ref.kind == "ramp":
        return Ramp(slope=_given(ref.slope), offset=ref.offset)
    if ref.kind == "aperiodic":
        return Aperiodic(
            amplitude=_given(ref.amplitude),
            bandwidth_hz=ref.bandwidth_hz,
            seed=ref.seed,
            rolloff=ref.rolloff,
        )
    path = str(ref.path)
    try:
        return Tabulated.from_csv(s.base_dir / path, scale=plant_spec(s.model).csv_scale)
    except ConfigError as exc:
        raise ConfigError(f"{where('reference', 'path', path)}: {exc}") from None


def _given(value: float | None) -> float:
    """A key the reader requires in this context (it refused the scenario otherwise)."""
    if value is None:
        raise ConfigError("a required scenario key is missing")  # pragma: no cover
    return value


def phm_error(s: Scenario) -> float:
    """Relative driver error bound ``e`` (7.12): ``driver_error_bound``, else
    ``z_(1-β) driver_sigma``, else the system's own rule (the EMA: σ of §7.5 or Table D.1),
    else 0 (the model taken as exact)."""
    prog = s.config.prognostics
    if prog.driver_error_bound is not None:
        return float(prog.driver_error_bound)
    if prog.driver_sigma is not None:
        return error_bound(prog.driver_sigma, prog.beta)
    rule = plant_spec(s.model).error_bound
    e = rule(s.config) if rule is not None else None
    return 0.0 if e is None else float(e)


def build_phm(s: Scenario) -> FaultPHM:
    """The PHM module: the scenario's fault modes, the error bound, the bound rule."""
    return FaultPHM(
        modes=s.faults,
        state_names=s.system.plant.state_names,
        error=phm_error(s),
        rule=s.config.prognostics.bound_rule,
    )


def build_law(cfg: SupervisorSettings, law: str | None = None) -> AdaptationLaw:
    """The adaptation law of ``[supervisor]`` (``law``, when given, instead of its own)."""
    if (law or cfg.law) == "inflection":
        return InflectionSearch(
            rho_min=cfg.rho_min,
            rho_max=cfg.rho_max,
            gain=cfg.gain,
            variance=cfg.variance,
            threshold=cfg.threshold,
        )
    return RULTracking(
        rho_min=cfg.rho_min,
        rho_max=cfg.rho_max,
        factor=cfg.factor,
        margin=cfg.margin,
        min_step=min(1e-3, 0.5 * (cfg.factor - 1.0)),
    )


def build_limits(s: Scenario) -> SetpointLimits:
    """Table 7.1's set-point limits of ``[constraints]`` (plant units)."""
    c = s.config.constraints
    return SetpointLimits.symmetric(_given(c.setpoint_max), _given(c.du_max), _given(c.rate_max))


def build_controller(s: Scenario) -> tuple[GuardedController, SetpointLimits, list[str]]:
    """The guarded set-point MPC of the scenario, its limits, and the weighted states that
    have neither a limit nor a normalizing value (their weight depends on their unit)."""
    mpc_cfg, lim = s.config.mpc, s.config.constraints
    limits = build_limits(s)
    weights = mpc_cfg.weights or {m.driver: 1.0 for m in s.faults}
    unscaled = [
        n
        for n, w in weights.items()
        if w > 0 and n not in mpc_cfg.normalize and n not in lim.state_max
    ]
    mpc = setpoint_mpc(
        s.system,
        Ts=mpc_cfg.Ts,
        horizon=mpc_cfg.horizon,
        hold=s.hold,
        limits=limits,
        weights=weights,
        normalize=mpc_cfg.normalize,
        state_max=lim.state_max,
        enforce_state_limits=lim.enforce_state_limits,
        cost=mpc_cfg.cost,
    )
    safety = s.config.safety
    deadline = safety.deadline_ms
    config = GuardConfig(
        max_missing=safety.max_missing,
        max_frozen=safety.max_frozen,
        deadline_s=None if deadline is None else deadline / 1000.0,
        measurement_limits=s.system.measurement_limits(),
    )
    return GuardedController(mpc, config), limits, unscaled


def loads(s: Scenario) -> tuple[float, ...]:
    """``[load]``: one constant per disturbance of the plant, in its order."""
    return tuple(float(s.config.load[n]) for n in s.system.plant.disturbance_names)


PLAUSIBLE_EXCESS = 10.0  # a command may exceed the set-point limit this many times, no more
DIGITS_CYCLES = 1e12  # periods in a run beyond which 2 pi f t keeps < 4 significant digits


def _samples(s: Scenario, reference: Reference) -> np.ndarray:
    """The command at 2001 points of the run (what the checks and warnings look at)."""
    with np.errstate(all="ignore"):
        return np.asarray(reference(np.linspace(0.0, s.config.simulation.duration_s, 2001)))


def _check_command(s: Scenario, reference: Reference) -> np.ndarray:
    """A command the actuator could be asked to follow: its peak over the run within
    :data:`PLAUSIBLE_EXCESS` times the set-point limit (beyond it the nominal loop's figures,
    and a mission's sensors and filter, are numbers of no actuator: 1e100 A); returns its
    samples (:func:`_samples`)."""
    T = s.config.simulation.duration_s
    if isinstance(reference, Sine) and reference.frequency_hz * T > DIGITS_CYCLES:
        raise ConfigError(
            f"{where('reference', 'frequency_hz', s.config.reference.frequency_hz)}: "
            f"{reference.frequency_hz * T:.3g} periods in the {T:g} s run; beyond "
            f"{DIGITS_CYCLES:.0e} the phase 2 pi f t loses its digits and the sine is not "
            "the one written"
        )
    values = _samples(s, reference)
    peak = float(np.max(np.abs(values)))
    u_max = build_limits(s).u_max
    if not math.isfinite(peak) or peak > PLAUSIBLE_EXCESS * u_max:
        raise ConfigError(
            f"scenario key [reference]: the command reaches {_setpoint_text(s, peak, '.4g')}, "
            f"more than {PLAUSIBLE_EXCESS:g} times the set-point limit "
            f"{_setpoint_text(s, u_max, '.4g')} ([constraints]): no actuator follows it; "
            "check its amplitude, offset, slope and scale"
        )
    return values


def _noise_check(s: Scenario, key: str, state: str, sigma: float) -> None:
    """A sensor's σ within the width of its state's plausible range (where one is known)."""
    span = s.system.roles.plausible_range.get(state)
    if span is None or sigma <= span[1] - span[0]:
        return
    exc = ConfigError(
        f"{where('sensors', key, sigma)}: wider than {state}'s whole plausible range "
        f"[{span[0]:g}, {span[1]:g}] {s.system.unit(state)}: not a sensor"
    )
    raise as_given(exc, plant_spec(s.model), s.given)


def _check_noise(s: Scenario) -> None:
    c = s.config.sensors
    for name, v in (c.state_noise or {}).items():
        _noise_check(s, f"state_noise.{name}", name, float(v))
    _noise_check(s, "driver_noise", s.driver, float(c.driver_noise))


def sensors_of(s: Scenario) -> Sensors:
    """``[sensors]`` as :class:`~prolong.simulation.sensors.Sensors` (the states by index)."""
    c = s.config.sensors
    names = s.system.plant.state_names
    noise = np.zeros(len(names))
    _check_noise(s)
    for name, v in (c.state_noise or {}).items():
        noise[s.system.index(name)] = float(v)
    given = c.measured
    if given is None:
        measured = tuple(range(len(names)))
    else:
        bad = [m for m in given if not isinstance(m, str) or m not in names]
        if bad or not given or len(set(given)) != len(given):
            raise ConfigError(
                f"[sensors] measured must list distinct states of the plant; got {given!r} "
                f"(states: {', '.join(names)})"
            )
        if s.driver not in given:
            raise ConfigError(
                f"[sensors] measured: the PHM reads the fault's driver {s.driver!r}; measure it"
            )
        measured = tuple(names.index(m) for m in given)
    try:
        return Sensors(
            state_noise=noise, measured=measured, driver_noise=float(c.driver_noise),
            temperature=bool(c.temperature), temperature_noise_K=float(c.temperature_noise_K),
            dropout_probability=float(c.dropout_probability),
            nan_probability=float(c.nan_probability), observer_speedup=float(c.observer_speedup),
        )  # fmt: skip
    except ConfigError as exc:
        raise ConfigError(f"[sensors] {exc}") from None


def scenario_warnings(
    s: Scenario, reference: Reference, values: np.ndarray | None = None
) -> list[str]:
    """What is odd about how the scenario is set, before anything runs: keys that are not
    used, a reference beyond the aliasing bound, the set-point limits or its table, a
    degenerate reference (``values``: its samples, if already taken)."""
    out: list[str] = []
    given = s.given.get("supervisor", {})
    idle = sorted(k for k in (given if isinstance(given, Mapping) else {}) if k != "law")
    if s.config.supervisor.law == "off" and idle:
        out.append(
            f"[supervisor] law = 'off': {', '.join(idle)} {'is' if len(idle) == 1 else 'are'} "
            "not used (rho stays at [mpc] rho)"
        )
    f_ub = nyquist_bound_hz(s.config.mpc.Ts)
    if reference.max_frequency_hz > f_ub:
        out.append(
            f"reference frequency {reference.max_frequency_hz:g} Hz exceeds the aliasing bound "
            f"f_ub = 1/(2 Ts) = {f_ub:g} Hz (6.8): the adjustment cannot follow it"
        )
    if isinstance(reference, Tabulated) and reference.end_s < s.config.simulation.duration_s:
        out.append(f"reference table ends at {reference.end_s:g} s; its last value is held")
    if isinstance(reference, Tabulated) and reference.t[0] > 0.0:
        out.append(
            f"reference table starts at {reference.t[0]:g} s; its first value is held before"
        )
    values = _samples(s, reference) if values is None else values
    out += _degenerate_reference(s, reference, values)
    peak = float(np.max(np.abs(values)))
    u_max = build_limits(s).u_max
    if peak > u_max:
        out.append(
            f"the reference reaches {_setpoint_text(s, peak, '.4g')}, beyond the set-point "
            f"limit {_setpoint_text(s, u_max, '.4g')} of [constraints]: "
            "the reconfigured loop saturates it and the nominal one does not, so eta and the "
            "life gained include the clipping, not only the MPC's adjustment"
        )
    plant, k = s.system.plant, s.system.tracked_index
    gain = float(plant.steady_state_gains()[0][k, 0])
    if not 0.5 < gain < 2.0:
        out.append(
            f"the tracked state {s.system.roles.tracked!r} settles at {gain:.3g} times the "
            "set-point (a production loop that tracks it gives about 1): check the sign of "
            "[plant] B_r and [plant] tracked"
        )
    return out


def _setpoint_text(s: Scenario, value: float, fmt: str) -> str:
    """A set-point value in the unit the user writes it in (degrees for the X-38)."""
    from prolong.simulation.labels import SignalLabels

    k, unit = SignalLabels.for_system(s.system).setpoint()
    return f"{value * k:{fmt}}" + (f" {unit}" if unit else "")


def _degenerate_reference(s: Scenario, reference: Reference, values: np.ndarray) -> list[str]:
    """Reference parameters that make it something else than the user wrote (issue 15)."""
    out = []
    if isinstance(reference, Sine) and abs(reference.phase) > 1e6:
        out.append(
            f"[reference] phase_deg = {s.config.reference.phase_deg:.4g} is so large that "
            "2 pi f t + phase loses its digits: the sine is not the one written (keep the "
            "phase within a few turns)"
        )
    if float(np.ptp(values)) == 0.0:
        out.append(
            f"the {s.config.reference.kind} reference is constant over the run "
            f"(r = {_setpoint_text(s, float(values[0]), '.6g')}): the plant sits at "
            "rest, so eta and the life "
            "gained measure only the load's steady state"
        )
    return out


def _whole_periods(per: float, Ts: float) -> str:
    """Advice: the shortest window of whole samples that holds whole periods (``per``
    samples each), if one of at most 100 periods exists."""
    for m in range(1, 101):
        n = m * per
        if abs(n - round(n)) <= 1e-6 * n:
            return f"use {round(n)} samples (window_s = {round(n) * Ts:.6g}, {m} period(s))"
    return f"use a multiple of {per:.4g} samples (no whole number within 100 periods)"


def _supervisor_period(s: Scenario, reference: Reference, warnings: list[str]) -> int:
    """Samples between the supervisor's evaluations (:func:`~prolong.app.scenario.
    window_samples`); a window that is not whole periods of a sine is warned."""
    n = window_samples(s.config)
    if not isinstance(reference, Sine):
        return n
    sup, Ts = s.config.supervisor, s.config.mpc.Ts
    per = 1.0 / (reference.frequency_hz * Ts)  # samples per reference period
    if sup.window_s is None and sup.period is None:
        if abs(n - per) > 1e-6 * per:
            warnings.append(
                f"one reference period is {per:.4g} samples, not a whole number: the "
                f"supervisor's window of {n} samples is not exactly one period"
            )
        return n
    cycles = n / per
    if abs(cycles - round(cycles)) > 1e-6 * max(1.0, cycles) or round(cycles) < 1:
        key = "period" if sup.window_s is None else "window_s"
        warnings.append(
            f"[supervisor] {key} = {getattr(sup, key):g} ({n} samples) is {cycles:.3g} periods of "
            "the reference: "
            "the PHM takes each window as the repeating duty, so its RUL estimates will "
            f"alternate; {_whole_periods(per, Ts)}"
        )
    return n


def _supervisor_horizon(s: Scenario, reference: Reference, period: int) -> int:
    """Samples of duty the PHM sees at each evaluation: ``[supervisor] horizon_s``, or the
    window; for an aperiodic profile at least one period of its slowest component (the RUL
    of a shorter stretch of it swings with the stretch, and the supervisor would engage
    and release on the swings)."""
    sup, Ts = s.config.supervisor, s.config.mpc.Ts
    if sup.horizon_s is not None:  # at least the window: refused on reading otherwise
        return round(sup.horizon_s / Ts)
    if isinstance(reference, Aperiodic):
        return max(period, period * math.ceil(1.0 / (reference.low_hz * Ts * period)))
    return period


def _horizon_warnings(s: Scenario, reference: Reference, horizon: int) -> list[str]:
    """A horizon that is not whole periods of a sine: the PHM takes it as the duty that
    repeats, so its RUL swings with the phase it starts at."""
    if s.config.supervisor.horizon_s is None or not isinstance(reference, Sine):
        return []
    per = 1.0 / (reference.frequency_hz * s.config.mpc.Ts)
    cycles = horizon / per
    if abs(cycles - round(cycles)) <= 1e-6 * max(1.0, cycles) and round(cycles) >= 1:
        return []
    return [
        f"[supervisor] horizon_s = {s.config.supervisor.horizon_s:g} is {cycles:.3g} periods of "
        "the reference: the PHM takes it as the repeating duty; "
        + _whole_periods(per, s.config.mpc.Ts)
    ]


def _reach_warnings(s: Scenario) -> list[str]:
    """Faults whose driver the set-point cannot move (Definition 4.1 fails,
    :meth:`~prolong.systems.linear.LinearPlant.reaches`): reconfiguration cannot help them."""
    out = []
    for fault in s.faults:
        if not s.system.plant.reaches(s.system.index(fault.driver)):
            out.append(
                f"fault {fault.name!r}: the set-point cannot move its driver {fault.driver!r} "
                "(not RUL controllable, Definition 4.1): reconfiguration cannot extend its life"
            )
    measured = s.config.sensors.measured
    if measured is not None:
        names = s.system.plant.state_names
        rows = [names.index(m) for m in measured]
        for fault in s.faults:
            if not s.system.plant.observes(s.system.index(fault.driver), rows):
                out.append(
                    f"fault {fault.name!r}: its driver {fault.driver!r} is neither measured nor "
                    f"observable from [sensors] measured = {list(measured)} (not RUL "
                    "observable, Definition 4.2): this run reads the true state, a real loop "
                    "could not"
                )
    return out


def _steady_start(s: Scenario, reference: Reference, warnings: list[str]) -> float:
    """Start of the steady window: ``steady_from_s``, moved later for a sine so that the
    window holds whole periods (η, RMS values and the RUL take the window as the duty that
    repeats: 1.5 periods would bias them)."""
    t0, end = s.config.simulation.steady_from_s, s.config.simulation.duration_s
    if not isinstance(reference, Sine):
        return float(t0)
    periods = (end - t0) * reference.frequency_hz
    whole = math.floor(periods + 1e-9)
    if whole < 1:
        warnings.append(
            f"the steady window [{t0:g}, {end:g}] s is shorter than one period of the "
            f"{reference.frequency_hz:g} Hz reference: eta, RMS values and the RUL are biased"
        )
        return float(t0)
    if abs(periods - whole) <= 1e-9 * max(1.0, periods):
        return float(t0)
    start = end - whole / reference.frequency_hz
    warnings.append(
        f"steady window [{t0:g}, {end:g}] s holds {periods:.3g} periods of the reference; "
        f"eta, RMS values and the RUL are taken over whole periods, t >= {start:.6g} s"
    )
    return float(start)
