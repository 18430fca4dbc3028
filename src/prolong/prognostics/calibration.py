"""Calibration of the Arrhenius constant c0 to a reported life.

Table E.1's c0 does not reproduce the lives the dissertation reports (Table 7.3):
read as hours it gives ~6e8 h at the 2 Hz, 60 deg operating point, read as seconds
~1.8e5 h, against 5.46e3 h in Table 7.3. Life is proportional to c0 with
everything else fixed, so one reported life fixes c0. Relative results (RLI,
life ratios between loads or before/after reconfiguration) do not depend on c0.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from prolong._validation import check_positive
from prolong.prognostics.periodic import periodic_damage_rate
from prolong.prognostics.winding import HOUR, WindingInsulationModel, WindingParameters

__all__ = ["calibrate_c0", "calibrate_table_7_3", "table_7_3_worst_case_current"]


def calibrate_c0(
    target_life_h: float,
    i_m2_period: np.ndarray,
    dt: float,
    T_a: float,
    *,
    L_fail: float = 1.0,
    base: WindingParameters | None = None,
) -> WindingParameters:
    """Parameters equal to ``base`` except c0, chosen so the life is ``target_life_h``.

    The life is the time for the damage to grow from 0 to ``L_fail`` under the
    periodic squared current ``i_m2_period`` (samples over one period, step ``dt``)
    at ambient ``T_a``. Since :math:`\\dot L \\propto c_0^{-1}`,
    :math:`c_0 = t_{life} \\cdot \\bar{\\dot L}|_{c_0 = 1\\,s} / L_{fail}`.

    Parameters
    ----------
    target_life_h : float
        The life to reproduce [h], > 0.
    i_m2_period : ndarray, shape (M,)
        Squared motor current over one period [A^2].
    dt : float
        Sample step [s].
    T_a : float
        Ambient temperature [K].
    L_fail : float
        Damage at failure [-], > 0.
    base : WindingParameters, optional
        The other constants (Table E.1 as printed when omitted).

    Returns
    -------
    WindingParameters
        ``base`` with the calibrated ``c0_s`` [s].

    Raises
    ------
    ConfigError
        If ``target_life_h`` or ``L_fail`` is not positive.

    Examples
    --------
    >>> from prolong.prognostics.periodic import life_under_periodic_duty_h
    >>> i2 = np.full(4, 25.0)
    >>> params = calibrate_c0(1000.0, i2, 0.1, 300.0)
    >>> round(life_under_periodic_duty_h(WindingInsulationModel(params), i2, 0.1, 300.0), 6)
    1000.0
    """
    check_positive("target_life_h", target_life_h)
    check_positive("L_fail", L_fail)
    unit = replace(base or WindingParameters(), c0_s=1.0)
    rate_unit = periodic_damage_rate(WindingInsulationModel(unit), i_m2_period, dt, T_a)
    return replace(unit, c0_s=target_life_h * HOUR * rate_unit / L_fail)


def table_7_3_worst_case_current(
    *,
    frequency_hz: float = 2.0,
    amplitude_a: float = 7.07,
    upper_factor: float = 1.395,
    load_inlbf: float = 0.1,
    amps_per_inlbf: float = 0.151,
    samples: int = 400,
) -> tuple[np.ndarray, float]:
    """One period of the worst-case current behind Table 7.3, and its sample step.

    From the dissertation: the nominal current at 2 Hz, 60 deg is
    :math:`7.07 \\sin(2\\pi f t)` (7.14, ~5 A RMS); its 95% upper bound is 1.395 times
    that (7.13, 7.15); a load adds the steady offset 0.151 A per in*lbf (7.19). The
    offset is not scaled by 1.395: that is the reading under which Table 7.3's lives
    at 22.3, 61.1 and 100 in*lbf follow from its life at 0.1 in*lbf (tested).

    Returns
    -------
    (ndarray, float)
        ``i_m(t)`` [A] at ``samples`` points over one period, and the step [s].
    """
    period = 1.0 / check_positive("frequency_hz", frequency_hz)
    dt = period / samples
    t = np.arange(samples) * dt
    i = upper_factor * amplitude_a * np.sin(2 * np.pi * frequency_hz * t)
    return i + amps_per_inlbf * load_inlbf, dt


def calibrate_table_7_3(
    *, target_life_h: float = 5.46e3, T_a: float = 300.0, L_fail: float = 1.0
) -> WindingParameters:
    """c0 that reproduces Table 7.3's t_RUL = 5.46e3 h at T_load = 0.1 in*lbf.

    The worst-case current of :func:`table_7_3_worst_case_current` at ``T_a`` = 300 K
    (§7.7.1) consumes the whole life (``L_fail`` = 1, the lower edge of the hazard
    zone) in ``target_life_h``. Table E.1's other constants are kept as printed.

    Parameters
    ----------
    target_life_h : float
        The life to reproduce [h].
    T_a : float
        Ambient temperature [K].
    L_fail : float
        Damage at failure [-].

    Returns
    -------
    WindingParameters
        Table E.1 with the calibrated ``c0_s`` [s].

    Raises
    ------
    ConfigError
        If ``target_life_h`` or ``L_fail`` is not positive.

    Examples
    --------
    >>> f"{calibrate_table_7_3().c0_s:.6g}"
    '1.30207e-06'
    """
    i, dt = table_7_3_worst_case_current()
    return calibrate_c0(target_life_h, i**2, dt, T_a, L_fail=L_fail)


def section_7_7_1_current(
    upper_factor: float = 1.0, samples: int = 400
) -> tuple[np.ndarray, float]:
    """One period of §7.7.1's current, ``upper_factor * 7.07 sin(2π 2 t)`` (7.14), no load."""
    return table_7_3_worst_case_current(upper_factor=upper_factor, load_inlbf=0.0, samples=samples)


def calibrate_hazard_upper(
    params: WindingParameters,
    *,
    width_h: float = 5.393e3,
    lower: float = 1.0,
    error: float = 0.395,
    T_a: float = 300.0,
) -> float:
    """``H_ub`` that gives §7.7.1's nominal confidence width ``ε_RUL = 5393 h``.

    The dissertation states no hazard zone. With ``H_lb = 1``, the worst case
    ``(1 + e) î`` reaching ``H_lb`` gives ``t_RUL(lb)`` and the best case ``(1 - e) î``
    reaching ``H_ub`` gives ``t_RUL(ub)`` (5.35)-(5.36); ``H_ub`` is set so that their
    difference is the printed width. Everything after reconfiguration (ε*, PUI, Δt_RUL,
    RLI) then follows without further fitting.
    """
    model = WindingInsulationModel(params)
    worst, dt = section_7_7_1_current(1.0 + error)
    best, _ = section_7_7_1_current(1.0 - error)
    rate_w = periodic_damage_rate(model, worst**2, dt, T_a) * HOUR
    rate_b = periodic_damage_rate(model, best**2, dt, T_a) * HOUR
    t_lb = lower / rate_w
    return float((t_lb + width_h) * rate_b)
