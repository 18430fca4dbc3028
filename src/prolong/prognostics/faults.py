"""Fault models as data: what a fault needs to say for the PHM module to predict its life.

A fault model names the plant state that drives it (``driver``), its hazard zone, and how
its damage ``L`` (the fraction of life consumed, 0 new, failure inside ``[H_lb, H_ub]``)
grows while a window of the driver repeats (§4.3.3: the duty is taken as repeating until
failure). The answer is a :class:`LifeCurve`: life consumed against time. Rate-based
models (:class:`RateModel`) give the mean damage rate of the repeated window at a damage
level, which may depend on the damage (crack growth, accelerating wear); the curve then
follows from ``t(L) = ∫ dL / rate(L)`` — one quadrature, since the averaged rate depends on
``L`` only.

Two models ship:

* :class:`ArrheniusThermal`: a first-order thermal state heated by the square of the
  driver, ``tau_s dT/dt = -(T - ambient_K) + gain_K_per_unit2 * driver²``, and an
  Arrhenius damage rate ``dL/dt = exp(-activation_K / T) / c0_s``. The winding insulation
  of Appendix E is one preset of it (:func:`arrhenius_preset`), an IEC 60085 thermal class
  another (:func:`insulation_class`).
* :class:`PowerLawWear`: ``dL/dt = k_per_s |driver|^exponent`` (bearings, gears, ball
  screws: L10 life falls as load^-3, ISO 281 / ISO 3408).

Any object with the attributes and the method of :class:`FaultModel` can be used (a
plug-in), and :mod:`prolong.prognostics.progpy_adapter` wraps a NASA ProgPy model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray, check_positive
from prolong.errors import ConfigError, ShapeError
from prolong.prognostics.hazard import HazardZone
from prolong.prognostics.periodic import periodic_damage_rate
from prolong.prognostics.winding import HOUR, WindingInsulationModel, WindingParameters

__all__ = [
    "IEC_60085_CLASSES",
    "ArrheniusThermal",
    "FaultModel",
    "LifeCurve",
    "PowerLawWear",
    "RateModel",
    "arrhenius_preset",
    "insulation_class",
    "life_from_rate",
]

# IEC 60085 thermal classes: the class temperature [°C] at which the insulation system
# is rated for its reference life (20,000 h is the customary reference, IEC 60216).
IEC_60085_CLASSES: dict[str, float] = {
    "Y": 90.0,
    "A": 105.0,
    "E": 120.0,
    "B": 130.0,
    "F": 155.0,
    "H": 180.0,
    "N": 200.0,
    "R": 220.0,
}


@dataclass(frozen=True)
class LifeCurve:
    """Life consumed ``L`` against time ``t`` [h] from ``t = 0`` (where ``L = L0``).

    Either a constant rate (``rate_per_h``; the curve is a line) or a table
    ``(t_h, L)`` increasing in both, linear in between and extended with the last slope.

    Attributes
    ----------
    L0 : float
        Life consumed at ``t = 0`` [-].
    rate_per_h : float
        Constant damage rate [1/h] (``nan`` for a tabulated curve).
    t_h : ndarray, shape (K,)
        Times of the table [h] (empty for a constant-rate curve).
    L : ndarray, shape (K,)
        Life consumed at ``t_h`` [-].

    Examples
    --------
    >>> curve = LifeCurve.constant(0.2, 0.1)
    >>> round(curve.time_to(1.0), 6), curve.at([0.0, 2.0])
    (8.0, array([0.2, 0.4]))
    """

    L0: float
    rate_per_h: float = math.nan
    t_h: FloatArray = field(default_factory=lambda: np.zeros(0))
    L: FloatArray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def constant(cls, L0: float, rate_per_h: float) -> LifeCurve:
        """The line ``L0 + rate t``."""
        return cls(L0=float(L0), rate_per_h=float(rate_per_h))

    @property
    def is_constant(self) -> bool:
        """True for a constant-rate curve."""
        return self.t_h.size == 0

    def time_to(self, level: float) -> float:
        """First time [h] at which ``L`` reaches ``level`` (0 if already there, inf never)."""
        if level <= self.L0:
            return 0.0
        if self.is_constant:
            return (level - self.L0) / self.rate_per_h if self.rate_per_h > 0 else math.inf
        if level > self.L[-1]:
            slope = _end_slope(self.t_h, self.L)
            return float(self.t_h[-1] + (level - self.L[-1]) / slope) if slope > 0 else math.inf
        return float(np.interp(level, self.L, self.t_h))

    def at(self, horizon_h: ArrayLike) -> FloatArray:
        """``L`` at the horizons ``horizon_h`` [h]."""
        h = np.asarray(horizon_h, dtype=float)
        if self.is_constant:
            return np.asarray(self.L0 + self.rate_per_h * h)
        inside = np.interp(h, self.t_h, self.L)
        beyond = self.L[-1] + _end_slope(self.t_h, self.L) * (h - self.t_h[-1])
        return np.asarray(np.where(h > self.t_h[-1], beyond, inside))


def _end_slope(t: FloatArray, L: FloatArray) -> float:
    dt = float(t[-1] - t[-2])
    return float((L[-1] - L[-2]) / dt) if dt > 0 else 0.0


@runtime_checkable
class FaultModel(Protocol):
    """What the PHM module needs of a fault.

    Attributes
    ----------
    name : str
        Name of the fault mode (unique on a plant).
    driver : str
        Name of the plant state that drives it.
    zone : HazardZone
        Failure when the damage enters ``[H_lb, H_ub]``.

    Examples
    --------
    A shipped model satisfies the protocol:

    >>> isinstance(PowerLawWear(driver="F", k_per_s=1e-6), FaultModel)
    True
    """

    @property
    def name(self) -> str:
        """Name of the fault mode."""
        ...

    @property
    def driver(self) -> str:
        """Name of the state that drives it."""
        ...

    @property
    def zone(self) -> HazardZone:
        """Hazard zone of the damage."""
        ...

    def life(self, driver: FloatArray, dt: float, L0: float) -> LifeCurve:
        """Life consumed from ``L0`` if the window ``driver`` (M samples at ``dt`` [s],
        one period of the duty) repeats."""
        ...


class RateModel(Protocol):
    """A fault whose damage rate, averaged over one period of the duty, depends on ``L`` only.

    Attributes
    ----------
    damage_dependent : bool
        Whether the mean rate depends on the damage ``L`` (else it is evaluated once).

    Examples
    --------
    >>> wear = PowerLawWear(driver="F", k_per_s=1e-6)
    >>> wear.damage_dependent, wear.mean_rate(np.array([2.0, -2.0]), 0.1, np.array([0.0]))
    (False, array([8.e-06]))
    """

    @property
    def damage_dependent(self) -> bool:
        """Whether the mean rate depends on the damage (else it is evaluated once)."""
        ...

    def mean_rate(self, driver: FloatArray, dt: float, L: FloatArray) -> FloatArray:
        """Mean damage rate [1/s] over the repeated window at damage levels ``L`` (K,)."""
        ...


def _window(driver: ArrayLike) -> FloatArray:
    d = np.asarray(driver, dtype=float)
    if d.ndim != 1 or d.size < 1:
        raise ShapeError(f"the driver window has shape {d.shape}; expected (M,) with M >= 1")
    if not np.all(np.isfinite(d)):
        raise ConfigError("the driver window contains NaN or infinite values")
    return d


def life_from_rate(
    model: RateModel, driver: FloatArray, dt: float, L0: float, L_end: float, *, points: int = 400
) -> LifeCurve:
    """The life curve of a rate model from ``L0`` up to ``L_end``.

    Constant rate: a line. Damage-dependent: ``t(L) = ∫_{L0}^{L} dL' / rate(L')`` by the
    trapezoidal rule on ``points`` levels spaced finer near ``L0`` (where a crack-like rate
    is smallest and the time is spent); a level where the rate vanishes is never reached.

    Parameters
    ----------
    model : RateModel
        The fault's mean damage rate.
    driver : ndarray, shape (M,)
        One period of the driving state, in its own unit.
    dt : float
        Sample step of ``driver`` [s].
    L0 : float
        Life consumed at the start [-].
    L_end : float
        Life consumed up to which the curve is tabulated [-] (damage-dependent rates).
    points : int
        Number of damage levels of the quadrature (damage-dependent rates).

    Returns
    -------
    LifeCurve
        Life consumed against time [h].

    Raises
    ------
    ShapeError
        If ``driver`` is not a non-empty 1-D array.
    ConfigError
        If ``driver`` is not finite or the model's rates are not finite or misshaped.

    Examples
    --------
    >>> wear = PowerLawWear.from_rating(driver="F", rated_driver=2.0, rated_life_h=1000.0)
    >>> round(life_from_rate(wear, np.array([4.0]), 0.1, 0.0, 1.0).time_to(1.0), 6)
    125.0
    """
    d = _window(driver)
    if not model.damage_dependent:
        return LifeCurve.constant(L0, float(model.mean_rate(d, dt, np.array([L0]))[0]) * HOUR)
    top = max(float(L_end), float(L0) + 1e-9)
    s = np.linspace(0.0, 1.0, int(points)) ** 2
    L = float(L0) + (top - float(L0)) * s
    rate = np.asarray(model.mean_rate(d, dt, L), dtype=float) * HOUR
    if rate.shape != L.shape or not np.all(np.isfinite(rate)):
        raise ConfigError("a fault model's mean_rate returned non-finite or wrongly shaped rates")
    with np.errstate(divide="ignore"):
        inv = np.where(rate > 0, 1.0 / np.maximum(rate, 1e-300), np.inf)
    seg = 0.5 * (inv[1:] + inv[:-1]) * np.diff(L)
    t = np.concatenate([[0.0], np.cumsum(seg)])
    finite = np.isfinite(t)
    return LifeCurve(L0=float(L0), t_h=t[finite], L=L[finite])


def _zone(zone: HazardZone | tuple[float, float]) -> HazardZone:
    return zone if isinstance(zone, HazardZone) else HazardZone(*zone)


@dataclass(frozen=True, kw_only=True)
class ThermalArrheniusParameters:
    """The constants of :class:`ArrheniusThermal` in the form the thermal numerics read."""

    tau_s: float  # thermal time constant [s]
    thermal_gain: float  # steady temperature rise per unit squared driver [K/unit²]
    activation_temperature: float  # E_a / k_B [K]
    c0_s: float  # Arrhenius life constant [s]

    @property
    def heating_per_unit2(self) -> float:
        """``gain / tau`` [K/(s unit²)]: the heating term of the thermal ODE."""
        return self.thermal_gain / self.tau_s


@dataclass(frozen=True, kw_only=True)
class ArrheniusThermal:
    """A thermal Arrhenius fault: ``tau dT/dt = -(T - T_a) + g d²``, ``dL/dt = e^{-T_act/T}/c0``.

    Parameters
    ----------
    driver : str
        Name of the state ``d`` that heats (e.g. the motor current).
    tau_s : float
        Thermal time constant [s] (Appendix E: ``R_wa C_wa`` = 7.5 s).
    gain_K_per_unit2 : float
        Steady temperature rise per unit mean squared driver [K/unit²] (``R_wa R_0``).
    activation_K : float
        Activation temperature ``E_a / k_B`` [K].
    c0_s : float
        Arrhenius life constant [s]: the life at temperature ``T`` is ``c0 e^{T_act/T}``.
    ambient_K : float
        Ambient temperature [K].
    zone : HazardZone or (float, float)
        Hazard zone of ``L`` (default ``[1, 1]``: failure when the life is consumed).
    name : str
        Name of the fault mode.

    Raises
    ------
    ConfigError
        If a constant is not finite and positive.

    Examples
    --------
    Class F insulation held at its class temperature (155 °C) lasts its 20,000 h:

    >>> act, c0 = insulation_class("F")
    >>> fault = ArrheniusThermal(
    ...     driver="i", tau_s=7.5, gain_K_per_unit2=0.12, activation_K=act, c0_s=c0,
    ...     ambient_K=428.15,
    ... )
    >>> round(fault.life(np.zeros(4), 0.1, 0.0).time_to(1.0), 3)
    20000.0
    """

    driver: str
    tau_s: float
    gain_K_per_unit2: float
    activation_K: float
    c0_s: float
    ambient_K: float = 300.0
    zone: HazardZone = field(default_factory=lambda: HazardZone(1.0, 1.0))
    name: str = "arrhenius_thermal"

    def __post_init__(self) -> None:
        for attr in ("tau_s", "gain_K_per_unit2", "activation_K", "c0_s", "ambient_K"):
            check_positive(f"ArrheniusThermal.{attr}", getattr(self, attr))
        object.__setattr__(self, "zone", _zone(self.zone))

    @classmethod
    def from_winding(
        cls, params: WindingParameters, *, driver: str, ambient_K: float, zone: HazardZone
    ) -> ArrheniusThermal:
        """The winding insulation of Appendix E (Table E.1) as a thermal Arrhenius fault."""
        return cls(
            driver=driver,
            tau_s=params.tau_s,
            gain_K_per_unit2=params.thermal_gain,
            activation_K=params.activation_temperature,
            c0_s=params.c0_s,
            ambient_K=ambient_K,
            zone=zone,
            name="winding_insulation",
        )

    @property
    def thermal(self) -> WindingInsulationModel:
        """The exact thermal/damage numerics of Appendix E with these constants."""
        return WindingInsulationModel(
            ThermalArrheniusParameters(  # type: ignore[arg-type]
                tau_s=self.tau_s,
                thermal_gain=self.gain_K_per_unit2,
                activation_temperature=self.activation_K,
                c0_s=self.c0_s,
            )
        )

    @property
    def damage_dependent(self) -> bool:
        """The Arrhenius rate depends on the temperature only."""
        return False

    def mean_rate(self, driver: FloatArray, dt: float, L: FloatArray) -> FloatArray:
        """Mean rate [1/s] on the periodic thermal orbit of the repeated window."""
        d = _window(driver)
        rate = periodic_damage_rate(self.thermal, d**2, dt, self.ambient_K)
        return np.full(np.shape(L), rate)

    def life(self, driver: FloatArray, dt: float, L0: float) -> LifeCurve:
        """Life consumed from ``L0`` under the repeated window (a line)."""
        return life_from_rate(self, driver, dt, L0, self.zone.upper)


def insulation_class(
    name: str, *, life_h: float = 20_000.0, halving_K: float = 10.0
) -> tuple[float, float]:
    """``(activation_K, c0_s)`` of an IEC 60085 thermal class.

    The class temperature ``T_c`` is taken as the temperature at which the insulation lasts
    ``life_h`` (20,000 h: the temperature-index convention of IEC 60216 for materials, an
    assumption for an insulation system), and the life halves from ``T_c`` to
    ``T_c + halving_K`` (the 10 K rule of thumb; IEC 60216 measures a halving interval per
    material). With Arrhenius ageing the activation temperature is then
    ``ln 2 · T_c (T_c + Δ) / Δ`` and ``c0 = life_h · 3600 / exp(T_act / T_c)``; further
    10 K steps change the life by slightly less (1.93 from ``T_c + 10`` to ``T_c + 20``).

    Parameters
    ----------
    name : str
        The class letter, a key of :data:`IEC_60085_CLASSES` (``"Y"`` ... ``"R"``).
    life_h : float
        Life at the class temperature [h].
    halving_K : float
        Temperature rise that halves the life [K].

    Returns
    -------
    activation_K : float
        Activation temperature ``E_a / k_B`` [K].
    c0_s : float
        Arrhenius life constant [s].

    Raises
    ------
    ConfigError
        If the class is unknown, ``life_h`` or ``halving_K`` is not positive, or they give
        no finite constants.

    Examples
    --------
    >>> act, c0 = insulation_class("F")
    >>> round(act, 3), f"{c0:.4g}"
    (13003.02, '4.653e-06')
    """
    if name not in IEC_60085_CLASSES:
        known = ", ".join(repr(k) for k in IEC_60085_CLASSES)
        raise ConfigError(f"unknown IEC 60085 insulation class {name!r}; choose one of {known}")
    check_positive("life_h", life_h)
    check_positive("halving_K", halving_K)
    T_c = IEC_60085_CLASSES[name] + 273.15
    activation = math.log(2.0) * T_c * (T_c + halving_K) / halving_K
    try:
        c0 = life_h * HOUR / math.exp(activation / T_c)
    except OverflowError:
        c0 = 0.0
    if not (math.isfinite(activation) and c0 > 0):
        raise ConfigError(
            f"halving_K = {halving_K!r} and life_h = {life_h!r} give no finite Arrhenius "
            "constants (the life would halve faster than floating point can follow)"
        )
    return activation, c0


def arrhenius_preset(name: str, *, driver: str, ambient_K: float = 300.0) -> ArrheniusThermal:
    """The winding-insulation presets of Appendix E (``dissertation_table_7_3``,
    ``as_printed``, ``as_printed_seconds``; see :mod:`prolong.prognostics.presets`).

    Parameters
    ----------
    name : str
        Name of the preset.
    driver : str
        Name of the plant state that heats the winding (the motor current).
    ambient_K : float
        Ambient temperature [K].

    Returns
    -------
    ArrheniusThermal
        The preset's winding insulation, with the preset's hazard zone.

    Raises
    ------
    ConfigError
        If the preset is unknown.

    Examples
    --------
    >>> fault = arrhenius_preset("dissertation_table_7_3", driver="i_m")
    >>> fault.name, fault.tau_s, fault.zone.upper
    ('winding_insulation', 7.5, 1.232967)
    """
    from prolong.prognostics.presets import prognostic_preset

    p = prognostic_preset(name)
    return ArrheniusThermal.from_winding(p.params, driver=driver, ambient_K=ambient_K, zone=p.zone)


@dataclass(frozen=True, kw_only=True)
class PowerLawWear:
    """Wear under load: ``dL/dt = k |d|^m`` (ISO 281 / ISO 3408: L10 life ∝ load^-3).

    Parameters
    ----------
    driver : str
        Name of the state ``d`` that loads the part (a force, a torque, a current).
    k_per_s : float
        Rate constant [1/(s unit^m)]: at a constant ``|d|`` the life is ``1/(k |d|^m)`` s.
    exponent : float
        ``m`` (3 for ball bearings and ball screws, 10/3 for roller bearings).
    zone : HazardZone or (float, float)
        Hazard zone of ``L`` (default ``[1, 1]``: failure when the life is consumed).
    name : str
        Name of the fault mode.

    Raises
    ------
    ConfigError
        If ``k_per_s`` or ``exponent`` is not finite and positive.

    Examples
    --------
    Rated for 1000 h at a constant load of 2 units, the part lasts 1000 h at that load:

    >>> wear = PowerLawWear.from_rating(driver="F", rated_driver=2.0, rated_life_h=1000.0)
    >>> round(wear.life(np.array([2.0, -2.0]), 0.1, 0.0).time_to(1.0), 6)
    1000.0
    """

    driver: str
    k_per_s: float
    exponent: float = 3.0
    zone: HazardZone = field(default_factory=lambda: HazardZone(1.0, 1.0))
    name: str = "power_law_wear"

    def __post_init__(self) -> None:
        check_positive("PowerLawWear.k_per_s", self.k_per_s)
        check_positive("PowerLawWear.exponent", self.exponent)
        object.__setattr__(self, "zone", _zone(self.zone))

    @classmethod
    def from_rating(
        cls,
        *,
        driver: str,
        rated_driver: float,
        rated_life_h: float,
        exponent: float = 3.0,
        zone: HazardZone | tuple[float, float] = (1.0, 1.0),
        name: str = "power_law_wear",
    ) -> PowerLawWear:
        """The rate constant from a rating: ``rated_life_h`` at a constant ``rated_driver``."""
        check_positive("rated_driver", rated_driver)
        check_positive("rated_life_h", rated_life_h)
        check_positive("exponent", exponent)
        try:
            k = 1.0 / (rated_life_h * HOUR * rated_driver**exponent)
        except (OverflowError, ZeroDivisionError):
            k = math.nan
        if not (math.isfinite(k) and k > 0):
            raise ConfigError(
                f"rated_driver = {rated_driver!r} and rated_life_h = {rated_life_h!r} with "
                f"exponent {exponent!r} give no finite, positive rate constant"
            )
        return cls(driver=driver, k_per_s=k, exponent=exponent, zone=_zone(zone), name=name)

    @property
    def damage_dependent(self) -> bool:
        """The wear rate depends on the load only."""
        return False

    def mean_rate(self, driver: FloatArray, dt: float, L: FloatArray) -> FloatArray:
        """``k`` times the mean of ``|d|^m`` over the window (closed period: sample mean)."""
        d = _window(driver)
        return np.full(np.shape(L), self.k_per_s * float(np.mean(np.abs(d) ** self.exponent)))

    def life(self, driver: FloatArray, dt: float, L0: float) -> LifeCurve:
        """Life consumed from ``L0`` under the repeated window (a line)."""
        return life_from_rate(self, driver, dt, L0, self.zone.upper)
