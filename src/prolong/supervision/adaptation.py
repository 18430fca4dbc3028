"""Adaptation laws for ρ: Definition 4.4 (4.17)-(4.19) and the concrete law (7.10)-(7.11).

A law is evaluated every ``N`` samples by the supervisor and returns the next ρ.

The two laws the dissertation prints disagree: Definition 4.4 asks for ``Γ < 0`` whenever
``t_RUL >= t_mission`` (4.18), while Ch. 7's concrete law (7.10)-(7.11) climbs η and never
looks at the RUL, so on the X-38 case it keeps raising ρ long after the mission is met (from
ρ ≈ 44 at 22 s to ρ ≈ 86, Fig. 7.7). :class:`InflectionSearch` is (7.10)-(7.11) as
printed (it reproduces Ch. 7); :class:`RULTracking` has the property (4.18) with a
hysteresis band and steps that shrink on every reversal, so it settles instead of
chattering. The supervisor (:mod:`prolong.supervision.supervisor`) adds the parts of
Fig. 4.5 that hold for both: the return to the production loop alone, and the
escalation when ρ can do no more.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.errors import ConfigError

__all__ = ["AdaptationLaw", "InflectionSearch", "RULTracking", "inflection_rho"]


class AdaptationLaw(Protocol):
    """Γ of Definition 4.4, in discrete time: the next ρ from the last one and the evidence.

    Attributes
    ----------
    rho_min : float
        Lower bound of ρ while reconfiguring [-].
    rho_max : float
        Upper bound of ρ [-]; reaching it ends the adaptation.

    Examples
    --------
    Both shipped laws are adaptation laws:

    >>> law: AdaptationLaw = RULTracking()
    >>> law.rho_min, law.rho_max
    (1.0, 100000.0)
    """

    @property
    def rho_min(self) -> float:
        """Lower bound of ρ while reconfiguring."""
        ...

    @property
    def rho_max(self) -> float:
        """Upper bound of ρ; reaching it ends the adaptation."""
        ...

    def update(
        self,
        rho: float,
        *,
        moves: Sequence[float] = (),
        t_rul_h: float,
        t_mission_h: float,
        eta: float,
        eta_prev: float,
        rng: np.random.Generator,
    ) -> float:
        """The next ρ, inside ``[rho_min, rho_max]``. ``moves``: the law's past moves of ρ
        since reconfiguration started, as ``log(ρ_after / ρ_before)``, latest last (holds
        are not moves)."""
        ...


def _check_range(rho_min: float, rho_max: float) -> None:
    check_positive("rho_min", rho_min)
    check_positive("rho_max", rho_max)
    if rho_max <= rho_min:
        raise ConfigError(f"need rho_min < rho_max; got {rho_min} and {rho_max}")


@dataclass(frozen=True, kw_only=True)
class InflectionSearch:
    """(7.10)-(7.11) with Table 7.2's parameters: climb η until it stops responding.

    Every evaluation: if ``|η[k] - η[k-N]| >= ε_η`` step ρ by ``γ_ρ sign(η[k] - η[k-N])``,
    otherwise by a Gaussian ``ϖ`` of variance ``σ_ϖ²``; then clip to ``[ρ_min, ρ_max]``.
    Since ``dη/dρ >= 0`` (Fig. 7.6), ρ rises while η still gains at least ``ε_η`` per step
    and then wanders near the knee of η(ρ), an approximation of ρ* of (7.9).

    Attributes
    ----------
    rho_min, rho_max : float
        Range of ρ, ``[ρ_min, ρ_max]`` (Table 7.2: 1 and 1e5) [-].
    gain : float
        ``γ_ρ``, the step of ρ while η responds [-].
    variance : float
        ``σ_ϖ²``, the variance of the random step once η stops responding [-].
    threshold : float
        ``ε_η``, the change of η that counts as a response [-].

    Raises
    ------
    ConfigError
        If ``rho_min``/``rho_max`` are not positive with ``rho_min < rho_max``, ``gain`` is
        not positive, or ``variance`` or ``threshold`` is negative.

    Examples
    --------
    η rose by more than ``ε_η``, so ρ steps up by ``γ_ρ``:

    >>> law = InflectionSearch()
    >>> law.update(1.0, t_rul_h=0.0, t_mission_h=0.0, eta=0.5, eta_prev=0.4,
    ...            rng=np.random.default_rng(0))
    2.0
    """

    rho_min: float = 1.0  # Table 7.2
    rho_max: float = 1.0e5
    reads_rul = False  # (7.10) steps on η only (class attribute, not a field)
    gain: float = 1.0  # γ_ρ
    variance: float = 1.0e-2  # σ_ϖ²
    threshold: float = 1.0e-3  # ε_η

    def __post_init__(self) -> None:
        _check_range(self.rho_min, self.rho_max)
        check_positive("gain", self.gain)
        check_positive("variance", self.variance, allow_zero=True)
        check_positive("threshold", self.threshold, allow_zero=True)

    def update(
        self,
        rho: float,
        *,
        moves: Sequence[float] = (),
        t_rul_h: float,
        t_mission_h: float,
        eta: float,
        eta_prev: float,
        rng: np.random.Generator,
    ) -> float:
        """(7.10) then (7.11), as printed: the RUL and the mission are not used (see the
        module: this is where Ch. 7's law departs from (4.18))."""
        d = eta - eta_prev
        if abs(d) >= self.threshold:  # (7.10); a NaN difference fails this: the random step
            step = self.gain * (1.0 if d > 0 else -1.0 if d < 0 else 0.0)
        else:
            step = math.sqrt(self.variance) * float(rng.standard_normal())
        return float(min(max(rho + step, self.rho_min), self.rho_max))


@dataclass(frozen=True, kw_only=True)
class RULTracking:
    """A law with the property (4.18): ρ grows while ``t_RUL < t_mission``, shrinks once
    ``t_RUL`` exceeds the mission by ``margin``, and holds in between.

    Steps are geometric (ρ spans decades), ``ρ · f`` or ``ρ / f``, clipped to
    ``[ρ_min, ρ_max]`` (4.19). ``f`` starts at ``factor``; a reversal of direction halves
    ``log f``; only a third move in a row in the same direction, with no hold between,
    doubles it again (up to ``factor``: a trend, e.g. the plant changed), so the law
    brackets the ρ where the RUL crosses into the band ``[t_mission, (1 + margin)
    t_mission]`` instead of jumping across it, also when the RUL estimates alternate
    between windows. A step smaller than ``min_step`` is taken only upward (the mission
    needs it); downward ρ then holds. It settles where the RUL just covers the mission:
    the smallest loss of tracking performance that meets it (scenario (c) of Fig. 4.1).
    Under noisy estimates it cannot settle exactly: its steps shrink to ``min_step`` and
    it dithers there (a reading's noise larger than the band also moves it, by that much).
    ``moves`` holds its past moves, 0 for a hold.

    Attributes
    ----------
    rho_min, rho_max : float
        Range of ρ (4.19) [-].
    factor : float
        Largest step factor ``f`` of ρ, in (1, 1e3].
    margin : float
        Fraction of the mission by which ``t_RUL`` must exceed it before ρ shrinks [-].
    min_step : float
        Smallest relative step of ρ [-], below ``factor - 1``.

    Raises
    ------
    ConfigError
        If the range is not positive and increasing, ``factor`` is outside (1, 1e3],
        ``margin`` is negative or ``min_step`` is not in (0, factor - 1).

    Examples
    --------
    The RUL misses the mission, so ρ grows by ``factor``:

    >>> law = RULTracking()
    >>> law.update(10.0, t_rul_h=100.0, t_mission_h=200.0, eta=0.0, eta_prev=0.0,
    ...            rng=np.random.default_rng(0))
    15.0
    >>> law.direction(201.0, 200.0), law.direction(300.0, 200.0)
    (0, -1)
    """

    rho_min: float = 1.0
    rho_max: float = 1.0e5
    factor: float = 1.5
    margin: float = 0.02  # ρ only shrinks once t_RUL exceeds the mission by this fraction
    min_step: float = 1.0e-3  # smallest relative step of ρ

    def __post_init__(self) -> None:
        _check_range(self.rho_min, self.rho_max)
        f = self.factor
        if not (isinstance(f, int | float) and not isinstance(f, bool) and 1.0 < f <= 1e3):
            raise ConfigError(f"factor must lie in (1, 1e3]; got {f!r:.40}")
        check_positive("margin", self.margin, allow_zero=True)
        check_positive("min_step", self.min_step)
        if not self.min_step < self.factor - 1.0:
            raise ConfigError(
                f"min_step must be smaller than factor - 1; got {self.min_step} and {self.factor}"
            )

    def direction(self, t_rul_h: float, t_mission_h: float) -> int:
        """+1 below the mission, -1 above the band, 0 inside it (Γ's sign, (4.18))."""
        if t_rul_h < t_mission_h:
            return 1
        return -1 if t_rul_h > (1.0 + self.margin) * t_mission_h else 0

    def update(
        self,
        rho: float,
        *,
        moves: Sequence[float] = (),
        t_rul_h: float,
        t_mission_h: float,
        eta: float,
        eta_prev: float,
        rng: np.random.Generator,
    ) -> float:
        """The next ρ (see the class)."""
        if not (math.isfinite(rho) and all(math.isfinite(m) and abs(m) < 700 for m in moves)):
            raise ConfigError(f"RULTracking.update needs a finite rho and moves; got {rho!r}")
        d = self.direction(t_rul_h, t_mission_h)
        if d == 0:
            return float(min(max(rho, self.rho_min), self.rho_max))
        full = math.log(self.factor)
        last = next((m for m in reversed(moves) if m != 0.0), 0.0)
        if last == 0.0:
            size = full
        elif (last > 0) != (d > 0):  # a reversal
            size = 0.5 * abs(last)
        elif (
            len(moves) >= 2
            and moves[-1] != 0.0
            and moves[-2] != 0.0
            and ((moves[-2] > 0) == (d > 0))
        ):  # a trend: the last two evaluations moved this way, no hold between
            size = min(2.0 * abs(last), full)
        else:
            size = abs(last)
        smallest = math.log1p(self.min_step)
        if size < smallest:
            if d < 0:
                return float(min(max(rho, self.rho_min), self.rho_max))
            size = smallest
        nxt = rho * math.exp(d * size)
        return float(min(max(nxt, self.rho_min), self.rho_max))


def inflection_rho(rho: FloatArray, eta: FloatArray) -> float:
    """ρ* of (7.9): the smallest ρ where ``d²η/dρ² <= 0``, from a sampled η(ρ) curve.

    Derivatives are taken with respect to ``log ρ`` (the curves of Fig. 7.6 are drawn on
    a log axis; on a linear axis η(ρ) is concave from the start). "<= 0" is read as
    "bends down" (``< 0`` beyond rounding), so a straight line has no ρ*. Returns ``nan``
    if η never bends over within the samples.

    Parameters
    ----------
    rho : ndarray, shape (K,)
        Sampled values of ρ [-], positive, K >= 3 (any order).
    eta : ndarray, shape (K,)
        Efficiency η (7.4) at each ρ [-].

    Returns
    -------
    float
        ρ* [-], one of the sampled ρ, or ``nan``.

    Raises
    ------
    ConfigError
        If there are fewer than three samples, the shapes differ or a ρ is not positive.

    Examples
    --------
    A logistic curve in ``log ρ`` bends over just after its midpoint ρ = 10:

    >>> rho = np.logspace(-1, 3, 41)
    >>> eta = 1.0 / (1.0 + np.exp(-(np.log(rho) - np.log(10.0))))
    >>> round(inflection_rho(rho, eta), 3)
    12.589
    >>> inflection_rho(np.array([1.0, 10.0, 100.0]), np.array([0.0, 1.0, 2.0]))
    nan
    """
    r = np.asarray(rho, dtype=float)
    e = np.asarray(eta, dtype=float)
    if r.ndim != 1 or r.shape != e.shape or r.size < 3 or np.any(r <= 0):
        raise ConfigError("inflection_rho needs >= 3 positive ρ values and as many η values")
    order = np.argsort(r)
    x, y = np.log(r[order]), e[order]
    d1 = np.gradient(y, x)
    d2 = np.gradient(d1, x)
    tol = 1e-9 * max(float(np.max(np.abs(d1))), 1e-300)
    idx = np.flatnonzero((d2 < -tol) & (np.arange(x.size) > 0))
    # the first bend after η has started to rise
    rising = np.flatnonzero(d1 > tol)
    idx = idx[idx >= (rising[0] if rising.size else 0)]
    return float(np.exp(x[idx[0]])) if idx.size else math.nan
