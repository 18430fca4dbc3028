"""Exact ZOH / FOH discretization, against scipy and against the invariants."""

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from prolong.errors import ConfigError
from prolong.plants import ema_plant
from prolong.systems import LinearPlant, discretize, hold_matrices, simulate


def _random(n=4, seed=1):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) - 2 * np.eye(n)
    return A, rng.standard_normal((n, 2))


def _exact_polynomial_input_response(A, B, t, u0, slope):
    """x(t) for x(0) = 0 and u(t) = u0 + slope * t, from one expm per time (independent)."""
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n], M[:n, n : n + m] = A, B
    M[n : n + m, n + m :] = np.eye(m)
    z0 = np.concatenate([np.zeros(n), u0, slope])
    return np.array([(scipy.linalg.expm(M * tk) @ z0)[:n] for tk in t])


@pytest.mark.parametrize("method", ["zoh", "foh"])
def test_matches_scipy_cont2discrete(method):
    A, B = _random()
    C, D = np.eye(4), np.zeros((4, 2))
    Ts = 0.13
    Ad, B0, B1 = hold_matrices(A, B, Ts, method)
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((A, B, C, D), Ts, method=method)
    np.testing.assert_allclose(Ad, ad, rtol=1e-12, atol=1e-13)
    # scipy's FOH uses the state xi = x - B1 u; its B is B0 + Ad B1 and its D is C B1
    np.testing.assert_allclose(B0 + Ad @ B1, bd, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(D + C @ B1, dd, rtol=1e-11, atol=1e-13)


def test_zoh_preserves_the_step_response_at_the_samples():
    A, B = _random()
    Ts, N = 0.05, 40
    Ad, B0, _ = hold_matrices(A, B, Ts, "zoh")
    u = np.array([1.0, -0.5])
    x, xs = np.zeros(4), [np.zeros(4)]
    for _ in range(N):
        x = Ad @ x + B0 @ u
        xs.append(x)
    exact = _exact_polynomial_input_response(A, B, Ts * np.arange(N + 1), u, np.zeros(2))
    np.testing.assert_allclose(np.array(xs), exact, rtol=1e-10, atol=1e-12)


def test_foh_preserves_the_ramp_response_at_the_samples_and_zoh_does_not():
    A, B = _random()
    Ts, N = 0.05, 40
    t = Ts * np.arange(N + 1)
    u0, slope = np.array([0.3, 0.0]), np.array([2.0, -1.0])
    exact = _exact_polynomial_input_response(A, B, t, u0, slope)
    for method, ok in (("foh", True), ("zoh", False)):
        Ad, B0, B1 = hold_matrices(A, B, Ts, method)
        x, xs = np.zeros(4), [np.zeros(4)]
        for k in range(N):
            x = Ad @ x + B0 @ (u0 + slope * t[k]) + B1 @ (u0 + slope * t[k + 1])
            xs.append(x)
        err = np.max(np.abs(np.array(xs) - exact))
        assert (err < 1e-10) == ok, (method, err)


def test_stiff_ema_discretization_is_finite_and_matches_eigenvalue_map():
    plant = ema_plant()
    d = discretize(plant, 0.02, "foh")
    assert np.all(np.isfinite(d.Ad)) and np.all(np.isfinite(d.Br0))
    # (A.4): the eigenvalues map as z = exp(lambda Ts)
    z = np.sort_complex(np.linalg.eigvals(d.Ad))
    np.testing.assert_allclose(z, np.sort_complex(np.exp(plant.eigenvalues() * 0.02)), atol=1e-12)
    # a constant reference: the sampled model has the continuous steady state
    xbar = plant.steady_state([1.0])
    np.testing.assert_allclose(d.Ad @ xbar + d.B_r[:, 0], xbar, rtol=1e-9, atol=1e-9)


def test_simulate_agrees_with_scipy_lsim_on_the_ema():
    plant = ema_plant()
    t = np.arange(0.0, 0.6, 2e-5)
    r = np.deg2rad(60) * np.sin(2 * np.pi * 2 * t)
    v = 5.0 * (t > 0.3)
    x = simulate(plant, t, r, v)
    sys = scipy.signal.StateSpace(
        plant.A, np.hstack([plant.B_r, plant.B_v]), plant.C, np.zeros((5, 2))
    )
    _, _, x_ref = scipy.signal.lsim(sys, np.column_stack([r, v]), t, interp=True)
    scale = np.max(np.abs(x_ref), axis=0)
    np.testing.assert_allclose(x / scale, x_ref / scale, atol=1e-8)


def test_bad_sample_time_and_hold():
    A, B = _random()
    with pytest.raises(ConfigError, match="Ts must be > 0"):
        hold_matrices(A, B, 0.0)
    with pytest.raises(ConfigError, match="hold must be one of 'zoh', 'foh'; got 'cubic'"):
        hold_matrices(A, B, 0.1, "cubic")
    plant = LinearPlant(A=A, B_r=B[:, :1], B_v=[], C=np.eye(4), D_v=0)
    with pytest.raises(ConfigError, match="uniformly spaced"):
        simulate(plant, [0.0, 0.1, 0.3], [0.0, 0.0, 0.0])


def test_lift_end_and_rows_from_powers_equal_the_recursion():
    """lift's end_only / row forms (powers of Ad, stacks of systems) against its recursion."""
    from prolong.systems.discretize import lift

    rng = np.random.default_rng(7)
    Ad = rng.normal(size=(3, 4, 4)) * 0.4
    B0, B1 = rng.normal(size=(3, 4, 2)), rng.normal(size=(3, 4, 2))
    end_x, end_g = lift(Ad, B0, B1, 6, end_only=True)
    for s in range(3):
        Sx, G = lift(Ad[s], B0[s], B1[s], 6)
        np.testing.assert_allclose(end_x[s], Sx[-4:], rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(end_g[s], G[-4:], rtol=1e-13, atol=1e-14)
        for j in range(4):
            row_x, row_g = lift(Ad[s], B0[s], B1[s], 6, row=j)
            np.testing.assert_allclose(row_x, Sx[j::4], rtol=1e-13, atol=1e-14)
            np.testing.assert_allclose(row_g, G[j::4], rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_hold_matrices_of_a_stack_equal_each_system_alone(hold):
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 3, 3)) - 2 * np.eye(3)
    B = rng.normal(size=(4, 3, 2))
    stacked = hold_matrices(A, B, 0.05, hold)
    for s in range(4):
        for got, one in zip(stacked, hold_matrices(A[s], B[s], 0.05, hold), strict=True):
            np.testing.assert_array_equal(got[s], one)
    Phi = scipy.linalg.expm(A[2] * 0.05)  # independent: scipy's expm of A T
    np.testing.assert_allclose(stacked[0][2], Phi, rtol=1e-12)
