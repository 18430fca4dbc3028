"""Winding-insulation fault-growth model of the EMA motor, Appendix E.

Thermal state (E.2), with the winding-to-ambient temperature ``T_wa = T_w - T_a``:

.. math:: \\dot T_{wa} = -(R_{wa} C_{wa})^{-1} T_{wa} + (R_0 / C_{wa})\\, i_m^2

Arrhenius life (E.3) and damage, the fraction of life consumed (E.4)-(E.7):

.. math:: t_{life}(T_w) = c_0 \\exp\\big(E_a / (k_B T_w)\\big), \\qquad
          \\dot L = c_0^{-1} \\exp\\big(-E_a / (k_B (T_{wa} + T_a))\\big)

Feature (E.8): :math:`f_p = T_{wa}`. The thermal state is linear and is integrated
exactly for any step; the damage over a step is a Gauss-Legendre quadrature of
the rate along that exact thermal solution, so steps of minutes or hours stay
accurate over horizons of 10^4 h. The printed discrete form (E.10) uses a forward
Euler step, which is unstable for steps longer than ``2 R_wa C_wa`` (15 s); it is
kept as :meth:`WindingInsulationModel.step_euler` for comparison only.

Time is in seconds inside the model; lives are reported in hours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray, check_positive, named
from prolong.errors import ConfigError, ShapeError
from prolong.systems.discretize import Hold, parse_hold

__all__ = [
    "HOUR",
    "PRESETS",
    "MeasurementNoise",
    "WindingInsulationModel",
    "WindingParameters",
    "WindingState",
    "preset",
]

HOUR = 3600.0  # seconds per hour
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)


def _p(value: float, unit: str, description: str) -> float:
    return field(default=value, metadata={"unit": unit, "description": description})


@dataclass(frozen=True, kw_only=True)
class WindingParameters:
    """Table E.1: parameters of the winding-insulation prognostic model.

    ``c0_s`` is the Arrhenius life constant in **seconds**; Table E.1 prints
    ``c_0 = 3.174e-5`` with the unit ``hr^-1``, which cannot be right since
    (E.3) makes ``c_0`` a time. See :data:`PRESETS` for the readings offered.

    Attributes
    ----------
    c0_s : float
        Arrhenius life constant ``c_0`` of (E.3) [s].
    k_B : float
        Boltzmann's constant [eV/K] (Table E.1's rounding, 8.62e-5).
    C_wa : float
        Thermal capacitance of the windings [J/K].
    E_a : float
        Activation energy [eV].
    R_0 : float
        Winding resistance [ohm].
    R_wa : float
        Winding-to-ambient thermal resistance [K/W].

    Raises
    ------
    ConfigError
        If a parameter is not finite and positive.

    Examples
    --------
    >>> p = WindingParameters()
    >>> round(p.tau_s, 6), round(p.thermal_gain, 6), round(p.activation_temperature, 3)
    (7.5, 0.12, 9280.742)
    """

    c0_s: float = _p(3.174e-5 * 3600.0, "s", "Arrhenius life constant c0 of (E.3)")
    k_B: float = _p(8.62e-5, "eV/K", "Boltzmann's constant (Table E.1's rounding)")
    C_wa: float = _p(1.00e1, "J/K", "thermal capacitance of the windings, W/(K/s)")
    E_a: float = _p(8.00e-1, "eV", "activation energy")
    R_0: float = _p(1.60e-1, "ohm", "winding resistance")
    R_wa: float = _p(7.50e-1, "K/W", "winding-to-ambient thermal resistance")

    def __post_init__(self) -> None:
        for f in fields(self):
            check_positive(f"WindingParameters.{f.name}", getattr(self, f.name))

    @property
    def tau_s(self) -> float:
        """Thermal time constant ``R_wa C_wa`` [s]."""
        return self.R_wa * self.C_wa

    @property
    def thermal_gain(self) -> float:
        """Steady-state temperature rise per unit mean squared current ``R_wa R_0`` [K/A^2]."""
        return self.R_wa * self.R_0

    @property
    def heating_per_unit2(self) -> float:
        """Heating term of (E.2), ``R_0 / C_wa`` [K/(s A^2)]."""
        return self.R_0 / self.C_wa

    @property
    def activation_temperature(self) -> float:
        """``E_a / k_B`` [K]."""
        return self.E_a / self.k_B

    def life_h(self, T_w: ArrayLike) -> FloatArray:
        """Arrhenius life (E.3) at constant winding temperature ``T_w`` [K], in hours."""
        T = np.asarray(T_w, dtype=float)
        return np.asarray(self.c0_s * np.exp(self.activation_temperature / T) / HOUR)


# Calibrated so that the dissertation's own worst-case current at 2 Hz, 60 deg and
# T_load = 0.1 in*lbf (eq. 7.13-7.15 and 7.19) consumes the life (L = 1) in the
# 5.46e3 h of Table 7.3; derivation in docs/prognostics.md and
# prolong.prognostics.calibration.calibrate_table_7_3, which a test re-runs.
_C0_TABLE_7_3_S = 1.302066085e-06

PRESETS: dict[str, WindingParameters] = {
    # Table E.1 as printed, c0 read as hours (the unit (E.3) requires): ~6e8 h life.
    "as_printed": WindingParameters(c0_s=3.174e-5 * HOUR),
    # Table E.1's number read as seconds: ~1.8e5 h life at the same operating point.
    "as_printed_seconds": WindingParameters(c0_s=3.174e-5),
    # c0 calibrated to Table 7.3 (t_RUL = 5.46e3 h at 0.1 in*lbf); other constants as printed.
    "dissertation_table_7_3": WindingParameters(c0_s=_C0_TABLE_7_3_S),
}


def preset(name: str) -> WindingParameters:
    """Return the named parameter preset; see :data:`PRESETS`.

    Parameters
    ----------
    name : str
        ``"as_printed"``, ``"as_printed_seconds"`` or ``"dissertation_table_7_3"``.

    Returns
    -------
    WindingParameters
        The preset's Table E.1 constants.

    Raises
    ------
    ConfigError
        If the name is not a preset.

    Examples
    --------
    >>> preset("as_printed_seconds").c0_s
    3.174e-05
    """
    return named("prognostic preset", PRESETS, name)


class WindingState(NamedTuple):
    """State of the prognostic model: temperature rise [K] and damage [-] (arrays broadcast).

    Attributes
    ----------
    T_wa : ndarray
        Winding-to-ambient temperature rise ``T_w - T_a`` [K].
    L : ndarray
        Damage, the fraction of life consumed [-].

    Examples
    --------
    >>> state = WindingState(np.asarray(10.0), np.asarray(0.5))
    >>> float(state.T_wa), float(state.L)
    (10.0, 0.5)
    """

    T_wa: FloatArray
    L: FloatArray


@dataclass(frozen=True, kw_only=True)
class MeasurementNoise:
    """Additive zero-mean Gaussian noise of (E.10), per step (standard deviations).

    Attributes
    ----------
    sigma_T : float
        Thermal process noise ``n_1,1`` [K].
    sigma_L : float
        Damage process noise ``n_1,2`` [-].
    sigma_f : float
        Feature measurement noise ``n_2`` [K].

    Raises
    ------
    ConfigError
        If a standard deviation is negative or not finite.

    Examples
    --------
    >>> MeasurementNoise(sigma_T=0.1)
    MeasurementNoise(sigma_T=0.1, sigma_L=0.0, sigma_f=0.0)
    """

    sigma_T: float = 0.0  # thermal process noise n_1,1 [K]
    sigma_L: float = 0.0  # damage process noise n_1,2 [-]
    sigma_f: float = 0.0  # feature measurement noise n_2 [K]

    def __post_init__(self) -> None:
        for f in fields(self):
            check_positive(f"MeasurementNoise.{f.name}", getattr(self, f.name), allow_zero=True)


@dataclass(frozen=True)
class WindingInsulationModel:
    """The prognostic model (E.9) and its exact discrete form.

    Parameters
    ----------
    params : WindingParameters
        Table E.1 constants (a preset from :data:`PRESETS` or your own); any object with
        ``tau_s``, ``thermal_gain``, ``heating_per_unit2``, ``activation_temperature`` and
        ``c0_s`` will do (:class:`prolong.prognostics.faults.ArrheniusThermal` passes its own).

    Examples
    --------
    The temperature rise under a constant 5 A, one time constant (7.5 s) per step:

    >>> model = WindingInsulationModel(preset("dissertation_table_7_3"))
    >>> model.thermal_trajectory(0.0, np.full(3, 25.0), 7.5).round(6)
    array([0.      , 1.896362, 2.593994])
    """

    params: WindingParameters = field(default_factory=WindingParameters)

    # ----------------------------------------------------- continuous (E.9)
    def damage_rate(self, T_wa: ArrayLike, T_a: ArrayLike) -> FloatArray:
        """:math:`\\dot L` of (E.7) [1/s]."""
        T_w = np.asarray(T_wa, dtype=float) + np.asarray(T_a, dtype=float)
        p = self.params
        return np.asarray(np.exp(-p.activation_temperature / T_w) / p.c0_s)

    def derivatives(
        self, state: WindingState, i_m2: ArrayLike, T_a: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Right-hand side of (E.9): ``(dT_wa/dt [K/s], dL/dt [1/s])``."""
        p = self.params
        T_wa = np.asarray(state.T_wa, dtype=float)
        dT = -T_wa / p.tau_s + p.heating_per_unit2 * np.asarray(i_m2, dtype=float)
        return np.asarray(dT), self.damage_rate(T_wa, T_a)

    # ------------------------------------------------------ exact stepping
    def thermal_coefficients(self, dt: float, hold: str | Hold = Hold.FOH) -> tuple[float, ...]:
        """``(a, b0, b1)`` with ``T[k+1] = a T[k] + b0 i2[k] + b1 i2[k+1]``, exact.

        ``hold`` says how the squared current ``i2`` varies within the step:
        constant (``zoh``) or linear (``foh``).
        """
        dt = check_positive("dt", dt)
        hold = parse_hold(hold)
        p = self.params
        x = dt / p.tau_s
        one_minus_a = -math.expm1(-x)
        a = math.exp(-x)
        K = p.thermal_gain
        if hold is Hold.ZOH:
            return a, K * one_minus_a, 0.0
        frac = one_minus_a / x  # (1 - a) tau / dt, accurate for small x
        return a, K * (frac - a), K * (1.0 - frac)

    def thermal_trajectory(
        self, T0: float, i_m2: ArrayLike, dt: float, hold: str | Hold = Hold.FOH
    ) -> FloatArray:
        """Exact ``T_wa`` at the samples of ``i_m2`` (shape (N,)), starting from ``T0``."""
        i2 = np.asarray(i_m2, dtype=float)
        if i2.ndim != 1 or i2.size < 1:
            raise ShapeError(f"i_m2 has shape {i2.shape}; expected (N,) with N >= 1")
        a, b0, b1 = self.thermal_coefficients(dt, hold)
        drive = np.empty_like(i2)
        drive[0] = 0.0
        drive[1:] = b0 * i2[:-1] + b1 * i2[1:]
        import scipy.signal  # loaded when first used (import prolong stays fast)

        out, _ = scipy.signal.lfilter([1.0], [1.0, -a], drive[1:], zi=[a * float(T0)])
        return np.concatenate([[float(T0)], out])

    def step(
        self,
        state: WindingState,
        i2_k: ArrayLike,
        i2_k1: ArrayLike | None,
        dt: float,
        T_a: ArrayLike,
        *,
        hold: str | Hold = Hold.FOH,
        noise: MeasurementNoise | None = None,
        rng: np.random.Generator | None = None,
    ) -> tuple[WindingState, FloatArray]:
        """One step of the discrete model (E.10), with an exact thermal update.

        Parameters
        ----------
        state : WindingState
            ``(T_wa[k], L[k])``; arrays broadcast (one entry per Monte Carlo sample).
        i2_k, i2_k1 : array_like
            Squared motor current [A^2] at the start and end of the step (``i2_k1`` is
            ignored, and may be None, for ``hold="zoh"``).
        dt : float
            Step [s], any size.
        T_a : array_like
            Ambient temperature [K], constant over the step.
        noise, rng :
            Additive Gaussian noise of (E.10); both or neither.

        Returns
        -------
        (WindingState, ndarray)
            The state at ``k+1`` and the measured feature ``f_p[k+1]``.
        """
        hold = parse_hold(hold)
        if noise is not None and rng is None:
            raise ConfigError("noise needs an rng (np.random.default_rng(seed))")
        T0 = np.asarray(state.T_wa, dtype=float)
        P0 = np.asarray(i2_k, dtype=float)
        P1 = P0 if hold is Hold.ZOH or i2_k1 is None else np.asarray(i2_k1, dtype=float)
        a, b0, b1 = self.thermal_coefficients(dt, hold)
        T1 = a * T0 + b0 * P0 + b1 * P1
        # damage: Gauss-Legendre along the exact intra-step solution T(s)
        p = self.params
        s = 0.5 * dt * (_GL_NODES + 1.0)
        a_s = np.exp(-s / p.tau_s)
        K = p.thermal_gain
        slope = (P1 - P0) / dt if hold is Hold.FOH else np.zeros_like(P0)
        Ts = (
            T0[..., None] * a_s
            + K * P0[..., None] * (1.0 - a_s)
            + K * slope[..., None] * (s - p.tau_s * (1.0 - a_s))
        )
        dL = 0.5 * dt * np.sum(_GL_WEIGHTS * self.damage_rate(Ts, np.asarray(T_a)[..., None]), -1)
        L1 = np.asarray(state.L, dtype=float) + dL
        f = T1
        if noise is not None and rng is not None:
            T1 = T1 + noise.sigma_T * rng.standard_normal(np.shape(T1))
            L1 = L1 + noise.sigma_L * rng.standard_normal(np.shape(L1))
            f = T1 + noise.sigma_f * rng.standard_normal(np.shape(T1))
        return WindingState(np.asarray(T1), np.asarray(L1)), np.asarray(f)

    def step_euler(
        self, state: WindingState, i2_k: ArrayLike, dt: float, T_a: ArrayLike
    ) -> WindingState:
        """(E.10) exactly as printed: a forward-Euler step (noise-free).

        Unstable for ``dt > 2 R_wa C_wa``; use :meth:`step` for real work.
        """
        p = self.params
        T0 = np.asarray(state.T_wa, dtype=float)
        T1 = (1.0 - dt / p.tau_s) * T0 + dt * p.heating_per_unit2 * np.asarray(i2_k, dtype=float)
        L1 = np.asarray(state.L, dtype=float) + dt * self.damage_rate(T0, T_a)
        return WindingState(np.asarray(T1), np.asarray(L1))

    def simulate(
        self,
        i_m2: ArrayLike,
        dt: float,
        T_a: float,
        *,
        initial: WindingState | None = None,
        hold: str | Hold = Hold.FOH,
        noise: MeasurementNoise | None = None,
        rng: np.random.Generator | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Run the model over squared-current samples ``i_m2`` (shape (N,)).

        Returns
        -------
        T_wa, L, f_p : ndarray, shape (N,)
            Temperature rise [K], damage [-] and measured feature [K] at each sample.
        """
        i2 = np.asarray(i_m2, dtype=float)
        if i2.ndim != 1 or i2.size < 1:
            raise ShapeError(f"i_m2 has shape {i2.shape}; expected (N,) with N >= 1")
        N = i2.size
        state = initial or WindingState(np.asarray(0.0), np.asarray(0.0))
        if noise is None:
            T = self.thermal_trajectory(float(state.T_wa), i2, dt, hold)
            dL = self._step_damage(T[:-1], i2[:-1], i2[1:], dt, T_a, hold)
            L = float(state.L) + np.concatenate([[0.0], np.cumsum(dL)])
            return T, L, T.copy()
        T, L, f = np.empty(N), np.empty(N), np.empty(N)
        T[0], L[0], f[0] = float(state.T_wa), float(state.L), float(state.T_wa)
        for k in range(N - 1):
            state, fk = self.step(state, i2[k], i2[k + 1], dt, T_a, hold=hold, noise=noise, rng=rng)
            T[k + 1], L[k + 1], f[k + 1] = float(state.T_wa), float(state.L), float(fk)
        return T, L, f

    def _step_damage(
        self,
        T0: FloatArray,
        P0: FloatArray,
        P1: FloatArray,
        dt: float,
        T_a: float,
        hold: str | Hold,
    ) -> FloatArray:
        new, _ = self.step(WindingState(T0, np.zeros_like(T0)), P0, P1, dt, T_a, hold=hold)
        return np.asarray(new.L)
