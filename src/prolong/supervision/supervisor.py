"""The low-level supervisor of Fig. 4.5.

Every ``period`` samples it receives the last window of the closed loop, asks the
PHM module for the RUL that this duty leaves, and decides ρ:

* while ``t_RUL(lb) >= t_mission`` and no reconfiguration has started, ``ρ = 0``: the
  production controller works alone (the remark under (4.19));
* once ``t_RUL(lb) < t_mission``, reconfiguration starts at ``ρ_0`` and the adaptation
  law updates ρ at every evaluation;
* when ρ reaches ``ρ_max`` no further adaptation is attempted.

η (7.4) is measured over the window by :func:`prolong.control.cost.efficiency` (the one
definition the report of a run uses too): the measured fault-driving state against the
reference model run without adjustment, ``η = 1 - Σ x_s² / Σ x_nom,s²`` over the samples.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.control.cost import efficiency
from prolong.errors import ConfigError
from prolong.prognostics.phm import PHMModule, PrognosticInput, RULPrediction
from prolong.supervision.adaptation import AdaptationLaw

__all__ = ["LowLevelSupervisor", "SupervisorRecord", "SupervisorWindow"]


@dataclass(frozen=True, eq=False)
class SupervisorWindow:
    """The last ``period`` samples of the loop, as the supervisor sees them."""

    t_end: float
    dt: float
    r: FloatArray
    delta_u: FloatArray
    x: FloatArray  # measured / estimated state (N, n_x)
    x_nominal: FloatArray  # reference model without adjustment (N, n_x)
    steady_offset: FloatArray  # state explained by the constant disturbance (n_x,)


@dataclass(frozen=True)
class SupervisorRecord:
    """One evaluation: time, ρ decided, RUL bounds predicted, η measured, whether active."""

    t: float
    rho: float
    t_rul_lb_h: float
    t_rul_ub_h: float
    eta: float
    active: bool


@dataclass
class LowLevelSupervisor:
    """Fig. 4.5: trigger reconfiguration when the RUL misses the mission, adapt ρ.

    Parameters
    ----------
    law : AdaptationLaw
    phm : PHMModule
    t_mission_h : float
        Mission time [h] the RUL lower bound must cover.
    period : int
        Samples between evaluations (the ``N`` of (7.10)).
    rho0 : float
        ρ when reconfiguration starts (Table 7.2: ρ[0] = 1).
    cost_state : int
        Index of the fault-driving state used for η.
    rng : numpy.random.Generator
        For the random step ϖ of (7.10).
    """

    law: AdaptationLaw
    phm: PHMModule
    t_mission_h: float
    period: int
    rng: np.random.Generator
    rho0: float = 1.0
    cost_state: int = 0
    rho: float = 0.0
    active: bool = False
    stopped: bool = False
    history: list[SupervisorRecord] = field(default_factory=list)
    last_prediction: RULPrediction | None = None
    _eta_prev: float = float("nan")

    def __post_init__(self) -> None:
        check_positive("t_mission_h", self.t_mission_h)
        if int(self.period) != self.period or self.period < 1:
            raise ConfigError(f"supervisor period must be a positive integer; got {self.period}")
        check_positive("rho0", self.rho0)

    def evaluate(self, w: SupervisorWindow) -> float:
        """Decide ρ from one window; returns the new ρ."""
        s = self.cost_state
        eta = efficiency(w.x[:, s], w.x_nominal[:, s])
        pred = self.phm.predict(
            PrognosticInput(
                dt=w.dt, r=w.r, delta_u=w.delta_u, x_m=w.x, steady_offset=w.steady_offset
            )
        )
        self.last_prediction = pred
        t_rul = pred.t_lb_h
        if not self.active:
            if t_rul < self.t_mission_h:
                self.active = True
                self.rho = self.rho0
        elif not self.stopped:
            self.rho = self.law.update(
                self.rho,
                t_rul_h=t_rul,
                t_mission_h=self.t_mission_h,
                eta=eta,
                eta_prev=self._eta_prev,
                rng=self.rng,
            )
            self.stopped = self.rho >= self.law.rho_max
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
