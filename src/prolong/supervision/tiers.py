"""The three tiers of §4.2 over objects: channels of one effect, the phases of a mission.

Several channels (actuators of the same plant, each with its own production loop,
guarded set-point MPC, low-level supervisor and PHM, and its own fault state) produce one
effect: ``E = Σ_i e_i u_i`` with effectiveness ``e_i`` (``Σ e_i = 1``). Channel ``i``
follows ``(s_i / e_i) σ_p r_p`` in phase ``p``: its share ``s_i`` of the command
(``Σ s_i = 1``) times the phase's demand scale ``σ_p``, so the commanded effect is
``σ_p r_p`` whatever the shares. One escalating supervisor (Fig. 4.5 extended):

1. **none / reconfiguration** — every channel runs every phase with the nominal shares;
   if the production loops alone leave every channel ``t_RUL(lb) >= t_mission`` over the
   mission the level is ``none``; if the low-level supervisors (ρ, new e+) make it, it is
   ``reconfiguration``;
2. **redistribution** — otherwise the shares move (:func:`~prolong.supervision.
   redistribution.allocate`) on each channel's simulated lives: the forecast from its
   simulated run nearest the share asked, then the plan simulated (the low-level tier
   keeps running on each channel on top), planned again and bisected on simulated lives
   until the least change of the shares is found (:func:`~prolong.supervision.search.
   refine`); nothing assumes life falls with the share;
3. **mission adaptation** — otherwise the lowest-priority phases' demand is scaled
   (:func:`~prolong.supervision.redistribution.adapt_mission`), searched likewise for
   the largest scales that meet; if even the smallest scales miss, the level is
   ``infeasible`` and the simulated shortfall in hours is reported.

The tiers run as stages of ``stage_s`` each on one clock (stage ``k`` starts at
``k · stage_s``); every decision is logged with its time, tier and reason.

Each channel simulates itself: ``run(phase, demand, reference)`` returns a
:class:`StageRun` (:func:`prolong.analysis.reconfiguration.stage_runner` makes one from a
system, a controller, a PHM and a supervisor; a scenario's channels run through the
scenario, :func:`prolong.app.hierarchy.run_hierarchy`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from prolong._validation import finite_real
from prolong.errors import ConfigError
from prolong.prognostics.phm import FaultPHM
from prolong.simulation.references import Reference, scaled
from prolong.supervision.phases import (
    DutyWindow,
    Phase,
    check_phases,
    mission_life,
)
from prolong.supervision.redistribution import (
    Allocation,
    adapt_mission,
    allocate,
    project_shares,
)
from prolong.supervision.search import FORECAST_POINTS, Plan, Search, SimulatedLives, refine

__all__ = [
    "FORECAST_POINTS",
    "LEVELS",
    "PLAN_MARGIN",
    "Channel",
    "ChannelResult",
    "Decision",
    "LimitsCannotCarry",
    "MissionPhase",
    "Stage",
    "StageRun",
    "TiersOutcome",
    "run_tiers",
]

LEVELS = ("none", "reconfiguration", "redistribution", "mission_adaptation", "infeasible")
# the tiers above aim this far above the mission: each plan is simulated and the forecast is
# exact at the plan's own run, so the aim need only keep a plan that lands on it from rounding
# below; life can be flat in a scale (a supervisor that engages absorbs it), so a wider aim
# would cost far more in the scale than in life
PLAN_MARGIN = 1e-4


class StageRun(Protocol):
    """What the tiers read of one channel's run in one phase (a
    :class:`~prolong.analysis.reconfiguration.Reconfiguration` is one)."""

    @property
    def reconfigured(self) -> Any: ...  # the loop with the MPC: t, r, u on its grid

    @property
    def metrics(self) -> Any: ...  # its rho_final

    @property
    def constraints(self) -> Any: ...  # its violation

    @property
    def supervisor_decisions(self) -> Sequence[Any]: ...  # t, tier, action, reason

    @property
    def warnings(self) -> Sequence[str]: ...

    def duty_window(self, loop: str = ..., points: int | None = ...) -> DutyWindow: ...


class LimitsCannotCarry(ConfigError):
    """The channels' set-point limits cannot carry a phase's command together."""


Runner = Callable[[int, float, Reference], Any]
_RUN_FIELDS = (
    "reconfigured",
    "metrics",
    "constraints",
    "supervisor_decisions",
    "warnings",
    "duty_window",
)


@dataclass(frozen=True, kw_only=True)
class Channel:
    """One actuator of the effect.

    Parameters
    ----------
    name : str
    run : callable
        ``run(phase, demand, reference) -> StageRun``: one stage of this channel in phase
        ``phase`` (an index), following ``reference``: the phase's command times
        ``demand`` (its share over its effectiveness times the phase's scale).
    phm : FaultPHM
        Its fault modes (its own ambient, its own plant).
    setpoint_max : float
        Its set-point limit (Table 7.1): the largest share it can carry follows.
    initial_damage : float
        The life fraction it has consumed already.
    effectiveness : float
        ``e_i`` (the channels' are normalized to sum 1).
    share : float, optional
        The nominal share (the channels' must sum to 1); its effectiveness by default.

    Examples
    --------
    See ``docs/api.md``: ``Channel(name="left", run=stage_runner(...), phm=phm,
    setpoint_max=1.0)``.
    """

    name: str
    run: Runner
    phm: FaultPHM
    setpoint_max: float
    initial_damage: float = 0.0
    effectiveness: float = 1.0
    share: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ConfigError(f"a channel's name must be a text; got {self.name!r:.40}")
        label = f"channel {self.name!r}"
        if not callable(self.run):
            raise ConfigError(f"{label}: run must be callable as run(phase, demand, reference)")
        if not isinstance(self.phm, FaultPHM):
            raise ConfigError(f"{label}: phm must be a FaultPHM; got {type(self.phm).__name__}")
        system = getattr(self.run, "system", None)  # a stage_runner's: its plant and PHM
        if system is not None:
            states = tuple(system.plant.state_names)
            if tuple(self.phm.state_names) != states:
                raise ConfigError(
                    f"{label}: the PHM's states ({', '.join(self.phm.state_names)}) are not its "
                    f"plant's, in its order ({', '.join(states)}): it would read the wrong columns"
                )
        _positive(f"{label}: effectiveness", self.effectiveness)
        _positive(f"{label}: setpoint_max", self.setpoint_max)
        d = self.initial_damage
        if not (finite_real(d) and 0.0 <= float(d) < 1.0):
            raise ConfigError(f"{label}: initial_damage must lie in [0, 1); got {d!r:.40}")
        if self.share is not None and not (finite_real(self.share) and float(self.share) > 0):
            raise ConfigError(
                f"{label}: share must be a finite number > 0 (a channel the tiers may use "
                f"carries some of the command; leave an idle one out); got {self.share!r:.40}"
            )


@dataclass(frozen=True)
class MissionPhase:
    """One phase of the mission and the command it repeats (at scale 1).

    Attributes
    ----------
    phase : Phase
        Its name, fraction of the mission, priority and smallest scale.
    reference : Reference
        The command of the phase at scale 1 (the effect the channels produce together).

    Examples
    --------
    >>> from prolong.simulation import Sine
    >>> MissionPhase(Phase(name="cruise", fraction=1.0), Sine(0.3, 0.5)).phase.name
    'cruise'
    """

    phase: Phase
    reference: Reference

    def __post_init__(self) -> None:
        if not isinstance(self.phase, Phase):
            raise ConfigError(
                f"MissionPhase.phase must be a Phase; got {type(self.phase).__name__}"
            )
        ref = self.reference
        if not (callable(ref) and hasattr(ref, "max_frequency_hz")):
            raise ConfigError(
                f"phase {self.phase.name!r}: reference must be a prolong.simulation Reference "
                f"(Sine, Ramp, ...); got {type(ref).__name__}"
            )


@dataclass(frozen=True)
class Decision:
    """A decision of one tier: time on the run's clock [s], tier, action, reason."""

    t: float
    tier: str
    action: str
    reason: str


@dataclass(frozen=True)
class ChannelResult:
    """One channel over the whole mission with the final allocation."""

    name: str
    share: float
    effectiveness: float
    initial_damage: float
    t_rul_lb_h: float
    t_rul_ub_h: float
    mission_met: bool
    rho_final: tuple[float, ...]  # per phase


@dataclass(frozen=True)
class Stage:
    """One stage of the run: from ``t_start`` [s] on, these shares and phase scales."""

    t_start: float
    tier: str
    shares: tuple[float, ...]
    scales: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class TiersOutcome:
    """The level reached, each channel's and phase's figures, the decisions and stages,
    and the final stage's runs (``runs[i][p]``: channel ``i`` in phase ``p``).

    Attributes
    ----------
    level : str
        One of :data:`LEVELS`.
    mission_met : bool
        Every channel's simulated t_RUL(lb) covers the mission.
    t_mission_h, infeasible_by_h : float
        The mission and the weakest channel's simulated shortfall (0 when met) [h].
    channels : tuple of ChannelResult
        Each channel's final share, effectiveness, damage, lives and final ρ per phase.
    phases : tuple of MissionPhase
    scales : tuple of float
        Each phase's final demand scale.
    decisions : tuple of Decision
        Every decision, with its time [s], tier, action and reason.
    stages : tuple of Stage
        Each stage's start [s], tier, shares and scales.
    runs : tuple of tuple
        The final stage's runs (``StageRun``).
    constraint_violation : float
        The largest limit violation of the final stage's runs.
    effect_error_max, effect_setpoint_error_max : float
        The largest error of the commanded effect from the references, and from the
        set-points applied, over the final stage (set-point unit).
    warnings : tuple of str

    Examples
    --------
    See ``docs/api.md``: ``run_tiers(...)`` returns one; ``docs/hierarchy.md`` explains the
    JSON of :meth:`to_json`.
    """

    level: str
    mission_met: bool
    t_mission_h: float
    infeasible_by_h: float
    channels: tuple[ChannelResult, ...]
    phases: tuple[MissionPhase, ...]
    scales: tuple[float, ...]
    decisions: tuple[Decision, ...]
    stages: tuple[Stage, ...]
    runs: tuple[tuple[Any, ...], ...]
    constraint_violation: float
    effect_error_max: float
    effect_setpoint_error_max: float
    warnings: tuple[str, ...] = field(default_factory=tuple)

    def to_json(self) -> dict[str, Any]:
        """The figures as JSON-ready keys (every plant the same)."""
        from dataclasses import asdict

        from prolong._version import SCHEMA_VERSION

        return {
            "schema_version": SCHEMA_VERSION,
            "level": self.level,
            "mission_met": self.mission_met,
            "t_mission_h": self.t_mission_h,
            "infeasible_by_h": self.infeasible_by_h,
            "channels": [
                {k: v for k, v in asdict(c).items() if k != "rho_final"}
                | {"rho_final": list(c.rho_final)}
                for c in self.channels
            ],
            "phases": [
                {
                    "name": p.phase.name,
                    "priority": p.phase.priority,
                    "fraction": p.phase.fraction,
                    "min_scale": p.phase.min_scale,
                    "scale": float(a),
                }
                for p, a in zip(self.phases, self.scales, strict=True)
            ],
            "decisions": [asdict(d) for d in self.decisions],
            "stages": [
                asdict(st) | {"shares": list(st.shares), "scales": list(st.scales)}
                for st in self.stages
            ],
            "constraint_violation": self.constraint_violation,
            "effect_error_max": self.effect_error_max,
            "effect_setpoint_error_max": self.effect_setpoint_error_max,
            "warnings": list(self.warnings),
        }


def _positive(label: str, value: Any) -> float:
    if not (finite_real(value) and float(value) > 0.0):
        raise ConfigError(f"{label} must be a finite number > 0; got {value!r:.40}")
    return float(value)


def _normalized(values: np.ndarray, what: str) -> np.ndarray:
    """``values / sum`` unless they already sum to 1 (then untouched, to the last bit)."""
    total = float(values.sum())
    if not (math.isfinite(total) and total > 0.0):
        raise ConfigError(f"the channels' {what} must have a finite sum > 0; got {total!r}")
    return values if abs(total - 1.0) <= 1e-12 else values / total


def _checked(channels: Any, phases: Any) -> tuple[tuple[Channel, ...], tuple[MissionPhase, ...]]:
    """The channels with their effectiveness and shares normalized; the phases checked."""
    try:
        chans, phs = tuple(channels), tuple(phases)
    except TypeError:
        raise ConfigError(
            "channels and phases must be sequences (lists of Channel, MissionPhase)"
        ) from None
    if not chans or not all(isinstance(c, Channel) for c in chans):
        raise ConfigError("the tiers need one or more Channel objects")
    if not phs or not all(isinstance(p, MissionPhase) for p in phs):
        raise ConfigError("the tiers need one or more MissionPhase objects")
    if len({c.name for c in chans}) != len(chans):
        raise ConfigError("two channels have the same name")
    check_phases([p.phase for p in phs])
    given = [c.share is not None for c in chans]
    if any(given) and not all(given):
        raise ConfigError("give every channel a share, or none (its effectiveness then)")
    e = _normalized(np.array([float(c.effectiveness) for c in chans]), "effectiveness")
    shares = np.array([float(c.share or 0.0) for c in chans]) if all(given) else e
    if all(given) and not abs(float(shares.sum()) - 1.0) <= 1e-9:
        raise ConfigError(f"the channels' shares must sum to 1; they sum to {shares.sum():.6g}")
    shares = _normalized(shares, "shares")
    out = tuple(
        dataclasses.replace(c, effectiveness=float(ei), share=float(si))
        for c, ei, si in zip(chans, e, shares, strict=True)
    )
    return out, phs


class _Runner:
    """The stages of :func:`run_tiers`: simulate an allocation, forecast from it."""

    def __init__(
        self,
        channels: Sequence[Channel],
        phases: Sequence[MissionPhase],
        t_mission_h: float,
        stage_s: float,
    ) -> None:
        self.channels, self.phases = _checked(channels, phases)
        self.T = _positive("t_mission_h", t_mission_h)
        self.duration = _positive("stage_s", stage_s)
        for c in self.channels:  # a stage_runner's own numbers must be the tiers'
            given = getattr(c.run, "settings", None)
            if not isinstance(given, Mapping):
                continue
            for key, want in (
                ("initial_damage", c.initial_damage),
                ("t_mission_h", self.T),
                ("duration_s", self.duration),
            ):
                if key in given and float(given[key]) != float(want):
                    what = "the channel's" if key == "initial_damage" else "the tiers'"
                    raise ConfigError(
                        f"channel {c.name!r}: its run has {key} = {given[key]!r}, {what} is "
                        f"{want!r} (stage_s is the runs' duration_s): give the same number"
                    )
        self.fractions = [p.phase.fraction for p in self.phases]
        self.e = np.array([c.effectiveness for c in self.channels])
        self.nominal = np.array([float(c.share or 0.0) for c in self.channels])
        # each channel's own Table 7.1 set-point limit and PHM (its plant, fault, ambient)
        self.u_max = np.array([float(c.setpoint_max) for c in self.channels])
        self.phm: list[FaultPHM] = [c.phm for c in self.channels]
        # each phase's command at scale 1, and its peak over a stage
        self.refs = [p.reference for p in self.phases]
        t = np.linspace(0.0, self.duration, 20_001)
        self.peak = [float(np.max(np.abs(ref(t)))) for ref in self.refs]
        lim = self.limit_shares(np.ones(len(self.phases)))
        if lim.sum() < 1.0 - 1e-12:
            worst = self.phases[int(np.argmax(self.peak))].phase.name
            raise LimitsCannotCarry(
                "the channels' set-point limits cannot carry the command of phase "
                f"{worst!r} together (their largest shares sum to {lim.sum():.3g} < 1)"
            )
        self.start_note = ""
        if np.any(self.nominal > lim * (1.0 + 1e-12)):  # the nominal split, within the limits
            self.nominal = project_shares(self.nominal, np.minimum(lim, 1.0))
            self.start_note = (
                "the nominal split puts a channel beyond its set-point limit; it starts from "
                + ", ".join(
                    f"{c.name} {x:.3f}" for c, x in zip(self.channels, self.nominal, strict=True)
                )
            )

    def run_one(self, i: int, k: int, demand: float) -> Any:
        """Channel ``i`` in phase ``k`` following the phase's command times ``demand``."""
        c, p = self.channels[i], self.phases[k]
        out = c.run(k, demand, scaled(p.reference, demand))
        missing = [a for a in _RUN_FIELDS if not hasattr(out, a)]
        if missing:
            raise ConfigError(
                f"channel {c.name!r}: its run returned a {type(out).__name__}, not a "
                f"stage's run (no {', '.join(missing)}; a Reconfiguration is one)"
            )
        return out

    def lives(self, runs: list[list[Any]], loop: str) -> list[tuple[float, float]]:
        return [
            mission_life(
                self.phm[i],
                [r.duty_window(loop) for r in runs[i]],
                self.fractions,
                [1.0] * len(runs[i]),
                c.initial_damage,
            )
            for i, c in enumerate(self.channels)
        ]

    def limit_shares(self, scales: np.ndarray) -> np.ndarray:
        """The largest share each channel's set-point limit allows in every phase."""
        peak = max(a * pk for a, pk in zip(scales, self.peak, strict=True))
        return np.full(self.e.size, np.inf) if peak == 0 else self.e * self.u_max / peak

    def widest(self) -> np.ndarray:
        """The largest share any plan may give each channel: its set-point limit at every
        phase's smallest scale (at most 1)."""
        lowest = np.array([p.phase.min_scale for p in self.phases])
        return np.minimum(self.limit_shares(lowest), 1.0)

    def allocate(self, lives: SimulatedLives, sigma: np.ndarray) -> Allocation:
        """The redistribution at phase scales ``sigma`` on the simulated lives, aiming
        :data:`PLAN_MARGIN` above the mission (the simulation then judges against it)."""
        return allocate(
            lives.life(sigma),
            self.nominal,
            self.limit_shares(sigma),
            self.T * (1.0 + PLAN_MARGIN),
        )

    def less_change(self, a: Plan, b: Plan) -> bool:
        """Plan ``a`` changes the mission less than ``b``: the highest-priority phases'
        demand kept first (each priority's fraction-weighted log scale), then the shares
        nearer the nominal split."""
        return self._change(a) < self._change(b)

    def _change(self, p: Plan) -> tuple[float, ...]:
        kept = []
        for prio in sorted({q.phase.priority for q in self.phases}):
            kept.append(
                -sum(
                    q.phase.fraction * math.log(float(a))
                    for q, a in zip(self.phases, p.scales, strict=True)
                    if q.phase.priority == prio
                )
            )
        return (*(round(k, 9) for k in kept), float(np.linalg.norm(p.shares - self.nominal)))


def run_tiers(
    channels: Sequence[Channel],
    phases: Sequence[MissionPhase],
    *,
    t_mission_h: float,
    stage_s: float,
) -> TiersOutcome:
    """The escalating supervisor of §4.2 over ``channels`` and ``phases`` (see the module).

    Parameters
    ----------
    channels : sequence of Channel
        The actuators of one effect, each simulating itself.
    phases : sequence of MissionPhase
        The mission's phases (their fractions sum to 1) and their commands.
    t_mission_h : float
        The mission every channel's t_RUL(lb) must cover [h].
    stage_s : float
        The length of one stage [s] (every channel and phase runs this long per stage).

    Returns
    -------
    TiersOutcome
        The level reached (:data:`LEVELS`), every decision with its time and reason, the
        stages, the channels' simulated lives and the final stage's runs.

    Raises
    ------
    ConfigError
        Channels or phases that are not ones, names twice, shares or fractions that do not
        sum to 1, set-point limits that cannot carry a phase's command together.

    Examples
    --------
    See ``docs/api.md``: two DC motors sharing one command.
    """
    run = _Runner(channels, phases, t_mission_h, stage_s)
    chans, T, D = run.channels, run.T, run.duration
    store = SimulatedLives(chans, run.phases, run.widest(), run.run_one)
    decisions: list[Decision] = []
    shares, scales = run.nominal.copy(), np.ones(len(run.phases))
    runs, lives = store.simulate(Plan(shares, scales))
    stages = [Stage(0.0, "reconfiguration", tuple(shares), tuple(scales))]
    if run.start_note:
        decisions.append(Decision(0.0, "redistribution", "shares", run.start_note))
    _log_low_level(runs, chans, run.phases, decisions, 0.0)
    nominal = run.lives(runs, "nominal")
    level = "none" if all(lb >= T for lb, _ in nominal) else "reconfiguration"
    short = [c.name for c, (lb, _) in zip(chans, lives, strict=True) if lb < T]
    if short:
        decisions.append(
            Decision(
                D,
                "reconfiguration",
                "exhausted",
                _short_text(chans, lives, T, "low-level reconfiguration leaves"),
            )
        )
        found = _redistribute(run, store, decisions, stages)
        level = "redistribution"
        if not found.met:
            found = _adapt(run, store, decisions, stages)
            level = "mission_adaptation" if found.met else "infeasible"
        shares, scales = np.asarray(found.plan.shares), np.asarray(found.plan.scales)
        runs, lives = found.runs, found.lives
    met = all(lb >= T for lb, _ in lives)
    results = tuple(
        ChannelResult(
            c.name,
            float(shares[i]),
            c.effectiveness,
            c.initial_damage,
            lb,
            ub,
            lb >= T,
            tuple(r.metrics.rho_final for r in runs[i]),
        )
        for i, (c, (lb, ub)) in enumerate(zip(chans, lives, strict=True))
    )
    errors = _effect_error(runs, chans, scales, run)
    return TiersOutcome(
        level=level if met or level == "infeasible" else "infeasible",
        mission_met=met,
        t_mission_h=T,
        infeasible_by_h=0.0 if met else T - min(lb for lb, _ in lives),  # simulated
        channels=results,
        phases=run.phases,
        scales=tuple(float(a) for a in scales),
        decisions=tuple(sorted(decisions, key=lambda d: d.t)),
        stages=tuple(stages),
        runs=tuple(tuple(row) for row in runs),
        constraint_violation=max(r.constraints.violation for row in runs for r in row),
        effect_error_max=errors[0],
        effect_setpoint_error_max=errors[1],
        warnings=tuple(_final_warnings(runs, chans, run.phases)),
    )


# a single run's verdicts on its own phase: the mission is judged over all phases here
_PHASE_VERDICTS = ("the mission is missed with the supervisor", "at t = ")


def _final_warnings(
    runs: Any, chans: Sequence[Channel], phases: Sequence[MissionPhase]
) -> list[str]:
    """The final stage's warnings, each said once per channel (and phase), without the
    single runs' verdicts on a mission that a phase alone does not decide."""
    out: list[str] = []
    for i, c in enumerate(chans):
        for k, p in enumerate(phases):
            where = c.name if len(phases) == 1 else f"{c.name}, {p.phase.name}"
            for w in runs[i][k].warnings:
                if not w.startswith(_PHASE_VERDICTS) and f"[{where}] {w}" not in out:
                    out.append(f"[{where}] {w}")
    return out


def _short_text(
    chans: Sequence[Channel], lives: Sequence[tuple[float, float]], T: float, what: str
) -> str:
    parts = [f"{c.name} {lb:,.0f} h" for c, (lb, _) in zip(chans, lives, strict=True) if lb < T]
    return f"{what} t_RUL(lb) < t_mission = {T:,.0f} h for " + ", ".join(parts)


def _log_low_level(
    runs: list[list[Any]],
    chans: Sequence[Channel],
    phases: Sequence[MissionPhase],
    out: list[Decision],
    t0: float,
) -> None:
    for i, c in enumerate(chans):
        for k, p in enumerate(phases):
            for d in runs[i][k].supervisor_decisions:
                where = c.name if len(phases) == 1 else f"{c.name}, phase {p.phase.name}"
                out.append(Decision(t0 + d.t, d.tier, d.action, f"{where}: {d.reason}"))


def _adopt(
    run: _Runner,
    tier: str,
    found: Search,
    decisions: list[Decision],
    stages: list[Stage],
) -> float:
    """The plan a tier found becomes the next stage: its start [s] on the run's clock, with
    the low-level supervisors' decisions of its runs logged from there."""
    t = len(stages) * run.duration
    stages.append(Stage(t, tier, tuple(found.plan.shares), tuple(found.plan.scales)))
    _log_low_level(found.runs, run.channels, run.phases, decisions, t)
    return t


def _searched(found: Search) -> str:
    how = "bisected on simulated lives" if found.bisected else f"{found.rounds} round(s)"
    runs = "no new channel runs" if found.simulations == 0 else f"{found.simulations} channel runs"
    return f"{runs}, {how}"


def _lives_text(chans: Sequence[Channel], lives: Sequence[tuple[float, float]]) -> str:
    return ", ".join(f"{c.name} {lb:,.0f}" for c, (lb, _) in zip(chans, lives, strict=True))


def _shares_text(chans: Sequence[Channel], shares: np.ndarray) -> str:
    return ", ".join(f"{c.name} {x:.3f}" for c, x in zip(chans, shares, strict=True))


def _probe(capacity: np.ndarray, nominal: np.ndarray, limits: np.ndarray) -> np.ndarray | None:
    """When no split meets on the forecast: the channels short of their nominal share at
    the largest share their forecast lets meet the mission, the rest of the command on the
    others in their nominal ratio (within their limits). A forecast from runs at lower
    shares cannot see a supervisor that engages once a channel's share rises (the life it
    buys makes the channel meet after all); simulating this split lets it show. None when
    the split cannot carry the command."""
    short = capacity < nominal
    if not np.any(short) or np.all(short) or np.any(capacity[short] <= 0):
        return None
    out = np.where(short, capacity, 0.0)
    rest = 1.0 - float(out.sum())
    donors = ~short
    out[donors] = rest * nominal[donors] / float(nominal[donors].sum())
    if np.any(out > limits * (1 + 1e-12)):
        return None
    return out / out.sum()


def _redistribute(
    run: _Runner, store: SimulatedLives, decisions: list[Decision], stages: list[Stage]
) -> Search:
    """Tier 2: the shares nearest the nominal split that meet the mission on simulated
    lives (:func:`~prolong.supervision.search.refine` over :func:`allocate`)."""
    T, t = run.T, len(stages) * run.duration
    scales = np.ones(len(run.phases))
    probed = False

    def propose(lives: SimulatedLives) -> Plan:
        nonlocal probed
        alloc = run.allocate(lives, scales)
        if not alloc.feasible and not probed:
            probed = True
            probe = _probe(alloc.capacity, run.nominal, run.limit_shares(scales))
            if probe is not None:
                return Plan(probe, scales, True)
        return Plan(alloc.shares, scales, alloc.feasible)

    found = refine(store, propose, T, run.less_change)
    if not found.met:
        margin = min(lb for lb, _ in found.lives) / T - 1.0
        decisions.append(
            Decision(
                t,
                "redistribution",
                "exhausted",
                f"no shares give every channel t_RUL(lb) >= {T:,.0f} h within the set-point "
                f"limits: the best, {_shares_text(run.channels, found.plan.shares)}, leave "
                f"t_RUL(lb) {_lives_text(run.channels, found.lives)} h (smallest margin "
                f"{margin:+.1%}; {_searched(found)}); the next tier is needed",
            )
        )
        return found
    _adopt(run, "redistribution", found, decisions, stages)
    decisions.append(
        Decision(
            t,
            "redistribution",
            "shares",
            f"new shares {_shares_text(run.channels, found.plan.shares)} (simulated t_RUL(lb) "
            f"{_lives_text(run.channels, found.lives)} h; {_searched(found)})",
        )
    )
    return found


def _adapt(
    run: _Runner, store: SimulatedLives, decisions: list[Decision], stages: list[Stage]
) -> Search:
    """Tier 3: the largest scales of the lowest-priority phases (with the redistribution
    under each) that meet the mission on simulated lives."""
    T, phases = run.T, [p.phase for p in run.phases]
    t = len(stages) * run.duration

    def propose(lives: SimulatedLives) -> Plan:
        plan = adapt_mission(
            phases, functools.partial(run.allocate, lives), T * (1.0 + PLAN_MARGIN)
        )
        return Plan(plan.allocation.shares, plan.scales, plan.feasible)

    found = refine(store, propose, T, run.less_change)
    _adopt(run, "mission_adaptation", found, decisions, stages)
    scales = ", ".join(f"{p.name} {a:.3f}" for p, a in zip(phases, found.plan.scales, strict=True))
    if found.met:
        decisions.append(
            Decision(
                t,
                "mission_adaptation",
                "scales",
                f"phase scales {scales}; shares {_shares_text(run.channels, found.plan.shares)} "
                f"(simulated t_RUL(lb) {_lives_text(run.channels, found.lives)} h; "
                f"{_searched(found)})",
            )
        )
    else:
        short = T - min(lb for lb, _ in found.lives)
        decisions.append(
            Decision(
                t,
                "mission_adaptation",
                "infeasible",
                f"even at every phase's min_scale ({scales}) the weakest channel's simulated "
                f"t_RUL(lb) falls {short:,.0f} h short of {T:,.0f} h ({_searched(found)})",
            )
        )
    return found


def _effect_error(
    runs: Any, chans: Sequence[Channel], scales: np.ndarray, run: _Runner
) -> tuple[float, float]:
    """Over the final stage's grids: the largest |Σ e_i r_i - σ_p r_p| where no channel's
    reference saturates (the allocation preserves the commanded effect: ~0), and the
    largest |Σ e_i u_i - σ_p r_p| of the set-points applied (the low-level adjustments and
    any saturation included: what the channels actually command together)."""
    alloc = applied = 0.0
    for k, ref1 in enumerate(run.refs):
        ref = scaled(ref1, float(scales[k]))
        t = runs[0][k].reconfigured.t
        total, commanded = np.zeros_like(t), np.zeros_like(t)
        free = np.ones(t.shape, dtype=bool)
        for i, c in enumerate(chans):
            res = runs[i][k].reconfigured
            total += c.effectiveness * np.clip(res.r, -run.u_max[i], run.u_max[i])
            commanded += c.effectiveness * res.u
            free &= np.abs(res.r) < run.u_max[i]
        want = ref(t)
        if free.any():
            alloc = max(alloc, float(np.max(np.abs(total - want)[free])))
        applied = max(applied, float(np.max(np.abs(commanded - want))))
    return alloc, applied
