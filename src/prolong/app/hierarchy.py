"""The three tiers of §4.2 on a scenario: ``[[channels]]`` and ``[[mission.phases]]``.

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
   redistribution.allocate`) on a forecast of each channel's mission life as its share
   changes, from its steady windows (:class:`~prolong.supervision.phases.
   ChannelForecast`); the new shares are simulated (the low-level tier keeps running on
   each channel on top) and the simulated lives decide;
3. **mission adaptation** — otherwise the lowest-priority phases' demand is scaled
   (:func:`~prolong.supervision.redistribution.adapt_mission`), simulated likewise; if
   even the smallest scales miss, the level is ``infeasible`` and the shortfall in hours
   is reported.

The tiers run as stages of ``[simulation] duration_s`` each on one clock (stage ``k``
starts at ``k · duration_s``); every decision is logged with its time, tier and reason.
"""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prolong.app.scenario import Scenario, parse_scenario
from prolong.app.schema import shown
from prolong.errors import ConfigError
from prolong.simulation.references import scaled
from prolong.supervision.phases import ChannelForecast, Phase, check_phases, mission_life
from prolong.supervision.redistribution import (
    Allocation,
    adapt_mission,
    allocate,
    project_shares,
)

__all__ = [
    "ChannelSpec",
    "Hierarchy",
    "HierarchyOutcome",
    "PhaseSpec",
    "parse_hierarchy",
    "run_hierarchy",
]

LEVELS = ("none", "reconfiguration", "redistribution", "mission_adaptation", "infeasible")
_CHANNEL_KEYS = (
    "name",
    "initial_damage",
    "ambient_K",
    "effectiveness",
    "share",
    "plant",
    "constraints",
)
_PHASE_KEYS = ("name", "fraction", "priority", "min_scale")
_CONFIRM = 3  # redistributions tried on the simulated windows before the next tier
# grid points of a window the forecasts take (every k-th of the fine grid): the current is
# smooth on it (2 Hz on 5 kHz), and the decision is confirmed on the whole grid anyway
FORECAST_POINTS = 1000
PLAN_MARGIN = 0.002  # the tiers above aim this far above the mission (forecast error ~0.1 %)


@dataclass(frozen=True)
class ChannelSpec:
    """One actuator: name, life fraction already consumed, ambient temperature override
    [K] (None: the fault's own), effectiveness ``e_i`` and nominal share (both normalized
    to sum 1)."""

    name: str
    initial_damage: float
    ambient_K: float | None
    effectiveness: float
    share: float
    plant: Mapping[str, Any] = field(default_factory=dict)  # merged into [plant]
    constraints: Mapping[str, Any] = field(default_factory=dict)  # merged into [constraints]


@dataclass(frozen=True)
class PhaseSpec:
    """One mission phase and the ``[reference]`` keys it sets (the file's vocabulary)."""

    phase: Phase
    reference: Mapping[str, Any]


@dataclass(frozen=True)
class Hierarchy:
    """The channels and the mission phases of a scenario."""

    channels: tuple[ChannelSpec, ...]
    phases: tuple[PhaseSpec, ...]


def _number(
    label: str,
    key: str,
    value: Any,
    *,
    low: float,
    high: float,
    open_low: bool,
    default: float | None = None,
) -> Any:
    """``value`` checked to lie in ``(low, high]`` (``[low, high]``); ``default`` if absent."""
    if value is None:
        return default
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value > low if open_low else value >= low) and value <= high
    if not ok:
        lo = "(" if open_low else "["
        raise ConfigError(
            f"scenario key {label} {key} = {shown(value)}: must lie in {lo}{low:g}, {high:g}]"
        )
    return float(value)


def _named(raw: Any, section: str, known: Any, hint: str) -> list[tuple[str, Mapping[str, Any]]]:
    """The tables of ``[[section]]``, each with its label: a name (unique, short), and
    only keys for which ``known(key)`` holds (``hint`` lists them in the error)."""
    if not isinstance(raw, list) or not raw or not all(isinstance(c, Mapping) for c in raw):
        raise ConfigError(f"scenario key [[{section}]]: expected one or more [[{section}]] tables")
    out: list[tuple[str, Mapping[str, Any]]] = []
    names: set[str] = set()
    for n, c in enumerate(raw, 1):
        name = c.get("name")
        if not isinstance(name, str) or not name or len(name) > 60:
            raise ConfigError(
                f"scenario key [[{section}]] {n} name = {shown(name)}: required, a short text"
            )
        label = f"[[{section}]] {name!r}"
        if name in names:
            raise ConfigError(f"scenario key {label} name: duplicate name")
        names.add(name)
        for key in c:
            if not known(key):
                raise ConfigError(f"scenario key {label} {shown(key, 40)[1:-1]}: unknown; {hint}")
        out.append((label, c))
    return out


def _channels(raw: Any, s: Scenario) -> tuple[ChannelSpec, ...]:
    if raw is None:
        d = s.config.prognostics.initial_damage
        return (ChannelSpec("channel", d, None, 1.0, 1.0),)
    out: list[tuple[str, float, float | None, float, float | None, dict[str, Any], dict[str, Any]]]
    out = []
    known = "known: " + ", ".join(_CHANNEL_KEYS)
    for label, c in _named(raw, "channels", _CHANNEL_KEYS.__contains__, known):
        name: str = c["name"]
        dmg = _number(
            label,
            "initial_damage",
            c.get("initial_damage"),
            low=0.0,
            high=1e3,
            open_low=False,
            default=s.config.prognostics.initial_damage,
        )
        amb = _number(label, "ambient_K", c.get("ambient_K"), low=100.0, high=1000.0, open_low=True)
        eff = _number(
            label,
            "effectiveness",
            c.get("effectiveness"),
            low=0.0,
            high=1e6,
            open_low=True,
            default=1.0,
        )
        share = _number(label, "share", c.get("share"), low=0.0, high=1.0, open_low=True)
        tables: list[dict[str, Any]] = []
        for key in ("plant", "constraints"):
            t = c.get(key, {})
            if not isinstance(t, Mapping):
                raise ConfigError(f"scenario key {label} {key} = {shown(t)}: expected a table")
            tables.append(dict(t))
        shared = sorted(set(tables[0]) & {"model", "mode", "substeps"})
        if shared:
            raise ConfigError(
                f"scenario key {label} plant {shared[0]}: the channels share the scenario's "
                "plant model, mode and grid (a channel may change its parameters)"
            )
        out.append((name, dmg, amb, eff, share, tables[0], tables[1]))
    given = [o[4] for o in out]
    if any(g is not None for g in given) and any(g is None for g in given):
        raise ConfigError("scenario key [[channels]] share: give it for every channel or none")
    total_e = sum(o[3] for o in out)
    if given[0] is not None:
        total = math.fsum(g for g in given if g is not None)
        if abs(total - 1.0) > 1e-9:
            raise ConfigError(
                "scenario key [[channels]] share: the shares must sum to 1; they sum to "
                f"{total:.6g}"
            )
    return tuple(
        ChannelSpec(name, dmg, amb, eff / total_e, (eff / total_e) if sh is None else sh, pl, co)
        for name, dmg, amb, eff, sh, pl, co in out
    )


def _phases(raw: Any, data: Mapping[str, Any], s: Scenario) -> tuple[PhaseSpec, ...]:
    if raw is None:
        return (PhaseSpec(Phase(name="mission", fraction=1.0), {}),)
    ref_keys = set(type(s.config.reference).model_fields) | set(data.get("reference", {}))
    from prolong.app.systems import plant_spec

    spec = plant_spec(s.model)
    ref_keys |= {a.key for a in spec.aliases if a.section == "reference"}
    ref_keys |= set(spec.extra_keys.get("reference", {}))
    out = []
    hint = f"a phase has {', '.join(_PHASE_KEYS)} and the [reference] keys"
    for label, p in _named(
        raw, "mission.phases", lambda k: k in _PHASE_KEYS or k in ref_keys, hint
    ):
        name = p["name"]
        if "fraction" not in p:
            raise ConfigError(f"scenario key {label} fraction: required")
        frac = _number(label, "fraction", p["fraction"], low=0.0, high=1.0, open_low=True)
        prio = p.get("priority", 1)
        if not isinstance(prio, int) or isinstance(prio, bool) or not 1 <= prio <= 1000:
            raise ConfigError(
                f"scenario key {label} priority = {shown(prio)}: an integer in [1, 1000]"
            )
        ms = _number(label, "min_scale", p.get("min_scale", 1.0), low=0.0, high=1.0, open_low=True)
        ref = {k: v for k, v in p.items() if k not in _PHASE_KEYS}
        out.append(PhaseSpec(Phase(name=name, fraction=frac, priority=prio, min_scale=ms), ref))
    try:
        check_phases([o.phase for o in out])
    except ConfigError as exc:
        raise ConfigError(f"scenario key [[mission.phases]] fraction/name: {exc}") from None
    for o in out:  # each phase's reference must make a valid scenario
        try:
            parse_scenario(_variant_data(data, o.reference, None, 1.0), base_dir=s.base_dir)
        except ConfigError as exc:
            raise ConfigError(f"[[mission.phases]] {o.phase.name!r}: {exc}") from None
    return tuple(out)


def parse_hierarchy(data: Mapping[str, Any], s: Scenario) -> Hierarchy:
    """The channels and phases of the scenario ``data`` (already parsed as ``s``)."""
    channels = _channels(data.get("channels"), s)
    phases = _phases(s.config.mission.phases, data, s)
    for c in channels:  # each channel's overrides must make a valid scenario
        try:
            parse_scenario(_variant_data(data, {}, c, 1.0), base_dir=s.base_dir)
        except ConfigError as exc:
            raise ConfigError(f"[[channels]] {c.name!r}: {exc}") from None
    return Hierarchy(channels, phases)


def _variant_data(
    data: Mapping[str, Any],
    reference: Mapping[str, Any],
    channel: ChannelSpec | None,
    scale: float,
) -> dict[str, Any]:
    """The single-loop scenario of one channel in one phase at demand ``scale``."""
    d = copy.deepcopy({k: v for k, v in data.items() if k != "channels"})
    mission = dict(d.get("mission", {}))
    mission.pop("phases", None)
    d["mission"] = mission
    ref = {**d.get("reference", {}), **reference}
    ref["scale"] = float(scale) * float(ref.get("scale", 1.0))  # the file's own scale stays
    d["reference"] = ref
    if channel is not None:
        plant = dict(d.get("plant", {}))
        for key, value in channel.plant.items():  # parameters = {...} merge key by key
            both = isinstance(value, Mapping) and isinstance(plant.get(key), Mapping)
            plant[key] = {**plant[key], **value} if both else value
        d["plant"] = plant
        d["constraints"] = {**d.get("constraints", {}), **channel.constraints}
        prog = dict(d.get("prognostics", {}))
        prog["initial_damage"] = channel.initial_damage
        if channel.ambient_K is not None:
            if isinstance(d.get("fault"), list | dict):
                faults = d["fault"] if isinstance(d["fault"], list) else [d["fault"]]
                for f in faults:
                    f["ambient_K"] = channel.ambient_K
            else:
                prog["ambient_K"] = channel.ambient_K
        d["prognostics"] = prog
    return d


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
class HierarchyOutcome:
    """The level reached, each channel's and phase's figures, the decisions and stages,
    and the final stage's runs (``runs[i][p]``, a ScenarioOutcome each)."""

    scenario: Scenario
    level: str
    mission_met: bool
    t_mission_h: float
    infeasible_by_h: float
    channels: tuple[ChannelResult, ...]
    phases: tuple[PhaseSpec, ...]
    scales: tuple[float, ...]
    decisions: tuple[Decision, ...]
    stages: tuple[Stage, ...]
    runs: tuple[tuple[Any, ...], ...]
    constraint_violation: float
    effect_error_max: float
    effect_setpoint_error_max: float
    warnings: tuple[str, ...] = field(default_factory=tuple)

    def to_json(self) -> dict[str, Any]:
        """The JSON object of ``prolong run --json`` for a scenario with channels/phases."""
        from dataclasses import asdict

        from prolong.analysis.reconfiguration import json_safe

        return json_safe(
            {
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
                "scenario": self.scenario.as_dict(),
            }
        )


class _Runner:
    """The stages of :func:`run_hierarchy`: simulate an allocation, forecast from it."""

    def __init__(self, s: Scenario) -> None:
        from prolong.app.runner import build_phm, build_reference

        self.s, self.h = s, s.hierarchy
        self.data = dict(s.given)
        self._variants: dict[tuple[int, int], Scenario] = {}
        self.T = float(s.config.mission.t_mission_h)
        self.fractions = [p.phase.fraction for p in self.h.phases]
        self.e = np.array([c.effectiveness for c in self.h.channels])
        self.nominal = np.array([c.share for c in self.h.channels])
        self.duration = float(s.config.simulation.duration_s)
        # each channel's own Table 7.1 set-point limit and PHM (its plant, fault, ambient)
        own = [self._scenario(c, self.h.phases[0], 1.0) for c in self.h.channels]
        self.u_max = np.array([sc.config.constraints.setpoint_max for sc in own])
        self.phm = [build_phm(sc) for sc in own]
        # each phase's command at scale 1, and its peak over a stage
        self.refs = [build_reference(self._scenario(None, p, 1.0)) for p in self.h.phases]
        t = np.linspace(0.0, self.duration, 20_001)
        self.peak = [float(np.max(np.abs(ref(t)))) for ref in self.refs]
        lim = self.limit_shares(np.ones(len(self.h.phases)))
        if lim.sum() < 1.0 - 1e-12:
            worst = self.h.phases[int(np.argmax(self.peak))].phase.name
            raise ConfigError(
                "scenario key [[channels]] constraints: the channels' set-point limits cannot "
                f"carry the command of phase {worst!r} together (their largest shares sum to "
                f"{lim.sum():.3g} < 1)"
            )
        self.start_note = ""
        if np.any(self.nominal > lim * (1.0 + 1e-12)):  # the nominal split, within the limits
            self.nominal = project_shares(self.nominal, np.minimum(lim, 1.0))
            self.start_note = (
                "the nominal split puts a channel beyond its set-point limit; it starts from "
                + ", ".join(
                    f"{c.name} {x:.3f}" for c, x in zip(self.h.channels, self.nominal, strict=True)
                )
            )

    def _scenario(self, c: ChannelSpec | None, p: PhaseSpec, scale: float) -> Scenario:
        return parse_scenario(
            _variant_data(self.data, p.reference, c, scale),
            source=self.s.source,
            base_dir=self.s.base_dir,
        )

    def _variant(self, i: int, k: int) -> Scenario:
        """Channel i's scenario in phase k, parsed once: a share or a scale changes only the
        demand of its reference (:func:`~prolong.app.runner.build_reference`), not the
        scenario."""
        key = (i, k)
        if key not in self._variants:
            self._variants[key] = self._scenario(self.h.channels[i], self.h.phases[k], 1.0)
        return self._variants[key]

    def simulate(self, shares: np.ndarray, scales: np.ndarray) -> list[list[Any]]:
        from prolong.app.runner import build_reference, run_scenario

        runs = []
        for i, c in enumerate(self.h.channels):
            row = []
            for k in range(len(self.h.phases)):
                s = self._variant(i, k)
                demand = float(shares[i] / c.effectiveness * scales[k])
                row.append(run_scenario(s, reference=build_reference(s, demand)))
            runs.append(row)
        return runs

    def lives(self, runs: list[list[Any]], loop: str) -> list[tuple[float, float]]:
        return [
            mission_life(
                self.phm[i],
                [r.duty_window(loop) for r in runs[i]],
                self.fractions,
                [1.0] * len(runs[i]),
                c.initial_damage,
            )
            for i, c in enumerate(self.h.channels)
        ]

    def limit_shares(self, scales: np.ndarray) -> np.ndarray:
        """The largest share each channel's set-point limit allows in every phase."""
        peak = max(a * pk for a, pk in zip(scales, self.peak, strict=True))
        return np.full(self.e.size, np.inf) if peak == 0 else self.e * self.u_max / peak

    def forecasts(self, runs: list[list[Any]], shares: np.ndarray, scales: np.ndarray) -> Any:
        """``life(σ)(i, s)``: channel i's forecast t_RUL(lb) with share s at phase scales σ,
        from the windows ``runs`` ran at ``shares`` and ``scales``."""
        # the largest demand a forecast is asked for: a channel's largest share (at the
        # smallest phase scales) over the share and scale its windows ran at
        lowest = np.array([p.phase.min_scale for p in self.h.phases])
        widest = np.minimum(self.limit_shares(lowest), 1.0)
        a_max = [
            min(20.0, max(2.0, 1.1 * widest[i] / shares[i] / float(np.min(scales)) + 0.05))
            for i in range(self.e.size)
        ]
        fc = [
            ChannelForecast(
                self.phm[i],
                [r.duty_window(points=FORECAST_POINTS) for r in runs[i]],
                self.fractions,
                c.initial_damage,
                a_max=a_max[i],
            )
            for i, c in enumerate(self.h.channels)
        ]

        def life(sigma: np.ndarray) -> Any:
            def at(i: int, s: float) -> float:
                return fc[i].life(
                    [s / shares[i] * sg / sc for sg, sc in zip(sigma, scales, strict=True)]
                )[0]

            return at

        return life

    def allocate(self, life: Any, sigma: np.ndarray) -> Allocation:
        """The redistribution at phase scales ``sigma``, aiming :data:`PLAN_MARGIN` above
        the mission (the forecast's error; the simulation then judges against the mission)."""
        return allocate(
            life(sigma), self.nominal, self.limit_shares(sigma), self.T * (1.0 + PLAN_MARGIN)
        )


def run_hierarchy(s: Scenario) -> HierarchyOutcome:
    """The escalating supervisor over the channels and phases of ``s`` (see the module)."""
    run = _Runner(s)
    chans, T, D = s.hierarchy.channels, run.T, run.duration
    n_ph = len(s.hierarchy.phases)
    decisions: list[Decision] = []
    shares, scales = run.nominal.copy(), np.ones(n_ph)
    runs = run.simulate(shares, scales)
    stages = [Stage(0.0, "reconfiguration", tuple(shares), tuple(scales))]
    if run.start_note:
        decisions.append(Decision(0.0, "redistribution", "shares", run.start_note))
    _log_low_level(runs, chans, s.hierarchy.phases, decisions, 0.0)
    nominal = run.lives(runs, "nominal")
    lives = run.lives(runs, "reconfigured")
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
        level, shares, runs, lives, t = _redistribute(run, runs, shares, scales, decisions, stages)
        if level != "redistribution":
            level, shares, scales, runs, lives, _forecast_short = _adapt(
                run, runs, shares, scales, decisions, stages, t
            )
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
    warnings = _final_warnings(runs, chans, s.hierarchy.phases)
    return HierarchyOutcome(
        scenario=s,
        level=level if met or level == "infeasible" else "infeasible",
        mission_met=met,
        t_mission_h=T,
        infeasible_by_h=0.0 if met else T - min(lb for lb, _ in lives),  # simulated
        channels=results,
        phases=s.hierarchy.phases,
        scales=tuple(float(a) for a in scales),
        decisions=tuple(sorted(decisions, key=lambda d: d.t)),
        stages=tuple(stages),
        runs=tuple(tuple(row) for row in runs),
        constraint_violation=max(r.constraints.violation for row in runs for r in row),
        effect_error_max=(errors := _effect_error(runs, chans, scales, run))[0],
        effect_setpoint_error_max=errors[1],
        warnings=tuple(warnings),
    )


# a single run's verdicts on its own phase: the mission is judged over all phases here
_PHASE_VERDICTS = ("the mission is missed with the supervisor", "at t = ")


def _final_warnings(
    runs: Any, chans: Sequence[ChannelSpec], phases: Sequence[PhaseSpec]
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
    chans: Sequence[ChannelSpec], lives: Sequence[tuple[float, float]], T: float, what: str
) -> str:
    parts = [f"{c.name} {lb:,.0f} h" for c, (lb, _) in zip(chans, lives, strict=True) if lb < T]
    return f"{what} t_RUL(lb) < t_mission = {T:,.0f} h for " + ", ".join(parts)


def _log_low_level(
    runs: list[list[Any]],
    chans: Sequence[ChannelSpec],
    phases: Sequence[PhaseSpec],
    out: list[Decision],
    t0: float,
) -> None:
    for i, c in enumerate(chans):
        for k, p in enumerate(phases):
            for d in runs[i][k].supervisor_decisions:
                where = c.name if len(phases) == 1 else f"{c.name}, phase {p.phase.name}"
                out.append(Decision(t0 + d.t, d.tier, d.action, f"{where}: {d.reason}"))


def _stage(
    run: _Runner,
    tier: str,
    shares: np.ndarray,
    scales: np.ndarray,
    decisions: list[Decision],
    stages: list[Stage],
    t: float,
) -> tuple[Any, list[tuple[float, float]], float]:
    """Simulate one stage from ``t``: its runs, each channel's simulated lives, its end."""
    stages.append(Stage(t, tier, tuple(shares), tuple(scales)))
    runs = run.simulate(shares, scales)
    _log_low_level(runs, run.h.channels, run.h.phases, decisions, t)
    return runs, run.lives(runs, "reconfigured"), t + run.duration


def _redistribute(
    run: _Runner,
    runs: Any,
    shares: np.ndarray,
    scales: np.ndarray,
    decisions: list[Decision],
    stages: list[Stage],
) -> Any:
    """Tier 2: move the shares on the forecast, simulate, up to :data:`_CONFIRM` times."""
    T, t = run.T, run.duration
    lives = run.lives(runs, "reconfigured")
    for _ in range(_CONFIRM):
        alloc = run.allocate(run.forecasts(runs, shares, scales), scales)
        if not alloc.feasible:
            decisions.append(
                Decision(
                    t,
                    "redistribution",
                    "exhausted",
                    f"no shares give every channel t_RUL(lb) >= {T:,.0f} h within the set-point "
                    f"limits (best smallest margin {alloc.min_margin:+.1%}); the next tier is "
                    "needed",
                )
            )
            return "insufficient", shares, runs, lives, t
        shares = alloc.shares
        decisions.append(
            Decision(
                t,
                "redistribution",
                "shares",
                "new shares "
                + ", ".join(
                    f"{c.name} {s_:.3f}" for c, s_ in zip(run.h.channels, shares, strict=True)
                )
                + " (forecast t_RUL(lb) "
                + ", ".join(f"{v:,.0f}" for v in alloc.t_rul_lb_h)
                + " h)",
            )
        )
        runs, lives, t = _stage(run, "redistribution", shares, scales, decisions, stages, t)
        if all(lb >= T for lb, _ in lives):
            return "redistribution", shares, runs, lives, t
        decisions.append(
            Decision(
                t,
                "redistribution",
                "confirm",
                _short_text(run.h.channels, lives, T, "the simulated shares leave"),
            )
        )
    return "insufficient", shares, runs, lives, t


def _adapt(
    run: _Runner,
    runs: Any,
    shares: np.ndarray,
    scales: np.ndarray,
    decisions: list[Decision],
    stages: list[Stage],
    t: float,
) -> Any:
    """Tier 3: scale the lowest-priority phases (with the redistribution under each)."""
    T, phases = run.T, [p.phase for p in run.h.phases]
    base_shares, base_scales = shares.copy(), scales.copy()
    for _ in range(_CONFIRM):
        life = run.forecasts(runs, base_shares, base_scales)
        plan = adapt_mission(phases, functools.partial(run.allocate, life), T * (1 + PLAN_MARGIN))
        scales, shares = plan.scales, plan.allocation.shares
        if not plan.feasible:
            decisions.append(
                Decision(
                    t,
                    "mission_adaptation",
                    "infeasible",
                    f"even at every phase's min_scale the weakest channel's forecast t_RUL(lb) "
                    f"falls {plan.shortfall_h:,.0f} h short of {T:,.0f} h",
                )
            )
        else:
            decisions.append(
                Decision(
                    t,
                    "mission_adaptation",
                    "scales",
                    "phase scales "
                    + ", ".join(f"{p.name} {a:.3f}" for p, a in zip(phases, scales, strict=True))
                    + "; shares "
                    + ", ".join(
                        f"{c.name} {x:.3f}" for c, x in zip(run.h.channels, shares, strict=True)
                    ),
                )
            )
        runs, lives, t = _stage(run, "mission_adaptation", shares, scales, decisions, stages, t)
        if not plan.feasible:
            return "infeasible", shares, scales, runs, lives, plan.shortfall_h
        if all(lb >= T for lb, _ in lives):
            return "mission_adaptation", shares, scales, runs, lives, 0.0
        decisions.append(
            Decision(
                t,
                "mission_adaptation",
                "confirm",
                _short_text(run.h.channels, lives, T, "the simulated plan leaves"),
            )
        )
        base_shares, base_scales = shares, scales
    return "infeasible", shares, scales, runs, lives, T - min(lb for lb, _ in lives)


def _effect_error(
    runs: Any, chans: Sequence[ChannelSpec], scales: np.ndarray, run: _Runner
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
