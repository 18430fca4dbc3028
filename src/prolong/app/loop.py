"""One closed loop's scenario: the validated configuration on its built system and fault
modes (:class:`Scenario`), read from nested tables (:func:`read_loop`), and a loop derived
from it with some keys changed (:func:`derive`: a channel of the tiers in a phase).

:mod:`prolong.app.scenario` reads a whole file on top of it (the channels and phases too);
the keys and their checks are described there.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from prolong.app import config as cfg
from prolong.app.config import (
    DEFAULT_WINDOW_S,
    PlantConfig,
    ScenarioConfig,
    describe,
    read_load,
    read_section,
    read_value,
    window_samples,
)
from prolong.app.schema import Key, Table, shown, unknown_key, where
from prolong.errors import ConfigError
from prolong.prognostics.faults import FaultModel
from prolong.systems.roles import System

if TYPE_CHECKING:
    from prolong.app.systems import SystemSpec

__all__ = [
    "DEFAULT_WINDOW_S",
    "PLANT_COMMON",
    "SCHEMA",
    "Scenario",
    "derive",
    "read_loop",
    "window_samples",
]

Spec = Key | Table

# The sections every plant has, described from their models (prolong.app.config): the
# generated reference and the bad-input corpus read them. ``[load]`` has one key per
# disturbance of the plant.
SCHEMA: dict[str, dict[str, Spec]] = {
    "reference": describe(cfg.ReferenceConfig),
    "load": {},
    **{name: describe(model) for name, model in cfg.SECTIONS.items() if name != "reference"},
}
PLANT_COMMON: dict[str, Spec] = describe(cfg.PlantConfig)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario on a built system.

    ``config`` holds every section typed (:class:`~prolong.app.config.ScenarioConfig`), in
    the plant's units, the defaults filled in; ``system`` is the plant with its roles,
    ``faults`` the fault modes; ``given`` is what the file said, in its own vocabulary, for
    the manifest.
    """

    config: ScenarioConfig
    system: System
    faults: tuple[FaultModel, ...]
    source: str = "<default>"
    base_dir: Path = field(default_factory=Path.cwd)
    given: Mapping[str, Any] = field(default_factory=dict)
    hierarchy: Any = None  # prolong.app.hierarchy.Hierarchy: channels and mission phases

    @property
    def model(self) -> str:
        """``[plant] model``."""
        return self.config.plant.model

    @property
    def hold(self) -> str:
        """``[mpc] hold``; by default ``foh`` on the continuous plant, ``zoh`` on the discrete."""
        return self.config.hold

    @property
    def driver(self) -> str:
        """The state driving the first fault mode (the cost state of η)."""
        return self.faults[0].driver

    def as_dict(self) -> dict[str, Any]:
        """What the scenario file said, the effective plant mode and hold filled in: a
        plain dict that loads back as the same scenario."""
        out = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in self.given.items()}
        plant = dict(out.get("plant", {}))
        plant.setdefault("model", self.model)
        plant.setdefault("mode", self.config.plant.mode)
        out["plant"] = plant
        mpc = dict(out.get("mpc", {}))
        mpc["hold"] = self.hold
        out["mpc"] = mpc
        return out


_RENAMED = {"missions": "population"}  # old section name -> new


def _check_sections(data: Mapping[str, Any]) -> None:
    known = [*SCHEMA, "plant", "fault", "channels"]
    for section in data:
        if section in _RENAMED:
            raise ConfigError(
                f"scenario section [{section}] is now [{_RENAMED[section]}] (the drawn "
                "population of prolong mission; a mission is one actuator's duty): rename it"
            )
        if section not in known:
            raise ConfigError(
                f"scenario has an unknown section [{shown(section, 60)[1:-1]}]; known: "
                f"{', '.join(known)}"
            )
        value = data[section]
        if section in ("fault", "channels") and isinstance(value, list):
            continue
        if not isinstance(value, Mapping):
            raise ConfigError(f"scenario key {section} = {shown(value)}: expected a [section]")


def read_loop(
    data: Mapping[str, Any], *, source: str = "<dict>", base_dir: Path | None = None
) -> Scenario:
    """Validate a scenario given as nested mappings (as read from TOML) and build its plant
    and fault modes: the single loop, without its channels and phases (which
    :func:`prolong.app.scenario.parse_scenario` reads on top of it).

    Raises
    ------
    ConfigError
        Naming the key and its value, for anything that is not a valid scenario.
    """
    from prolong.app.faults import build_faults

    if not isinstance(data, Mapping):
        raise ConfigError("a scenario is a table of [sections]")
    _check_sections(data)
    base = base_dir or Path.cwd()
    spec, plant, system = _read_plant(data.get("plant", {}), base)
    names = _signals(system)

    raw = {name: dict(data.get(name, {})) for name in SCHEMA}
    for alias in spec.aliases:
        alias.apply(raw)
    sections: dict[str, Any] = {}
    for name, section_model in cfg.SECTIONS.items():
        try:
            sections[name] = read_section(
                name,
                spec.sections.get(name, section_model),
                _with_defaults(name, raw[name], spec.defaults),
                context=names,
                known=[a.key for a in spec.aliases if a.section == name],
            )
        except ConfigError as exc:
            raise as_given(exc, spec, data) from None
    load_defaults = {k: v for (sec, k), v in spec.defaults.items() if sec == "load"}
    load = read_load(
        raw["load"],
        system.plant.disturbance_names,
        load_defaults,
        [a.key for a in spec.aliases if a.section == "load"],
    )
    try:
        config = ScenarioConfig.of(names, plant=plant, load=load, **sections)
    except ConfigError as exc:
        raise as_given(exc, spec, data) from None
    faults = build_faults(
        data.get("fault"), config, system, spec, base, frozenset(data.get("prognostics", {}))
    )
    _below_the_zones(config.prognostics.initial_damage, faults)
    return Scenario(
        config=config,
        system=system,
        faults=faults,
        source=source,
        base_dir=base,
        given={k: v for k, v in data.items()},
    )


def as_given(exc: ConfigError, spec: SystemSpec, data: Mapping[str, Any]) -> ConfigError:
    """``exc`` about a generic key the file gave under the plant's own name: that name and
    value added (``current_sigma = 7`` is read as ``driver_sigma``)."""
    text = str(exc)
    for a in spec.aliases:
        given = data.get(a.section)
        if not isinstance(given, Mapping) or a.key not in given:
            continue
        target = f"[{'.'.join(a.target[:-1])}] {a.target[-1]}"
        if f"key {target} " in text or f"key {target}:" in text:
            return ConfigError(f"{text} (given as [{a.section}] {a.key} = {shown(given[a.key])})")
    return exc


def _read_plant(given: Mapping[str, Any], base: Path) -> tuple[SystemSpec, PlantConfig, System]:
    """``[plant]`` read and its system built (a stable production loop)."""
    from prolong.app.systems import check_hurwitz, plant_spec

    plant_given = dict(given)
    model = plant_given.setdefault("model", "x38_ema")
    if not isinstance(model, str):
        raise ConfigError(f"{where('plant', 'model', model)}: expected a str")
    spec = plant_spec(model)
    plant = read_section(
        "plant", spec.plant_model, plant_given, unknown_context=f" for model {spec.name!r}"
    )
    system = spec.build(plant, base)
    check_hurwitz(system.plant.A, f"scenario key [plant] model = {spec.name!r}: the plant is")
    return spec, plant, system


def _below_the_zones(damage: float, faults: tuple[FaultModel, ...]) -> None:
    """The damage already consumed lies below every mode's hazard zone (at ``H_lb`` the
    actuator has failed: nothing is left to predict)."""
    for m in faults:
        if damage >= m.zone.lower:
            raise ConfigError(
                f"scenario key [prognostics] initial_damage = {damage:g}: at or beyond the "
                f"hazard zone of fault {m.name!r} (H_lb = {m.zone.lower:g}): the actuator has "
                "failed already"
            )


def _signals(system: System) -> dict[str, tuple[str, ...]]:
    return {"states": system.plant.state_names, "disturbances": system.plant.disturbance_names}


def _merged(base: Mapping[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    """``changes`` over ``base``, a sub-table (``parameters``, ``state_max``) entry by entry."""
    out = dict(base)
    for key, value in changes.items():
        both = isinstance(value, Mapping) and isinstance(out.get(key), Mapping)
        out[key] = {**out[key], **value} if both else value
    return out


def derive(
    s: Scenario,
    *,
    plant: Mapping[str, Any] | None = None,
    ambient_K: float | None = None,
    **sections: Mapping[str, Any],
) -> Scenario:
    """The single-loop scenario ``s`` with some of its keys changed, in the file's own
    vocabulary (the plant's names such as ``u_max_deg`` included), checked as a file's are:
    a channel of the tiers (its plant's parameters, its limits, its damage) in a phase (its
    ``[reference]`` keys).

    Parameters
    ----------
    s : Scenario
        The scenario read from its file.
    plant : mapping, optional
        ``[plant]`` keys merged into the file's (``parameters`` entry by entry); the model,
        mode and grid stay. The system is rebuilt from them.
    ambient_K : float, optional
        The fault modes' ambient temperature [K] (an Arrhenius-thermal mode's, or the
        plant's built-in fault's ``[prognostics] ambient_K``).
    **sections : mapping
        Keys of other sections merged into the configuration (sub-tables entry by entry).

    Returns
    -------
    Scenario
        Its own configuration, system and fault modes; no channels or phases.

    Raises
    ------
    ConfigError
        A key or value the reader would refuse, or a plant whose signals differ from the
        scenario's.
    """
    from prolong.app.faults import with_ambient
    from prolong.app.systems import plant_spec

    if not isinstance(s, Scenario):
        raise ConfigError(f"derive takes a Scenario; got {type(s).__name__}")
    if s.hierarchy is not None:
        raise ConfigError(
            "derive makes one loop of a single-loop scenario; this one has [[channels]] or "
            "[[mission.phases]] (its loops are scenario.hierarchy.loops)"
        )
    for name, table in (("plant", plant), *sections.items()):
        if table is not None and not isinstance(table, Mapping):
            raise ConfigError(f"scenario key {name} = {shown(table)}: expected a table")
    if ambient_K is not None:
        ambient_K = read_value("channels", "ambient_K", cfg.AmbientK, ambient_K)
    spec = plant_spec(s.model)
    system, config = s.system, s.config
    if plant:
        shared = sorted(set(plant) & {"model", "mode", "substeps"})
        if shared:
            raise ConfigError(
                f"{where('plant', shared[0], plant[shared[0]])}: the channels share the "
                "scenario's plant model, mode and grid (a channel may change its parameters)"
            )
        _, plant_cfg, system = _read_plant(_merged(s.given.get("plant", {}), plant), s.base_dir)
        if _signals(system) != dict(config.signals):
            raise ConfigError(
                "scenario key plant: a channel's plant has the scenario's signals; these "
                "change its states or disturbances"
            )
        ours, theirs = s.system.roles, system.roles
        for role in ("tracked", "units", "long_names"):
            if getattr(ours, role) != getattr(theirs, role):
                raise ConfigError(
                    f"scenario key plant {role}: a channel's plant tracks the scenario's state "
                    "with the scenario's names and units (it may change its parameters)"
                )
        fields = {name: getattr(config, name) for name in type(config).model_fields}
        config = ScenarioConfig.of(config.signals, **(fields | {"plant": plant_cfg}))
    builtin = "fault" not in s.given
    if ambient_K is not None and builtin:
        sections = {**sections, "prognostics": {**sections.get("prognostics", {}),
                                                "ambient_K": ambient_K}}  # fmt: skip
    changes: dict[str, Any] = {}
    for name, table in sections.items():
        if name not in SCHEMA:
            raise ConfigError(f"no section [{name}] to change")
        generic = _generic(spec, name, table)
        current = getattr(config, name)
        base = current if name == "load" else current.model_dump()
        changes[name] = {k: v for k, v in _merged(base, generic).items() if k in generic}
    if changes:
        config = config.replace(**changes)
    if builtin:
        faults = spec.builtin_faults(config, system) if spec.builtin_faults else s.faults
    else:
        faults = s.faults if ambient_K is None else with_ambient(s.faults, ambient_K)
    return Scenario(config=config, system=system, faults=faults, source=s.source,
                    base_dir=s.base_dir, given=s.given)  # fmt: skip


def _generic(spec: SystemSpec, section: str, table: Mapping[str, Any]) -> dict[str, Any]:
    """``table``, keys of ``[section]`` in the file's vocabulary, in the generic keys (the
    plant's own names read through its aliases)."""
    if not isinstance(table, Mapping):
        raise ConfigError(f"scenario key {section} = {shown(table)}: expected a table")
    own = [a.key for a in spec.aliases if a.section == section]
    fields = [*spec.sections.get(section, cfg.SECTIONS.get(section, cfg.Section)).model_fields]
    for key, value in table.items():
        if section != "load" and key not in fields and key not in own:
            raise unknown_key(section, key, value, [*fields, *own])
    raw: dict[str, dict[str, Any]] = {name: {} for name in SCHEMA}
    raw[section] = dict(table)
    for alias in spec.aliases:
        if alias.section == section:
            alias.apply(raw)
    return raw[section]


# sub-tables whose defaults stay unless the file names the same entry (the EMA's current limit)
_MERGED = (("constraints", "state_max"),)


def _with_defaults(
    section: str, given: dict[str, Any], defaults: Mapping[tuple[str, str], Any]
) -> dict[str, Any]:
    """``given`` with the plant's defaults of ``section`` for the keys it leaves out (and,
    for the merged sub-tables, the entries)."""
    out = dict(given)
    for (sec, key), d in defaults.items():
        if sec != section:
            continue
        if key not in out:
            out[key] = dict(d) if isinstance(d, Mapping) else d
        elif (sec, key) in _MERGED and isinstance(d, Mapping) and isinstance(out[key], Mapping):
            out[key] = {**d, **out[key]}
    return out
