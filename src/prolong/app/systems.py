"""The systems a scenario can name in ``[plant] model``, and how each is built.

* ``x38_ema`` (the default): the X-38 rudder EMA of Appendix D with the winding-insulation
  fault of Appendix E; it keeps its scenario keys in degrees, in*lbf and amperes
  (:data:`EMA_ALIASES`), which are read into the generic keys.
* ``statespace``: a plant written in the scenario: ``states``, ``A``, ``B_r``, optional
  ``B_v`` with ``disturbances``, ``tracked``, optional ``units``, ``long_names``,
  ``plausible_range``.
* ``python``: ``factory = "package.module:function"`` (or ``"file.py:function"`` next to
  the scenario) returning a :class:`~prolong.systems.roles.System`, or a
  :class:`~prolong.systems.linear.LinearPlant` / python-control ``StateSpace`` whose roles
  the ``[plant]`` keys give; ``parameters = {...}`` are passed to it as keyword arguments.
* further registered systems (:data:`SYSTEMS`), e.g. ``dc_motor`` and ``ball_screw``.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, create_model

from prolong.app import config as cfg
from prolong.app.config import (
    Count,
    NonNegative,
    Number,
    PlantConfig,
    Positive,
    Prognostics,
    ScenarioConfig,
    Section,
    describe,
    read_value,
)
from prolong.app.schema import (
    Key,
    Spec,
    Table,
    shown,
    typed_matrix,
    typed_names,
    typed_table,
    unknown_key,
    where,
)
from prolong.errors import ConfigError, ProlongError
from prolong.plants import ball_screw, dc_motor, ema_scenario
from prolong.prognostics.faults import FaultModel
from prolong.systems.linear import LinearPlant
from prolong.systems.roles import PlantRoles, System, as_plant

__all__ = ["SYSTEMS", "Alias", "SystemSpec", "load_factory", "plant_spec", "python_system"]


@dataclass(frozen=True)
class Alias:
    """A key of a system's own vocabulary read into a generic key: ``target = scale * value``.

    ``target`` is ``(section, key)`` or ``(section, table, name)`` for an entry of a
    sub-table (``("constraints", "state_max", "i_m")``); ``kind`` is the value's annotated
    type (:data:`~prolong.app.config.Positive`, ...).
    """

    section: str
    key: str
    target: tuple[str, ...]
    kind: Any
    doc: str = ""
    scale: float = 1.0

    @property
    def spec(self) -> Key:
        """The key, described (for the reference and the corpus)."""
        return Key(cfg.toml_kind(self.kind), None, None, self.doc)

    def apply(self, raw: dict[str, dict[str, Any]]) -> None:
        """Check the aliased value (if given) and move it to its target in ``raw`` (the
        sections as given); both given is an error."""
        sec = raw[self.section]
        if self.key not in sec:
            return
        value = read_value(self.section, self.key, self.kind, sec.pop(self.key))
        tsec = raw[self.target[0]]
        holder = tsec if len(self.target) == 2 else tsec.setdefault(self.target[1], {})
        if not isinstance(holder, dict):  # the sub-table itself is wrong: it says so
            return
        name = self.target[-1]
        if name in holder:
            tgt = f"[{'.'.join(self.target[:-1])}] {name}"
            raise ConfigError(
                f"{where(self.section, self.key, value)}: also given as {tgt}; give one of them"
            )
        holder[name] = value * self.scale if isinstance(value, float) else value


Builder = Callable[[Any, Path], System]
FaultBuilder = Callable[[ScenarioConfig, System], tuple[FaultModel, ...]]
ErrorRule = Callable[[ScenarioConfig], float | None]


@dataclass(frozen=True)
class SystemSpec:
    """How to build one kind of ``[plant]`` and what it adds to the scenario.

    Attributes
    ----------
    name : str
    build : callable
        ``build(plant, base_dir) -> System`` (``plant``: an instance of ``plant_model``).
    plant_model : type
        The ``[plant]`` section's model (:mod:`prolong.app.config`).
    aliases : tuple of Alias
        Keys of its own vocabulary (units in the key name).
    defaults : mapping
        Defaults of generic keys, in the plant's units: ``{(section, key): value}``.
    sections : mapping
        Models of sections it extends with keys of its own (``{"prognostics": ...}``).
    builtin_faults : callable, optional
        The fault modes it comes with when the scenario has no ``[fault]``.
    error_bound : callable, optional
        The relative driver error bound it uses when ``[prognostics]`` gives none.
    csv_scale : float
        What a CSV reference's values are multiplied by (the EMA's CSV is in degrees).
    description : str
    """

    name: str
    build: Builder
    plant_model: type[PlantConfig]
    aliases: tuple[Alias, ...] = ()
    defaults: Mapping[tuple[str, str], Any] = field(default_factory=dict)
    sections: Mapping[str, type[Section]] = field(default_factory=dict)
    builtin_faults: FaultBuilder | None = None
    error_bound: ErrorRule | None = None
    csv_scale: float = 1.0
    description: str = ""

    @property
    def plant_keys(self) -> Mapping[str, Spec]:
        """The ``[plant]`` keys it reads beyond ``model``, ``mode`` and ``substeps``."""
        return describe(self.plant_model, skip=tuple(PlantConfig.model_fields))

    @property
    def extra_keys(self) -> Mapping[str, Mapping[str, Spec]]:
        """The keys only this system has, per section."""
        return {
            name: describe(model, skip=tuple(cfg.SECTIONS[name].model_fields))
            for name, model in self.sections.items()
        }


# ----------------------------------------------------------------------------- statespace
_ROLE_KEYS = ("tracked", "units", "long_names", "plausible_range")
_PAIRS = Table("states", pair=True, doc="[lo, hi] per state")


def _strings(section: str, key: str, value: Any, allowed: tuple[str, ...]) -> dict[str, str]:
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where(section, key, value)}: expected a table of names = text")
    out = {}
    for name, text in value.items():
        if name not in allowed:
            raise ConfigError(
                f"{where(section + '.' + key, name, text)}: {name!r} is not a signal of the "
                f"plant; signals: {', '.join(allowed)}"
            )
        if not isinstance(text, str):
            raise ConfigError(f"{where(section + '.' + key, name, text)}: expected a text")
        out[name] = text
    return out


def _roles(
    p: cfg.StateSpacePlant | cfg.PythonPlant,
    plant: LinearPlant,
    *,
    tracked_default: str | None = None,
) -> PlantRoles:
    signals = plant.state_names + plant.reference_names + plant.disturbance_names
    tracked = p.tracked or tracked_default
    if tracked is None:
        raise ConfigError(
            "scenario key [plant] tracked: required (the state that follows the set-point; "
            f"states: {', '.join(plant.state_names)})"
        )
    if tracked not in plant.state_names:
        raise ConfigError(
            f"{where('plant', 'tracked', tracked)}: not a state of the plant; states: "
            f"{', '.join(plant.state_names)}"
        )
    return PlantRoles(
        tracked=tracked,
        units=_strings("plant", "units", p.units, signals),
        long_names=_strings("plant", "long_names", p.long_names, signals),
        plausible_range=typed_table(
            "plant", "plausible_range", _PAIRS, p.plausible_range, plant.state_names
        ),
    )


def check_hurwitz(A: np.ndarray, label: str) -> None:
    """Eq. (5.2) needs a stable production loop: every eigenvalue of ``A`` in the open left
    half plane; ``label`` says where the plant came from (``"... the plant is"``)."""
    lam = np.linalg.eigvals(A)
    worst = lam[np.argmax(lam.real)]
    if not worst.real < 0:
        raise ConfigError(
            f"{label} not Hurwitz (eigenvalue {worst.real:.4g}{worst.imag:+.4g}j): the "
            "production loop must be stable (Eq. 5.2)"
        )


def _statespace(p: cfg.StateSpacePlant, base: Path) -> System:
    for key in ("states", "A", "B_r"):
        if key not in p.model_fields_set:
            raise ConfigError(f"scenario key [plant] {key}: required for model = 'statespace'")
    states = typed_names("plant", "states", p.states)
    n = len(states)
    A = typed_matrix("plant", "A", p.A, n, n)
    check_hurwitz(A, "scenario key [plant] A:")
    B_r = typed_matrix("plant", "B_r", p.B_r, n, 1)
    dist = typed_names("plant", "disturbances", p.disturbances, allow_empty=True)
    if "B_v" in p.model_fields_set:
        B_v = typed_matrix("plant", "B_v", p.B_v, n, len(dist) or None)
        if B_v.shape[1] != len(dist):
            raise ConfigError(
                f"scenario key [plant] B_v: has {B_v.shape[1]} columns but disturbances names "
                f'{len(dist)}: name each column, disturbances = ["...", ...]'
            )
    elif dist:
        raise ConfigError("scenario key [plant] B_v: required when disturbances are named")
    else:
        B_v = np.zeros((n, 0))
    setpoint = p.setpoint
    if not setpoint.strip():
        raise ConfigError(f"{where('plant', 'setpoint', setpoint)}: needs a name")
    if setpoint in states or setpoint in dist:
        raise ConfigError(
            f"{where('plant', 'setpoint', setpoint)}: also names a state or disturbance"
        )
    both = sorted(set(states) & set(dist))
    if both:
        raise ConfigError(
            f"{where('plant', 'disturbances', list(dist))}: {', '.join(map(repr, both))} also "
            "names a state; every signal needs its own name"
        )
    if not np.any(B_r):
        raise ConfigError(f"{where('plant', 'B_r', p.B_r)}: all zero, the set-point moves nothing")
    plant = LinearPlant(
        A=A,
        B_r=B_r,
        B_v=B_v,
        C=np.eye(n),
        D_v=np.zeros((n, len(dist))),
        state_names=states,
        reference_names=(setpoint,),
        disturbance_names=dist,
        output_names=states,
    )
    return System(
        name="statespace",
        plant=plant,
        roles=_roles(p, plant),
        description="state-space plant of the scenario",
    )


def load_factory(spec: str, base: Path, section: str) -> Callable[..., Any]:
    """The callable named by ``"package.module:function"`` or ``"file.py:function"`` (a file
    relative to ``base``, the scenario's folder), for the key ``[section] factory``."""
    label = where(section, "factory", spec)
    module_name, sep, func = spec.partition(":")
    if not sep or not module_name or not func:
        raise ConfigError(f"{label}: expected 'package.module:function' or 'file.py:function'")
    try:
        if module_name.endswith(".py"):
            path = (base / module_name).resolve()
            if not path.is_file():
                raise ConfigError(f"{label}: file {str(path)!r} does not exist")
            mspec = importlib.util.spec_from_file_location(f"prolong_user_{path.stem}", path)
            if mspec is None or mspec.loader is None:
                raise ConfigError(f"{label}: cannot load {str(path)!r} as Python")
            module = importlib.util.module_from_spec(mspec)
            mspec.loader.exec_module(module)
        else:
            module = importlib.import_module(module_name)
    except ProlongError:
        raise
    except Exception as exc:  # the user's module: any failure to import is their error
        raise ConfigError(
            f"{label}: cannot import {module_name!r} ({type(exc).__name__}: {exc})"
        ) from None
    target = getattr(module, func, None)
    if not callable(target):
        raise ConfigError(f"{label}: {module_name!r} has no function {func!r}")
    return target


def call_factory(factory: Callable[..., Any], params: Mapping[str, Any], label: str) -> Any:
    """``factory(**params)``; anything it raises becomes a ConfigError naming the key."""
    try:
        return factory(**params)
    except ProlongError as exc:
        raise ConfigError(f"{label}: {exc}") from None
    except KeyboardInterrupt:
        raise
    except SystemExit as exc:  # the user's code called sys.exit: not prolong's way to end
        raise ConfigError(f"{label}: the factory called sys.exit({exc.code!r})") from None
    except Exception as exc:  # the user's code
        raise ConfigError(
            f"{label}: the factory raised {type(exc).__name__}: {shown(str(exc), 200)}"
        ) from None


def _python(p: cfg.PythonPlant, base: Path) -> System:
    if not p.factory:
        raise ConfigError("scenario key [plant] factory: required for model = 'python'")
    return python_system(p, base, load_factory(p.factory, base, "plant"), {})


def python_system(p: cfg.PythonPlant, base: Path, factory: Callable[..., Any],
                  overrides: Mapping[str, float]) -> System:  # fmt: skip
    """The plant ``factory(**[plant] parameters, **overrides)`` makes, with its roles."""
    label = where("plant", "factory", p.factory)
    made = call_factory(factory, {**p.parameters, **overrides}, label)
    if isinstance(made, System):
        if p.model_fields_set & set(_ROLE_KEYS):
            raise ConfigError(
                f"{label}: returned a System with its roles; drop the [plant] role keys"
            )
        check_hurwitz(made.plant.A, f"{label}: the plant is")
        return made
    try:
        plant = as_plant(made)
    except ProlongError as exc:
        raise ConfigError(f"{label}: {exc}") from None
    for i, (re, im) in enumerate((z.real, z.imag) for z in np.linalg.eigvals(plant.A)):
        if not re < 0:
            raise ConfigError(
                f"{label}: the plant is not Hurwitz (eigenvalue {i}: {re:.4g}{im:+.4g}j)"
            )
    return System(
        name="python", plant=plant, roles=_roles(p, plant), description=f"from {p.factory}"
    )


# -------------------------------------------------------------------------------- X-38 EMA
def _ema(p: cfg.ParametricPlant, base: Path) -> System:
    """The X-38 EMA of Table D.1; ``[plant] parameters = {...}`` overrides its entries (a
    heavier rudder, another motor; the fault and its error bound stay Appendix E's)."""
    from prolong.plants.ema import EMAParameters, ema_system

    return ema_system(_parameters(EMAParameters, p) if p.parameters else None)


_KINDS: dict[str, Any] = {
    "number": Number,
    "non_negative": NonNegative,
    "positive": Positive,
    "bool": bool,
    "count": Count,
    "kelvin": cfg.AmbientK,
}


def _aliases(declared: Any) -> tuple[Alias, ...]:
    """A plant's own keys (plain data in its module) as :class:`Alias` objects."""
    return tuple(
        Alias(a.section, a.key, a.target, _KINDS[a.kind], a.doc, a.scale) for a in declared
    )


def _section_model(name: str, base: type[Section], keys: Mapping[str, Any]) -> type[Section]:
    """``base`` with a plant's own keys (``name -> (kind, default, doc, choices)``)."""
    fields: dict[str, Any] = {}
    for key, (kind, default, doc, choices) in keys.items():
        annotation = Literal[tuple(choices)] if kind == "choice" else _KINDS[kind]
        fields[key] = (annotation, Field(default, description=doc))
    model: type[Section] = create_model(name, __base__=base, **fields)
    return model


EMA_ALIASES: tuple[Alias, ...] = _aliases(ema_scenario.ALIASES)
X38Prognostics = _section_model("X38Prognostics", Prognostics, ema_scenario.PROGNOSTICS_KEYS)


def _own(section: Section, key: str) -> Any:
    """A plant's own key of a section (declared by the plant, so unknown to mypy)."""
    return getattr(section, key)


def _ema_faults(c: ScenarioConfig, system: System) -> tuple[FaultModel, ...]:
    prog = c.prognostics
    return ema_scenario.builtin_faults(_own(prog, "preset"), _own(prog, "ambient_K"))


def _ema_error(c: ScenarioConfig) -> float | None:
    from prolong.prognostics.phm import error_bound

    prog = c.prognostics
    uncertainty = _own(prog, "uncertainty")
    sigma = ema_scenario.current_sigma(uncertainty, _own(prog, "seed"))
    e = error_bound(sigma, prog.beta)
    if not 0.0 <= e < 1.0:
        raise ConfigError(
            f"{where('prognostics', 'beta', prog.beta)}: with the current's relative sigma "
            f"{sigma:.4g} ([prognostics] uncertainty = {uncertainty!r}) the error "
            f"bound z(1 - beta) sigma = {e:.3g} is not below 1: raise beta"
        )
    return e


_X38 = SystemSpec(
    name="x38_ema",
    build=_ema,
    plant_model=cfg.X38Plant,
    aliases=EMA_ALIASES,
    defaults=ema_scenario.DEFAULTS,
    sections={"prognostics": X38Prognostics},
    builtin_faults=_ema_faults,
    error_bound=_ema_error,
    csv_scale=ema_scenario.CSV_SCALE,
    description=ema_scenario.DESCRIPTION,
)


def _parameters(cls: type, p: Any) -> Any:
    """``cls(**[plant] parameters)`` with errors that name the key."""
    params = p.parameters
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key, value in params.items():
        if key not in fields:
            raise unknown_key("plant.parameters", key, value, sorted(fields))
        numeric = fields[key].type in (float, "float")
        if numeric and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise ConfigError(f"{where('plant.parameters', key, value)}: expected a number")
    try:
        return cls(**params)
    except ProlongError as exc:
        raise ConfigError(f"scenario key [plant] parameters: {exc}") from None
    except TypeError as exc:
        raise ConfigError(f"scenario key [plant] parameters: {exc}") from None


def _dc_motor(p: cfg.ParametricPlant, base: Path) -> System:
    from prolong.plants.dc_motor import DCMotorParameters, dc_motor_system

    return dc_motor_system(_parameters(DCMotorParameters, p))


def _dc_motor_faults(c: ScenarioConfig, system: System) -> tuple[FaultModel, ...]:
    from prolong.plants.dc_motor import DCMotorParameters, dc_motor_fault

    return (dc_motor_fault(_parameters(DCMotorParameters, c.plant)),)


def _ball_screw(p: cfg.ParametricPlant, base: Path) -> System:
    from prolong.plants.ball_screw import BallScrewParameters, ball_screw_system

    return ball_screw_system(_parameters(BallScrewParameters, p))


def _ball_screw_faults(c: ScenarioConfig, system: System) -> tuple[FaultModel, ...]:
    from prolong.plants.ball_screw import BallScrewParameters, ball_screw_fault

    return (ball_screw_fault(_parameters(BallScrewParameters, c.plant)),)


SYSTEMS: dict[str, SystemSpec] = {
    "x38_ema": _X38,
    "dc_motor": SystemSpec(
        name="dc_motor",
        build=_dc_motor,
        plant_model=cfg.DCMotorPlant,
        defaults=dc_motor.SCENARIO_DEFAULTS,
        builtin_faults=_dc_motor_faults,
        description="DC motor speed loop, PI controller, IEC 60085 class F insulation",
    ),
    "ball_screw": SystemSpec(
        name="ball_screw",
        build=_ball_screw,
        plant_model=cfg.BallScrewPlant,
        defaults=ball_screw.SCENARIO_DEFAULTS,
        builtin_faults=_ball_screw_faults,
        description="ball-screw feed axis, ISO 3408-5 rolling-contact fatigue",
    ),
    "statespace": SystemSpec(
        name="statespace",
        build=_statespace,
        plant_model=cfg.StateSpacePlant,
        description="matrices in the scenario",
    ),
    "python": SystemSpec(
        name="python",
        build=_python,
        plant_model=cfg.PythonPlant,
        description="a Python factory",
    ),
}


def plant_spec(model: str) -> SystemSpec:
    """The registered system ``model``."""
    if model not in SYSTEMS:
        raise ConfigError(
            f"scenario key [plant] model = {model!r}: unknown; choose one of "
            f"{', '.join(repr(k) for k in SYSTEMS)}"
        )
    return SYSTEMS[model]
