"""Two time scales for a whole mission (issue 13, the scheme): fast windows, slow jumps.

A mission lasts thousands of hours; the closed loop runs at milliseconds. The scheme
alternates:

* a **window** at mission time ``t`` with damage ``L``: a few reference periods of the
  fast closed loop with the plant as it is then (its parameters may depend on ``L``),
  which gives the damage rate of that duty (on its periodic orbit the damage grows at a
  constant rate) and, from the controller's side, what its PHM predicts;
* a **jump** of ``Δt`` hours during which the damage grows at that rate — corrected for
  how the rate itself changes with the damage, estimated from the last two windows
  (``s = Δrate / Δdamage``): with the rate taken linear in the damage over the jump the
  growth is exponential and integrated exactly, ``L(Δt) = L + (r / s)(e^{s Δt} − 1)`` —
  unless the failure threshold is crossed first, at ``ln(1 + s (thr − L) / r) / s``.

``Δt`` adapts: a fraction of the remaining life the window's rate implies, within
``[min_step_h, max_step_h]``, so the windows crowd where the damage (and with it the
plant) changes fastest relative to what is left.

A window on the periodic orbit misses two things a thermal fault does between orbits,
both counted when the first window reports them: the **warm-up** from the start's thermal
state (cold: less damage than on the orbit, ``Window.warmup_damage``, the transient's
exact integral under the first window's duty), and the **lag** of the rate behind a duty
that changes with the damage (the temperature follows its heating with the time constant
``τ``, ``Window.lag_h``: a rate that grows with the damage by ``s = dr/dL`` then grows
``1 + τ s`` times slower than on the orbit, to first order in ``τ s``). Against a
continuous simulation of the loop to failure (:mod:`prolong.simulation.continuous`) the
scheme is measured in the tests and ``prolong bench``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.errors import ConfigError

__all__ = ["MissionTrace", "Spacing", "Window", "simulate_mission"]


@dataclass(frozen=True)
class Window:
    """What one fast window gives: the true damage rate [1/h] of its duty, and what the
    controller's PHM makes of it — the remaining life (lower bound, upper bound, median)
    [h], its damage estimate (mean, σ), a draw of its RUL distribution [h] — its weight
    ρ, the samples its sensors lost and the steps its guard fell back in, and the model's
    prediction error over the MPC's horizon (simulated, Theorem 5.3's bound as printed, as
    it holds; :func:`prolong.prognostics.state_bounds.prediction_error_bound`) and the
    observer's error against Theorem 5.2 (``observer_error_bound``) — nan, empty or 0
    where the window does not say. The first window of a mission may say what the
    thermal warm-up from the start costs against the orbit (``warmup_damage``, negative
    from cold) and how far the rate lags the duty (``lag_h``, a thermal time constant):
    the scheme then counts both (module docstring)."""

    rate_per_h: float
    t_rul_lb_h: float = math.nan
    t_rul_ub_h: float = math.nan
    t_rul_median_h: float = math.nan
    damage_estimate: float = math.nan
    damage_estimate_std: float = math.nan
    rul_samples_h: FloatArray = field(default_factory=lambda: np.zeros(0))
    rho: float = math.nan
    lost_samples: int = 0
    fallbacks: int = 0
    prediction_error: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    observer_error: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    warmup_damage: float = 0.0
    lag_h: float = 0.0


@dataclass(frozen=True, kw_only=True)
class Spacing:
    """How far the scheme jumps after a window: ``fraction`` of the remaining life the
    window's rate implies, within ``[min_step_h, max_step_h]``."""

    fraction: float = 0.05
    min_step_h: float = 1.0
    max_step_h: float = 500.0

    def __post_init__(self) -> None:
        if not (isinstance(self.fraction, int | float) and 0.0 < self.fraction <= 1.0):
            raise ConfigError(f"Spacing.fraction must lie in (0, 1]; got {self.fraction!r}")
        check_positive("Spacing.min_step_h", self.min_step_h)
        check_positive("Spacing.max_step_h", self.max_step_h)
        if self.max_step_h < self.min_step_h:
            raise ConfigError("Spacing needs min_step_h <= max_step_h")

    def step_h(self, remaining_h: float) -> float:
        """The next jump [h] when the life left at the current rate is ``remaining_h``."""
        want = self.fraction * remaining_h if math.isfinite(remaining_h) else self.max_step_h
        return float(min(max(want, self.min_step_h), self.max_step_h))


@dataclass(frozen=True, eq=False)
class MissionTrace:
    """One mission: the windows' times [h], damage before each, rates [1/h], and what
    each :class:`Window` said (one entry per window; ``rul_samples_h`` is (windows, D));
    whether and when [h] it failed (``t_end_h`` otherwise), the threshold."""

    t_h: FloatArray
    damage: FloatArray
    rate_per_h: FloatArray
    t_rul_lb_h: FloatArray
    t_rul_ub_h: FloatArray
    t_rul_median_h: FloatArray
    damage_estimate: FloatArray
    damage_estimate_std: FloatArray
    rul_samples_h: FloatArray
    rho: FloatArray
    lost_samples: np.ndarray
    fallbacks: np.ndarray
    prediction_error: FloatArray  # (windows, 3): simulated, printed bound, corrected bound
    observer_error: FloatArray  # (windows, 3): likewise for the observer (Theorem 5.2)
    failed: bool
    t_failure_h: float
    threshold: float
    t_end_h: float

    @property
    def windows(self) -> int:
        """Fast windows simulated."""
        return int(self.t_h.size)

    @property
    def true_rul_h(self) -> FloatArray:
        """The true remaining life at each window [h] (nan where the mission did not end in
        failure within ``t_end_h``: the truth is not known there)."""
        if not self.failed:
            return np.full(self.t_h.shape, np.nan)
        return self.t_failure_h - self.t_h


def simulate_mission(
    window: Callable[[float, float], Window],
    *,
    threshold: float,
    t_end_h: float,
    damage0: float = 0.0,
    spacing: Spacing | None = None,
    max_windows: int = 100_000,
) -> MissionTrace:
    """Run one mission by the scheme of the module.

    Parameters
    ----------
    window : callable
        ``window(t_h, damage) -> Window``: the fast closed loop at mission time ``t_h``
        with the damage reached; it may change the plant with the damage, decide the
        controller's weight from its own prediction, and so on.
    threshold : float
        The damage at which the actuator fails (drawn from the hazard zone by the caller).
    t_end_h : float
        Where the simulation stops if nothing failed (the mission, or beyond it to see
        the failure time).
    damage0 : float
        The damage at the start.
    spacing : Spacing, optional
    max_windows : int
        A guard against a window that never lets the damage grow.
    """
    check_positive("threshold", threshold)
    check_positive("t_end_h", t_end_h)
    sp = spacing or Spacing()
    t, L = 0.0, float(damage0)
    ts: list[float] = []
    Ls: list[float] = []
    ws: list[Window] = []
    if L >= threshold:
        return _trace(ts, Ls, ws, True, 0.0, threshold, t_end_h)
    warm, lag = 0.0, 0.0  # the warm-up's damage not yet counted, the rate's lag [h]
    for _ in range(int(max_windows)):
        w = window(t, L)
        r = float(w.rate_per_h)
        if not (math.isfinite(r) and r >= 0.0):
            raise ConfigError(f"a window's damage rate must be a number >= 0; got {r!r}")
        if not ws:
            warm, lag = float(w.warmup_damage), float(w.lag_h)
        ts.append(t)
        Ls.append(L)
        ws.append(w)
        # how the rate moves with the damage, from the last two windows: a growing rate
        # exponentially in L (log-secant: exact for r ∝ e^{κL}, as Arrhenius of a heating
        # that grows with the damage nearly is), else linearly (secant)
        slope, kappa = 0.0, 0.0
        if len(Ls) >= 2 and Ls[-1] > Ls[-2]:
            r_prev = ws[-2].rate_per_h
            if r > r_prev > 0.0:
                kappa = math.log(r / r_prev) / (Ls[-1] - Ls[-2])
            else:
                slope = (r - r_prev) / (Ls[-1] - Ls[-2])
        # the lag: the temperature follows its heating with tau, so a rate growing with the
        # damage by s = dr/dL grows 1 + tau s times slower (first order; module docstring)
        grow = kappa * r if kappa > 0.0 else max(slope, 0.0)
        f = 1.0 / (1.0 + lag * grow)
        r_eff, s_eff, k_eff = r * f, slope * f, kappa
        # the warm-up's damage (negative from cold) accrues over the first jumps
        gap = threshold - L - warm
        left = _time_exp(gap, r_eff, k_eff) if k_eff > 0.0 else _time_to(gap, r_eff, s_eff)
        # until two windows tell how the rate moves with the damage, jump a tenth as far
        dt = min(sp.step_h(left) * (1.0 if len(ws) >= 2 else 0.1), t_end_h - t)
        if left <= dt:
            return _trace(ts, Ls, ws, True, t + left, threshold, t_end_h)
        grown = (_growth_exp(dt, r_eff, k_eff) if k_eff > 0.0 else _growth(dt, r_eff, s_eff)) + warm
        warm = min(grown, 0.0)
        t, L = t + dt, L + max(grown, 0.0)
        if t >= t_end_h * (1.0 - 1e-12):
            return _trace(ts, Ls, ws, False, t_end_h, threshold, t_end_h)
    raise ConfigError(f"the mission needed more than {max_windows} windows")


def _growth(dt: float, r: float, s: float) -> float:
    """Damage grown over ``dt`` from rate ``r`` that changes by ``s`` per unit damage."""
    x = s * dt
    if abs(x) < 1e-8:
        return r * dt * (1.0 + 0.5 * x)
    return r / s * math.expm1(x)


def _growth_exp(dt: float, r: float, kappa: float) -> float:
    """Damage grown over ``dt`` from rate ``r`` growing as ``e^{κ ΔL}`` (``dL/dt = r e^{κ ΔL}``;
    inf if it diverges within ``dt``)."""
    x = kappa * r * dt
    return -math.log1p(-x) / kappa if x < 1.0 else math.inf


def _time_exp(gap: float, r: float, kappa: float) -> float:
    """Time for the damage to grow by ``gap`` at rate ``r e^{κ ΔL}``."""
    if r <= 0.0:
        return math.inf
    return -math.expm1(-kappa * gap) / (kappa * r)


def _time_to(gap: float, r: float, s: float) -> float:
    """Time for the damage to grow by ``gap`` (inf if it never does)."""
    if r <= 0.0:
        return math.inf
    y = s * gap / r
    if abs(y) < 1e-8:
        return gap / r * (1.0 - 0.5 * y)
    if y <= -1.0:  # the rate falls to zero before the gap is closed
        return math.inf
    return math.log1p(y) / s


def _trace(
    ts: list[float], Ls: list[float], ws: list[Window], failed: bool, t_f: float, thr: float,
    t_end: float,
) -> MissionTrace:  # fmt: skip
    def a(name: str) -> FloatArray:
        return np.asarray([getattr(w, name) for w in ws], dtype=float)

    width = max((np.size(w.rul_samples_h) for w in ws), default=0)
    draws = np.full((len(ws), width), np.nan, dtype=np.float32)
    for i, w in enumerate(ws):
        draws[i, : np.size(w.rul_samples_h)] = w.rul_samples_h
    return MissionTrace(
        np.asarray(ts, dtype=float), np.asarray(Ls, dtype=float), a("rate_per_h"),
        a("t_rul_lb_h"), a("t_rul_ub_h"), a("t_rul_median_h"), a("damage_estimate"),
        a("damage_estimate_std"), draws, a("rho"),
        np.asarray([w.lost_samples for w in ws], dtype=int),
        np.asarray([w.fallbacks for w in ws], dtype=int),
        np.asarray([w.prediction_error for w in ws], dtype=float).reshape(len(ws), 3),
        np.asarray([w.observer_error for w in ws], dtype=float).reshape(len(ws), 3),
        failed, t_f, thr, t_end,
    )  # fmt: skip
