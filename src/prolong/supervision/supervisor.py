"""The low-level supervisor of Fig. 4.5, with Definition 4.4 (4.17)-(4.19).

Every ``period`` samples it receives the last window of the closed loop, asks the PHM
module for the RUL that this duty leaves, and decides:

* while ``t_RUL(lb) >= t_mission`` and no reconfiguration has started, ``ρ = 0``: the
  production controller works alone (the remark under (4.19));
* once ``t_RUL(lb) < t_mission``, reconfiguration starts at ``ρ_0`` with the Δu bounds
  ``e_min+``/``e_max+`` of :class:`AdjustmentAuthority` (4.13)-(4.14), and the adaptation
  law updates ρ at every evaluation;
* the production loop alone is given back the duty (``ρ = 0``, the bounds reset) when the
  RUL the *unadjusted* duty would leave, predicted from the reference model run without
  adjustment over the same window, has covered the mission by the margin for ``patience``
  evaluations in a row: reconfiguration is no longer needed (4.18);
* when ρ can do no more — it reached ``ρ_max``, or the mission has been missed for
  ``patience`` evaluations while ρ no longer rose (the (7.10) law at the knee of η(ρ)) —
  the Δu bounds widen by :attr:`AdjustmentAuthority.growth`, up to Table 7.1's hard
  limits; when they are at those limits too, low-level reconfiguration is exhausted: the
  supervisor says so once, calls ``on_exhausted`` (the next tier of the hierarchy, §4.2),
  and makes no further adaptation attempt at ``ρ_max`` (Fig. 4.5). :attr:`exhausted`
  clears again if the mission is met later (the duty changed).

The law is told its past moves of ρ (``moves``, holds left out), so that a law whose step
size follows its moves (:class:`~prolong.supervision.adaptation.RULTracking`) keeps it
across the evaluations it holds.

Every decision is logged (:class:`SupervisorDecision`: time, tier, action, reason).

η (7.4) is measured over the window by :func:`prolong.control.cost.efficiency` (the one
definition the report of a run uses too): the measured fault-driving state against the
reference model run without adjustment, ``η = 1 - Σ x_s² / Σ x_nom,s²`` over the samples.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.control.constraints import SetpointLimits
from prolong.control.cost import efficiency
from prolong.control.mpc import real_number
from prolong.errors import ConfigError
from prolong.prognostics.phm import PHMModule, PrognosticInput, RULPrediction
from prolong.supervision.adaptation import AdaptationLaw

__all__ = [
    "AdjustmentAuthority",
    "LowLevelSupervisor",
    "SupervisorDecision",
    "SupervisorRecord",
    "SupervisorWindow",
]

TIER = "reconfiguration"  # the tier of §4.2 this supervisor is


@dataclass(frozen=True, eq=False)
class SupervisorWindow:
    """The last ``horizon`` samples of the loop, as the supervisor sees them: the PHM takes
    them as the duty that repeats; η is measured over the last ``recent`` (the evaluation
    window, 0: all).

    Attributes
    ----------
    t_end : float
        Time of the window's last sample [s].
    dt : float
        Sample step [s].
    r, delta_u : ndarray, shape (N,)
        Reference and set-point adjustment, in the set-point's unit (rad for the EMA).
    x : ndarray, shape (N, n_x)
        Measured / estimated state.
    x_nominal : ndarray, shape (N, n_x)
        The reference model's state without adjustment.
    steady_offset : ndarray, shape (n_x,)
        Part of the state explained by the constant disturbance.
    recent : int
        Samples at the end over which η is measured (0: all).
    x_predicted : ndarray, shape (N, n_x), optional
        ``x_nominal + Δx̂`` of Theorem 5.4, for ``phm_input = "theorem_5_4"``.

    Examples
    --------
    Ten samples of a one-state duty (:class:`LowLevelSupervisor` evaluates one):

    >>> x = np.full((10, 1), 2.0)
    >>> window = SupervisorWindow(t_end=1.0, dt=0.1, r=np.zeros(10), delta_u=np.zeros(10), x=x,
    ...                           x_nominal=x, steady_offset=np.zeros(1))
    >>> window.x.shape
    (10, 1)
    """

    t_end: float
    dt: float
    r: FloatArray
    delta_u: FloatArray
    x: FloatArray  # measured / estimated state (N, n_x)
    x_nominal: FloatArray  # reference model without adjustment (N, n_x)
    steady_offset: FloatArray  # state explained by the constant disturbance (n_x,)
    recent: int = 0
    x_predicted: FloatArray | None = None  # x_nominal + Δx̂ of Theorem 5.4 (N, n_x)


@dataclass(frozen=True)
class SupervisorRecord:
    """One evaluation: time, ρ decided, RUL bounds predicted, η measured, whether active.

    Attributes
    ----------
    t : float
        Time of the evaluation (the window's end) [s].
    rho : float
        ρ decided [-].
    t_rul_lb_h, t_rul_ub_h : float
        RUL bounds predicted for the window's duty [h].
    eta : float
        Efficiency η (7.4) measured over the window [-].
    active : bool
        Whether reconfiguration is on after the evaluation.

    Examples
    --------
    One is appended to ``LowLevelSupervisor.history`` at every evaluation (its example):

    >>> SupervisorRecord(t=1.0, rho=1.0, t_rul_lb_h=1000.0, t_rul_ub_h=1000.0, eta=0.0,
    ...                  active=True).active
    True
    """

    t: float
    rho: float
    t_rul_lb_h: float
    t_rul_ub_h: float
    eta: float
    active: bool


@dataclass(frozen=True)
class SupervisorDecision:
    """A change of course: ``action`` is ``engage``, ``release``, ``widen`` (new
    ``e_min+``/``e_max+``) or ``exhausted``; ``reason`` says why, with the numbers.

    Attributes
    ----------
    t : float
        Time of the decision [s].
    tier : str
        The tier of §4.2 that decided (``"reconfiguration"``).
    action : str
        ``"engage"``, ``"release"``, ``"widen"`` or ``"exhausted"``.
    reason : str
        Why, with the numbers.

    Examples
    --------
    One is appended to ``LowLevelSupervisor.decisions`` at a change of course (its
    example shows the first of a run):

    >>> SupervisorDecision(t=1.0, tier="reconfiguration", action="engage", reason="...").action
    'engage'
    """

    t: float
    tier: str
    action: str
    reason: str


@dataclass(frozen=True, kw_only=True)
class AdjustmentAuthority:
    """The Δu bounds of (4.13)-(4.14) the supervisor adopts, within Table 7.1's.

    Parameters
    ----------
    limits : SetpointLimits
        Table 7.1's hard limits (the widest the supervisor may adopt).
    start : float
        Fraction of the hard Δu bounds adopted when reconfiguration starts, in (0, 1]
        (1: the hard bounds from the start, nothing left to widen).
    growth : float
        Factor by which the bounds widen each time ρ can do no more (> 1).

    Raises
    ------
    ConfigError
        If ``limits`` is not :class:`SetpointLimits`, ``start`` is outside [1e-6, 1] or
        ``growth`` is outside [1.05, 1e6).

    Examples
    --------
    >>> authority = AdjustmentAuthority(limits=SetpointLimits.symmetric(1, 0.1, 0.05), start=0.25)
    >>> authority.at(0.5).du_max, authority.at(authority.start).du_min
    (0.05, -0.025)
    """

    limits: SetpointLimits
    start: float = 1.0
    growth: float = 2.0

    def __post_init__(self) -> None:
        if not isinstance(self.limits, SetpointLimits):
            raise ConfigError("AdjustmentAuthority.limits must be SetpointLimits")
        number = (int, float)
        start, growth = self.start, self.growth
        if not (isinstance(start, number) and not isinstance(start, bool) and 1e-6 <= start <= 1):
            raise ConfigError(f"start must lie in [1e-6, 1]; got {start!r}")
        if not (isinstance(growth, number) and not isinstance(growth, bool)
                and 1.05 <= growth < 1e6):  # fmt: skip
            raise ConfigError(f"growth must lie in [1.05, 1e6); got {growth!r}")

    def at(self, fraction: float) -> SetpointLimits:
        """The limits with the Δu bounds at ``fraction`` of the hard ones."""
        f = min(max(real_number("fraction", fraction), 0.0), 1.0)
        lim = self.limits
        return dataclasses.replace(lim, du_min=f * lim.du_min, du_max=f * lim.du_max)


@dataclass
class LowLevelSupervisor:
    """Fig. 4.5: trigger reconfiguration when the RUL misses the mission, adapt ρ and the
    Δu bounds, give the duty back when it is not needed, escalate when it is not enough.

    Parameters
    ----------
    law : AdaptationLaw
        The law that updates ρ at every evaluation (:mod:`prolong.supervision.adaptation`).
    phm : PHMModule
        The PHM module that predicts the RUL of the window's duty.
    t_mission_h : float
        Mission time [h] the RUL lower bound must cover.
    period : int
        Samples between evaluations (the ``N`` of (7.10)).
    horizon : int, optional
        Samples of the duty the PHM sees at each evaluation (the last ``horizon``; at least
        ``period``, the default). Longer than the window for a reference whose slow content
        a window does not hold (an aperiodic profile): the RUL of a short window of it
        swings with the window. The first evaluation waits until it has that many.
    rng : numpy.random.Generator
        For the random step ϖ of (7.10).
    rho0 : float
        ρ when reconfiguration starts (Table 7.2: ρ[0] = 1).
    cost_state : int
        Index of the fault-driving state used for η.
    margin : float
        The band above the mission: the unadjusted duty must leave ``(1 + margin)
        t_mission`` before the production loop gets it back (hysteresis).
    patience : int
        Evaluations with the mission missed and ρ not rising by more than 1 % that count
        as "ρ can do no more"; and evaluations in a row the unadjusted duty must meet the
        mission with the margin before the duty is given back.
    authority : AdjustmentAuthority, optional
        The Δu bounds to adopt and widen; None: the controller's own, never changed.
    on_exhausted : callable, optional
        ``on_exhausted(t, prediction)``, called once when low-level reconfiguration is
        exhausted: the hook of the next tier.
    damage : float or sequence of float
        The life fraction already consumed (per fault mode, or one for all): the PHM's
        predictions start from it.
    phm_input : {"measured", "theorem_5_4"}
        The state the PHM takes as ``x_m`` of (4.16): the measured one (default), or the
        model's prediction for the adjusted duty, ``x_nominal + Δx̂`` with Δx̂ the model's
        response to Δu alone (Theorem 5.4, (5.27)); they agree when the model is matched
        (docs/prognostics.md says by how much, and where they part).

    Raises
    ------
    ConfigError
        If a count, the mission, ``rho0`` or ``margin`` is invalid, ``rho0`` is outside the
        law's range, ``horizon < period``, or an argument has the wrong type.

    Examples
    --------
    A part rated 1000 h at the duty, on a 2000 h mission: the supervisor engages at ρ = 1.

    >>> from prolong.prognostics import FaultPHM, PowerLawWear
    >>> from prolong.supervision.adaptation import RULTracking
    >>> wear = PowerLawWear.from_rating(driver="x0", rated_driver=2.0, rated_life_h=1000.0)
    >>> phm = FaultPHM(modes=(wear,), state_names=("x0",))
    >>> sup = LowLevelSupervisor(law=RULTracking(), phm=phm, t_mission_h=2000.0, period=10,
    ...                          rng=np.random.default_rng(0))
    >>> x = np.full((10, 1), 2.0)
    >>> window = SupervisorWindow(t_end=1.0, dt=0.1, r=np.zeros(10), delta_u=np.zeros(10), x=x,
    ...                           x_nominal=x, steady_offset=np.zeros(1))
    >>> sup.evaluate(window)
    1.0
    >>> sup.active, sup.rho, sup.last_prediction.t_lb_h
    (True, 1.0, 1000.0)
    >>> sup.history[0]
    SupervisorRecord(t=1.0, rho=1.0, t_rul_lb_h=1000.0, t_rul_ub_h=1000.0, eta=0.0, active=True)
    >>> decision = sup.decisions[0]
    >>> decision.tier, decision.action
    ('reconfiguration', 'engage')
    >>> decision.reason
    't_RUL(lb) = 1,000 h < t_mission = 2,000 h: reconfiguration starts at rho = 1'
    """

    law: AdaptationLaw
    phm: PHMModule
    t_mission_h: float
    period: int
    rng: np.random.Generator
    rho0: float = 1.0
    cost_state: int = 0
    horizon: int | None = None
    margin: float = 0.02
    patience: int = 4
    authority: AdjustmentAuthority | None = None
    on_exhausted: Callable[[float, RULPrediction], None] | None = None
    phm_input: str = "measured"
    damage: float | tuple[float, ...] = 0.0
    rho: float = 0.0
    active: bool = False
    stopped: bool = False
    exhausted: bool = False
    fraction: float = 1.0  # of the hard Δu bounds, now
    history: list[SupervisorRecord] = field(default_factory=list)
    decisions: list[SupervisorDecision] = field(default_factory=list)
    last_prediction: RULPrediction | None = None
    _eta_prev: float = float("nan")
    _moves: list[float] = field(default_factory=list)
    _nominal_lb: float = float("nan")
    _release_votes: int = 0
    _settling: int = 0  # evaluations left before the law may move ρ again
    _lag: int = 0  # evaluations the PHM's horizon needs to hold only the new ρ's duty
    _stall: list[float] = field(default_factory=list)
    _cooldown: int = 0  # evaluations a widening is given before the next escalation

    def __post_init__(self) -> None:
        for name in ("t_mission_h", "rho0", "margin"):
            check_positive(
                name, real_number(name, getattr(self, name)), allow_zero=name == "margin"
            )
        self.period = _count("period", self.period)
        self.horizon = self.period if self.horizon is None else _count("horizon", self.horizon)
        if self.horizon < self.period:
            raise ConfigError(
                f"supervisor horizon must be a whole number of samples >= the period "
                f"({self.period}); got {self.horizon}"
            )
        self._lag = math.ceil(self.horizon / self.period) - 1
        self.patience = _count("patience", self.patience)
        self.cost_state = _count("cost_state", self.cost_state, low=0)
        for name, needs in (("law", "update"), ("phm", "predict")):
            if not callable(getattr(getattr(self, name), needs, None)):
                raise ConfigError(f"LowLevelSupervisor.{name} needs a {needs}() method")
        if not isinstance(self.rng, np.random.Generator):
            raise ConfigError("LowLevelSupervisor.rng must be a numpy.random.Generator")
        if self.on_exhausted is not None and not callable(self.on_exhausted):
            raise ConfigError("LowLevelSupervisor.on_exhausted must be callable or None")
        if self.authority is not None and not isinstance(self.authority, AdjustmentAuthority):
            raise ConfigError("LowLevelSupervisor.authority must be an AdjustmentAuthority")
        if not self.law.rho_min <= self.rho0 <= self.law.rho_max:
            raise ConfigError(
                f"rho0 = {self.rho0:g} must lie in the law's [rho_min, rho_max] = "
                f"[{self.law.rho_min:g}, {self.law.rho_max:g}]"
            )
        if self.authority is not None:
            self.fraction = self.authority.start
        if self.phm_input not in ("measured", "theorem_5_4"):
            raise ConfigError(
                f"phm_input must be 'measured' or 'theorem_5_4'; got {self.phm_input!r}"
            )

    @property
    def limits(self) -> SetpointLimits | None:
        """The Δu bounds adopted now (None: the controller's own)."""
        return None if self.authority is None else self.authority.at(self.fraction)

    def _predict(
        self, w: SupervisorWindow, x_m: FloatArray, delta_u: FloatArray | None = None
    ) -> RULPrediction:
        """The PHM on the window with state ``x_m`` (and ``delta_u``, the window's own by
        default), from the damage already consumed."""
        return self.phm.predict(
            PrognosticInput(
                dt=w.dt,
                r=w.r,
                delta_u=w.delta_u if delta_u is None else delta_u,
                x_m=x_m,
                steady_offset=w.steady_offset,
                damage=self.damage,
            )
        )

    def _decide(self, t: float, action: str, reason: str) -> None:
        self.decisions.append(SupervisorDecision(t, TIER, action, reason))

    def evaluate(self, w: SupervisorWindow) -> float:
        """Decide ρ (and the Δu bounds, :attr:`limits`) from one window; returns ρ."""
        s, n = self.cost_state, -int(w.recent) if w.recent else 0
        eta = efficiency(w.x[n:, s], w.x_nominal[n:, s])
        x_m = w.x
        if self.phm_input == "theorem_5_4":
            if w.x_predicted is None:
                raise ConfigError("phm_input = 'theorem_5_4' needs the window's x_predicted")
            x_m = w.x_predicted
        pred = self._predict(w, x_m)
        self.last_prediction = pred
        t_rul, mission = pred.t_lb_h, self.t_mission_h
        rho_before = self.rho
        if t_rul >= mission:
            self.exhausted = False
        if t_rul > (1.0 + self.margin) * mission:
            self.stopped = False  # the duty lightened: (4.18) wants ρ down again
        if not self.active:
            if t_rul < mission:
                self._engage(w.t_end, t_rul)
        elif self._unneeded(w, t_rul):
            self._release(w.t_end)
        elif self._settling > 0:  # the horizon still holds the duty of an earlier ρ
            self._settling -= 1
        else:
            if not self.stopped:
                self.rho = self.law.update(
                    self.rho,
                    moves=tuple(self._moves[-8:]),
                    t_rul_h=t_rul,
                    t_mission_h=mission,
                    eta=eta,
                    eta_prev=self._eta_prev,
                    rng=self.rng,
                )
                moved = self.rho != rho_before and rho_before > 0
                self._moves.append(math.log(self.rho / rho_before) if moved else 0.0)
                if moved and getattr(self.law, "reads_rul", True):
                    self._settling = self._lag
            self._escalate(w.t_end, t_rul, pred, rho_before)
        self._eta_prev = eta
        self.history.append(
            SupervisorRecord(
                t=w.t_end,
                rho=self.rho,
                t_rul_lb_h=t_rul,
                t_rul_ub_h=pred.t_ub_h,
                eta=eta,
                active=self.active,
            )
        )
        return self.rho

    def _engage(self, t: float, t_rul: float) -> None:
        self.active, self.rho, self._stall, self._moves = True, self.rho0, [], []
        extra = (
            "" if self.authority is None else f" with Δu bounds at {self.fraction:.3g} of the hard"
        )
        self._decide(
            t,
            "engage",
            f"t_RUL(lb) = {t_rul:,.0f} h < t_mission = {self.t_mission_h:,.0f} h: "
            f"reconfiguration starts at rho = {self.rho0:g}{extra}",
        )

    def _unneeded(self, w: SupervisorWindow, t_rul: float) -> bool:
        """The unadjusted duty (the model's run without Δu over this window) leaves the
        mission plus the margin: reconfiguration is not needed any more.

        The model's figure is corrected by how far the plant is from the model right now:
        the ratio of the RUL of the measured state to that of the state the model predicts
        for the same adjusted duty (Theorem 5.4, ``x_predicted``); 1 when they agree. A
        hotter plant than its model does not get the duty back on the model's word."""
        nominal = self._predict(w, w.x_nominal, np.zeros_like(w.delta_u))
        bias = 1.0
        if w.x_predicted is not None:
            model = self._predict(w, w.x_predicted).t_lb_h
            measured = t_rul if self.phm_input == "measured" else self._predict(w, w.x).t_lb_h
            if math.isfinite(model) and model > 0 and math.isfinite(measured):
                bias = measured / model
        self._nominal_lb = nominal.t_lb_h * bias
        met = self._nominal_lb >= (1.0 + self.margin) * self.t_mission_h
        self._release_votes = self._release_votes + 1 if met else 0
        return self._release_votes >= self.patience

    def _release(self, t: float) -> None:
        self.active, self.stopped, self.exhausted, self.rho = False, False, False, 0.0
        self._release_votes, self._moves, self._settling = 0, [], 0
        if self.authority is not None:
            self.fraction = self.authority.start
        self._decide(
            t,
            "release",
            f"the unadjusted duty has left t_RUL(lb) >= {1.0 + self.margin:g} x t_mission for "
            f"{self.patience} evaluations ({self._nominal_lb:,.0f} h now): the production "
            "loop works alone (rho = 0)",
        )

    def _escalate(self, t: float, t_rul: float, pred: RULPrediction, rho_run: float) -> None:
        """Widen the Δu bounds, or declare the tier exhausted, when ρ can do no more: the
        window was run at ``rho_run``, so "at ρ_max" is judged on it (the step that reaches
        ρ_max has not been seen yet)."""
        missed = t_rul < self.t_mission_h
        span = max(2, self.patience)  # "not rising" needs two evaluations at least
        self._stall = [*self._stall, self.rho][-span:] if missed else []
        if self._cooldown > 0:  # a widening is given `patience` evaluations to act
            self._cooldown -= 1
            return
        at_max = rho_run >= self.law.rho_max
        stalled = len(self._stall) == span and max(self._stall) <= 1.01 * self._stall[0]
        if not (missed and (at_max or stalled)):
            return
        why = (
            "rho reached rho_max"
            if at_max
            else f"rho rose by less than 1 % over {span} evaluations under the law (with "
            "(7.10): eta no longer responds; a law that reads the RUL may still gain)"
        )
        self._stall = []
        if self.authority is not None and self.fraction < 1.0:
            self.fraction = min(1.0, self.fraction * self.authority.growth)
            self._decide(
                t,
                "widen",
                f"mission missed (t_RUL(lb) = {t_rul:,.0f} h) and {why}: new e_min+/e_max+, "
                f"Δu bounds at {self.fraction:.3g} of the hard limits",
            )
            self._cooldown = self.patience
            return
        if not self.exhausted:
            self.exhausted = True
            self._decide(
                t,
                "exhausted",
                f"mission missed (t_RUL(lb) = {t_rul:,.0f} h < {self.t_mission_h:,.0f} h), "
                f"{why}, and the Δu bounds are at the hard limits: low-level "
                "reconfiguration gives no more life here; the next tier is needed",
            )
            if self.on_exhausted is not None:
                self.on_exhausted(t, pred)
        self.stopped = at_max


def _count(name: str, value: Any, low: int = 1) -> int:
    """``value`` as a whole number >= ``low``, or a ConfigError naming it."""
    ok = isinstance(value, int | float | np.integer) and not isinstance(value, bool)
    if not ok or not math.isfinite(float(value)) or int(value) != value or value < low:
        raise ConfigError(f"supervisor {name} must be a whole number >= {low}; got {value!r:.40}")
    return int(value)
