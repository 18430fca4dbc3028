"""``[fault]`` (one mode) or ``[[fault]]`` (several): the fault modes of a scenario.

``model`` is one of

* ``"arrhenius_thermal"``: ``driver``, ``tau_s``, ``gain_K_per_unit2``, ``activation_K``,
  ``c0_s``, ``ambient_K``, ``hazard = [lo, hi]``; ``preset`` (a winding preset of Appendix
  E) or ``insulation_class`` (an IEC 60085 class, with ``life_h`` at the class temperature
  and ``halving_K``) fill in the constants they define;
* ``"power_law_wear"``: ``driver``, ``k_per_s`` (or ``rated_driver`` and ``rated_life_h``),
  ``exponent``, ``hazard``;
* ``"python"``: ``factory = "package.module:function"`` returning a fault model (the
  :class:`~prolong.prognostics.faults.FaultModel` protocol) or a NASA ProgPy
  ``PrognosticsModel`` (wrapped by :class:`~prolong.prognostics.progpy_adapter.ProgPyFault`
  with ``driver``, ``input``, ``event``), ``parameters = {...}`` passed to it.

Every mode has an optional ``name`` (unique). Without any ``[fault]`` the system's own fault
is used (the X-38 EMA: the winding insulation of ``[prognostics] preset``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from prolong._validation import HUGE, finite_real
from prolong.app.config import (
    FAULT_MODELS,
    TINY,
    ArrheniusFault,
    PowerLawFault,
    PythonFault,
    describe,
    read_section,
)
from prolong.app.schema import Key, Spec, one_of, typed, where
from prolong.errors import ConfigError, ProlongError
from prolong.prognostics.faults import (
    ArrheniusThermal,
    FaultModel,
    PowerLawWear,
    arrhenius_preset,
    insulation_class,
)
from prolong.prognostics.hazard import HazardZone
from prolong.systems.roles import System

if TYPE_CHECKING:
    from prolong.app.config import ScenarioConfig
    from prolong.app.systems import SystemSpec

__all__ = ["FAULT_KEYS", "build_faults", "with_ambient"]

#: the keys of each fault model, described (the generated reference, the corpus)
FAULT_KEYS: dict[str, Mapping[str, Spec]] = {name: describe(m) for name, m in FAULT_MODELS.items()}
_MODEL = Key(str, None, one_of(*FAULT_MODELS), "fault model")


def _hazard(label: str, value: Any, default: HazardZone) -> HazardZone:
    if value is None:
        return default
    ok = (
        isinstance(value, list)
        and len(value) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    )
    if not ok:
        raise ConfigError(f"{where(label, 'hazard', value)}: expected [H_lb, H_ub]")
    if not all(finite_real(v) for v in value):
        raise ConfigError(f"{where(label, 'hazard', value)}: must be finite")
    lo, hi = float(value[0]), float(value[1])
    if not (0 < lo <= hi) or hi == float("inf"):
        raise ConfigError(f"{where(label, 'hazard', value)}: needs 0 < H_lb <= H_ub < inf")
    if not (TINY <= lo and hi < HUGE):
        raise ConfigError(
            f"{where(label, 'hazard', value)}: its bounds must lie in [{TINY:g}, {HUGE:g})"
        )
    return HazardZone(lo, hi)


def _required(label: str, model: str, values: Mapping[str, Any], *keys: str) -> None:
    for key in keys:
        if values.get(key) is None:
            raise ConfigError(f"scenario key [{label}] {key}: required for model = {model!r}")


def _arrhenius(label: str, cfg: ArrheniusFault) -> ArrheniusThermal:
    base: dict[str, Any] = {}
    zone = HazardZone(1.0, 1.0)
    driver = str(cfg.driver)
    if cfg.preset is not None and cfg.insulation_class is not None:
        raise ConfigError(
            f"scenario key [{label}] insulation_class: give preset or insulation_class, not both"
        )
    if cfg.preset:
        p = arrhenius_preset(cfg.preset, driver=driver)
        base = {
            "tau_s": p.tau_s,
            "gain_K_per_unit2": p.gain_K_per_unit2,
            "activation_K": p.activation_K,
            "c0_s": p.c0_s,
        }
        zone = p.zone
    if cfg.insulation_class is not None:
        try:
            act, c0 = insulation_class(
                cfg.insulation_class, life_h=cfg.life_h, halving_K=cfg.halving_K
            )
        except ConfigError as exc:
            raise ConfigError(
                f"{where(label, 'insulation_class', cfg.insulation_class)}: {exc}"
            ) from None
        base = {"activation_K": act, "c0_s": c0}
    for key in ("tau_s", "gain_K_per_unit2", "activation_K", "c0_s"):
        value = getattr(cfg, key)
        if value is None:
            continue
        if key in base:
            source = "preset" if cfg.preset is not None else "insulation_class"
            raise ConfigError(
                f"{where(label, key, value)}: {source} = {getattr(cfg, source)!r} sets it "
                "already; give one of them"
            )
        base[key] = value
    if cfg.insulation_class is None:
        for key in ("life_h", "halving_K"):
            if key in cfg.model_fields_set:  # given: it means something only with a class
                raise ConfigError(
                    f"{where(label, key, getattr(cfg, key))}: only with insulation_class"
                )
    _required(label, cfg.model, base, "tau_s", "gain_K_per_unit2", "activation_K", "c0_s")
    return ArrheniusThermal(
        driver=driver,
        ambient_K=cfg.ambient_K,
        zone=_hazard(label, cfg.hazard, zone),
        name=cfg.name or "arrhenius_thermal",
        **base,
    )


def _power_law(label: str, cfg: PowerLawFault) -> PowerLawWear:
    zone = _hazard(label, cfg.hazard, HazardZone(1.0, 1.0))
    name = cfg.name or "power_law_wear"
    driver = str(cfg.driver)
    if cfg.k_per_s is not None:
        if cfg.rated_driver is not None or cfg.rated_life_h is not None:
            raise ConfigError(
                f"scenario key [{label}] k_per_s: give k_per_s or rated_driver and "
                "rated_life_h, not both"
            )
        return PowerLawWear(
            driver=driver, k_per_s=cfg.k_per_s, exponent=cfg.exponent, zone=zone, name=name
        )
    if cfg.rated_driver is None or cfg.rated_life_h is None:
        key = "rated_driver" if cfg.rated_driver is None else "rated_life_h"
        raise ConfigError(
            f"scenario key [{label}] {key}: required for model = 'power_law_wear' (or give "
            "k_per_s instead of rated_driver and rated_life_h)"
        )
    return PowerLawWear.from_rating(
        driver=driver,
        rated_driver=cfg.rated_driver,
        rated_life_h=cfg.rated_life_h,
        exponent=cfg.exponent,
        zone=zone,
        name=name,
    )


def _python(label: str, cfg: PythonFault, base: Path) -> FaultModel:
    from prolong.app.systems import call_factory, load_factory

    if not cfg.factory:
        raise ConfigError(f"scenario key [{label}] factory: required for model = 'python'")
    tag = where(label, "factory", cfg.factory)
    made = call_factory(load_factory(cfg.factory, base, label), cfg.parameters or {}, tag)
    if _is_progpy(made):
        from prolong.prognostics.progpy_adapter import ProgPyFault

        if cfg.input is None:
            raise ConfigError(f"scenario key [{label}] input: required for model = 'python'")
        try:
            return ProgPyFault(
                made,
                driver=str(cfg.driver),
                input=cfg.input,
                event=cfg.event,
                other_inputs=cfg.other_inputs,
                zone=_hazard(label, cfg.hazard, HazardZone(1.0, 1.0)),
                name=cfg.name or type(made).__name__,
            )
        except ProlongError as exc:
            raise ConfigError(f"{tag}: {exc}") from None
    if not isinstance(made, FaultModel):
        raise ConfigError(
            f"{tag}: returned a {type(made).__name__}, which is neither a fault model (name, "
            "driver, zone, life(driver, dt, L0)) nor a ProgPy PrognosticsModel"
        )
    for key in ("driver", "hazard", "name"):
        if getattr(cfg, key) is not None:
            raise ConfigError(f"scenario key [{label}] {key}: the factory's fault model sets it")
    for key in ("input", "event", "other_inputs"):
        if getattr(cfg, key) is not None:
            raise ConfigError(
                f"scenario key [{label}] {key}: for a ProgPy model; the factory returned a "
                f"{type(made).__name__}"
            )
    zone = made.zone
    if not isinstance(made.name, str) or not made.name or not isinstance(made.driver, str):
        raise ConfigError(f"{tag}: the fault model's name and driver must be non-empty texts")
    if not isinstance(zone, HazardZone) or not 0 < zone.lower <= zone.upper:
        raise ConfigError(
            f"{tag}: the fault model's zone must be a HazardZone with 0 < H_lb <= H_ub; "
            f"got {zone!r}"
        )
    return made


def _is_progpy(obj: Any) -> bool:
    return any(
        c.__name__ == "PrognosticsModel" and c.__module__.startswith("progpy")
        for c in type(obj).__mro__
    )


def build_faults(
    raw: Any,
    config: ScenarioConfig,
    system: System,
    spec: SystemSpec,
    base: Path,
    given_prognostics: frozenset[str] = frozenset(),
) -> tuple[FaultModel, ...]:
    """The fault modes of ``[fault]`` / ``[[fault]]``, or the system's own.

    ``given_prognostics`` are the ``[prognostics]`` keys the file set: those that only
    configure the system's own fault are an error beside a ``[fault]``.
    """
    if raw is None:
        if spec.builtin_faults is None:
            raise ConfigError(
                f"scenario section [fault]: required for plant model {spec.name!r} (which "
                "state drives which fault: model = 'arrhenius_thermal', 'power_law_wear' or "
                "'python')"
            )
        return spec.builtin_faults(config, system)
    if spec.builtin_faults is not None:
        for key in spec.extra_keys.get("prognostics", {}):
            if key in ("preset", "ambient_K") and key in given_prognostics:
                raise ConfigError(
                    f"scenario key [prognostics] {key}: sets the built-in fault, which [fault] "
                    "replaces; give it in [fault] instead"
                )
    tables = raw if isinstance(raw, list) else [raw]
    if not tables:
        raise ConfigError("scenario section [[fault]]: empty; give at least one mode")
    modes: list[FaultModel] = []
    for i, cfg_in in enumerate(tables):
        label = "fault" if not isinstance(raw, list) else f"fault #{i + 1}"
        if not isinstance(cfg_in, Mapping):
            raise ConfigError(f"scenario key {label} = {cfg_in!r:.60}: expected a [fault] table")
        model = typed(label, "model", _MODEL, cfg_in.get("model", "<missing>"))
        cfg = read_section(
            label, FAULT_MODELS[model], cfg_in, unknown_context=f" for model {model!r}"
        )
        if model != "python" or cfg.driver is not None:
            if cfg.driver is None:
                raise ConfigError(f"scenario key [{label}] driver: required for model = {model!r}")
            if cfg.driver not in system.plant.state_names:
                raise ConfigError(
                    f"{where(label, 'driver', cfg.driver)}: not a state of the plant; states: "
                    f"{', '.join(system.plant.state_names)}"
                )
        try:
            if isinstance(cfg, ArrheniusFault):
                mode: FaultModel = _arrhenius(label, cfg)
            elif isinstance(cfg, PowerLawFault):
                mode = _power_law(label, cfg)
            else:
                mode = _python(label, cfg, base)
        except ConfigError:
            raise
        except ProlongError as exc:
            raise ConfigError(f"scenario section [{label}]: {exc}") from None
        if mode.driver not in system.plant.state_names:
            raise ConfigError(
                f"scenario section [{label}]: the fault's driver {mode.driver!r} is not a state "
                f"of the plant; states: {', '.join(system.plant.state_names)}"
            )
        if any(m.name == mode.name for m in modes):
            raise ConfigError(f"{where(label, 'name', mode.name)}: two fault modes have this name")
        modes.append(mode)
    return tuple(modes)


def with_ambient(modes: Sequence[FaultModel], ambient_K: float) -> tuple[FaultModel, ...]:
    """The fault modes at another ambient temperature [K] (a channel's own).

    Raises
    ------
    ConfigError
        A mode that has no ambient temperature (only an Arrhenius-thermal one has).
    """
    out = []
    for m in modes:
        if not isinstance(m, ArrheniusThermal):
            raise ConfigError(
                f"scenario key ambient_K = {ambient_K:g}: the fault mode {m.name!r} "
                f"({type(m).__name__}) has no ambient temperature"
            )
        out.append(dataclasses.replace(m, ambient_K=float(ambient_K)))
    return tuple(out)
