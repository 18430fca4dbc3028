"""The life a channel's duty leaves over a mission of several phases (§4.2.3).

A mission is a list of :class:`Phase` (a name, the fraction of the mission time it lasts,
a priority, and how far its demand may be scaled down). A channel runs each phase's duty;
its steady window in each phase (:class:`DutyWindow`) is what the PHM sees. Two facts
make the whole mission's life cheap to forecast for any allocation:

* on the periodic orbit of each phase the damage grows at a constant rate (the PHM's
  prediction is for the window repeated), so over the mission the rates add weighted by
  the phases' fractions (phases long against the thermal time constant; the transitions
  between phases are neglected): ``t_RUL = (H - L0) / Σ_p f_p (H / t_p)`` with ``t_p`` the
  phase's life from no damage to ``H`` (``H_lb`` for ``t_RUL(lb)``, ``H_ub`` for the upper
  bound);
* the plant is linear, so scaling the demand (the reference a channel follows: its share
  of the command, or a phase's scale) scales the part of every state the reference drives:
  ``x(a) = x_v + a (x - x_v)`` with ``x_v`` the part the steady disturbance explains (the
  same split as the PHM's ``gain`` rule). Exact for the production loop, an approximation
  once the MPC adjusts (its bounds are not linear); the hierarchy confirms every decision
  by simulating it (:mod:`prolong.app.hierarchy`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray, finite_real
from prolong.errors import ConfigError
from prolong.prognostics.phm import PHMModule, PrognosticInput

__all__ = ["ChannelForecast", "DutyWindow", "Phase", "check_phases", "mission_life", "window_rates"]


@dataclass(frozen=True, kw_only=True)
class Phase:
    """One phase of the mission.

    Parameters
    ----------
    name : str
    fraction : float
        Fraction of the mission time, in (0, 1]; the phases' fractions sum to 1.
    priority : int
        1 = highest; mission adaptation scales the largest numbers first.
    min_scale : float
        The smallest scale of the phase's demand (reference amplitude or slope), in (0, 1].

    Examples
    --------
    >>> Phase(name="training", fraction=0.3, priority=2, min_scale=0.5).min_scale
    0.5
    """

    name: str
    fraction: float
    priority: int = 1
    min_scale: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ConfigError(f"a phase's name must be a text; got {self.name!r:.40}")
        if not (finite_real(self.fraction) and 0.0 < float(self.fraction) <= 1.0):
            raise ConfigError(f"phase {self.name!r}: fraction must lie in (0, 1]")
        p = self.priority
        if isinstance(p, bool) or not isinstance(p, int | np.integer) or p < 1:
            raise ConfigError(f"phase {self.name!r}: priority must be an integer >= 1")
        if not (finite_real(self.min_scale) and 0.0 < float(self.min_scale) <= 1.0):
            raise ConfigError(f"phase {self.name!r}: min_scale must lie in (0, 1]")


def check_phases(phases: Sequence[Phase]) -> tuple[Phase, ...]:
    """The phases, checked: at least one, unique names, fractions summing to 1."""
    out = tuple(phases)
    if not out:
        raise ConfigError("a mission needs at least one phase")
    names = [p.name for p in out]
    if len(set(names)) != len(names):
        raise ConfigError(f"phase names must be unique; got {names}")
    total = math.fsum(p.fraction for p in out)
    if abs(total - 1.0) > 1e-9:
        raise ConfigError(f"the phases' fractions must sum to 1; they sum to {total:.6g}")
    return out


@dataclass(frozen=True, eq=False)
class DutyWindow:
    """A channel's steady window in one phase, as the PHM takes it (4.16): sample step,
    reference, adjustment, state (N, n_x) and the state the steady disturbance explains."""

    dt: float
    r: FloatArray
    delta_u: FloatArray
    x: FloatArray
    steady_offset: FloatArray

    def scaled(self, scale: float, damage: float | Sequence[float] = 0.0) -> PrognosticInput:
        """The prognostic input of this duty with its demand scaled by ``scale``."""
        a = float(scale)
        off = np.asarray(self.steady_offset, dtype=float)
        x = off + a * (np.asarray(self.x, dtype=float) - off)
        return PrognosticInput(
            dt=self.dt,
            r=a * np.asarray(self.r, dtype=float),
            delta_u=a * np.asarray(self.delta_u, dtype=float),
            x_m=x,
            steady_offset=off,
            damage=damage,
        )


def _rate(level: float, t: float) -> float:
    """The constant rate that reaches ``level`` in ``t`` hours (inf at once, 0 never)."""
    if t <= 0.0:
        return math.inf
    return level / t if math.isfinite(t) else 0.0


def _phase_rates(phm: PHMModule, window: DutyWindow, scale: float) -> tuple[FloatArray, FloatArray]:
    """Per mode, the rates toward ``H_lb``/``H_ub`` (modes, 2) and the zones (modes, 2)."""
    pred = phm.predict(window.scaled(scale, 0.0))
    zones = np.array([(m.zone.lower, m.zone.upper) for m in pred.modes])
    rates = np.array(
        [
            (_rate(m.zone.lower, m.estimate.t_lb), _rate(m.zone.upper, m.estimate.t_ub))
            for m in pred.modes
        ]
    )
    return rates, zones


def window_rates(phm: PHMModule, window: DutyWindow, scale: float) -> list[tuple[float, float]]:
    """Per fault mode, the damage rates [1/h] toward ``H_lb`` and ``H_ub`` (the worst and
    best case) of ``window`` repeated at ``scale``, from no damage; 0 where a case never
    gets there."""
    return [(float(a), float(b)) for a, b in _phase_rates(phm, window, scale)[0]]


def _lives(rates: FloatArray, remaining: FloatArray) -> tuple[float, float]:
    """``(t_RUL(lb), t_RUL(ub))``: per mode, the damage ``remaining`` to each edge (modes, 2)
    at the ``rates`` (modes, 2); the first mode to get there sets each bound."""
    t = [
        [_time(float(g), float(r)) for g, r in zip(gr, rr, strict=True)]
        for gr, rr in zip(remaining, rates, strict=True)
    ]
    return min(x[0] for x in t), min(x[1] for x in t)


def _remaining(zones: FloatArray, damage: float | Sequence[float]) -> FloatArray:
    L0 = np.broadcast_to(np.asarray(damage, dtype=float).reshape(-1, 1), (len(zones), 1))
    return np.asarray(zones - L0)


def mission_life(
    phm: PHMModule,
    windows: Sequence[DutyWindow],
    fractions: Sequence[float],
    scales: Sequence[float],
    damage: float | Sequence[float] = 0.0,
) -> tuple[float, float]:
    """``(t_RUL(lb), t_RUL(ub))`` [h] of a channel over the mission: phase ``p`` runs
    ``windows[p]`` at demand ``scales[p]`` for the fraction ``fractions[p]`` of the time;
    ``damage``: the life fraction already consumed, per mode or one for all. The first
    mode to fail sets each bound (as :class:`~prolong.prognostics.phm.FaultPHM` does)."""
    if not (len(windows) == len(fractions) == len(scales)) or not windows:
        raise ConfigError("mission_life needs one window, fraction and scale per phase")
    per_phase = [_phase_rates(phm, w, a) for w, a in zip(windows, scales, strict=True)]
    rates = sum(f * r for f, (r, _) in zip(fractions, per_phase, strict=True))
    return _lives(np.asarray(rates), _remaining(per_phase[0][1], damage))


def _time(remaining: float, rate: float) -> float:
    if remaining <= 0.0:
        return 0.0
    if rate <= 0.0:
        return math.inf
    return remaining / rate


class ChannelForecast:
    """A channel's mission life for any demand scales, from its windows (one per phase).

    The damage rates of each phase are computed by the PHM on a grid of demand scales
    ``a`` in ``[0, a_max]`` (``points`` each) and interpolated, monotone (PCHIP), in
    ``log rate``: a forecast then costs microseconds, where :func:`mission_life` costs one
    PHM prediction per phase (a test holds the two within 0.2 %).
    """

    def __init__(
        self,
        phm: PHMModule,
        windows: Sequence[DutyWindow],
        fractions: Sequence[float],
        damage: float | Sequence[float],
        a_max: float,
        points: int = 40,
    ) -> None:
        from scipy.interpolate import PchipInterpolator

        if not (math.isfinite(a_max) and a_max > 0):
            raise ConfigError(f"a_max must be a positive number; got {a_max!r}")
        self.fractions = np.asarray(fractions, dtype=float)
        self.grid = np.linspace(0.0, float(a_max), int(points))
        pred = phm.predict(windows[0].scaled(1.0, 0.0))
        self.zones = [(m.zone.lower, m.zone.upper) for m in pred.modes]
        self._left = _remaining(np.array(self.zones), damage)
        # log rates per phase on a fine grid (from the PCHIP through the PHM's points), so
        # that a forecast is a linear interpolation: (phases, fine grid, modes, 2)
        self.fine = np.linspace(0.0, float(a_max), 4001)
        tabs = []
        for w in windows:
            rates = np.array([window_rates(phm, w, a) for a in self.grid])  # (G, modes, 2)
            logs = np.log(np.clip(rates, 1e-300, 1e300))
            tabs.append(PchipInterpolator(self.grid, logs, axis=0)(self.fine))
        self._tab = np.exp(np.array(tabs))  # rates, (P, F, modes, 2)
        self._f3 = self.fractions[:, None, None]

    def rates(self, scales: ArrayLike) -> FloatArray:
        """Mission damage rates [1/h] toward ``H_lb`` and ``H_ub``, per mode: (modes, 2)."""
        a = np.clip(np.asarray(scales, dtype=float), 0.0, self.fine[-1])
        pos = a / self.fine[-1] * (self.fine.size - 1)
        i0 = np.minimum(pos.astype(int), self.fine.size - 2)
        w = (pos - i0)[:, None, None]
        P = np.arange(a.size)
        per_phase = (1.0 - w) * self._tab[P, i0] + w * self._tab[P, i0 + 1]
        return np.asarray((self._f3 * per_phase).sum(axis=0))

    def life(self, scales: ArrayLike) -> tuple[float, float]:
        """``(t_RUL(lb), t_RUL(ub))`` [h] with phase ``p``'s demand at ``scales[p]``."""
        return _lives(self.rates(scales), self._left)
