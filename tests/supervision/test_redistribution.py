"""Mid-level redistribution and high-level mission adaptation (§4.2.2-4.2.3) against
closed forms and scipy's optimizer; the mission-life forecast against the PHM itself."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from prolong.errors import ConfigError
from prolong.plants.ema import ema_phm
from prolong.prognostics import WindingInsulationModel, prognostic_preset
from prolong.supervision.phases import (
    ChannelForecast,
    DutyWindow,
    Phase,
    check_phases,
    mission_life,
)
from prolong.supervision.redistribution import adapt_mission, allocate

T = 1000.0


def _inverse_square(K):
    """life_i(s) = K_i / s²: the cap for a mission T is sqrt(K_i / T)."""
    return lambda i, s: math.inf if s == 0 else K[i] / s**2


def test_feasible_shares_are_the_projection_of_the_equal_split_onto_the_caps():
    K = [0.16 * T, 0.64 * T]  # caps 0.4 and 0.8: the weak channel carries 0.4
    a = allocate(_inverse_square(K), [0.5, 0.5], [1.0, 1.0], T)
    assert a.feasible
    np.testing.assert_allclose(a.shares, [0.4, 0.6], atol=1e-9)
    np.testing.assert_allclose(a.capacity, [0.4, 0.8], atol=1e-9)
    assert np.all(a.t_rul_lb_h >= T * (1 - 1e-9))
    # scipy: the closest point to (0.5, 0.5) with sum 1 and every life >= T
    res = minimize(
        lambda s: np.sum((s - 0.5) ** 2), [0.3, 0.7], method="SLSQP",
        constraints=[{"type": "eq", "fun": lambda s: s.sum() - 1},
                     *({"type": "ineq", "fun": lambda s, i=i: K[i] / s[i] ** 2 / T - 1}
                       for i in range(2))],
        bounds=[(1e-6, 1)] * 2,
    )  # fmt: skip
    np.testing.assert_allclose(a.shares, res.x, atol=1e-5)


def test_equal_split_when_it_already_meets_the_mission():
    a = allocate(_inverse_square([T, T, T]), [1 / 3] * 3, [1.0] * 3, T)
    assert a.feasible
    np.testing.assert_allclose(a.shares, [1 / 3] * 3, atol=1e-12)


def test_infeasible_shares_equalize_the_margins():
    """Caps 0.3 + 0.4 < 1: no split meets T; max-min margin gives K1/s1² = K2/s2²."""
    K = [0.09 * T, 0.16 * T]
    a = allocate(_inverse_square(K), [0.5, 0.5], [1.0, 1.0], T)
    assert not a.feasible
    want = np.sqrt(K) / np.sqrt(K).sum()
    np.testing.assert_allclose(a.shares, want, atol=1e-9)
    lives = [K[i] / a.shares[i] ** 2 for i in range(2)]
    assert lives[0] == pytest.approx(lives[1], rel=1e-6)
    assert a.min_margin == pytest.approx(lives[0] / T - 1, rel=1e-6)


def test_limits_cap_the_shares_and_a_dead_channel_gets_none():
    a = allocate(_inverse_square([T, T]), [0.5, 0.5], [0.55, 1.0], T)
    assert a.shares[0] <= 0.55 + 1e-12
    dead = lambda i, s: 0.0 if i == 0 else T * 10  # noqa: E731 (no share saves channel 0)
    b = allocate(dead, [0.5, 0.5], [1.0, 1.0], T)
    assert not b.feasible and b.shares[0] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ConfigError, match="cannot carry the command"):
        allocate(_inverse_square([T, T]), [0.5, 0.5], [0.3, 0.4], T)
    with pytest.raises(ConfigError, match="effectiveness"):
        allocate(_inverse_square([T, T]), [0.5, 0.6], [1.0, 1.0], T)


PHASES = (
    Phase(name="cruise", fraction=0.6, priority=1, min_scale=1.0),
    Phase(name="training", fraction=0.3, priority=3, min_scale=0.5),
    Phase(name="survey", fraction=0.1, priority=2, min_scale=0.8),
)


def _plan_of(K, d):
    """Each channel's consumption rate is Σ_p f_p (a_p s)² / K_i: life = 1 / that."""

    def plan(scales):
        rate = sum(p.fraction * scales[k] ** 2 for k, p in enumerate(PHASES))
        return allocate(lambda i, s: math.inf if s == 0 else K[i] / (rate * s**2) * (1 - d[i]),
                        [0.5, 0.5], [1.0, 1.0], T)  # fmt: skip

    return plan


def test_mission_adaptation_scales_the_lowest_priority_first_and_least():
    # equal split misses: with rate 1 the lives are 0.2 T / 0.25 = 0.8 T each
    plan = _plan_of([0.2 * T, 0.2 * T], [0.0, 0.0])
    m = adapt_mission(PHASES, plan, T)
    assert m.feasible and m.shortfall_h == 0.0
    assert m.scales[0] == 1.0 and m.scales[2] == 1.0  # only the priority-3 phase moves
    # least scale: Σ f a² = 0.8 exactly: 0.6 + 0.3 a² + 0.1 = 0.8 -> a² = 1/3
    assert m.scales[1] == pytest.approx(math.sqrt(1 / 3), rel=1e-6)
    assert not plan(np.array([1.0, 1.0, 1.0])).feasible


def test_mission_adaptation_moves_to_the_next_priority_and_then_gives_up():
    plan = _plan_of([0.1875 * T, 0.1875 * T], [0.0, 0.0])  # needs Σ f a² <= 0.75
    m = adapt_mission(PHASES, plan, T)  # training at 0.5 gives 0.775: survey must help
    assert m.feasible and m.scales[1] == 0.5 and m.scales[0] == 1.0
    assert m.scales[2] == pytest.approx(math.sqrt((0.75 - 0.6 - 0.075) / 0.1), rel=1e-6)
    worse = adapt_mission(PHASES, _plan_of([0.1 * T, 0.1 * T], [0.0, 0.0]), T)
    assert not worse.feasible
    np.testing.assert_allclose(worse.scales, [1.0, 0.5, 0.8])
    best = 0.1 * T / ((0.6 + 0.3 * 0.25 + 0.1 * 0.64) * 0.25)
    assert worse.shortfall_h == pytest.approx(T - best, rel=1e-6)


def test_phases_are_checked():
    with pytest.raises(ConfigError, match="sum to 1"):
        check_phases([Phase(name="a", fraction=0.5), Phase(name="b", fraction=0.4)])
    with pytest.raises(ConfigError, match="unique"):
        check_phases([Phase(name="a", fraction=0.5), Phase(name="a", fraction=0.5)])
    with pytest.raises(ConfigError, match="min_scale"):
        Phase(name="a", fraction=1.0, min_scale=0.0)
    with pytest.raises(ConfigError, match="fraction"):
        Phase(name="a", fraction=1.5)


@pytest.fixture(scope="module")
def phm():
    p = prognostic_preset("dissertation_table_7_3")
    return ema_phm(WindingInsulationModel(p.params), p.zone, 300.0)


def _window(amp):
    t = np.arange(25) * 0.02
    x = np.zeros((25, 5))
    x[:, 0] = amp * np.sin(2 * np.pi * 2.0 * t)
    return DutyWindow(dt=0.02, r=np.zeros(25), delta_u=np.zeros(25), x=x, steady_offset=np.zeros(5))


def test_mission_life_of_one_phase_is_the_phms_prediction(phm):
    w = _window(12.0)
    for L0 in (0.0, 0.3, 0.9):
        direct = phm.predict(w.scaled(1.0, L0))
        lb, ub = mission_life(phm, [w], [1.0], [1.0], L0)
        assert lb == pytest.approx(direct.t_lb_h, rel=2e-3)
        assert ub == pytest.approx(direct.t_ub_h, rel=2e-3)


def test_the_interpolated_forecast_holds_the_direct_one(phm):
    windows, fr = [_window(12.0), _window(6.0)], [0.7, 0.3]
    f = ChannelForecast(phm, windows, fr, 0.2, a_max=2.0)
    for scales in ([1.0, 1.0], [0.5, 1.7], [1.3, 0.2], [0.0, 0.0]):
        direct = mission_life(phm, windows, fr, scales, 0.2)
        got = f.life(scales)
        assert got[0] == pytest.approx(direct[0], rel=2e-3), scales
        assert got[1] == pytest.approx(direct[1], rel=2e-3), scales


def test_an_infeasible_mission_gets_the_max_min_shares_when_a_share_of_zero_lasts_forever():
    """The newcomer's review: a fault that does not age without its driver has a life of
    1e300 at share 0; the bisection on the margin started there and returned the caps'
    split instead of equal margins. Analytic case: life_i(s) = c_i / s^3, the max-min
    shares equalize c_i / s_i^3, so s_i ∝ c_i^(1/3)."""
    import numpy as np

    from prolong.supervision.redistribution import allocate

    c = np.array([1.0, 0.8, 0.35]) * 1000.0

    def life(i: int, s: float) -> float:
        return float(c[i] / s**3) if s > 0 else 1e300

    out = allocate(life, np.full(3, 1 / 3), np.full(3, 0.5), t_mission_h=1e6)
    assert not out.feasible
    want = np.cbrt(c) / np.cbrt(c).sum()
    np.testing.assert_allclose(out.shares, want, rtol=2e-3)
    np.testing.assert_allclose(out.t_rul_lb_h, out.t_rul_lb_h.mean(), rtol=5e-3)
