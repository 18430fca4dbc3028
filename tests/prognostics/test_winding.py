"""Winding-insulation model (Appendix E): exact thermal state, accurate damage, presets."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from prolong.errors import ConfigError
from prolong.prognostics import (
    HOUR,
    PRESETS,
    MeasurementNoise,
    WindingInsulationModel,
    WindingParameters,
    WindingState,
    calibrate_table_7_3,
    life_under_periodic_duty_h,
    periodic_thermal_orbit,
    preset,
)
from prolong.prognostics.calibration import table_7_3_worst_case_current

MODEL = WindingInsulationModel(preset("dissertation_table_7_3"))
T_A = 300.0


def _sine_current(amplitude=7.07, f=2.0, load_offset=0.0, samples=400):
    dt = 1.0 / f / samples
    t = np.arange(samples) * dt
    return amplitude * np.sin(2 * np.pi * f * t) + load_offset, dt


def test_thermal_trajectory_matches_solve_ivp():
    f = 0.3
    t = np.linspace(0, 40, 4001)
    i2 = (5 + 3 * np.sin(2 * np.pi * f * t)) ** 2
    T = MODEL.thermal_trajectory(1.0, i2, t[1] - t[0], "foh")
    p = MODEL.params

    def rhs(tt, y):  # i^2 linear between samples: what the FOH assumes, exactly
        return [-y[0] / p.tau_s + p.R_0 / p.C_wa * np.interp(tt, t, i2)]

    # DOP853: RK45 at these tolerances leaves ~2e-8 of its own error at the forcing's kinks
    ref = solve_ivp(
        rhs, (0, 40), [1.0], method="DOP853", t_eval=t, rtol=1e-12, atol=1e-12, max_step=0.005
    ).y[0]
    np.testing.assert_allclose(T, ref, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("dt", [0.01, 1.0, 60.0, HOUR])
def test_thermal_step_is_exact_for_any_step(dt):
    """Constant i^2: T(t) = K i^2 + (T0 - K i^2) exp(-t/tau), by hand; a 1 h step is one step."""
    p = MODEL.params
    new, f = MODEL.step(WindingState(np.asarray(2.0), np.asarray(0.0)), 30.0, 30.0, dt, T_A)
    K = p.thermal_gain * 30.0
    assert float(new.T_wa) == pytest.approx(K + (2.0 - K) * np.exp(-dt / p.tau_s), rel=1e-13)
    assert float(f) == float(new.T_wa)


def test_printed_euler_form_e10_is_unstable_beyond_two_time_constants():
    p = MODEL.params
    state = WindingState(np.asarray(1.0), np.asarray(0.0))
    dt = 2.5 * p.tau_s
    for _ in range(20):
        state = MODEL.step_euler(state, 0.0, dt, T_A)
    assert abs(float(state.T_wa)) > 1e3  # |1 - dt/tau| = 1.5 per step
    exact, _ = MODEL.step(WindingState(np.asarray(1.0), np.asarray(0.0)), 0.0, 0.0, 20 * dt, T_A)
    assert 0 < float(exact.T_wa) < 1e-20


def test_damage_at_constant_temperature_is_time_over_life():
    """(E.4): at constant T_w the damage after t is t / t_life(T_w), t_life from (E.3)."""
    p = MODEL.params
    K = p.thermal_gain * 25.0  # start on the equilibrium: T_wa stays constant
    i2 = np.full(10_001, 25.0)
    T, L, _ = MODEL.simulate(i2, HOUR, T_A, initial=WindingState(np.asarray(K), np.asarray(0.0)))
    life_s = p.c0_s * np.exp(p.E_a / (p.k_B * (T_A + K)))
    np.testing.assert_allclose(L[-1], 10_000 * HOUR / life_s, rtol=1e-12)
    assert np.all(np.diff(L) > 0)


def test_damage_with_transient_matches_solve_ivp_over_long_coarse_steps():
    """Steps of 60 s (8 time constants) across a current change, checked against an ODE solver."""
    t = np.arange(0, 3 * HOUR + 1, 60.0)
    i2 = np.where(t < HOUR, 20.0, 120.0)
    _, L, _ = MODEL.simulate(i2, 60.0, T_A, hold="foh")

    def current2(tt):
        # FOH: linear between the samples, as the model assumes
        return np.interp(tt, t, i2)

    def rhs(tt, y):
        dT, dL = MODEL.derivatives(WindingState(y[0], y[1]), current2(tt), T_A)
        return [dT, dL]

    ref = solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-16, max_step=5.0).y[
        1
    ]
    np.testing.assert_allclose(L, ref, rtol=1e-6)


def test_periodic_orbit_matches_brute_force_convergence():
    i, dt = _sine_current(amplitude=9.0, f=0.05, samples=2000)  # slow duty: visible ripple
    orbit = periodic_thermal_orbit(MODEL, i**2, dt)
    reps = 40  # 800 s, ~100 time constants
    T = MODEL.thermal_trajectory(0.0, np.concatenate([np.tile(i**2, reps), i[:1] ** 2]), dt)
    np.testing.assert_allclose(T[-i.size - 1 :], orbit, rtol=1e-9, atol=1e-12)
    assert orbit.max() - orbit.min() > 0.1  # the ripple is real and reproduced


def test_as_printed_lives_at_the_dissertation_operating_point():
    """Issue 2's numbers: ~5 A RMS (7.14) at 300 K gives ~6e8 h (c0 in h) or ~1.8e5 h (in s)."""
    i, dt = _sine_current()
    hours = life_under_periodic_duty_h(WindingInsulationModel(preset("as_printed")), i**2, dt, T_A)
    secs = life_under_periodic_duty_h(
        WindingInsulationModel(preset("as_printed_seconds")), i**2, dt, T_A
    )
    assert hours == pytest.approx(6.4e8, rel=0.02)
    assert secs == pytest.approx(1.77e5, rel=0.02)
    assert hours / secs == pytest.approx(3600.0, rel=1e-9)


def test_table_7_3_preset_reproduces_the_table():
    """Table 7.3 (p. 96), t_RUL column, from the worst-case current of (7.13)-(7.15), (7.19).

    Only the 0.1 in*lbf entry is used to calibrate c0; the other loads are predictions.
    """
    assert preset("dissertation_table_7_3").c0_s == pytest.approx(
        calibrate_table_7_3().c0_s, rel=1e-8
    )
    table = {
        0.1: 5.46e3,
        0.444: 5.46e3,
        1.18: 5.44e3,
        5.18: 5.41e3,
        22.3: 4.75e3,
        61.1: 2.05e3,
        100.0: 4.53e2,
    }
    for load, printed in table.items():
        i, dt = table_7_3_worst_case_current(load_inlbf=load)
        ours = life_under_periodic_duty_h(MODEL, i**2, dt, T_A)
        assert ours == pytest.approx(printed, rel=0.01), (load, ours, printed)


def test_relative_results_do_not_depend_on_c0():
    """Life ratios across loads and before/after a (1 - eta) cut of i^2 are c0-free."""
    ratios = []
    for name in PRESETS:
        model = WindingInsulationModel(preset(name))
        i0, dt = table_7_3_worst_case_current(load_inlbf=0.1)
        i1, _ = table_7_3_worst_case_current(load_inlbf=61.1)
        base = life_under_periodic_duty_h(model, i0**2, dt, T_A)
        ratios.append(
            (
                base / life_under_periodic_duty_h(model, i1**2, dt, T_A),
                life_under_periodic_duty_h(model, 0.81 * i0**2, dt, T_A) / base - 1.0,
            )
        )
    np.testing.assert_allclose(ratios, [ratios[0]] * len(ratios), rtol=1e-10)
    # and the RLI of §7.7.1 (eta = 0.19 on the worst case) is the printed ~0.116
    assert ratios[0][1] == pytest.approx(0.116, abs=0.003)


def test_noise_is_seeded_and_has_the_requested_spread():
    noise = MeasurementNoise(sigma_T=0.0, sigma_L=0.0, sigma_f=0.5)
    i2 = np.full(5001, 25.0)
    _, _, f1 = MODEL.simulate(i2, 1.0, T_A, noise=noise, rng=np.random.default_rng(1))
    T, _, f2 = MODEL.simulate(i2, 1.0, T_A, noise=noise, rng=np.random.default_rng(1))
    np.testing.assert_array_equal(f1, f2)
    assert np.std(f1[1:] - T[1:]) == pytest.approx(0.5, rel=0.05)
    with pytest.raises(ConfigError, match="rng"):
        MODEL.step(WindingState(np.asarray(0.0), np.asarray(0.0)), 1.0, 1.0, 1.0, T_A, noise=noise)


def test_bad_parameters_and_preset_names():
    with pytest.raises(ConfigError, match="WindingParameters.R_wa must be > 0"):
        WindingParameters(R_wa=-1.0)
    with pytest.raises(ConfigError, match="unknown prognostic preset 'nope'"):
        preset("nope")
    assert replace(preset("as_printed"), E_a=0.9).E_a == 0.9
