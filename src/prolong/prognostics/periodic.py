"""Periodic steady state of the thermal model and the damage rate of a repeated duty.

A duty cycle lasts seconds while a life lasts thousands of hours. For a periodic
squared current (or a finite profile repeated, as Fig. 7.13 does) the thermal
state converges to a periodic orbit with time constant ``R_wa C_wa`` (7.5 s); on
that orbit the damage grows by the same amount every period. The orbit follows
in closed form from the exact one-period map ``T(P) = a^M T(0) + c``, so the
life under such a duty is exact and costs one pass over one period.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray, check_positive
from prolong.errors import ShapeError
from prolong.prognostics.winding import HOUR, WindingInsulationModel, WindingState
from prolong.systems.discretize import Hold

__all__ = ["life_under_periodic_duty_h", "periodic_damage_rate", "periodic_thermal_orbit"]


def _period_samples(i_m2_period: ArrayLike) -> FloatArray:
    i2 = np.asarray(i_m2_period, dtype=float)
    if i2.ndim != 1 or i2.size < 1:
        raise ShapeError(f"i_m2_period has shape {i2.shape}; expected (M,) with M >= 1")
    return np.concatenate([i2, i2[:1]])  # close the period: sample M is sample 0


def periodic_thermal_orbit(
    model: WindingInsulationModel, i_m2_period: ArrayLike, dt: float, hold: str | Hold = Hold.FOH
) -> FloatArray:
    """``T_wa`` on the periodic orbit at ``t = 0, dt, ..., M dt`` (shape (M+1,)).

    ``i_m2_period`` holds M samples of the squared current over one period
    ``[0, M dt)``; the signal is taken as repeating with period ``M dt``.

    Parameters
    ----------
    model : WindingInsulationModel
        The prognostic model (E.9).
    i_m2_period : array_like, shape (M,)
        Squared motor current over one period [A^2].
    dt : float
        Sample step [s], > 0.
    hold : {"foh", "zoh"}
        How the squared current varies between samples.

    Returns
    -------
    ndarray, shape (M+1,)
        Temperature rise ``T_wa`` [K] on the orbit; the last sample equals the first.

    Raises
    ------
    ConfigError
        If ``dt`` is not positive or ``hold`` is not a hold.
    ShapeError
        If ``i_m2_period`` is not a non-empty 1-D array.

    Examples
    --------
    A constant 5 A settles at ``R_wa R_0 i^2 = 3 K``:

    >>> model = WindingInsulationModel()
    >>> periodic_thermal_orbit(model, np.full(4, 25.0), 0.1).round(6)
    array([3., 3., 3., 3., 3.])
    """
    dt = check_positive("dt", dt)
    i2 = _period_samples(i_m2_period)
    a, _, _ = model.thermal_coefficients(dt, hold)
    from_zero = model.thermal_trajectory(0.0, i2, dt, hold)
    aM = a ** (i2.size - 1)
    one_minus = 1.0 - aM
    if one_minus < 1e-8:  # a period much shorter than the time constant: 1 - a^M loses digits
        one_minus = -math.expm1((i2.size - 1) * math.log(a))
    T0 = from_zero[-1] / one_minus
    return model.thermal_trajectory(T0, i2, dt, hold)


def periodic_damage_rate(
    model: WindingInsulationModel,
    i_m2_period: ArrayLike,
    dt: float,
    T_a: float,
    hold: str | Hold = Hold.FOH,
) -> float:
    """Mean damage rate :math:`\\bar{\\dot L}` [1/s] on the periodic orbit.

    Parameters
    ----------
    model : WindingInsulationModel
        The prognostic model (E.9).
    i_m2_period : array_like, shape (M,)
        Squared motor current over one period [A^2].
    dt : float
        Sample step [s], > 0.
    T_a : float
        Ambient temperature [K].
    hold : {"foh", "zoh"}
        How the squared current varies between samples.

    Returns
    -------
    float
        The damage per period divided by the period [1/s].

    Raises
    ------
    ConfigError
        If ``dt`` is not positive or ``hold`` is not a hold.
    ShapeError
        If ``i_m2_period`` is not a non-empty 1-D array.

    Examples
    --------
    >>> from prolong.prognostics.winding import preset
    >>> model = WindingInsulationModel(preset("dissertation_table_7_3"))
    >>> f"{periodic_damage_rate(model, np.full(4, 25.0), 0.1, 300.0):.4g}"
    '3.829e-08'
    """
    i2 = _period_samples(i_m2_period)
    T = periodic_thermal_orbit(model, i_m2_period, dt, hold)
    new, _ = model.step(
        WindingState(T[:-1], np.zeros(T.size - 1)), i2[:-1], i2[1:], dt, T_a, hold=hold
    )
    return float(np.sum(new.L) / ((i2.size - 1) * dt))


def life_under_periodic_duty_h(
    model: WindingInsulationModel,
    i_m2_period: ArrayLike,
    dt: float,
    T_a: float,
    *,
    L_fail: float = 1.0,
    L0: float = 0.0,
    hold: str | Hold = Hold.FOH,
) -> float:
    """Hours until the damage reaches ``L_fail`` under the repeated duty.

    Uses the periodic orbit from the first period on (the thermal transient of at
    most a few ``R_wa C_wa``, i.e. under a minute, is negligible against hours).

    Parameters
    ----------
    model : WindingInsulationModel
        The prognostic model (E.9).
    i_m2_period : array_like, shape (M,)
        Squared motor current over one period [A^2].
    dt : float
        Sample step [s], > 0.
    T_a : float
        Ambient temperature [K].
    L_fail : float
        Damage at failure [-].
    L0 : float
        Damage at the start [-].
    hold : {"foh", "zoh"}
        How the squared current varies between samples.

    Returns
    -------
    float
        Time until ``L`` reaches ``L_fail`` [h].

    Raises
    ------
    ConfigError
        If ``dt`` is not positive or ``hold`` is not a hold.
    ShapeError
        If ``i_m2_period`` is not a non-empty 1-D array.

    Examples
    --------
    >>> from prolong.prognostics.winding import preset
    >>> model = WindingInsulationModel(preset("dissertation_table_7_3"))
    >>> f"{life_under_periodic_duty_h(model, np.full(4, 25.0), 0.1, 300.0):.4g}"
    '7254'
    """
    rate = periodic_damage_rate(model, i_m2_period, dt, T_a, hold)
    return float((L_fail - L0) / rate / HOUR)
