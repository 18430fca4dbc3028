"""The three tiers of §4.2 on a scenario: ``[[channels]]`` and ``[[mission.phases]]``.

The tiers themselves (the channels' shares and effectiveness, the escalation from
low-level reconfiguration to redistribution to mission adaptation, the decisions and the
stages) are :func:`prolong.supervision.tiers.run_tiers`; this module reads the scenario's
channels and phases (:func:`parse_hierarchy`) and turns them into its ``Channel`` and
``MissionPhase`` objects (:func:`run_hierarchy`), each stage ``[simulation] duration_s``
long.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from prolong.app.config import ChannelTable, PhaseTable, ScenarioConfig, Section, read_section
from prolong.app.loop import Scenario, derive
from prolong.errors import ConfigError
from prolong.simulation.references import Reference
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
    "tiers_of",
]


MAX_LOOPS = 64  # channels x phases: the loops each stage of the tiers simulates


@dataclass(frozen=True)
class ChannelSpec:
    """One actuator: name, life fraction already consumed, ambient temperature override
    [K] (None: the fault's own), effectiveness ``e_i`` and nominal share (both normalized
    to sum 1), and the ``[plant]`` and ``[constraints]`` keys it changes (the file's
    vocabulary)."""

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


@dataclass(frozen=True, eq=False)
class Hierarchy:
    """The channels and the mission phases of a scenario, and the objects they run on,
    built once when the scenario is read.

    Attributes
    ----------
    channels, phases : tuple
        As the file gives them.
    loops : tuple of tuple of Scenario
        ``loops[i][k]``: channel ``i``'s single loop in phase ``k`` (its own plant, limits,
        fault state, and the phase's command at demand 1).
    commands : tuple of Scenario
        Phase ``k``'s command on the scenario's own plant (the reference of the tiers).
    references : tuple of Reference
        Each phase's ``[reference]`` built (before its ``scale``; a table read once).
    config : ScenarioConfig
        The configuration they were built from.
    """

    channels: tuple[ChannelSpec, ...]
    phases: tuple[PhaseSpec, ...]
    loops: tuple[tuple[Scenario, ...], ...]
    commands: tuple[Scenario, ...]
    references: tuple[Reference, ...]
    config: ScenarioConfig


def _read(label: str, section: str, model: type[Section], table: Any) -> Any:
    try:
        return read_section(section, model, table)
    except ConfigError as exc:
        raise ConfigError(f"{label}: {exc}") from None


def _channels(raw: Any, s: Scenario) -> tuple[ChannelSpec, ...]:
    d = s.config.prognostics.initial_damage
    if raw is None:
        return (ChannelSpec("channel", d, None, 1.0, 1.0),)
    if not isinstance(raw, list) or not raw or not all(isinstance(c, Mapping) for c in raw):
        raise ConfigError("scenario key [[channels]]: expected one or more [[channels]] tables")
    if len(raw) > MAX_LOOPS:
        raise ConfigError(
            f"scenario key [[channels]]: {len(raw)} channels; at most {MAX_LOOPS} (each runs "
            "every phase at every stage of the tiers)"
        )
    tables: list[ChannelTable] = []
    for n, c in enumerate(raw, 1):
        name = c.get("name")
        label = f"[[channels]] {name!r}" if isinstance(name, str) else f"[[channels]] {n}"
        tables.append(_read(label, "channels", ChannelTable, c))
    names = [c.name for c in tables]
    for name in names:
        if names.count(name) > 1:
            raise ConfigError(f"scenario key [[channels]] {name!r} name: duplicate name")
    given = [c.share is not None for c in tables]
    if any(given) and not all(given):
        raise ConfigError("scenario key [[channels]] share: give it for every channel or none")
    if all(given):
        total = math.fsum(c.share for c in tables if c.share is not None)
        if abs(total - 1.0) > 1e-9:
            raise ConfigError(
                "scenario key [[channels]] share: the shares must sum to 1; they sum to "
                f"{total:.6g}"
            )
    total_e = math.fsum(c.effectiveness for c in tables)
    return tuple(
        ChannelSpec(
            name=c.name,
            initial_damage=d if c.initial_damage is None else c.initial_damage,
            ambient_K=c.ambient_K,
            effectiveness=c.effectiveness / total_e,
            share=c.effectiveness / total_e if c.share is None else c.share,
            plant=c.plant,
            constraints=c.constraints,
        )
        for c in tables
    )


def _phases(tables: Sequence[PhaseTable] | None) -> tuple[PhaseSpec, ...]:
    if tables is None:
        return (PhaseSpec(Phase(name="mission", fraction=1.0), {}),)
    out = tuple(
        PhaseSpec(
            Phase(name=p.name, fraction=p.fraction, priority=p.priority, min_scale=p.min_scale),
            p.reference,
        )
        for p in tables
    )
    try:
        check_phases([o.phase for o in out])
    except ConfigError as exc:
        raise ConfigError(f"scenario key [[mission.phases]] fraction/name: {exc}") from None
    return out


def _loop(s: Scenario, c: ChannelSpec | None, p: PhaseSpec) -> Scenario:
    """Channel ``c``'s single loop in phase ``p`` (``c`` None: the scenario's own plant)."""
    if c is None:
        return derive(s, reference=p.reference)
    return derive(
        s,
        plant=c.plant,
        ambient_K=c.ambient_K,
        reference=p.reference,
        constraints=c.constraints,
        prognostics={"initial_damage": c.initial_damage},
    )


def parse_hierarchy(data: Mapping[str, Any], s: Scenario) -> Hierarchy:
    """The channels and phases of the scenario ``data`` (already parsed as ``s``), and each
    channel's loop in each phase, built once.

    Raises
    ------
    ConfigError
        A channel or a phase the reader refuses, or a channel in a phase that is not a
        valid loop, naming them and the key.
    """
    channels = _channels(data.get("channels"), s)
    phases = _phases(s.config.mission.phases)
    if len(channels) * len(phases) > MAX_LOOPS:
        raise ConfigError(
            f"scenario keys [[channels]] x [[mission.phases]]: {len(channels)} channels in "
            f"{len(phases)} phases are {len(channels) * len(phases)} loops to simulate at each "
            f"stage of the tiers; at most {MAX_LOOPS}"
        )
    from prolong.app.builder import command_of

    commands, references = [], []
    for p in phases:
        try:
            commands.append(_loop(s, None, p))
            references.append(command_of(commands[-1]))  # a table read here, once
        except ConfigError as exc:
            raise ConfigError(f"[[mission.phases]] {p.phase.name!r}: {exc}") from None
    loops = []
    for c in channels:
        try:
            loops.append(tuple(_loop(s, c, p) for p in phases))
        except ConfigError as exc:
            raise ConfigError(f"[[channels]] {c.name!r}: {exc}") from None
    return Hierarchy(channels, phases, tuple(loops), tuple(commands), tuple(references), s.config)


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

    def plot(self, kind: str = "channels") -> Any:
        """``"channels"`` (each channel's driver over the final stage and its life consumed
        over the mission) or ``"allocation"`` (the shares over the stages, each phase's
        scale against its ``min_scale``); returns the figure."""
        from prolong.plotting.hierarchy import plot_allocation, plot_channels

        draw = {"channels": plot_channels, "allocation": plot_allocation}
        if kind not in draw:
            raise ConfigError(f"plot(kind={kind!r}): one of {', '.join(draw)}")
        return draw[kind](self)

    def to_json(self) -> dict[str, Any]:
        """The JSON object of ``prolong run --json`` for a scenario with channels/phases."""
        from prolong.analysis.reconfiguration import json_safe

        return json_safe(self.tiers.to_json() | {"scenario": self.scenario.as_dict()})


def _channels_of(h: Hierarchy) -> list[Channel]:
    """The tiers' channels: each runs its own loop of each phase at a demand."""
    from prolong.app.builder import build_limits, build_phm, build_reference
    from prolong.app.runner import run_scenario

    out = []
    for i, c in enumerate(h.channels):
        own = h.loops[i][0]  # its plant, fault and limits

        def run(k: int, demand: float, _ref: Any, i: int = i) -> Any:
            loop = h.loops[i][k]
            command = build_reference(loop, demand, command=h.references[k])
            return run_scenario(loop, reference=command)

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


def tiers_of(s: Scenario) -> tuple[list[Channel], list[MissionPhase]]:
    """The tiers' :class:`~prolong.supervision.tiers.Channel` and
    :class:`~prolong.supervision.tiers.MissionPhase` objects of scenario ``s`` (each channel
    runs its own loop of each phase, built when ``s`` was read, at a demand)."""
    from prolong.app.builder import build_reference

    if not isinstance(s, Scenario):
        raise ConfigError(f"tiers_of takes a Scenario; got {type(s).__name__}")
    h = s.hierarchy
    if h is None:
        raise ConfigError("this scenario has no [[channels]] or [[mission.phases]]")
    if h.config != s.config:
        raise ConfigError(
            "the tiers build each channel and phase from what the scenario file says; this "
            "scenario's configuration was changed after it was read: change the file (or the "
            "dict) instead, or run prolong.supervision.run_tiers with Channel objects"
        )
    phases = [
        MissionPhase(p.phase, build_reference(c, command=r))
        for p, c, r in zip(h.phases, h.commands, h.references, strict=True)
    ]
    return _channels_of(h), phases


def run_hierarchy(s: Scenario) -> HierarchyOutcome:
    """The tiers of §4.2 (:func:`~prolong.supervision.tiers.run_tiers`) over the channels
    and phases of ``s``, each stage ``[simulation] duration_s`` long."""
    channels, phases = tiers_of(s)
    try:
        out = run_tiers(
            channels,
            phases,
            t_mission_h=s.config.mission.t_mission_h,
            stage_s=s.config.simulation.duration_s,
        )
    except LimitsCannotCarry as exc:
        raise ConfigError(f"scenario key [[channels]] constraints: {exc}") from None
    return HierarchyOutcome(scenario=s, tiers=out)
