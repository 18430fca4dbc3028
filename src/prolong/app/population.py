"""``[population]`` into an :class:`~prolong.simulation.population.ActuatorPopulation`.

Every kind of ``[plant]`` names its parameters so a mission can draw and drift them:

* a registered plant (``x38_ema``, ``dc_motor``, ``ball_screw``): the fields of its
  parameter dataclass (``[plant] parameters`` overrides are the nominal values); the X-38
  declares Table D.1's 95 % bands and its drift preset (:func:`prolong.plants.ema.ema_drift`);
* ``statespace``: every matrix entry, named by its signals: ``"A[row,col]"``,
  ``"B_r[row]"``, ``"B_v[row,col]"`` (``row``, ``col`` state or disturbance names);
* ``python``: the factory's numeric keyword arguments (``[plant] parameters``).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from prolong.app.loop import Scenario
from prolong.errors import ConfigError
from prolong.prognostics.faults import ArrheniusThermal
from prolong.simulation.population import ActuatorPopulation, ParameterDrift
from prolong.systems.roles import System

__all__ = ["PlantParameters", "plant_parameters", "population_of"]


@dataclass(frozen=True)
class PlantParameters:
    """What a ``[plant]`` gives a mission: its build function, nominal named parameters,
    declared 95 % bands, drift preset, self-heating and the particle filter's indicator
    loss (:class:`~prolong.simulation.missions.ParticleFilterPHM`)."""

    build: Callable[[Mapping[str, float]], System]
    nominal: Mapping[str, float]
    declared_bands: Mapping[str, float] = dataclasses.field(default_factory=dict)
    drift: tuple[ParameterDrift, ...] = ()
    self_heating_per_K: float = 0.0
    indicator_loss: float = 0.0


def _dataclass_system(system: Callable[[Any], System], cls: type, params: Mapping[str, float],
                      given: Mapping[str, Any]) -> System:  # fmt: skip
    return system(cls(**{**given, **params}))


def _registered(s: Scenario, module: str, cls_name: str, fn: str) -> PlantParameters:
    import importlib

    mod = importlib.import_module(module)
    cls, system = getattr(mod, cls_name), getattr(mod, fn)
    given = dict(s.config.plant.parameters)  # type: ignore[union-attr]
    nominal_obj = cls(**given)
    nominal = {
        f.name: float(getattr(nominal_obj, f.name)) for f in dataclasses.fields(cls)
        if isinstance(getattr(nominal_obj, f.name), float | int)
        and not isinstance(getattr(nominal_obj, f.name), bool)
    }  # fmt: skip
    others = {k: v for k, v in given.items() if k not in nominal}
    build = functools.partial(_dataclass_system, system, cls, given=others)
    return PlantParameters(build=build, nominal=nominal)


def _x38(s: Scenario) -> PlantParameters:
    from prolong.plants import ema

    base = _registered(s, "prolong.plants.ema", "EMAParameters", "ema_system")
    bands = {f: ema.EMAParameters.uncertainty(f) for f in ema.EMAParameters.uncertain_fields()}
    return dataclasses.replace(
        base, declared_bands=bands, drift=ema.ema_drift(), self_heating_per_K=ema.COPPER_PER_K,
        indicator_loss=ema.KT_LOSS,
    )  # fmt: skip


def _entries(system: System) -> dict[str, float]:
    P = system.plant
    xs, vs = P.state_names, P.disturbance_names
    out = {f"A[{r},{c}]": float(P.A[i, j]) for i, r in enumerate(xs) for j, c in enumerate(xs)}
    out.update({f"B_r[{r}]": float(P.B_r[i, 0]) for i, r in enumerate(xs)})
    out.update({f"B_v[{r},{c}]": float(P.B_v[i, j]) for i, r in enumerate(xs)
                for j, c in enumerate(vs)})  # fmt: skip
    return out


def _statespace_system(base: System, params: Mapping[str, float]) -> System:
    P = base.plant
    xs, vs = P.state_names, P.disturbance_names
    A, B_r, B_v = P.A.copy(), P.B_r.copy(), P.B_v.copy()
    for i, r in enumerate(xs):
        for j, c in enumerate(xs):
            A[i, j] = params[f"A[{r},{c}]"]
        B_r[i, 0] = params[f"B_r[{r}]"]
        for j, c in enumerate(vs):
            B_v[i, j] = params[f"B_v[{r},{c}]"]
    return dataclasses.replace(base, plant=dataclasses.replace(P, A=A, B_r=B_r, B_v=B_v))


def _statespace(s: Scenario) -> PlantParameters:
    return PlantParameters(
        build=functools.partial(_statespace_system, s.system), nominal=_entries(s.system)
    )


@functools.lru_cache(maxsize=8)
def _factory(spec: str, base: str) -> Callable[..., Any]:
    from prolong.app.systems import load_factory

    return load_factory(spec, Path(base), "plant")


def _python_system(plant: Any, base: str, params: Mapping[str, float]) -> System:
    from prolong.app.systems import python_system

    return python_system(plant, Path(base), _factory(plant.factory, base), params)


def _python(s: Scenario) -> PlantParameters:
    p = s.config.plant
    given = dict(p.parameters)  # type: ignore[union-attr]
    nominal = {k: float(v) for k, v in given.items()
               if isinstance(v, int | float) and not isinstance(v, bool)}  # fmt: skip
    return PlantParameters(
        build=functools.partial(_python_system, p, str(s.base_dir)), nominal=nominal
    )


_REGISTERED = {
    "dc_motor": ("prolong.plants.dc_motor", "DCMotorParameters", "dc_motor_system"),
    "ball_screw": ("prolong.plants.ball_screw", "BallScrewParameters", "ball_screw_system"),
}
_PLANTS: dict[str, Callable[[Scenario], PlantParameters]] = {
    "x38_ema": _x38,
    **{
        k: functools.partial(lambda s, spec: _registered(s, *spec), spec=v)
        for k, v in _REGISTERED.items()
    },
    "statespace": _statespace,
    "python": _python,
}


def plant_parameters(s: Scenario) -> PlantParameters:
    """The named parameters of the scenario's plant (module docstring)."""
    return _PLANTS[s.model](s)


def population_of(s: Scenario, p: PlantParameters | None = None) -> ActuatorPopulation:
    """The drawn actuators of ``[population]`` for the scenario's plant and first fault.

    Raises
    ------
    ConfigError
        A band or drift naming no parameter, an Arrhenius-only key given for another fault.
    """
    p = p or plant_parameters(s)
    c = s.config.population
    fault = s.faults[0]
    bands: Mapping[str, float]
    if c.plant_bands in ("declared", "table_d1"):
        if c.plant_bands == "table_d1" and s.model != "x38_ema":
            raise ConfigError(
                "scenario key [population] plant_bands = 'table_d1': Table D.1 is the X-38's; "
                "give 'declared', 'none' or a table of bands by parameter"
            )
        bands = p.declared_bands
    elif c.plant_bands == "none":
        bands = {}
    else:
        bands = dict(c.plant_bands)
    thermal = isinstance(fault, ArrheniusThermal)
    arrhenius_keys = ("gain_band", "activation_band", "tau_band", "ambient_band_K")
    fault_bands: dict[str, float] = {}
    if thermal:
        fault_bands = {"gain_K_per_unit2": c.gain_band, "activation_K": c.activation_band,
                       "tau_s": c.tau_band}  # fmt: skip
    else:
        given = sorted((set(arrhenius_keys) | {"self_heating_per_K"}) & c.model_fields_set)
        if given:
            raise ConfigError(
                f"scenario key [population] {given[0]}: an Arrhenius-thermal fault's key; the "
                f"fault is {type(fault).__name__} (its bands go in fault_bands)"
            )
    fault_bands.update(c.fault_bands)
    heating = p.self_heating_per_K if c.self_heating_per_K is None else c.self_heating_per_K
    try:
        drift = p.drift if c.drift is None else tuple(
            ParameterDrift(parameter=d.parameter, per_damage=d.per_damage,
                           per_kelvin=d.per_kelvin, damage_cap=d.damage_cap) for d in c.drift
        )  # fmt: skip
        return ActuatorPopulation(
            build=p.build, nominal=p.nominal, fault=fault, plant_bands=bands,
            fault_bands=fault_bands, ambient_band_K=c.ambient_band_K if thermal else 0.0,
            drift=drift, self_heating_per_K=heating if thermal else 0.0,
        )  # fmt: skip
    except ConfigError as exc:
        raise ConfigError(f"scenario key [population] {exc}") from None


def check_population(pop: ActuatorPopulation) -> None:
    """Build the plant at the bands' ends (every banded parameter at its low and at its high
    end) new and worn to the hazard zone's top, cold and hot: a band or drift that makes the
    plant unbuildable or unstable is refused before any mission."""
    truth = pop.draw(np.random.default_rng(0))
    worn = max(pop.fault.zone.upper, 1.0)
    for end in (-1.0, 1.0):
        params = {k: v * (1.0 + end * pop.plant_bands.get(k, 0.0)) for k, v in pop.nominal.items()}
        probe = dataclasses.replace(truth, parameters=params)
        for L, rise in ((0.0, 0.0), (worn, 0.0), (worn, 80.0 if truth.drifts else 0.0)):
            try:
                plant = probe.system(L, rise).plant
            except ConfigError as exc:
                raise ConfigError(f"scenario key [population] the drawn plant: {exc}") from None
            worst = max(np.linalg.eigvals(plant.A).real)
            if not worst < 0:
                side = "high" if end > 0 else "low"
                raise ConfigError(
                    f"scenario key [population]: an actuator at its bands' {side} end worn to "
                    f"L = {L:g} is not stable (eigenvalue real part {worst:.4g}): its bands or "
                    "drift are too wide"
                )
