"""The supervisor of Fig. 4.5 with (4.17)-(4.19) whole, against a scripted PHM.

The PHM here is a plain function of ρ (the RUL a duty adjusted with weight ρ leaves), so
the supervisor's decisions can be checked against what Fig. 4.5 and Definition 4.4 say
they must be, without a closed loop in between.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prolong.control.constraints import SetpointLimits
from prolong.errors import ConfigError
from prolong.prognostics.hazard import RULEstimate, RULStatus
from prolong.prognostics.phm import RULPrediction
from prolong.supervision import (
    AdjustmentAuthority,
    InflectionSearch,
    LowLevelSupervisor,
    RULTracking,
    SupervisorWindow,
)

LIMITS = SetpointLimits.symmetric(1.0, 0.1, 0.05)
MISSION = 1000.0


class ScriptedPHM:
    """t_RUL(lb) = rul(ρ, window): the window's Δu column carries ρ·fraction (set by the
    test's loop), the nominal window has Δu = 0."""

    def __init__(self, rul):
        self.rul = rul
        self.calls = 0

    def predict(self, u_f):
        self.calls += 1
        t = float(self.rul(float(u_f.delta_u[0]), self.calls))
        est = RULEstimate(t_lb=t, t_ub=2 * t, beta=math.nan, status=RULStatus.OK)
        return RULPrediction(estimate=est, t_expected_h=t, modes=(), limiting=0)


def _window(k, rho, du_bound=1.0):
    x = np.ones((4, 1))
    return SupervisorWindow(
        t_end=0.5 * k, dt=0.02, r=np.zeros(4), delta_u=np.full(4, rho * du_bound),
        x=x, x_nominal=x, steady_offset=np.zeros(1),
    )  # fmt: skip


def _drive(sup, evaluations):
    """The loop as the supervisor sees it: each window was run with the ρ (and Δu bound)
    it decided last."""
    for k in range(1, evaluations + 1):
        frac = sup.fraction if sup.authority is not None else 1.0
        sup.evaluate(_window(k, sup.rho, frac))
    return np.array([h.rho for h in sup.history])


def _turns(rhos):
    steps = np.sign(np.diff(rhos))
    steps = steps[steps != 0]
    return int(np.count_nonzero(np.diff(steps)))


def _sup(law, rul, **kw):
    return LowLevelSupervisor(
        law=law, phm=ScriptedPHM(rul), t_mission_h=MISSION, period=25,
        rng=np.random.default_rng(0), **kw,
    )  # fmt: skip


def test_rho_rises_while_the_mission_is_missed_falls_beyond_the_band_and_settles():
    """(4.18) with hysteresis: RUL = 900 + ρ (nominal 900 h misses 1000 h). ρ grows, then
    settles in [1000, 1020] h: never below the mission at the end, a few turns only."""
    sup = _sup(RULTracking(factor=1.5, margin=0.02), lambda du, _: 900.0 + du)
    rhos = _drive(sup, 200)
    last = sup.history[-1]
    assert MISSION <= last.t_rul_lb_h <= 1.02 * MISSION + 1.0
    assert _turns(rhos) <= 12
    assert np.all(rhos[-50:] == rhos[-1])  # settled: it holds
    assert sup.decisions[0].action == "engage" and len(sup.decisions) == 1


@settings(max_examples=60, deadline=None)
@given(
    gain=st.floats(0.05, 50.0),
    noise=st.floats(0.0, 30.0),
    start=st.floats(700.0, 990.0),
)
def test_rul_tracking_turns_a_bounded_number_of_times_under_alternating_estimates(
    gain, noise, start
):
    """Estimates that alternate between windows (a window that is not whole periods) by
    ±noise around an RUL rising with log ρ: the law brackets and stops turning."""
    rul = lambda du, n: start + gain * 10.0 * math.log1p(du) + (noise if n % 2 else -noise)  # noqa: E731
    sup = _sup(RULTracking(factor=1.5, margin=0.02), rul)
    rhos = _drive(sup, 400)
    assert _turns(rhos) <= 30
    assert _turns(rhos[200:]) <= 2  # none, or the last bracket, in the second half


def test_the_production_loop_gets_the_duty_back_when_reconfiguration_is_not_needed():
    """The duty eases at evaluation 40 (the unadjusted duty now leaves 1100 h): after
    `patience` evaluations of evidence, ρ = 0, inactive, with a logged reason."""
    rul = lambda du, n: (1100.0 if n > 80 else 900.0) + du  # noqa: E731  (2 calls/eval)
    sup = _sup(RULTracking(), rul, patience=3)
    rhos = _drive(sup, 80)
    assert rhos[-1] == 0.0 and not sup.active
    acts = [d.action for d in sup.decisions]
    assert acts == ["engage", "release"]
    assert "production loop works alone" in sup.decisions[-1].reason


def test_the_delta_u_bounds_widen_when_rho_can_do_no_more_then_the_tier_is_exhausted():
    """RUL = 900 + 100 · (Δu bound fraction): ρ cannot help, only authority can. The bounds
    widen 0.25 -> 0.5 -> 1.0 (new e+), then the tier is exhausted once, the hook called."""
    calls = []
    rul = lambda du, n: 900.0 + 99.0 * min(du, 1.0) if du else 900.0  # noqa: E731
    sup = _sup(
        InflectionSearch(variance=0.0), lambda du, n: rul(du, n),
        authority=AdjustmentAuthority(limits=LIMITS, start=0.25, growth=2.0),
        patience=3, on_exhausted=lambda t, pred: calls.append(t),
    )  # fmt: skip
    # the window's Δu column is ρ · fraction; ρ stays at 1 (η flat): RUL follows the bound
    sup.law = InflectionSearch(variance=0.0, threshold=1.0)
    for k in range(1, 40):
        sup.evaluate(_window(k, 1.0 if sup.active else 0.0, sup.fraction))
    acts = [d.action for d in sup.decisions]
    assert acts == ["engage", "widen", "widen", "exhausted"]
    assert sup.fraction == 1.0 and sup.exhausted and len(calls) == 1
    assert sup.limits.du_max == LIMITS.du_max  # the hard limit, never beyond
    widened = [d for d in sup.decisions if d.action == "widen"]
    assert "e_min+/e_max+" in widened[0].reason


def test_at_rho_max_with_the_mission_missed_no_further_adaptation_is_attempted():
    sup = _sup(RULTracking(rho_max=50.0), lambda du, n: 500.0)
    rhos = _drive(sup, 40)
    assert rhos[-1] == 50.0 and sup.stopped and sup.exhausted
    assert [d.action for d in sup.decisions] == ["engage", "exhausted"]


def test_the_printed_law_7_10_departs_from_4_18():
    """The dissertation's inconsistency, kept visible: with the mission met (RUL 1200 h >
    1000 h) Definition 4.4 wants Γ < 0, but (7.10) keeps climbing while η responds."""
    law = InflectionSearch()
    nxt = law.update(40.0, t_rul_h=1200.0, t_mission_h=1000.0, eta=0.10, eta_prev=0.09,
                     rng=np.random.default_rng(0))  # fmt: skip
    assert nxt > 40.0
    assert RULTracking().update(40.0, t_rul_h=1200.0, t_mission_h=1000.0, eta=0.10,
                                eta_prev=0.09, rng=np.random.default_rng(0)) < 40.0  # fmt: skip


def test_bad_supervisor_settings_are_refused():
    with pytest.raises(ConfigError, match="start must lie in"):
        AdjustmentAuthority(limits=LIMITS, start=0.0)
    with pytest.raises(ConfigError, match="growth must lie in"):
        AdjustmentAuthority(limits=LIMITS, growth=1.0)
    with pytest.raises(ConfigError, match="horizon"):
        _sup(RULTracking(), lambda du, n: 1.0, horizon=10)
    with pytest.raises(ConfigError, match="patience"):
        _sup(RULTracking(), lambda du, n: 1.0, patience=0)
    with pytest.raises(ConfigError, match="min_step"):
        RULTracking(factor=1.0005)
    # the API, not only the scenario: a hostile reviewer's cases
    for bad in ({"t_mission_h": "4700"}, {"margin": "0.1"}, {"patience": float("nan")},
                {"period": None}, {"horizon": float("inf")}, {"cost_state": 1.5},
                {"rng": None}, {"on_exhausted": 5}, {"authority": "x"}, {"rho0": 1e6}):  # fmt: skip
        kw = dict(law=RULTracking(), phm=ScriptedPHM(lambda du, n: 1.0), t_mission_h=MISSION,
                  period=25, rng=np.random.default_rng(0))  # fmt: skip
        with pytest.raises(ConfigError):
            LowLevelSupervisor(**{**kw, **bad})
    with pytest.raises(ConfigError, match="needs a predict"):
        LowLevelSupervisor(law=RULTracking(), phm=None, t_mission_h=1.0, period=1,
                           rng=np.random.default_rng(0))  # fmt: skip
    with pytest.raises(ConfigError, match="factor"):
        RULTracking(factor=float("inf"))
    with pytest.raises(ConfigError, match="finite"):
        RULTracking().update(float("nan"), t_rul_h=1.0, t_mission_h=2.0, eta=0.0,
                             eta_prev=0.0, rng=np.random.default_rng(0))  # fmt: skip
    with pytest.raises(ConfigError, match="start"):
        AdjustmentAuthority(limits=LIMITS, start=True)


def test_patience_one_does_not_declare_a_climbing_rho_stalled():
    """A hostile finding: with patience = 1 the stall test compared ρ with itself."""
    sup = _sup(InflectionSearch(variance=0.0, threshold=0.0), lambda du, n: 900.0 + du,
               patience=1)  # fmt: skip
    for k in range(1, 12):  # η rises with every step (the window's Δu column is ρ)
        x = np.full((4, 1), 1.0 / (1.0 + k))
        w = SupervisorWindow(t_end=0.5 * k, dt=0.02, r=np.zeros(4),
                             delta_u=np.full(4, sup.rho), x=x, x_nominal=np.ones((4, 1)),
                             steady_offset=np.zeros(1))  # fmt: skip
        sup.evaluate(w)
    assert all(d.action != "exhausted" for d in sup.decisions)


def test_after_exhaustion_a_lighter_duty_brings_rho_down_again():
    """Exhausted at rho_max, then the duty lightens: (4.18) wants ρ down, not frozen."""
    rul = lambda du, n: 500.0 if n < 40 else 5000.0  # noqa: E731
    sup = _sup(RULTracking(rho_max=50.0), rul)
    rhos = _drive(sup, 60)
    assert "exhausted" in [d.action for d in sup.decisions]
    assert rhos[-1] < 50.0
