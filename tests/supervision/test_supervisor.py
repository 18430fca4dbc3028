"""Adaptation laws (4.17)-(4.19), (7.10)-(7.11), (7.9) and the supervisor of Fig. 4.5."""

import math

import numpy as np
import pytest

from prolong.control import SetpointMPC
from prolong.errors import ConfigError
from prolong.plants.ema import ema_phm
from prolong.prognostics import WindingInsulationModel, prognostic_preset
from prolong.simulation import Sine, run_closed_loop
from prolong.supervision import InflectionSearch, LowLevelSupervisor, RULTracking, inflection_rho
from prolong.systems import discretize

DEG = np.pi / 180
RNG = np.random.default_rng(0)


def test_inflection_search_7_10_7_11():
    law = InflectionSearch()  # Table 7.2
    kw = dict(t_rul_h=1.0, t_mission_h=2.0, rng=np.random.default_rng(1))
    assert law.update(5.0, eta=0.10, eta_prev=0.09, **kw) == 6.0  # η still rising: +γ
    assert law.update(5.0, eta=0.09, eta_prev=0.10, **kw) == 4.0  # η fell: -γ
    assert law.update(1.0, eta=0.0, eta_prev=0.5, **kw) == 1.0  # clipped at ρ_min (7.11)
    assert law.update(1e5, eta=0.5, eta_prev=0.0, **kw) == 1e5  # clipped at ρ_max
    steps = [law.update(50.0, eta=0.1, eta_prev=0.1 + 1e-4, **kw) - 50.0 for _ in range(4000)]
    assert np.std(steps) == pytest.approx(0.1, rel=0.05)  # ϖ with σ² = 1e-2
    assert abs(np.mean(steps)) < 0.01
    with pytest.raises(ConfigError, match="rho_min < rho_max"):
        InflectionSearch(rho_min=10.0, rho_max=1.0)


def test_rul_tracking_has_the_sign_property_4_18():
    law = RULTracking(factor=2.0, margin=0.0)
    kw = dict(eta=0.0, eta_prev=0.0, rng=RNG)
    assert law.update(4.0, t_rul_h=10.0, t_mission_h=20.0, **kw) == 8.0  # RUL short: Γ > 0
    assert law.update(4.0, t_rul_h=30.0, t_mission_h=20.0, **kw) == 2.0  # RUL long: Γ < 0
    assert law.update(1.0, t_rul_h=30.0, t_mission_h=20.0, **kw) == 1.0  # bounded (4.19)


def test_inflection_rho_7_9():
    """η = tanh-like in log ρ with its inflection at ρ = 100: ρ* = 100 (to the grid)."""
    rho = np.logspace(-1, 5, 61)
    eta = 0.19 / (1 + np.exp(-(np.log(rho) - np.log(100.0))))
    assert inflection_rho(rho, eta) == pytest.approx(100.0, rel=0.26)  # grid step 10^0.1
    assert math.isnan(inflection_rho(rho, np.log(rho)))  # never bends over: nan


@pytest.fixture(scope="module")
def phm():
    p = prognostic_preset("dissertation_table_7_3")
    return ema_phm(WindingInsulationModel(p.params), p.zone, 300.0)


def _run(plant, weights, limits, phm, law, mission, duration=20.0):
    Q, R = weights
    mpc = SetpointMPC(discretize(plant, 0.02, "foh"), 5, Q, R, limits)
    sup = LowLevelSupervisor(
        law=law, phm=phm, t_mission_h=mission, period=25, rng=np.random.default_rng(0)
    )
    res = run_closed_loop(
        plant, Sine(60 * DEG, 2.0), duration=duration, Ts=0.02, controller=mpc, supervisor=sup
    )
    return sup, res


def test_no_reconfiguration_while_the_mission_is_met(plant, weights, limits, phm):
    sup, res = _run(plant, weights, limits, phm, InflectionSearch(), mission=100.0, duration=5.0)
    assert not sup.active and np.all(res.rho_k == 0.0)
    assert np.all(res.delta_u_k == 0.0)
    assert sup.history[0].t_rul_lb_h > 100.0


def test_supervisor_starts_reconfiguration_and_adapts(plant, weights, limits, phm):
    """Fig. 7.7: after the first evaluation shows t_RUL < t_mission, ρ starts at ρ_0 = 1 and
    climbs by γ = 1 per evaluation while η responds; η and the RUL rise with it."""
    sup, res = _run(plant, weights, limits, phm, InflectionSearch(), mission=1e5)
    rhos = [h.rho for h in sup.history]
    assert rhos[0] == 1.0 and sup.active
    assert rhos[-1] == pytest.approx(len(rhos), abs=1.0)  # +1 per evaluation so far
    assert sup.history[-1].eta > sup.history[1].eta > 0
    assert sup.history[-1].t_rul_lb_h > sup.history[0].t_rul_lb_h
    assert np.all(np.diff(res.rho_k[res.rho_k > 0]) >= 0)


def test_rul_tracking_settles_where_the_mission_is_just_met(plant, weights, limits, phm):
    base, _ = _run(plant, weights, limits, phm, RULTracking(), mission=1e5, duration=1.0)
    nominal_rul = base.history[0].t_rul_lb_h
    mission = 1.03 * nominal_rul
    sup, _ = _run(plant, weights, limits, phm, RULTracking(), mission=mission)
    final = sup.history[-1]
    assert mission <= final.t_rul_lb_h <= 1.06 * mission
    assert 1.0 < final.rho < 1e5


def test_supervisor_sees_the_sensor_and_survives_its_faults(plant, weights, limits, phm):
    """With NaN bursts and dropouts on the sensor, the supervisor's evidence stays finite (it
    holds the last good measurement) and the run keeps every limit."""
    from prolong.analysis import check_constraints

    Q, R = weights
    mpc = SetpointMPC(discretize(plant, 0.02, "foh"), 5, Q, R, limits)
    sup = LowLevelSupervisor(
        law=InflectionSearch(), phm=phm, t_mission_h=1e5, period=25, rng=np.random.default_rng(0)
    )

    def sensor(k, x):
        if k % 17 < 3:
            return np.full_like(x, np.nan)
        return None if k % 29 == 0 else x

    res = run_closed_loop(
        plant,
        Sine(60 * DEG, 2.0),
        duration=6.0,
        Ts=0.02,
        controller=mpc,
        supervisor=sup,
        sensor=sensor,
    )
    assert all(math.isfinite(h.eta) and math.isfinite(h.t_rul_lb_h) for h in sup.history)
    assert sup.history[-1].rho > 1.0
    assert check_constraints(res, limits, tol=1e-12).ok


def test_one_eta_the_report_and_the_supervisor_agree_on_the_same_window():
    """#16, item 2: η of (7.4) has one definition (prolong.control.cost.efficiency, on the
    MPC's samples). The supervisor's last η, over its window [t - N Ts, t), equals η
    computed from the run's own nominal and reconfigured results over those samples; the
    report's η is the same function over the steady window."""
    import tomllib
    from importlib import resources

    from prolong.app.runner import run_scenario
    from prolong.app.scenario import parse_scenario
    from prolong.control.cost import efficiency

    data = tomllib.loads(
        resources.files("prolong").joinpath("scenarios/default.toml").read_text("utf-8")
    )
    data["simulation"] = {"duration_s": 12.0, "steady_from_s": 10.0}
    out = run_scenario(parse_scenario(data))
    last = out.supervisor_history[-1]
    n, r = out.nominal, out.reconfigured
    ns = round(r.Ts / (r.t[1] - r.t[0]))
    tk = n.t[::ns]
    N = out.scenario.config.supervisor.period
    window = (tk >= last.t - N * r.Ts - 1e-9) & (tk < last.t - 1e-9)
    assert window.sum() == N
    j = out.scenario.system.index(out.scenario.driver)
    on_window = efficiency(r.x[::ns][window, j], n.x[::ns][window, j])
    np.testing.assert_allclose(last.eta, on_window, rtol=1e-12)
    steady = tk >= 10.0 - 1e-12
    assert out.metrics.eta == efficiency(r.x[::ns][steady, j], n.x[::ns][steady, j])
    assert out.to_json()["eta"] == out.metrics.eta
