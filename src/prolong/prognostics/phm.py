"""The PHM module (§4.3.3): RUL with bounds from the operating conditions.

Its prognostic input is ``u_f = [r, Δu, x_m]`` (4.16) over a window of the duty
cycle, plus the feature ``f`` (for the winding, the measured temperature rise) and
the damage already accumulated. The window is taken as the duty that repeats until
failure (a periodic reference, or a profile played in a loop as in Fig. 7.13), so the
prediction over any horizon follows from one period (:mod:`prolong.prognostics.periodic`).

The module is fault-agnostic: :class:`FaultPHM` holds one or more fault modes
(:mod:`prolong.prognostics.faults`), each naming the state that drives it; a prediction
carries, for each mode, the life-consumed curves of the worst, expected and best case, and
the RUL of the plant is that of the first mode to fail.

Uncertainty follows §5.4-5.5: the modeling error of the fault-driving state is
bounded by ``|e_m| <= z_(1-β) σ |x̂|`` (7.12) with ``σ`` the relative spread of the model's
prediction and ``β`` the type-II error, so the worst case is ``(1 + e) x̂`` and the best
``(1 - e) x̂`` (5.31)-(5.34). The worst case reaching ``H_lb`` gives ``t_RUL(lb)``, the best
case reaching ``H_ub`` gives ``t_RUL(ub)`` (5.35)-(5.36).

:class:`PHMModule` is the protocol a PHM implements (the X-38 EMA's winding PHM of
Appendix E is :func:`prolong.plants.ema.ema_phm`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.errors import ConfigError, ShapeError
from prolong.prognostics.faults import FaultModel, LifeCurve
from prolong.prognostics.hazard import HazardZone, RULEstimate, RULStatus
from prolong.prognostics.state_bounds import adjustment_bounds, boundary_states

__all__ = [
    "DISSERTATION_CURRENT_SIGMA",
    "FaultPHM",
    "ModePrediction",
    "PHMModule",
    "PrognosticInput",
    "RULPrediction",
    "error_bound",
]

# §7.5: "the standard deviation of the percent change in motor current is approximately
# less than 0.2014 for 95% of the simulations"; 1.96 * 0.2014 = 0.395 of (7.12).
DISSERTATION_CURRENT_SIGMA = 0.2014


def error_bound(sigma: float, beta: float) -> float:
    """Relative modeling-error bound ``e = z_(1-β) σ`` ((7.12): 1.96 * 0.2014 = 0.395).

    Parameters
    ----------
    sigma : float
        Relative spread of the model's prediction of the fault-driving state [-], >= 0.
    beta : float
        Type-II error, in (0, 0.5).

    Returns
    -------
    float
        The relative error bound ``e`` [-].

    Raises
    ------
    ConfigError
        If ``beta`` is not in (0, 0.5) or ``sigma`` is negative.

    Examples
    --------
    >>> round(error_bound(DISSERTATION_CURRENT_SIGMA, 0.025), 3)
    0.395
    """
    if not 0.0 < beta < 0.5:
        raise ConfigError(f"beta must lie in (0, 0.5); got {beta!r}")
    check_positive("sigma", sigma, allow_zero=True)
    from scipy.stats import norm  # scipy.stats loads in ~0.3 s: only when used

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
    damage : float or sequence of float
        Fault dimension accumulated so far, ``L0``: one value for every fault mode, or one
        per mode in the PHM's order.
    steady_offset : ndarray, shape (n_x,)
        Part of the state that a constant disturbance explains (e.g. the load current
        0.151 A per in*lbf, (7.19)); it is taken as known, the modeling-error bound applies
        to the rest (the reading that reproduces Table 7.3).

    Raises
    ------
    ConfigError
        If ``dt`` is not positive or ``x_m`` is not finite.
    ShapeError
        If ``r``, ``delta_u`` and ``x_m`` do not have the same number of samples.

    Examples
    --------
    >>> u_f = PrognosticInput.from_driver(np.full(10, 2.0), 0.01, n_x=2)
    >>> u_f.x_m.shape, u_f.steady_offset
    ((10, 2), array([0., 0.]))
    """

    dt: float
    r: FloatArray
    delta_u: FloatArray
    x_m: FloatArray
    feature: float | None = None
    damage: float | Sequence[float] = 0.0
    steady_offset: FloatArray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def from_driver(
        cls, values: FloatArray, dt: float, *, n_x: int = 1, index: int = 0, offset: float = 0.0
    ) -> PrognosticInput:
        """A window in which only one fault-driving state (column ``index`` of ``n_x``) is
        known; ``offset`` is the part of it a steady disturbance explains (see
        ``steady_offset``)."""
        c = np.asarray(values, dtype=float)
        if not (isinstance(n_x, int) and isinstance(index, int) and 0 <= index < n_x):
            raise ConfigError(f"index {index!r} must be a column of n_x = {n_x!r} states")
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
class ModePrediction:
    """RUL of one fault mode: bounds, and life consumed against horizon for three cases.

    ``worst``, ``expected`` and ``best`` are the life curves of the driver at the upper
    bound of the modeling error, without error, and at the lower bound (§5.5.1).

    Attributes
    ----------
    name : str
        Name of the fault mode.
    driver : str
        Name of the state that drives it.
    estimate : RULEstimate
        ``t_RUL(lb)`` and ``t_RUL(ub)`` of the mode [h].
    t_expected_h : float
        Time for the expected case to reach ``H_lb`` [h].
    worst, expected, best : LifeCurve
        Life consumed against horizon [h] for the three cases.
    damage : float
        Damage of the mode at the start of the prediction [-].
    zone : HazardZone
        Hazard zone of the mode's damage [-].

    Examples
    --------
    >>> from prolong.prognostics.faults import PowerLawWear
    >>> wear = PowerLawWear.from_rating(driver="F", rated_driver=2.0, rated_life_h=1000.0)
    >>> phm = FaultPHM(modes=(wear,), state_names=("F",), error=0.1)
    >>> mode = phm.predict(PrognosticInput.from_driver(np.full(10, 2.0), 0.01)).modes[0]
    >>> mode.name, round(mode.t_expected_h, 6), round(mode.worst.rate_per_h, 6)
    ('power_law_wear', 1000.0, 0.001331)
    """

    name: str
    driver: str
    estimate: RULEstimate
    t_expected_h: float
    worst: LifeCurve
    expected: LifeCurve
    best: LifeCurve
    damage: float
    zone: HazardZone


@dataclass(frozen=True)
class RULPrediction:
    """RUL bounds of the plant (times in hours): the first fault mode to fail.

    ``estimate`` holds ``t_RUL(lb)`` and ``t_RUL(ub)``. With several modes the plant fails
    at the first mode's failure time ``min_i T_i``, and ``T_i`` in ``[lb_i, ub_i]`` gives
    ``[min lb_i, min ub_i]``; ``modes`` holds each mode's own prediction and ``limiting``
    the index of the one with the smallest lower bound.

    Attributes
    ----------
    estimate : RULEstimate
        ``t_RUL(lb)`` and ``t_RUL(ub)`` of the plant [h].
    t_expected_h : float
        The smallest expected failure time of the modes [h].
    modes : tuple of ModePrediction
        Each fault mode's prediction, in the PHM's order.
    limiting : int
        Index in ``modes`` of the mode with the smallest lower bound.

    Examples
    --------
    >>> from prolong.prognostics.faults import PowerLawWear
    >>> wear = PowerLawWear.from_rating(driver="F", rated_driver=2.0, rated_life_h=1000.0)
    >>> phm = FaultPHM(modes=(wear,), state_names=("F",), error=0.1)
    >>> pred = phm.predict(PrognosticInput.from_driver(np.full(10, 2.0), 0.01))
    >>> round(pred.t_lb_h, 3), round(pred.t_ub_h, 3), pred.first.name
    (751.315, 1371.742, 'power_law_wear')
    """

    estimate: RULEstimate
    t_expected_h: float
    modes: tuple[ModePrediction, ...]
    limiting: int = 0

    @property
    def t_lb_h(self) -> float:
        """``t_RUL(lb)`` [h]."""
        return self.estimate.t_lb

    @property
    def t_ub_h(self) -> float:
        """``t_RUL(ub)`` [h]."""
        return self.estimate.t_ub

    @property
    def first(self) -> ModePrediction:
        """The mode that limits the life."""
        return self.modes[self.limiting]

    @property
    def zone(self) -> HazardZone:
        """Hazard zone of the limiting mode."""
        return self.first.zone

    @property
    def damage(self) -> float:
        """Damage of the limiting mode now."""
        return self.first.damage

    def life_consumed(self, horizon_h: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Life consumed of the limiting mode vs horizon (Fig. 7.11): worst, expected, best."""
        m = self.first
        return m.worst.at(horizon_h), m.expected.at(horizon_h), m.best.at(horizon_h)


class PHMModule(Protocol):
    """What the supervisor and the runner need of a PHM module.

    Any object with a method ``predict(u_f: PrognosticInput) -> RULPrediction`` is one; it
    has no attributes the core reads.

    Examples
    --------
    :class:`FaultPHM` is a PHM module:

    >>> from prolong.prognostics.faults import PowerLawWear
    >>> wear = PowerLawWear(driver="F", k_per_s=1e-6)
    >>> phm: PHMModule = FaultPHM(modes=(wear,), state_names=("F",))
    >>> callable(phm.predict)
    True
    """

    def predict(self, u_f: PrognosticInput) -> RULPrediction:
        """RUL bounds if the window of ``u_f`` repeats until failure."""
        ...


_RULES = ("gain", "envelope")


@dataclass(frozen=True, eq=False)
class FaultPHM:
    """PHM module for any fault modes of a plant whose states are named.

    Parameters
    ----------
    modes : sequence of FaultModel
        The fault modes (:class:`~prolong.prognostics.faults.ArrheniusThermal`,
        :class:`~prolong.prognostics.faults.PowerLawWear`, a plug-in, a ProgPy adapter).
    state_names : sequence of str
        Names of the columns of ``x_m``; each mode's ``driver`` must be one of them.
    error : float
        Relative modeling-error bound of the drivers, ``e`` of (7.12) (0.395 in §7.6); in
        [0, 1).
    rule : {"gain", "envelope"}
        How the bound makes the worst and best case. ``gain`` (default): the part of the
        driver not explained by the steady disturbance is scaled by ``1 ± e`` (a gain error
        of the model, the disturbance's share taken as known); this reproduces Table 7.3.
        ``envelope``: (5.32)-(5.34) literally with ``|e_m| = e |x̂|`` (7.12), which under a
        large disturbance puts the whole offset inside the error band.

    Raises
    ------
    ConfigError
        If a driver is not a state, two modes share a name, or ``error``/``rule`` is invalid.

    Examples
    --------
    A part rated for 1000 h at its load, with a 10 % modeling error of the load:

    >>> from prolong.prognostics.faults import PowerLawWear
    >>> wear = PowerLawWear.from_rating(driver="F", rated_driver=2.0, rated_life_h=1000.0)
    >>> phm = FaultPHM(modes=(wear,), state_names=("F",), error=0.1)
    >>> pred = phm.predict(PrognosticInput.from_driver(np.full(10, 2.0), 0.01))
    >>> round(pred.t_lb_h, 3), round(pred.t_expected_h, 3), round(pred.t_ub_h, 3)
    (751.315, 1000.0, 1371.742)
    """

    modes: tuple[FaultModel, ...]
    state_names: tuple[str, ...]
    error: float = 0.0
    rule: str = "gain"
    _index: tuple[int, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        modes, names = tuple(self.modes), tuple(self.state_names)
        if not modes:
            raise ConfigError("a PHM module needs at least one fault mode")
        if self.rule not in _RULES:
            raise ConfigError(f"rule must be 'gain' or 'envelope'; got {self.rule!r}")
        err = float(self.error)
        if not (math.isfinite(err) and 0.0 <= err < 1.0):
            raise ConfigError(f"the relative error bound must lie in [0, 1); got {self.error!r}")
        seen: set[str] = set()
        index = []
        for m in modes:
            if m.driver not in names:
                raise ConfigError(
                    f"fault mode {m.name!r}: driver {m.driver!r} is not a state of the plant; "
                    f"states: {', '.join(names)}"
                )
            if m.name in seen:
                raise ConfigError(f"two fault modes are named {m.name!r}; names must be unique")
            seen.add(m.name)
            index.append(names.index(m.driver))
        object.__setattr__(self, "modes", modes)
        object.__setattr__(self, "state_names", names)
        object.__setattr__(self, "error", err)
        object.__setattr__(self, "_index", tuple(index))

    def _damages(self, damage: float | Sequence[float]) -> tuple[float, ...]:
        if isinstance(damage, int | float):
            return (float(damage),) * len(self.modes)
        out = tuple(float(d) for d in damage)
        if len(out) != len(self.modes):
            raise ShapeError(
                f"damage has {len(out)} entries; expected one per mode ({len(self.modes)})"
            )
        return out

    def _cases(self, x: FloatArray, offset: float) -> tuple[FloatArray, FloatArray]:
        if self.rule == "envelope":  # (7.12) and (5.32)-(5.34) as printed
            dx_lb, dx_ub = adjustment_bounds(np.zeros_like(x), self.error * np.abs(x))
            return boundary_states(x, dx_lb, dx_ub)
        # a gain error on the part the reference drives; the disturbance's share is known
        return offset + (1.0 + self.error) * (x - offset), offset + (1.0 - self.error) * (
            x - offset
        )

    def predict(self, u_f: PrognosticInput) -> RULPrediction:
        """RUL bounds (5.35)-(5.36) of every mode for the repeated window of ``u_f``."""
        x_m = np.asarray(u_f.x_m, dtype=float)
        if x_m.ndim != 2 or x_m.shape[1] != len(self.state_names):
            raise ShapeError(
                f"x_m has shape {x_m.shape}; expected (N, {len(self.state_names)}) for the "
                f"states {', '.join(self.state_names)}"
            )
        damages = self._damages(u_f.damage)
        preds = []
        for mode, j, L0 in zip(self.modes, self._index, damages, strict=True):
            d = x_m[:, j]
            offset = float(u_f.steady_offset[j]) if u_f.steady_offset.size else 0.0
            hi, lo = self._cases(d, offset)
            cw, cx, cb = (_life(mode, c, u_f.dt, L0) for c in (hi, d, lo))
            if cb.time_to(mode.zone.lower) < cw.time_to(mode.zone.lower):
                cw, cb = (
                    cb,
                    cw,
                )  # the smaller gain is the faster one (the AC part opposes the offset)
            lb, ub = cw.time_to(mode.zone.lower), cb.time_to(mode.zone.upper)
            est = RULEstimate(
                t_lb=max(lb, 0.0),
                t_ub=max(ub, 0.0),
                beta=math.nan,
                status=RULStatus.OK
                if math.isfinite(lb) and math.isfinite(ub)
                else (RULStatus.BEYOND_HORIZON),
            )
            expected = max(cx.time_to(mode.zone.lower), 0.0)
            preds.append(
                ModePrediction(mode.name, mode.driver, est, expected, cw, cx, cb, L0, mode.zone)
            )
        first = min(range(len(preds)), key=lambda i: preds[i].estimate.t_lb)
        lb = min(p.estimate.t_lb for p in preds)
        ub = min(p.estimate.t_ub for p in preds)
        ok = math.isfinite(lb) and math.isfinite(ub)
        est = RULEstimate(
            t_lb=lb, t_ub=ub, beta=math.nan, status=RULStatus.OK if ok else RULStatus.BEYOND_HORIZON
        )
        return RULPrediction(
            estimate=est,
            t_expected_h=min(p.t_expected_h for p in preds),
            modes=tuple(preds),
            limiting=first,
        )


def _life(mode: FaultModel, driver: FloatArray, dt: float, L0: float) -> LifeCurve:
    """``mode.life(...)``, checked: a plug-in must return a LifeCurve that grows."""
    curve = mode.life(driver, dt, L0)
    if not isinstance(curve, LifeCurve):
        raise ConfigError(
            f"fault mode {mode.name!r}: life() returned a {type(curve).__name__}, not a LifeCurve"
        )
    bad = (curve.is_constant and not (curve.rate_per_h >= 0)) or (
        not curve.is_constant
        and (
            not np.all(np.isfinite(curve.t_h))
            or np.any(np.diff(curve.t_h) < 0)
            or np.any(np.diff(curve.L) < 0)
        )
    )
    if bad:
        raise ConfigError(
            f"fault mode {mode.name!r}: life() returned a curve that is not non-decreasing "
            "in time and damage (a negative or NaN rate?)"
        )
    return curve
