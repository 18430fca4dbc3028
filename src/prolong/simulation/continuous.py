"""The continuous truth a mission scheme is measured against: the loop run to failure.

:func:`continuous_mission` runs one drawn actuator's production loop (the nominal arm of a
mission: no MPC) *continuously* from rest — every sample of its whole life, on the fine
grid of the mission's windows — with the plant drifting as it ages (re-discretized every
reference period at the damage and mean temperature rise reached), the fault's thermal
state integrated exactly through its warm-up from ``rise0_K`` (cold: 0) and every lag, and
the damage accumulated sample by sample until it crosses the threshold. It shares none of
the two-time-scale scheme's assumptions (no periodic orbit, no windows, no jumps, no rate
extrapolated over the damage); it costs the whole life at the fast rate, so it serves
time-compressed cases (a fault whose life constant is cut so that it lives minutes to
hours), on which the scheme runs too (:func:`prolong.simulation.missions.one_mission`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.errors import ConfigError
from prolong.prognostics.faults import ArrheniusThermal
from prolong.prognostics.winding import WindingState
from prolong.simulation.missions import MissionSetup
from prolong.simulation.population import TrueActuator, window_rate

__all__ = [
    "ContinuousRun",
    "SchemeCheck",
    "compressed",
    "continuous_mission",
    "scheme_against_continuous",
]


@dataclass(frozen=True, eq=False)
class ContinuousRun:
    """A continuous run: per reference period its start time [h], damage, mean
    temperature rise [K] and the driver's mean square [unit²]; whether and when [h] it
    failed (``t_end_h`` otherwise)."""

    t_h: FloatArray
    damage: FloatArray
    rise_K: FloatArray
    driver_ms: FloatArray
    failed: bool
    t_failure_h: float

    @property
    def periods(self) -> int:
        """Reference periods simulated."""
        return int(self.t_h.size)


def continuous_mission(
    setup: MissionSetup,
    truth: TrueActuator,
    *,
    t_end_h: float,
    rise0_K: float = 0.0,
    max_periods: int = 2_000_000,
) -> ContinuousRun:
    """The nominal loop of ``truth`` run continuously until it fails or ``t_end_h``.

    Parameters
    ----------
    setup : MissionSetup
        The duty (reference, load), the fine grid (``Ts / substeps``), the initial damage.
    truth : TrueActuator
        The drawn actuator (typically time-compressed: its life constant cut).
    t_end_h : float
        Where it stops if nothing failed [h].
    rise0_K : float
        The fault's temperature rise at the start [K] (0: cold, at ambient).
    max_periods : int
        A guard on the cost.

    Returns
    -------
    ContinuousRun

    Raises
    ------
    ConfigError
        If the life would need more than ``max_periods`` reference periods.

    Examples
    --------
    See tests/simulation/test_continuous.py and ``prolong bench``'s missions part.
    """
    from prolong.simulation._fast import linear_run
    from prolong.systems.discretize import discretize

    check_positive("t_end_h", t_end_h)
    f = getattr(setup.reference, "frequency_hz", None)
    period = 1.0 / f if f else 1.0
    dt = float(setup.controller.mpc.model.Ts) / setup.substeps
    M = max(round(period / dt), 1)
    period = M * dt
    n_periods = math.ceil(t_end_h * 3600.0 / period)
    if n_periods > max_periods:
        raise ConfigError(
            f"a continuous run of {t_end_h:g} h is {n_periods:,} periods (> {max_periods:,}): "
            "compress the life further"
        )
    fault, j = truth.fault, setup.driver
    thermal = fault.thermal if isinstance(fault, ArrheniusThermal) else None
    heating = truth.population.self_heating_per_K
    n_x = setup.system.plant.n_x
    v = np.asarray(setup.load, dtype=float)
    L, rise, thr = float(setup.damage0), float(rise0_K), truth.threshold
    r0 = np.asarray(setup.reference(np.zeros(1)), dtype=float)
    x = truth.system(L, rise).plant.steady_state(r0, v)  # at rest, as every window starts
    mean_rise = rise
    ts: list[float] = []
    Ls: list[float] = []
    rises: list[float] = []
    ms: list[float] = []
    step = np.arange(M + 1) * dt
    for k in range(n_periods):
        t0 = k * period
        ts.append(t0 / 3600.0)
        Ls.append(L)
        rises.append(mean_rise)
        d = discretize(truth.system(L, mean_rise).plant, dt, "foh")
        r = np.asarray(setup.reference(t0 + step), dtype=float).reshape(-1, 1)
        u = np.hstack([r, np.broadcast_to(v, (M + 1, v.size))]) if v.size else r
        B0 = np.hstack([d.Br0, d.Bv0]) if v.size else d.Br0
        B1 = np.hstack([d.Br1, d.Bv1]) if v.size else d.Br1
        drive = np.ascontiguousarray(u[:-1] @ B0.T + u[1:] @ B1.T)
        X = np.asarray(linear_run(x, d.Ad, drive, np.empty((M + 1, n_x))))
        drv = X[:, j]
        ms.append(float(np.mean(drv[:-1] ** 2)))
        if thermal is not None:
            assert isinstance(fault, ArrheniusThermal)
            # heating ∝ R(T) at every sample: the rise through the period from the one
            # at its start, then again from the rise that gives (a fixed point, twice)
            T = np.full(M + 1, rise)
            for _ in range(2 if heating else 1):
                i2 = drv**2 * (1.0 + heating * T)
                T = thermal.thermal_trajectory(rise, i2, dt, "foh")
            new, _ = thermal.step(
                WindingState(T[:-1], np.zeros(M)), i2[:-1], i2[1:], dt, fault.ambient_K
            )
            dL = np.asarray(new.L)
            rise, mean_rise = float(T[-1]), float(np.mean(T))
        else:
            rate_s = window_rate(fault, drv[:-1], dt, L)[0] / 3600.0
            dL = np.full(M, rate_s * dt)
        cum = L + np.cumsum(dL)
        if cum[-1] >= thr:
            i = int(np.searchsorted(cum, thr))
            before = L if i == 0 else float(cum[i - 1])
            frac = (thr - before) / float(dL[i]) if dL[i] > 0 else 1.0
            t_f = (t0 + (i + frac) * dt) / 3600.0
            return _run(ts, Ls, rises, ms, True, t_f)
        x, L = X[-1], float(cum[-1])
    return _run(ts, Ls, rises, ms, False, t_end_h)


def _run(ts: list[float], Ls: list[float], rises: list[float], ms: list[float], failed: bool,
         t_f: float) -> ContinuousRun:  # fmt: skip
    a = np.asarray
    return ContinuousRun(a(ts, float), a(Ls, float), a(rises, float), a(ms, float), failed,
                         float(t_f))  # fmt: skip


def compressed(truth: TrueActuator, factor: float) -> TrueActuator:
    """``truth`` aging ``factor`` times faster (its life constant divided, or its rate
    constant multiplied): a case a continuous run can reach the end of.

    Examples
    --------
    See :func:`continuous_mission`.
    """
    check_positive("factor", factor)
    fault: Any = truth.fault
    if isinstance(fault, ArrheniusThermal):
        fast = dataclasses.replace(fault, c0_s=fault.c0_s / factor)
    elif hasattr(fault, "k_per_s"):
        fast = dataclasses.replace(fault, k_per_s=fault.k_per_s * factor)
    else:
        raise ConfigError(f"cannot compress a {type(fault).__name__}'s life")
    return dataclasses.replace(truth, fault=fast)


@dataclass(frozen=True)
class SchemeCheck:
    """The two-time-scale scheme against the continuous run of the same actuator: both
    failure times [h], the scheme's relative error, its windows and the run's periods, and
    how much the damage rate grew over the life (the scheme's last window over its first)."""

    scheme_h: float
    continuous_h: float
    error: float
    windows: int
    periods: int
    rate_growth: float


def scheme_against_continuous(
    setup: MissionSetup, truth: TrueActuator, *, t_end_h: float, rise0_K: float = 0.0
) -> SchemeCheck:
    """The nominal mission of ``truth`` by the scheme (the setup's spacing scaled to this
    life) and continuously (:func:`continuous_mission`), both from the rise ``rise0_K``.

    Parameters
    ----------
    setup : MissionSetup
    truth : TrueActuator
        The drawn actuator, time-compressed (:func:`compressed`).
    t_end_h : float
        Where the continuous run gives up [h].
    rise0_K : float
        The fault's temperature rise at the start [K] (0: cold).

    Returns
    -------
    SchemeCheck

    Raises
    ------
    ConfigError
        If the continuous run does not fail by ``t_end_h``.

    Examples
    --------
    ``prolong bench`` (``bench_missions``) and tests/simulation/test_continuous.py: the
    default X-38 actuator, cut 2e4-fold, within 1e-4.
    """
    from prolong.simulation.missions import one_mission
    from prolong.simulation.two_scale import Spacing

    c = continuous_mission(setup, truth, t_end_h=t_end_h, rise0_K=rise0_K)
    if not c.failed:
        raise ConfigError(f"the continuous run did not fail within {t_end_h:g} h")
    T = c.t_failure_h
    sp = setup.the_spacing
    spacing = Spacing(fraction=sp.fraction, min_step_h=0.002 * T, max_step_h=0.05 * T)
    here = dataclasses.replace(setup, start_rise_K=rise0_K)
    tr = one_mission(here, truth, False, np.random.default_rng(0), spacing=spacing,
                     t_end_h=t_end_h)  # fmt: skip
    growth = float(tr.rate_per_h[-1] / tr.rate_per_h[0]) if tr.rate_per_h[0] > 0 else math.inf
    return SchemeCheck(tr.t_failure_h, T, tr.t_failure_h / T - 1.0, tr.windows, c.periods,
                       growth)  # fmt: skip
