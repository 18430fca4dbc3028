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

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from prolong._validation import finite_real
from prolong.app.schema import Key, one_of, positive, typed, unknown_key, where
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

__all__ = ["FAULT_KEYS", "build_faults"]

_COMMON: dict[str, Key] = {
    "model": Key(str, None, one_of("arrhenius_thermal", "power_law_wear", "python"), "fault model"),
    "name": Key(str, None, None, "name of the mode"),
    "driver": Key(str, None, None, "the state that drives the fault"),
    "hazard": Key(list, None, None, "[H_lb, H_ub] of the damage"),
}
FAULT_KEYS: dict[str, dict[str, Key]] = {
    "arrhenius_thermal": {
        **_COMMON,
        "preset": Key(
            str,
            None,
            one_of("dissertation_table_7_3", "as_printed", "as_printed_seconds"),
            "winding preset of App. E",
        ),
        "insulation_class": Key(
            str, None, None, "IEC 60085 thermal class (Y, A, E, B, F, H, N, R)"
        ),
        "life_h": Key(float, 20_000.0, positive, "life at the class temperature [h]"),
        "halving_K": Key(float, 10.0, positive, "temperature rise that halves the life [K]"),
        "tau_s": Key(float, None, positive, "thermal time constant [s]"),
        "gain_K_per_unit2": Key(
            float, None, positive, "temperature rise per unit mean square driver [K/unit^2]"
        ),
        "activation_K": Key(float, None, positive, "activation temperature E_a/k_B [K]"),
        "c0_s": Key(float, None, positive, "Arrhenius life constant [s]"),
        "ambient_K": Key(float, 300.0, positive, "ambient temperature [K]"),
    },
    "power_law_wear": {
        **_COMMON,
        "k_per_s": Key(float, None, positive, "rate constant [1/(s unit^m)]"),
        "rated_driver": Key(float, None, positive, "driver of the rating [unit]"),
        "rated_life_h": Key(float, None, positive, "life at the rated driver [h]"),
        "exponent": Key(float, 3.0, positive, "m of |d|^m"),
    },
    "python": {
        **_COMMON,
        "factory": Key(str, None, None, "package.module:function or file.py:function"),
        "parameters": Key(dict, None, None, "keyword arguments of the factory"),
        "input": Key(str, None, None, "ProgPy: the input the driver feeds"),
        "event": Key(str, None, None, "ProgPy: the event whose state is 1 - L"),
    },
}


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
    return HazardZone(lo, hi)


def _required(label: str, cfg: Mapping[str, Any], *keys: str) -> None:
    for key in keys:
        if cfg.get(key) is None:
            raise ConfigError(
                f"scenario key [{label}] {key}: required for model = {cfg['model']!r}"
            )


def _arrhenius(label: str, cfg: dict[str, Any]) -> ArrheniusThermal:
    base: dict[str, Any] = {}
    zone = HazardZone(1.0, 1.0)
    if cfg.get("preset") and cfg.get("insulation_class"):
        raise ConfigError(
            f"scenario key [{label}] insulation_class: give preset or insulation_class, not both"
        )
    if cfg.get("preset"):
        p = arrhenius_preset(cfg["preset"], driver=cfg["driver"])
        base = {
            "tau_s": p.tau_s,
            "gain_K_per_unit2": p.gain_K_per_unit2,
            "activation_K": p.activation_K,
            "c0_s": p.c0_s,
        }
        zone = p.zone
    if cfg.get("insulation_class"):
        try:
            act, c0 = insulation_class(
                cfg["insulation_class"], life_h=cfg["life_h"], halving_K=cfg["halving_K"]
            )
        except ConfigError as exc:
            raise ConfigError(
                f"{where(label, 'insulation_class', cfg['insulation_class'])}: {exc}"
            ) from None
        base = {"activation_K": act, "c0_s": c0}
    for key in ("tau_s", "gain_K_per_unit2", "activation_K", "c0_s"):
        if cfg.get(key) is None:
            continue
        if key in base:
            source = "preset" if cfg.get("preset") else "insulation_class"
            raise ConfigError(
                f"{where(label, key, cfg[key])}: {source} = {cfg[source]!r} sets it already; "
                "give one of them"
            )
        base[key] = cfg[key]
    if not cfg.get("insulation_class"):
        for key in ("life_h", "halving_K"):
            if cfg.get(key) != FAULT_KEYS["arrhenius_thermal"][key].default:
                raise ConfigError(f"{where(label, key, cfg[key])}: only with insulation_class")
    _required(
        label, {**base, "model": cfg["model"]}, "tau_s", "gain_K_per_unit2", "activation_K", "c0_s"
    )
    return ArrheniusThermal(
        driver=cfg["driver"],
        ambient_K=cfg["ambient_K"],
        zone=_hazard(label, cfg.get("hazard"), zone),
        name=cfg.get("name") or "arrhenius_thermal",
        **base,
    )


def _power_law(label: str, cfg: dict[str, Any]) -> PowerLawWear:
    zone = _hazard(label, cfg.get("hazard"), HazardZone(1.0, 1.0))
    name = cfg.get("name") or "power_law_wear"
    if cfg.get("k_per_s") is not None:
        if cfg.get("rated_driver") is not None or cfg.get("rated_life_h") is not None:
            raise ConfigError(
                f"scenario key [{label}] k_per_s: give k_per_s or rated_driver and "
                "rated_life_h, not both"
            )
        return PowerLawWear(
            driver=cfg["driver"],
            k_per_s=cfg["k_per_s"],
            exponent=cfg["exponent"],
            zone=zone,
            name=name,
        )
    for key in ("rated_driver", "rated_life_h"):
        if cfg.get(key) is None:
            raise ConfigError(
                f"scenario key [{label}] {key}: required for model = 'power_law_wear' (or give "
                "k_per_s instead of rated_driver and rated_life_h)"
            )
    return PowerLawWear.from_rating(
        driver=cfg["driver"],
        rated_driver=cfg["rated_driver"],
        rated_life_h=cfg["rated_life_h"],
        exponent=cfg["exponent"],
        zone=zone,
        name=name,
    )


def _python(label: str, cfg: dict[str, Any], base: Path) -> FaultModel:
    from prolong.app.systems import call_factory, load_factory

    _required(label, cfg, "factory")
    tag = where(label, "factory", cfg["factory"])
    made = call_factory(load_factory(cfg["factory"], base, label), cfg.get("parameters") or {}, tag)
    if _is_progpy(made):
        from prolong.prognostics.progpy_adapter import ProgPyFault

        _required(label, cfg, "input")
        try:
            return ProgPyFault(
                made,
                driver=cfg["driver"],
                input=cfg["input"],
                event=cfg.get("event"),
                zone=_hazard(label, cfg.get("hazard"), HazardZone(1.0, 1.0)),
                name=cfg.get("name") or type(made).__name__,
            )
        except ProlongError as exc:
            raise ConfigError(f"{tag}: {exc}") from None
    if not isinstance(made, FaultModel):
        raise ConfigError(
            f"{tag}: returned a {type(made).__name__}, which is neither a fault model (name, "
            "driver, zone, life(driver, dt, L0)) nor a ProgPy PrognosticsModel"
        )
    for key in ("driver", "hazard", "name"):
        if cfg.get(key) is not None:
            raise ConfigError(f"scenario key [{label}] {key}: the factory's fault model sets it")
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
        model = typed(label, "model", _COMMON["model"], cfg_in.get("model", "<missing>"))
        keys = FAULT_KEYS[model]
        cfg: dict[str, Any] = {}
        for key, value in cfg_in.items():
            if key not in keys:
                raise unknown_key(label, key, value, list(keys), f" for model {model!r}")
            cfg[key] = typed(label, key, keys[key], value)
        for key, k in keys.items():
            cfg.setdefault(key, k.default)
        if model != "python" or cfg.get("driver") is not None:
            _required(label, cfg, "driver")
            if cfg["driver"] not in system.plant.state_names:
                raise ConfigError(
                    f"{where(label, 'driver', cfg['driver'])}: not a state of the plant; states: "
                    f"{', '.join(system.plant.state_names)}"
                )
        try:
            if model == "arrhenius_thermal":
                mode: FaultModel = _arrhenius(label, cfg)
            elif model == "power_law_wear":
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
