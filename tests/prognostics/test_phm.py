"""The PHM module against §7.6-7.7.1 and Table 7.3; the periodic shortcut against brute force."""

import numpy as np
import pytest

from prolong.plants.ema import ema_phm
from prolong.prognostics import (
    HOUR,
    PrognosticInput,
    WindingInsulationModel,
    error_bound,
    prognostic_preset,
    pui,
    rli,
)
from prolong.prognostics.calibration import calibrate_hazard_upper, section_7_7_1_current

PRESET = prognostic_preset("dissertation_table_7_3")


def _u_f(i, dt, offset=0.0):
    return PrognosticInput.from_driver(i, dt, n_x=5, offset=offset)


def test_error_bound_7_12():
    """(7.12): 95% (β = 0.025) with σ = 0.2014 gives |e_m| <= 0.395 î_m."""
    assert error_bound(0.2014, 0.025) == pytest.approx(0.395, abs=5e-4)


def test_hazard_upper_bound_is_the_fit_of_section_7_7_1():
    assert PRESET.zone.upper == pytest.approx(calibrate_hazard_upper(PRESET.params), rel=1e-6)


def test_section_7_7_1_numbers():
    """§7.7.1 (2 Hz, 60 deg, η = 0.19, bounds 0.605-1.395 î): printed Δt_RUL = 617.8 h,
    ε_RUL = 5393 h, ε*_RUL = 5003 h, RLI = 0.116, PUI = -0.080.

    c0 comes from Table 7.3 and H_ub from ε_RUL (both fits); the rest is predicted:
    Δt_RUL 637 h (+3%), ε* 4990 h (-0.3%), RLI 0.117 (+0.7%). PUI comes out -0.075; the
    printed -0.080 does not follow from the printed widths either ((5003-5393)/5393 = -0.072).
    """
    phm = ema_phm(WindingInsulationModel(PRESET.params), PRESET.zone, 300.0, error=0.395)
    i, dt = section_7_7_1_current()
    before = phm.predict(_u_f(i, dt))
    after = phm.predict(_u_f(np.sqrt(1 - 0.19) * i, dt))  # (1 - η) i² (7.17)
    assert before.estimate.width == pytest.approx(5393.0, rel=1e-4)  # fitted
    assert after.estimate.width == pytest.approx(5003.0, rel=0.01)
    assert after.t_lb_h - before.t_lb_h == pytest.approx(617.8, rel=0.04)
    assert rli(before.estimate, after.estimate) == pytest.approx(0.116, rel=0.01)
    assert pui(before.estimate, after.estimate) == pytest.approx(-0.080, abs=0.006)


def test_table_7_3_rli_column_is_reproduced():
    """Table 7.3 RLI for 0.1 ... 100 in*lbf with the load current 0.151 A/in*lbf known."""
    phm = ema_phm(WindingInsulationModel(PRESET.params), PRESET.zone, 300.0, error=0.395)
    table = {0.1: 0.112, 5.18: 0.112, 22.3: 0.110, 61.1: 0.105, 100.0: 0.096}
    for load, printed in table.items():
        i, dt = section_7_7_1_current()
        off = 0.151 * load
        before = phm.predict(_u_f(i + off, dt, off))
        after = phm.predict(_u_f(np.sqrt(0.81) * i + off, dt, off))
        assert rli(before.estimate, after.estimate) == pytest.approx(printed, abs=0.006), load


def test_periodic_prediction_equals_brute_force_integration():
    """Damage after 2 h of the repeated duty: periodic shortcut vs step-by-step integration."""
    model = WindingInsulationModel(PRESET.params)
    i, dt = section_7_7_1_current(samples=100)
    phm = ema_phm(model, PRESET.zone, 300.0, error=0.0)
    pred = phm.predict(_u_f(i, dt))
    reps = int(2 * HOUR / (i.size * dt))
    i2 = np.concatenate([np.tile(i**2, reps), i[:1] ** 2])
    T0 = model.params.thermal_gain * np.mean(i**2)  # start near the orbit
    from prolong.prognostics import WindingState

    _, L, _ = model.simulate(i2, dt, 300.0, initial=WindingState(np.asarray(T0), np.asarray(0.0)))
    horizon_h = reps * i.size * dt / HOUR
    _, expected, _ = pred.life_consumed(np.array([horizon_h]))
    assert L[-1] == pytest.approx(expected[0], rel=1e-6)


def test_envelope_rule_as_printed_does_not_give_table_7_3_under_load():
    """(5.33)-(5.34) with |e_m| = 0.395 |î| (7.12) literally: identical to the gain rule without
    load, but at 100 in*lbf the load current falls inside the error band and t_RUL(lb) drops
    far below Table 7.3's 453 h. The gain rule (default) gives 452 h."""
    model = WindingInsulationModel(PRESET.params)
    gain = ema_phm(model, PRESET.zone, 300.0, error=0.395)
    env = ema_phm(model, PRESET.zone, 300.0, error=0.395, rule="envelope")
    i, dt = section_7_7_1_current()
    assert env.predict(_u_f(i, dt)).t_lb_h == pytest.approx(gain.predict(_u_f(i, dt)).t_lb_h)
    off = 0.151 * 100.0
    assert gain.predict(_u_f(i + off, dt, off)).t_lb_h == pytest.approx(453.0, rel=0.01)
    assert env.predict(_u_f(i + off, dt, off)).t_lb_h < 0.25 * 453.0


def test_boundary_selection_5_33_5_34():
    from prolong.prognostics.state_bounds import adjustment_bounds, boundary_states

    x = np.array([2.0, -3.0, 0.5])
    lo, hi = adjustment_bounds(np.zeros(3), np.array([0.5, 1.0, 1.0]))
    x_ub, x_lb = boundary_states(x, lo, hi)
    np.testing.assert_allclose(x_ub, [2.5, -4.0, 1.5])  # larger magnitude
    np.testing.assert_allclose(x_lb, [1.5, -2.0, -0.5])


def test_theorem_5_4_state_adjustment_matches_the_closed_loop(plant, weights, limits):
    """(5.27): reconfigured minus nominal trajectory = the model's response to Δu alone."""
    from prolong.control import SetpointMPC
    from prolong.prognostics.state_bounds import state_adjustment
    from prolong.simulation import Sine, run_closed_loop
    from prolong.systems import discretize

    Q, R = weights
    mpc = SetpointMPC(discretize(plant, 0.02, "foh"), 5, Q, R, limits)
    ref = Sine(np.deg2rad(60.0), 2.0)
    nom = run_closed_loop(plant, ref, duration=1.0, Ts=0.02, hold="foh")
    rec = run_closed_loop(plant, ref, duration=1.0, Ts=0.02, controller=mpc, rho=1e4)
    dx = state_adjustment(plant, rec.t, rec.delta_u)
    scale = np.abs(rec.x - nom.x).max(axis=0) + 1e-30
    np.testing.assert_allclose((rec.x - nom.x) / scale, dx / scale, atol=1e-9)
