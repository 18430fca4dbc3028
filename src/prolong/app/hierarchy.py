"""The three tiers of §4.2 on a scenario: ``[[channels]]`` and ``[[mission.phases]]``.

The tiers themselves (the channels' shares and effectiveness, the escalation from
low-level reconfiguration to redistribution to mission adaptation, the decisions and the
stages) are :func:`prolong.supervision.tiers.run_tiers`; this module reads the scenario's
channels and phases (:func:`parse_hierarchy`) and turns them into its ``Channel`` and
``MissionPhase`` objects (:func:`run_hierarchy`), each stage ``[simulation] duration_s``
long.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from prolong._validation import finite_real
from prolong.app.scenario import Scenario, parse_scenario
from prolong.app.schema import shown
from prolong.errors import ConfigError
from prolong.supervision.phases import Phase, check_phases
from prolong.supervision.tiers import (
    LEVELS,
    Channel,
    LimitsCannotCarry,
    MissionPhase,
    TiersOutcome,
    run_tiers,
)

__all__ = [
    "LEVELS",
    "ChannelSpec",
    "Hierarchy",
    "HierarchyOutcome",
    "PhaseSpec",
    "parse_hierarchy",
    "run_hierarchy",
]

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
    open_high: bool = False,
    default: float | None = None,
) -> Any:
    """``value`` checked to lie in ``(low, high]`` (``[low, high]``, ``open_high``: ``high``
    excluded); ``default`` if absent."""
    if value is None:
        return default
    ok = finite_real(value)
    ok = ok and (value > low if open_low else value >= low)
    ok = ok and (value < high if open_high else value <= high)
    if not ok:
        lo = "(" if open_low else "["
        hi_ = ")" if open_high else "]"
        raise ConfigError(
            f"scenario key {label} {key} = {shown(value)}: must lie in {lo}{low:g}, {high:g}{hi_}"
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
            high=1.0,
            open_low=False,
            open_high=True,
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


@dataclass(frozen=True, eq=False)
class HierarchyOutcome:
    """The tiers' outcome (:class:`~prolong.supervision.tiers.TiersOutcome`) on a scenario:
    its figures, and the scenario they ran. ``runs[i][p]`` are ScenarioOutcomes."""

    scenario: Scenario
    tiers: TiersOutcome

    @property
    def phases(self) -> tuple[PhaseSpec, ...]:
        """The scenario's phases with the [reference] keys each sets."""
        return tuple(self.scenario.hierarchy.phases)

    def __getattr__(self, name: str) -> Any:  # level, channels, decisions, runs, ...
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self.tiers, name)

    def to_json(self) -> dict[str, Any]:
        """The JSON object of ``prolong run --json`` for a scenario with channels/phases."""
        from prolong.analysis.reconfiguration import json_safe

        return json_safe(self.tiers.to_json() | {"scenario": self.scenario.as_dict()})


class _Channels:
    """The scenario's channels as the tiers' :class:`~prolong.supervision.tiers.Channel`
    objects: channel ``i`` in phase ``k`` is the scenario of its overrides and the phase's
    reference keys, parsed once (a share or a scale is only a demand on its reference)."""

    def __init__(self, s: Scenario) -> None:
        self.s, self.h = s, s.hierarchy
        self.data = dict(s.given)
        self._variants: dict[tuple[int, int], Scenario] = {}

    def _scenario(self, c: ChannelSpec | None, p: PhaseSpec, scale: float) -> Scenario:
        return parse_scenario(
            _variant_data(self.data, p.reference, c, scale),
            source=self.s.source,
            base_dir=self.s.base_dir,
        )

    def variant(self, i: int, k: int) -> Scenario:
        """Channel i's scenario in phase k, parsed once."""
        key = (i, k)
        if key not in self._variants:
            self._variants[key] = self._scenario(self.h.channels[i], self.h.phases[k], 1.0)
        return self._variants[key]

    def channels(self) -> list[Channel]:
        from prolong.app.runner import build_limits, build_phm

        out = []
        for i, c in enumerate(self.h.channels):
            own = self.variant(i, 0)  # its plant, fault and limits (parsed once, reused)

            def run(k: int, demand: float, _ref: Any, i: int = i) -> Any:
                from prolong.app.runner import build_reference, run_scenario

                s = self.variant(i, k)
                return run_scenario(s, reference=build_reference(s, demand))

            out.append(
                Channel(
                    name=c.name,
                    run=run,
                    phm=build_phm(own),
                    setpoint_max=build_limits(own).u_max,
                    initial_damage=c.initial_damage,
                    effectiveness=c.effectiveness,
                    share=c.share,
                )
            )
        return out

    def phases(self) -> list[MissionPhase]:
        from prolong.app.runner import build_reference

        return [
            MissionPhase(p.phase, build_reference(self._scenario(None, p, 1.0)))
            for p in self.h.phases
        ]


def run_hierarchy(s: Scenario) -> HierarchyOutcome:
    """The tiers of §4.2 (:func:`~prolong.supervision.tiers.run_tiers`) over the channels
    and phases of ``s``, each stage ``[simulation] duration_s`` long."""
    if s.hierarchy is None:
        raise ConfigError("this scenario has no [[channels]] or [[mission.phases]]")
    if parse_scenario(dict(s.given), source=s.source, base_dir=s.base_dir).config != s.config:
        raise ConfigError(
            "the tiers build each channel and phase from what the scenario file says; this "
            "scenario's configuration was changed after it was read: change the file (or the "
            "dict) instead, or run prolong.supervision.run_tiers with Channel objects"
        )
    built = _Channels(s)
    try:
        out = run_tiers(
            built.channels(),
            built.phases(),
            t_mission_h=s.config.mission.t_mission_h,
            stage_s=s.config.simulation.duration_s,
        )
    except LimitsCannotCarry as exc:
        raise ConfigError(f"scenario key [[channels]] constraints: {exc}") from None
    return HierarchyOutcome(scenario=s, tiers=out)
