"""Run a scenario on any plant: the nominal and the reconfigured loop, side by side.

Everything plant-specific comes from the scenario's system and its roles: the tracked
state (tracking error), the first fault's driver (η, the RMS driver, the supervisor's cost
state), the state limits, the plausible measurement range, the units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong.analysis.efficiency import ConstraintReport
from prolong.analysis.reconfiguration import (
    ModeMetrics,
    PrognosticMetrics,
    Reconfiguration,
    ReconfigurationMetrics,
    compare_reconfiguration,
    json_safe,
    predict_rul,
)
from prolong.app.config import SupervisorSettings
from prolong.app.scenario import Scenario, window_samples
from prolong.app.schema import where
from prolong.app.systems import plant_spec
from prolong.control.builder import setpoint_mpc
from prolong.control.constraints import SetpointLimits
from prolong.control.guard import GuardConfig, GuardedController
from prolong.errors import ConfigError
from prolong.prognostics.phm import FaultPHM, RULPrediction, error_bound
from prolong.simulation.closed_loop import ClosedLoopResult
from prolong.simulation.references import (
    Aperiodic,
    Ramp,
    Reference,
    Sine,
    Tabulated,
    nyquist_bound_hz,
    scaled,
)
from prolong.supervision.adaptation import AdaptationLaw, InflectionSearch, RULTracking
from prolong.supervision.phases import DutyWindow
from prolong.supervision.supervisor import (
    AdjustmentAuthority,
    LowLevelSupervisor,
    SupervisorDecision,
    SupervisorRecord,
)

__all__ = [
    "ModeMetrics",
    "PrognosticMetrics",
    "ScenarioOutcome",
    "build_controller",
    "build_phm",
    "build_reference",
    "loads",
    "phm_error",
    "predict_rul",
    "run_scenario",
    "scenario_warnings",
]

DEG = math.pi / 180.0

# The X-38 EMA's JSON keys of earlier versions: (key, generic key, divisor).
_EMA_JSON = (
    ("rms_current_nominal_A", "rms_driver_nominal", 1.0),
    ("rms_current_reconfigured_A", "rms_driver_reconfigured", 1.0),
    ("max_abs_current_nominal_A", "max_abs_driver_nominal", 1.0),
    ("max_abs_current_reconfigured_A", "max_abs_driver_reconfigured", 1.0),
    ("max_abs_delta_u_deg", "max_abs_delta_u", DEG),
    ("max_abs_delta_u_step_deg", "max_abs_delta_u_step", DEG),
    ("max_abs_u_deg", "max_abs_u", DEG),
    ("tracking_error_max_deg", "tracking_error_max", DEG),
    ("tracking_error_max_nominal_deg", "tracking_error_max_nominal", DEG),
    ("current_error_bound", "driver_error_bound", 1.0),
)


def build_reference(s: Scenario, demand: float = 1.0) -> Reference:
    """The reference of ``[reference]`` in the plant's units, times ``[reference] scale``
    and ``demand`` (a channel's share of a phase's command, say)."""
    return scaled(_reference(s), float(demand) * float(s.config.reference.scale))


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


@dataclass(frozen=True, eq=False)
class ScenarioOutcome:
    """A scenario's comparison (:class:`~prolong.analysis.reconfiguration.Reconfiguration`)
    with what the scenario adds: the scenario itself and warnings about how it was set."""

    scenario: Scenario
    comparison: Reconfiguration
    warnings: tuple[str, ...]

    @property
    def nominal(self) -> ClosedLoopResult:
        return self.comparison.nominal

    @property
    def reconfigured(self) -> ClosedLoopResult:
        return self.comparison.reconfigured

    @property
    def metrics(self) -> ReconfigurationMetrics:
        return self.comparison.metrics

    @property
    def prognostics(self) -> PrognosticMetrics:
        return self.comparison.prognostics

    @property
    def modes(self) -> tuple[ModeMetrics, ...]:
        return self.comparison.modes

    @property
    def rul_nominal(self) -> RULPrediction:
        return self.comparison.rul_nominal

    @property
    def rul_reconfigured(self) -> RULPrediction:
        return self.comparison.rul_reconfigured

    @property
    def supervisor_history(self) -> tuple[SupervisorRecord, ...]:
        return self.comparison.supervisor_history

    @property
    def supervisor_decisions(self) -> tuple[SupervisorDecision, ...]:
        return self.comparison.supervisor_decisions

    @property
    def constraints(self) -> ConstraintReport:
        return self.comparison.constraints

    @property
    def undefined(self) -> Mapping[str, str]:
        return self.comparison.undefined

    @property
    def saturation(self) -> str:
        return self.comparison.saturation

    @property
    def steady_from_s(self) -> float:
        return self.comparison.steady_from_s

    def duty_window(self, loop: str = "reconfigured", points: int | None = None) -> DutyWindow:
        """The steady window of one loop as the PHM takes it
        (:meth:`~prolong.analysis.reconfiguration.Reconfiguration.duty_window`)."""
        return self.comparison.duty_window(loop, points)

    def to_json(self) -> dict[str, Any]:
        """The comparison's JSON (:meth:`Reconfiguration.to_json`) with the plant's names and
        units, every warning and the scenario (the X-38 EMA also keeps its keys in degrees
        and amperes)."""
        out = self.comparison.figures()
        if self.scenario.model == "x38_ema":
            for legacy, key, divisor in _EMA_JSON:
                v = out[key]
                out[legacy] = v / divisor if divisor != 1.0 and v is not None else v
        system = self.scenario.system
        out |= {
            "plant": system.name,
            "tracked": system.roles.tracked,
            "driver": self.scenario.driver,
            "units": {
                "setpoint": system.setpoint_unit,
                "driver": system.unit(self.scenario.driver),
            },
            **self.comparison.records(),
            "warnings": list(self.warnings),  # the scenario's and the comparison's
            "scenario": self.scenario.as_dict(),
        }
        return json_safe(out)


def scenario_warnings(s: Scenario, reference: Reference) -> list[str]:
    """What is odd about how the scenario is set, before anything runs: keys that are not
    used, a reference beyond the aliasing bound, the set-point limits or its table, a
    degenerate reference."""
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
    t = np.linspace(0.0, s.config.simulation.duration_s, 2001)
    values = reference(t)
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


def _supervisor_warnings(
    history: tuple[SupervisorRecord, ...], decisions: Sequence[SupervisorDecision],
    cfg: SupervisorSettings, met: bool, t_lb_h: float, t_h: float,
) -> list[str]:  # fmt: skip
    """What a supervised run's end says about its figures (issue 16): ρ still moving, at its
    bound, switching back and forth, stalled, or the mission missed. Moves within the
    random step of (7.10) (three of its standard deviations, or 1 % of ρ) are dither, not
    adaptation."""
    out: list[str] = []
    if not history:
        return [
            "the supervisor never evaluated: its window or horizon is longer than the run "
            "(see [supervisor] window_s, period, horizon_s and [simulation] duration_s)"
        ]
    rhos = np.array([h.rho for h in history])
    last = history[-1]
    dither = 3.0 * math.sqrt(cfg.variance) if cfg.law == "inflection" else 0.0
    moves = np.diff(rhos)
    moves[np.abs(moves) <= np.maximum(0.01 * np.abs(rhos[1:]), dither)] = 0.0
    if last.active and moves.size and moves[-1] != 0.0:
        out.append(
            f"the supervisor's rho was still changing at the end of the run ({rhos[-2]:.4g} -> "
            f"{rhos[-1]:.4g} at t = {last.t:g} s): the figures are those of a loop still "
            "adapting; run longer"
        )
    if last.active and rhos[-1] >= cfg.rho_max:
        out.append(
            f"rho reached [supervisor] rho_max = {cfg.rho_max:g}: "
            + (
                "the mission is met only at the largest weight the law allows"
                if met
                else "low-level reconfiguration cannot give more life"
            )
        )
    steps = np.sign(moves)
    steps = steps[steps != 0]
    turns = int(np.count_nonzero(np.diff(steps)))
    if turns > 3:
        out.append(
            f"rho changed direction {turns} times (beyond the law's random step) over "
            f"{len(rhos)} evaluations: the adaptation chatters between values"
            + (
                "; (7.10) steps on the change of eta between windows, which a duty that "
                "differs from window to window moves by itself: law = 'rul_tracking' does "
                "not use eta"
                if cfg.law == "inflection"
                else ""
            )
        )
    stalled = (
        cfg.law == "inflection"
        and last.active
        and not met
        and float(rhos.max() - rhos[rhos > 0].min()) < 5.0 * cfg.gain
    )
    if stalled:
        out.append(
            f"the inflection law (7.10) never climbed (rho {rhos[rhos > 0].min():.3g} to "
            f"{rhos.max():.3g}): eta gained less than [supervisor] threshold = "
            f"{cfg.threshold:g} per step of rho (eta = {last.eta:.3g} at the end); try "
            "law = 'rul_tracking', or a larger weight on the driver"
        )
    releases = sum(d.action == "release" for d in decisions)
    if releases > 3:
        out.append(
            f"the supervisor engaged and released {releases} times: the RUL of its horizon "
            "swings about the mission; give it a longer [supervisor] horizon_s"
        )
    exhausted = [d for d in decisions if d.action == "exhausted"]
    if exhausted and not met:
        out.append(f"at t = {exhausted[-1].t:g} s {exhausted[-1].reason}")
    if not met:
        out.append(
            f"the mission is missed with the supervisor: t_RUL(lb) = {t_lb_h:,.0f} h < "
            f"{t_h:,.0f} h at rho = {rhos[-1]:.4g}"
        )
    return out


def _sample_grid_warning(history: Sequence[SupervisorRecord], t_lb_fine_h: float) -> list[str]:
    """The supervisor judges the RUL from the samples, the report from the fine grid; when
    they part by more than 2 % at the end (a reference with kinks between samples, such as
    a table at the sample rate, drives current the samples do not see), say so."""
    if not history or not (math.isfinite(t_lb_fine_h) and t_lb_fine_h > 0):
        return []
    seen = history[-1].t_rul_lb_h
    if not math.isfinite(seen) or abs(seen / t_lb_fine_h - 1.0) <= 0.02:
        return []
    return [
        f"the supervisor's last t_RUL(lb), from the samples, is {seen:,.0f} h; the fine grid "
        f"gives {t_lb_fine_h:,.0f} h ({seen / t_lb_fine_h - 1:+.1%}): its decisions rest on "
        "a duty the samples do not show whole (a reference with kinks between samples, e.g. "
        "a table at the sample rate)"
    ]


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


def run_scenario(s: Scenario, *, reference: Reference | None = None) -> ScenarioOutcome:
    """Run the nominal loop (Δu ≡ 0) and the reconfigured loop of scenario ``s``: build its
    objects, then :func:`~prolong.analysis.reconfiguration.compare_reconfiguration`.
    ``reference`` replaces the scenario's own (the tiers pass a phase's command scaled by a
    channel's share, without making a scenario of each)."""
    system = s.system
    reference = build_reference(s) if reference is None else reference
    sim_cfg, sup_cfg = s.config.simulation, s.config.supervisor
    warnings = scenario_warnings(s, reference)
    mpc, limits, unscaled = build_controller(s)
    if unscaled:
        warnings.append(
            f"the MPC weighs {', '.join(unscaled)} without [constraints.state_max] or "
            "[mpc.normalize]: Q normalizes by 1 in the state's unit, so the weight depends on it"
        )
    phm = build_phm(s)
    t_mission = s.config.mission.t_mission_h
    j = system.index(s.driver)
    supervisor = None
    if sup_cfg.law != "off":
        supervisor = LowLevelSupervisor(
            law=build_law(sup_cfg),
            phm=phm,
            t_mission_h=t_mission,
            period=(period := _supervisor_period(s, reference, warnings)),
            horizon=(horizon := _supervisor_horizon(s, reference, period)),
            rho0=sup_cfg.rho0,
            cost_state=j,
            rng=np.random.default_rng(sup_cfg.seed),
            margin=sup_cfg.margin,
            patience=sup_cfg.patience,
            phm_input=sup_cfg.phm_input,
            damage=s.config.prognostics.initial_damage,
            # e+ of (4.14) adopted and widened by the supervisor (none to widen at 1)
            authority=None
            if sup_cfg.du_start == 1.0
            else AdjustmentAuthority(
                limits=limits, start=sup_cfg.du_start, growth=sup_cfg.du_growth
            ),
        )
    if supervisor is not None:
        warnings += _horizon_warnings(s, reference, horizon)
    warnings += _reach_warnings(s)
    t0 = _steady_start(s, reference, warnings)
    comparison = compare_reconfiguration(
        system,
        reference,
        mpc,
        phm,
        t_mission_h=t_mission,
        duration_s=sim_cfg.duration_s,
        steady_from_s=t0,
        rho=s.config.mpc.rho,
        supervisor=supervisor,
        load=loads(s),  # constant, one per disturbance
        mode=s.config.plant.mode,
        substeps=s.config.plant.substeps,
        hold=s.hold,
        # a long run keeps the fine grid of its steady part only (the figures use it)
        record_from_s=sim_cfg.steady_from_s,
        state_limits=dict(s.config.constraints.state_max),
        initial_damage=s.config.prognostics.initial_damage,
    )
    if supervisor is not None:
        after = comparison.rul_reconfigured
        warnings += _supervisor_warnings(
            comparison.supervisor_history,
            comparison.supervisor_decisions,
            sup_cfg,
            comparison.prognostics.mission_met,
            after.t_lb_h,
            t_mission,
        )
        warnings += _sample_grid_warning(comparison.supervisor_history, after.t_lb_h)
    if not math.isfinite(comparison.rul_nominal.t_lb_h):
        warnings.append(
            "the fault never progresses under this duty (t_RUL infinite without "
            "reconfiguration): check its driver, its inputs and its constants"
        )
    return ScenarioOutcome(
        scenario=s, comparison=comparison, warnings=tuple(warnings + list(comparison.warnings))
    )
