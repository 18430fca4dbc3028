"""Prediction matrices (C.1), (6.3), and the integrated interval cost."""

import numpy as np
import pytest
import scipy.integrate

from prolong.control import build_prediction, interval_cost_matrix
from prolong.systems import discretize, hold_matrices, simulate


def test_zoh_matrices_equal_the_printed_block_forms(plant):
    """S_x = [A; A²; ...; A^p], S_u lower block-triangular with A^(i-j) B (C.1)."""
    m = discretize(plant, 0.02, "zoh")
    p = 4
    pr = build_prediction(m, p)
    Ad, B, Bv = m.Ad, m.Br0, m.Bv0
    mp = np.linalg.matrix_power
    for i in range(p):
        np.testing.assert_allclose(pr.Sx[5 * i : 5 * i + 5], mp(Ad, i + 1), rtol=1e-12, atol=1e-12)
        for j in range(p):
            want = mp(Ad, i - j) @ B if j <= i else np.zeros((5, 1))
            np.testing.assert_allclose(
                pr.Su[5 * i : 5 * i + 5, j : j + 1], want, rtol=1e-12, atol=1e-12 * np.abs(B).max()
            )
            want_v = mp(Ad, i - j) @ Bv if j <= i else np.zeros((5, 1))
            np.testing.assert_allclose(pr.Gv[5 * i : 5 * i + 5, j : j + 1], want_v, atol=1e-12)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_prediction_equals_simulation_of_the_sampled_model(plant, hold):
    m = discretize(plant, 0.02, hold)
    p = 6
    pr = build_prediction(m, p)
    rng = np.random.default_rng(2)
    x0 = plant.steady_state([0.4]) + 1e-3 * rng.standard_normal(5)
    r = 0.4 + 0.1 * rng.standard_normal(p + 1)
    v = 3.0 * rng.standard_normal(p + 1)
    z = 0.05 * rng.standard_normal(p)
    du_prev = 0.02
    pred = (pr.K @ pr.theta(x0, r, v[:, None], du_prev) + pr.Su @ z).reshape(p, 5)
    du = pr.Z @ z + pr.z_prev * du_prev  # adjustment at the knots
    x, xs = x0, []
    for j in range(p):
        x = (
            m.Ad @ x
            + m.Br0[:, 0] * (r[j] + du[j])
            + m.Br1[:, 0] * (r[j + 1] + du[j + 1])
            + m.Bv0[:, 0] * v[j]
            + m.Bv1[:, 0] * v[j + 1]
        )
        xs.append(x)
    np.testing.assert_allclose(pred, np.array(xs), rtol=1e-9, atol=1e-12)


def test_interval_cost_matches_fine_simulation(plant):
    """∫ i_m² dt over one 20 ms interval of the stiff EMA, vs Simpson's rule on 20 000 steps."""
    Q = np.diag([1.0, 0, 0, 0, 0])
    B = np.hstack([plant.B_r, plant.B_v])
    W = interval_cost_matrix(plant.A, B, 0.02, Q)
    x0 = plant.steady_state([0.3], [1.0]) + np.array([2.0, 1e-3, 1.0, 1e-3, 0.5])
    w0, w1 = np.array([0.3, 1.0]), np.array([0.35, 4.0])
    t = np.linspace(0, 0.02, 20001)
    u = np.column_stack(
        [np.interp(t, [0, 0.02], [w0[0], w1[0]]), np.interp(t, [0, 0.02], [w0[1], w1[1]])]
    )
    x = simulate(plant, t, u[:, 0], u[:, 1], x0=x0)
    ref = scipy.integrate.simpson(x[:, 0] ** 2, x=t)
    xi = np.concatenate([x0, w0, w1])
    assert xi @ W @ xi == pytest.approx(ref, rel=1e-7)
    assert np.all(np.linalg.eigvalsh(W) > -1e-12 * np.abs(W).max())  # positive semi-definite


def test_interval_cost_doubling_equals_a_plain_quadrature_on_a_mild_system():
    """Non-stiff system: W against Gauss-Legendre quadrature of the exact response."""
    A = np.array([[-1.0, 3.0], [-3.0, -0.5]])
    B = np.array([[0.0], [1.0]])
    Q = np.array([[2.0, 0.3], [0.3, 1.0]])
    T = 2.0
    W = interval_cost_matrix(A, B, T, Q)
    xi = np.array([0.4, -0.2, 1.0, -0.5])
    nodes, weights = np.polynomial.legendre.leggauss(40)
    s = 0.5 * T * (nodes + 1)
    total = 0.0
    for sk, wk in zip(s, weights, strict=True):
        Ad, B0, B1 = hold_matrices(A, B, sk, "foh")
        u_end = xi[2] + (xi[3] - xi[2]) * sk / T  # the FOH input at time sk
        x = Ad @ xi[:2] + B0[:, 0] * xi[2] + B1[:, 0] * u_end
        total += 0.5 * T * wk * x @ Q @ x
    assert xi @ W @ xi == pytest.approx(total, rel=1e-10)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_states_between_samples_match_the_continuous_plant(plant, hold):
    m = discretize(plant, 0.02, hold)
    p = 3
    pr = build_prediction(m, p)
    x0 = plant.steady_state([0.2], [5.0])
    r = np.array([0.2, 0.25, 0.22, 0.3])
    v = np.array([5.0, 6.0, 4.0, 5.0])
    z = np.array([0.03, -0.02, 0.04])
    du_prev = 0.01
    fr = np.array([0.25, 0.5, 1.0])
    E, D = pr.states_between_samples(m, fr)
    pred = (E @ pr.theta(x0, r, v[:, None], du_prev) + D @ z).reshape(p, fr.size, 5)
    # the same inputs on a fine grid of the continuous plant
    du = pr.Z @ z + pr.z_prev * du_prev
    t = np.linspace(0, p * 0.02, p * 400 + 1)
    k = np.minimum(np.floor(t / 0.02 + 1e-9).astype(int), p - 1)
    s = t / 0.02 - k
    if hold == "foh":
        u = (r[k] + du[k]) * (1 - s) + (r[k + 1] + du[k + 1]) * s
        w = v[k] * (1 - s) + v[k + 1] * s
    else:
        u, w = r[k] + du[k], v[k]
    x = simulate(plant, t, u, w, x0=x0, hold=hold)  # ZOH: each grid value held to the next
    for j in range(p):
        for i, f in enumerate(fr):
            idx = round((j + f) * 400)
            np.testing.assert_allclose(pred[j, i], x[idx], rtol=1e-7, atol=1e-10)
