"""The PHM module (§4.3.3): RUL with bounds from the operating conditions.

Its prognostic input is ``u_f = [r, Δu, x_m]`` (4.16) over a window of the duty
cycle, plus the feature ``f`` (for the winding, the measured temperature rise) and
the damage already accumulated. The window is taken as the duty that repeats until
failure (a periodic reference, or a profile played in a loop as in Fig. 7.13), so the
prediction over any horizon follows from one period (:mod:`prolong.prognostics.periodic`).

Uncertainty follows §5.4-5.5: the modeling error of the fault-driving state is
bounded by ``|e_m| <= z_(1-β) σ |x̂|`` (7.12) with ``σ`` the relative spread of the model's
prediction and ``β`` the type-II error, so the worst case is ``(1 + e) x̂`` and the best
``(1 - e) x̂`` (5.31)-(5.34). The worst case reaching ``H_lb`` gives ``t_RUL(lb)``, the best
case reaching ``H_ub`` gives ``t_RUL(ub)`` (5.35)-(5.36).

:class:`PHMModule` is the protocol other fault-growth models implement;
:class:`WindingPHM` is the winding-insulation model of Appendix E.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from scipy.stats import norm

from prolong._validation import FloatArray, check_positive
from prolong.errors import ConfigError, ShapeError
from prolong.prognostics.hazard import HazardZone, RULEstimate, RULStatus
from prolong.prognostics.periodic import periodic_damage_rate
from prolong.prognostics.state_bounds import adjustment_bounds, boundary_states
from prolong.prognostics.winding import HOUR, WindingInsulationModel

__all__ = [
    "DISSERTATION_CURRENT_SIGMA",
    "PHMModule",
    "PrognosticInput",
    "RULPrediction",
    "WindingPHM",
    "error_bound",
]

# §7.5: "the standard deviation of the percent change in motor current is approximately
# less than 0.2014 for 95% of the simulations"; 1.96 * 0.2014 = 0.395 of (7.12).
DISSERTATION_CURRENT_SIGMA = 0.2014


def error_bound(sigma: float, beta: float) -> float:
    """Relative modeling-error bound ``e = z_(1-β) σ`` ((7.12): 1.96 * 0.2014 = 0.395)."""
    if not 0.0 < beta < 0.5:
        raise ConfigError(f"beta must lie in (0, 0.5); got {beta!r}")
    check_positive("sigma", sigma, allow_zero=True)
    return float(norm.ppf(1.0 - beta) * sigma)


@dataclass(frozen=True, eq=False)
class PrognosticInput:
    """``u_f`` of (4.16) over one window of the duty, time-major, with the feature.

    Attributes
    ----------
    dt : float
        Sample step of the window [s]; the window lasts ``len(r) * dt`` and repeats.
    r, delta_u : ndarray, shape (N,)
        Reference and set-point adjustment.
    x_m : ndarray, shape (N, n_x)
        Modeled (estimated) plant state.
    feature : float or None
        Measured feature now (the winding temperature rise ``T_wa`` [K]); None if unknown.
    damage : float
        Fault dimension accumulated so far, ``L0``.
    steady_offset : ndarray, shape (n_x,)
        Part of the state that a constant disturbance explains (e.g. the load current
        0.151 A per in*lbf, (7.19)); it is taken as known, the modeling-error bound applies
        to the rest (the reading that reproduces Table 7.3).
    """

    dt: float
    r: FloatArray
    delta_u: FloatArray
    x_m: FloatArray
    feature: float | None = None
    damage: float = 0.0
    steady_offset: FloatArray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def from_current(
        cls, current: FloatArray, dt: float, *, n_x: int = 5, index: int = 0, offset: float = 0.0
    ) -> PrognosticInput:
        """A window in which only the fault-driving state (the motor current) is known.

        ``offset`` is the part of it a steady load explains (see ``steady_offset``).
        """
        c = np.asarray(current, dtype=float)
        x = np.zeros((c.size, n_x))
        x[:, index] = c
        off = np.zeros(n_x)
        off[index] = offset
        return cls(dt=dt, r=np.zeros(c.size), delta_u=np.zeros(c.size), x_m=x, steady_offset=off)

    def __post_init__(self) -> None:
        check_positive("PrognosticInput.dt", self.dt)
        n = np.shape(self.r)[0] if np.ndim(self.r) == 1 else -1
        if n < 1 or np.shape(self.delta_u) != (n,) or np.shape(self.x_m)[0] != n:
            raise ShapeError(
                f"u_f needs r (N,), delta_u (N,), x_m (N, n_x); got {np.shape(self.r)}, "
                f"{np.shape(self.delta_u)}, {np.shape(self.x_m)}"
            )
        if not np.all(np.isfinite(self.x_m)):
            raise ConfigError("the prognostic input x_m contains NaN or infinite values")


@dataclass(frozen=True)
class RULPrediction:
    """RUL bounds and the damage rates behind them (times in hours).

    ``estimate`` holds ``t_RUL(lb)`` and ``t_RUL(ub)``; ``t_expected_h`` is the RUL of the
    estimated state without modeling error; the rates are the mean damage rates [1/h] of
    the worst, expected and best case on the periodic orbit.
    """

    estimate: RULEstimate
    t_expected_h: float
    rate_worst_per_h: float
    rate_expected_per_h: float
    rate_best_per_h: float
    damage: float
    zone: HazardZone

    @property
    def t_lb_h(self) -> float:
        """``t_RUL(lb)`` [h]."""
        return self.estimate.t_lb

    @property
    def t_ub_h(self) -> float:
        """``t_RUL(ub)`` [h]."""
        return self.estimate.t_ub

    def life_consumed(self, horizon_h: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Fault dimension vs prognostic horizon (Fig. 7.11): worst, expected, best case."""
        h = np.asarray(horizon_h, dtype=float)
        return (
            self.damage + self.rate_worst_per_h * h,
            self.damage + self.rate_expected_per_h * h,
            self.damage + self.rate_best_per_h * h,
        )


class PHMModule(Protocol):
    """A fault-growth model that turns operating conditions into RUL bounds."""

    def predict(self, u_f: PrognosticInput) -> RULPrediction:
        """RUL bounds if the window of ``u_f`` repeats until failure."""
        ...


@dataclass(frozen=True)
class WindingPHM:
    """PHM module of the winding-insulation fault (Appendix E).

    Parameters
    ----------
    model : WindingInsulationModel
    zone : HazardZone
        Failure when the consumed life enters ``[H_lb, H_ub]``.
    ambient_K : float
        Ambient temperature ``T_a`` [K].
    error : float
        Relative modeling-error bound of the current, ``e`` of (7.12) (0.395 in §7.6).
    current_index : int
        Index of the motor current in ``x_m``.
    rule : {"gain", "envelope"}
        How the error bound makes the worst and best case. ``gain`` (default): the part of
        the current not explained by the steady load is scaled by ``1 ± e`` (the modeling
        error of §7.5 is a gain error measured on load-free sines; the load current
        ``T/(8 k_t)`` is known to k_t's 5%); this reproduces Table 7.3. ``envelope``:
        (5.32)-(5.34) literally with ``|e_m| = e |î|`` (7.12), which under a large load puts
        the whole offset inside the error band (60 h instead of Table 7.3's 453 h at
        100 in*lbf).
    """

    model: WindingInsulationModel
    zone: HazardZone
    ambient_K: float = 300.0
    error: float = 1.96 * DISSERTATION_CURRENT_SIGMA
    current_index: int = 0
    rule: str = "gain"

    def __post_init__(self) -> None:
        check_positive("ambient_K", self.ambient_K)
        if self.rule not in ("gain", "envelope"):
            raise ConfigError(f"rule must be 'gain' or 'envelope'; got {self.rule!r}")
        if not 0.0 <= self.error < 1.0:
            raise ConfigError(f"the relative error bound must lie in [0, 1); got {self.error!r}")

    def _rate_per_h(self, current: FloatArray, dt: float) -> float:
        return periodic_damage_rate(self.model, current**2, dt, self.ambient_K) * HOUR

    def predict(self, u_f: PrognosticInput) -> RULPrediction:
        """RUL bounds (5.35)-(5.36) for the repeated window of ``u_f``."""
        i = np.asarray(u_f.x_m, dtype=float)[:, self.current_index]
        offset = float(u_f.steady_offset[self.current_index]) if u_f.steady_offset.size else 0.0
        if self.rule == "envelope":  # (7.12) and (5.32)-(5.34) as printed
            dx_lb, dx_ub = adjustment_bounds(np.zeros_like(i), self.error * np.abs(i))
            worst, best = boundary_states(i, dx_lb, dx_ub)
        else:  # a gain error on the current the reference drives; the load's share is known
            worst = offset + (1.0 + self.error) * (i - offset)
            best = offset + (1.0 - self.error) * (i - offset)
        r_w, r_x, r_b = (self._rate_per_h(c, u_f.dt) for c in (worst, i, best))
        L0 = float(u_f.damage)
        lb = (self.zone.lower - L0) / r_w
        ub = (self.zone.upper - L0) / r_b
        expected = (self.zone.lower - L0) / r_x
        ok = all(math.isfinite(v) for v in (lb, ub))
        est = RULEstimate(
            t_lb=max(lb, 0.0),
            t_ub=max(ub, 0.0),
            beta=math.nan,
            status=RULStatus.OK if ok else RULStatus.BEYOND_HORIZON,
        )
        return RULPrediction(
            estimate=est,
            t_expected_h=max(expected, 0.0),
            rate_worst_per_h=r_w,
            rate_expected_per_h=r_x,
            rate_best_per_h=r_b,
            damage=L0,
            zone=self.zone,
        )
