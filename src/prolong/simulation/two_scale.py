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
plant) changes fastest relative to what is left. The error of the scheme is the error of
holding the rate over a jump; :func:`simulate_mission` with ``fraction`` → 0 is the
full-rate reference (every window back to back), and a test measures the difference on
a case with a closed form.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.errors import ConfigError

__all__ = ["MissionTrace", "Spacing", "Window", "simulate_mission"]


@dataclass(frozen=True)
class Window:
    """What one fast window gives: the true damage rate [1/h] of its duty, and the
    controller's prediction of the remaining life (lower, upper bound) [h], or nan."""

    rate_per_h: float
    t_rul_lb_h: float = math.nan
    t_rul_ub_h: float = math.nan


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
    """One mission: the windows' times [h], damage before each, rates [1/h], the
    predictions [h]; whether and when [h] it failed (``t_end_h`` otherwise), the threshold."""

    t_h: FloatArray
    damage: FloatArray
    rate_per_h: FloatArray
    t_rul_lb_h: FloatArray
    t_rul_ub_h: FloatArray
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
    rs: list[float] = []
    lbs: list[float] = []
    ubs: list[float] = []
    if L >= threshold:
        return _trace(ts, Ls, rs, lbs, ubs, True, 0.0, threshold, t_end_h)
    for _ in range(int(max_windows)):
        w = window(t, L)
        r = float(w.rate_per_h)
        if not (math.isfinite(r) and r >= 0.0):
            raise ConfigError(f"a window's damage rate must be a number >= 0; got {r!r}")
        ts.append(t)
        Ls.append(L)
        rs.append(r)
        lbs.append(float(w.t_rul_lb_h))
        ubs.append(float(w.t_rul_ub_h))
        slope = 0.0  # d rate / d damage, from the last two windows
        if len(Ls) >= 2 and Ls[-1] > Ls[-2]:
            slope = (rs[-1] - rs[-2]) / (Ls[-1] - Ls[-2])
        left = _time_to(threshold - L, r, slope)
        # until two windows tell how the rate moves with the damage, jump a tenth as far
        dt = min(sp.step_h(left) * (1.0 if len(Ls) >= 2 else 0.1), t_end_h - t)
        if left <= dt:
            return _trace(ts, Ls, rs, lbs, ubs, True, t + left, threshold, t_end_h)
        t, L = t + dt, L + _growth(dt, r, slope)
        if t >= t_end_h * (1.0 - 1e-12):
            return _trace(ts, Ls, rs, lbs, ubs, False, t_end_h, threshold, t_end_h)
    raise ConfigError(f"the mission needed more than {max_windows} windows")


def _growth(dt: float, r: float, s: float) -> float:
    """Damage grown over ``dt`` from rate ``r`` that changes by ``s`` per unit damage."""
    x = s * dt
    if abs(x) < 1e-8:
        return r * dt * (1.0 + 0.5 * x)
    return r / s * math.expm1(x)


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
    ts: list[float], Ls: list[float], rs: list[float], lbs: list[float], ubs: list[float],
    failed: bool, t_f: float, thr: float, t_end: float,
) -> MissionTrace:  # fmt: skip
    def a(v: list[float]) -> FloatArray:
        return np.asarray(v, dtype=float)

    return MissionTrace(a(ts), a(Ls), a(rs), a(lbs), a(ubs), failed, t_f, thr, t_end)
