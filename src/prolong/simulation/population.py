"""The actuators a mission study draws, and how a drawn one drifts as it ages.

A whole-mission study (:mod:`prolong.simulation.missions`) runs *true* actuators that the
controller does not know exactly. :class:`ActuatorPopulation` says, as data, how they
differ and how they change:

* the plant's named parameters (a registered plant's physical constants, a state-space
  matrix entry such as ``"A[omega,i]"``, a Python factory's keyword arguments), each drawn
  from a relative 95 % band about its nominal value (a normal truncated at the band);
* the fault model's parameters, likewise (any field of its dataclass; the Arrhenius fault's
  ambient temperature in kelvin, :attr:`ActuatorPopulation.ambient_band_K`);
* the failure threshold, uniform on the fault's hazard zone;
* the **drift** of the true plant while it runs: a parameter scaled by
  ``(1 + per_damage min(L, damage_cap)) (1 + per_kelvin ΔT)`` with the damage ``L`` and the
  fault's mean temperature rise ``ΔT`` (:class:`ParameterDrift`; the X-38's copper ``R(T)``
  and torque-constant loss are its preset, :func:`prolong.plants.ema.ema_population`), and
  the fault's self-heating: its thermal gain grows by ``self_heating_per_K`` per kelvin of
  rise (a copper winding's resistance heats it more as it warms).

``build(parameters) -> System`` makes the plant from the named parameters; the population
never knows which plant it is.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prolong._validation import check_positive
from prolong.errors import ConfigError
from prolong.prognostics.faults import ArrheniusThermal, FaultModel
from prolong.systems.roles import System

__all__ = [
    "ActuatorPopulation",
    "ParameterDrift",
    "TrueActuator",
    "warm_up_damage",
    "window_rate",
]


@dataclass(frozen=True, kw_only=True)
class ParameterDrift:
    """How one named plant parameter of the true actuator drifts as it runs.

    The parameter is its drawn value times
    ``(1 + per_damage * min(L, damage_cap)) * (1 + per_kelvin * dT)``.

    Parameters
    ----------
    parameter : str
        A name :attr:`ActuatorPopulation.nominal` holds.
    per_damage : float
        Relative change per unit damage ``L`` (e.g. ``-0.15``: 15 % lost at ``L = 1``).
    per_kelvin : float
        Relative change per kelvin of the fault's mean temperature rise (copper: ``0.00393``).
    damage_cap : float
        The damage beyond which the parameter no longer changes.

    Examples
    --------
    >>> ParameterDrift(parameter="k_t", per_damage=-0.15).factor(1.0, 0.0)
    0.85
    """

    parameter: str
    per_damage: float = 0.0
    per_kelvin: float = 0.0
    damage_cap: float = 1.5

    def __post_init__(self) -> None:
        if not (isinstance(self.parameter, str) and self.parameter.strip()):
            raise ConfigError(f"ParameterDrift.parameter must be a name; got {self.parameter!r}")
        for name in ("per_damage", "per_kelvin"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and abs(v) <= 10.0):
                raise ConfigError(f"ParameterDrift.{name} must be a number in [-10, 10]; got {v!r}")
        check_positive("ParameterDrift.damage_cap", self.damage_cap)
        if 1.0 + self.per_damage * self.damage_cap <= 0.0:
            raise ConfigError(
                f"ParameterDrift {self.parameter!r}: per_damage = {self.per_damage!r} takes the "
                f"parameter to zero or below before L = {self.damage_cap!r} (damage_cap)"
            )

    def factor(self, damage: float, rise_K: float) -> float:
        """The parameter's factor at damage ``damage`` and temperature rise ``rise_K`` [K]."""
        worn = 1.0 + self.per_damage * min(max(damage, 0.0), self.damage_cap)
        return worn * (1.0 + self.per_kelvin * rise_K)


def _z(rng: np.random.Generator) -> float:
    """A standard normal in units of a 95 % band (1.96 σ), truncated at the band."""
    v = rng.standard_normal() / 1.96
    return float(min(max(v, -1.0), 1.0))


@dataclass(frozen=True, kw_only=True, eq=False)
class ActuatorPopulation:
    """The true actuators of a mission study (module docstring).

    Parameters
    ----------
    build : callable
        ``build(parameters) -> System``: the plant from a mapping of every name in
        ``nominal`` to a value (picklable, to run on a cluster).
    nominal : mapping of str to float
        The plant's named parameters as the controller knows them.
    fault : FaultModel
        The nominal fault model (a frozen dataclass when it has bands).
    plant_bands : mapping of str to float
        Relative 95 % band of each drawn plant parameter (in [0, 1)).
    fault_bands : mapping of str to float
        Relative 95 % band of each drawn field of ``fault``.
    ambient_band_K : float
        95 % band of an Arrhenius fault's ambient temperature [K].
    drift : tuple of ParameterDrift
        How the true plant drifts with the damage and the temperature rise.
    self_heating_per_K : float
        An Arrhenius fault's heating grows by this per kelvin of rise [1/K].

    Raises
    ------
    ConfigError
        If a band, drift or heating names no parameter or is out of its range.

    Examples
    --------
    A first-order plant whose time constant is known within 10 %, worn 20 % slower at
    ``L = 1``:

    >>> from prolong.prognostics.faults import PowerLawWear
    >>> from prolong.systems.linear import LinearPlant
    >>> from prolong.systems.roles import PlantRoles
    >>> def build(p):
    ...     a = -1.0 / p["tau"]
    ...     plant = LinearPlant(A=[[a]], B_r=[[-a]], B_v=np.zeros((1, 0)), C=[[1.0]],
    ...                         D_v=np.zeros((1, 0)), state_names=("y",))
    ...     return System(name="lag", plant=plant, roles=PlantRoles(tracked="y"))
    >>> pop = ActuatorPopulation(
    ...     build=build, nominal={"tau": 0.5}, plant_bands={"tau": 0.1},
    ...     fault=PowerLawWear(driver="y", k_per_s=1e-6), fault_bands={"k_per_s": 0.2},
    ...     drift=(ParameterDrift(parameter="tau", per_damage=0.2),),
    ... )
    >>> truth = pop.draw(np.random.default_rng(1))
    >>> abs(truth.parameters["tau"] / 0.5 - 1) <= 0.1, truth.threshold
    (True, 1.0)
    >>> truth.system(1.0, 0.0).plant.A.round(3)
    array([[-1.638]])
    """

    build: Callable[[Mapping[str, float]], System]
    nominal: Mapping[str, float]
    fault: FaultModel
    plant_bands: Mapping[str, float] = field(default_factory=dict)
    fault_bands: Mapping[str, float] = field(default_factory=dict)
    ambient_band_K: float = 0.0
    drift: tuple[ParameterDrift, ...] = ()
    self_heating_per_K: float = 0.0

    def __post_init__(self) -> None:
        names = set(self.nominal)
        checks = (("plant_bands", self.plant_bands, names),
                  ("fault_bands", self.fault_bands, self._fault_fields()))  # fmt: skip
        for label, bands, known in checks:
            for k, v in bands.items():
                if k not in known:
                    raise ConfigError(
                        f"{label} names {k!r}, which is not a parameter; parameters: "
                        f"{', '.join(sorted(known)) or '(none)'}"
                    )
                if not (isinstance(v, int | float) and 0.0 <= v < 1.0):
                    raise ConfigError(f"{label} {k!r}: a relative band in [0, 1); got {v!r}")
        for d in self.drift:
            if d.parameter not in names:
                raise ConfigError(
                    f"drift names {d.parameter!r}, which is not a plant parameter; "
                    f"parameters: {', '.join(sorted(names)) or '(none)'}"
                )
        thermal = isinstance(self.fault, ArrheniusThermal)
        check_positive("ambient_band_K", self.ambient_band_K, allow_zero=True)
        if not thermal and (self.ambient_band_K or self.self_heating_per_K):
            raise ConfigError(
                "ambient_band_K and self_heating_per_K are an Arrhenius-thermal fault's; "
                f"the fault is {type(self.fault).__name__}"
            )
        if not thermal and any(d.per_kelvin for d in self.drift):
            raise ConfigError(
                "a drift per kelvin needs a fault with a temperature (Arrhenius-thermal); "
                f"the fault is {type(self.fault).__name__}"
            )
        check_positive("self_heating_per_K", self.self_heating_per_K, allow_zero=True)

    def _fault_fields(self) -> set[str]:
        if not dataclasses.is_dataclass(self.fault):
            return set()
        return {
            f.name for f in dataclasses.fields(self.fault)
            if isinstance(getattr(self.fault, f.name), float)
        }  # fmt: skip

    def draw(self, rng: np.random.Generator) -> TrueActuator:
        """One true actuator: the plant's and the fault's banded parameters, then an
        Arrhenius fault's ambient, then the threshold (in that order, from ``rng``)."""
        params = dict(self.nominal)
        for k, band in self.plant_bands.items():
            params[k] = self.nominal[k] * (1.0 + band * _z(rng))
        fault = self.fault
        changes = {k: getattr(fault, k) * (1.0 + band * _z(rng))
                   for k, band in self.fault_bands.items()}  # fmt: skip
        if isinstance(fault, ArrheniusThermal):
            changes["ambient_K"] = fault.ambient_K + self.ambient_band_K * _z(rng)
        if changes:
            fault = dataclasses.replace(fault, **changes)  # type: ignore[type-var]
        zone = fault.zone
        threshold = (
            float(rng.uniform(zone.lower, zone.upper)) if zone.upper > zone.lower else zone.lower
        )
        return TrueActuator(parameters=params, fault=fault, threshold=threshold, population=self)


@dataclass(frozen=True, kw_only=True, eq=False)
class TrueActuator:
    """One drawn actuator: its plant parameters, its fault model and failure threshold.

    Built by :meth:`ActuatorPopulation.draw`; :meth:`system` gives its plant as it has
    drifted.

    Attributes
    ----------
    parameters : mapping of str to float
        Every named plant parameter, as drawn.
    fault : FaultModel
        The fault model with its drawn constants.
    threshold : float
        The damage at which it fails.
    population : ActuatorPopulation
        Where it was drawn from (its build function and drift).

    Examples
    --------
    See :class:`ActuatorPopulation`.
    """

    parameters: Mapping[str, float]
    fault: FaultModel
    threshold: float
    population: ActuatorPopulation

    def system(self, damage: float, rise_K: float) -> System:
        """The true plant at damage ``damage`` and mean temperature rise ``rise_K`` [K] (built
        once when it does not drift)."""
        if not self.population.drift:
            return self._undrifted
        p = dict(self.parameters)
        for d in self.population.drift:
            p[d.parameter] = p[d.parameter] * d.factor(damage, rise_K)
        return self.population.build(p)

    @functools.cached_property
    def _undrifted(self) -> System:
        return self.population.build(dict(self.parameters))

    @property
    def drifts(self) -> bool:
        """Whether the plant changes as the actuator runs."""
        return bool(self.population.drift)

    @property
    def drawn(self) -> dict[str, float]:
        """What was drawn, by name: ``plant.<parameter>``, ``fault.<field>`` (an Arrhenius
        fault's ``fault.ambient_K`` too) and ``threshold``."""
        out = {f"plant.{k}": float(self.parameters[k]) for k in self.population.plant_bands}
        out.update({f"fault.{k}": float(getattr(self.fault, k))
                    for k in self.population.fault_bands})  # fmt: skip
        if isinstance(self.fault, ArrheniusThermal):
            out["fault.ambient_K"] = float(self.fault.ambient_K)
        out["threshold"] = float(self.threshold)
        return out

    def rate_per_h(self, driver: Any, dt: float, damage: float) -> tuple[float, float]:
        """The true damage rate [1/h] and mean temperature rise [K] of a repeated window of
        the driver (:func:`window_rate` with the population's self-heating)."""
        return window_rate(self.fault, driver, dt, damage, self.population.self_heating_per_K)


def window_rate(fault: FaultModel, driver: Any, dt: float, damage: float,
                self_heating_per_K: float = 0.0) -> tuple[float, float]:  # fmt: skip
    """The damage rate [1/h] of ``fault`` under a repeated window of its driver (samples at
    ``dt`` [s], one period, the end point not repeated) at damage ``damage``, and the
    fault's mean temperature rise [K] (0 without a temperature).

    An Arrhenius fault's heating grows by ``self_heating_per_K`` per kelvin of rise (the
    rise solved with the heating it implies); a fault that gives its life only (a ProgPy
    model) gives the curve's first slope.

    Examples
    --------
    >>> from prolong.prognostics.faults import PowerLawWear
    >>> wear = PowerLawWear.from_rating(driver="F", rated_driver=2.0, rated_life_h=1000.0)
    >>> window_rate(wear, np.array([2.0, -2.0]), 0.1, 0.0)
    (0.001, 0.0)
    """
    d = np.asarray(driver, dtype=float)
    if isinstance(fault, ArrheniusThermal):
        hot, rise = _self_heated(fault, float(np.mean(d**2)), self_heating_per_K)
        return float(hot.mean_rate(d, dt, np.zeros(1))[0]) * 3600.0, rise
    mean_rate = getattr(fault, "mean_rate", None)
    if callable(mean_rate):
        return float(mean_rate(d, dt, np.array([damage]))[0]) * 3600.0, 0.0
    curve = fault.life(d, dt, damage)  # a model that gives its life only: the slope
    if curve.is_constant:
        return float(curve.rate_per_h), 0.0
    h = float(curve.t_h[1]) if curve.t_h.size > 1 else 1.0
    return float((curve.at([h])[0] - damage) / h), 0.0


def _self_heated(fault: ArrheniusThermal, m2: float,
                 per_K: float) -> tuple[ArrheniusThermal, float]:  # fmt: skip
    """``fault`` with its heating at the mean temperature rise a driver of mean square
    ``m2`` gives when the heating grows by ``per_K`` per kelvin (the rise solved with the
    heating it implies), and that rise [K]."""
    g = fault.gain_K_per_unit2
    rise = g * m2 / max(1.0 - per_K * g * m2, 1e-6)
    hot = dataclasses.replace(fault, gain_K_per_unit2=g * (1.0 + per_K * rise)) if per_K else fault
    return hot, rise


def warm_up_damage(fault: FaultModel, driver: Any, dt: float, self_heating_per_K: float = 0.0,
                   rise0_K: float = 0.0, *, time_constants: float = 12.0) -> float:  # fmt: skip
    """What the thermal transient from the rise ``rise0_K`` [K] (0: cold) costs against the
    periodic orbit, in damage, under a repeated window of the driver (one period, samples
    at ``dt`` [s]): the transient's damage over ``time_constants`` time constants minus the
    orbit's over the same time (negative from cold; 0 for a fault without a temperature).

    The thermal ODE is linear, so the transient is the orbit plus its initial offset decaying
    with the time constant, exactly; the heating is the orbit's throughout (its
    self-heating at the orbit's rise: a first-order error in ``self_heating_per_K`` times
    the warm-up's own deficit). The excess rate is summed over the samples.

    Examples
    --------
    From cold, an Arrhenius winding ages less than on its orbit while it warms; started on
    the orbit it does not:

    >>> from prolong.prognostics.faults import arrhenius_preset
    >>> fault = arrhenius_preset("dissertation_table_7_3", driver="i")
    >>> d = 6.0 * np.sin(np.linspace(0.0, 2 * np.pi, 50, endpoint=False))
    >>> warm_up_damage(fault, d, 0.01) < 0.0
    True
    >>> cold = warm_up_damage(fault, d, 0.01)
    >>> rise = window_rate(fault, d, 0.01, 0.0)[1]
    >>> abs(warm_up_damage(fault, d, 0.01, rise0_K=rise)) < 0.05 * abs(cold)
    True
    """
    from prolong.prognostics.periodic import periodic_thermal_orbit

    if not isinstance(fault, ArrheniusThermal):
        return 0.0
    d2 = np.asarray(driver, dtype=float) ** 2
    model = _self_heated(fault, float(np.mean(d2)), self_heating_per_K)[0].thermal
    M = d2.size
    orbit = periodic_thermal_orbit(model, d2, dt)  # (M + 1,), the last the first
    periods = max(math.ceil(time_constants * fault.tau_s / (M * dt)), 1)
    t = np.arange(periods * M) * dt
    T_orbit = np.tile(orbit[:-1], periods)
    T = T_orbit + (float(rise0_K) - orbit[0]) * np.exp(-t / fault.tau_s)
    # the difference of two sums on the same samples: their quadrature errors cancel
    excess = model.damage_rate(T, fault.ambient_K) - model.damage_rate(T_orbit, fault.ambient_K)
    return float(np.sum(excess)) * dt
