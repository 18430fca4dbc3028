"""Observers (5.12): pole placement by python-control, convergence on the EMA."""

import numpy as np
import pytest

from prolong.control import LuenbergerObserver, MeasuredState, observer_gain
from prolong.errors import ConfigError
from prolong.systems import LinearPlant, discretize


def _position_only(plant):
    return LinearPlant(
        A=plant.A, B_r=plant.B_r, B_v=plant.B_v, C=np.eye(5)[[3]], D_v=np.zeros((1, 1))
    )


def test_gain_places_the_sampled_poles(plant):
    sensed = _position_only(plant)
    assert sensed.is_observable()  # the load position alone reveals the whole state
    m = discretize(sensed, 0.02, "foh")
    # the current and motor modes (-2.3e5, -843 rad/s) die out within a sample and are barely
    # visible from theta_l: keep them fast; move the slow ones
    s = np.array([-2.4e5, -900.0, -300.0, -200.0, -120.0])
    L = observer_gain(m, s)
    z = np.sort(np.linalg.eigvals(m.Ad - L @ m.C).real)
    np.testing.assert_allclose(z, np.sort(np.exp(s * 0.02)), atol=1e-9)


def test_luenberger_estimate_converges_from_a_wrong_start(plant):
    sensed = _position_only(plant)
    m = discretize(sensed, 0.02, "foh")
    obs = LuenbergerObserver(
        m,
        observer_gain(m, [-2.4e5, -900.0, -300.0, -200.0, -120.0]),
        x_hat=np.array([5.0, 0.5, 10.0, 0.05, 3.0]),
    )
    x = np.zeros(5)
    t = 0.02 * np.arange(101)
    u = 0.5 * np.sin(2 * np.pi * 1.0 * t)
    for k in range(100):
        w0, w1 = np.array([u[k], 0.0]), np.array([u[k + 1], 0.0])
        y = m.C @ x
        obs.advance(y, w0, w1)
        x = m.Ad @ x + m.Br0[:, 0] * u[k] + m.Br1[:, 0] * u[k + 1]
    err = np.abs(obs.estimate(m.C @ x) - x)
    assert np.all(err < 1e-6 * np.maximum(1.0, np.abs(x)))


def test_measured_state_and_bad_poles(plant):
    y = np.arange(5.0)
    np.testing.assert_array_equal(MeasuredState().estimate(y), y)
    m = discretize(plant, 0.02, "zoh")
    with pytest.raises(ConfigError, match="open left half plane"):
        observer_gain(m, [-1.0, -2.0, 0.5, -3.0, -4.0])
    with pytest.raises(ConfigError, match="need 5 observer poles"):
        observer_gain(m, [-1.0])
