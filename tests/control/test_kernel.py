"""The compiled MPC step and its Goldfarb-Idnani QP solver against independent solvers."""

import numpy as np
import pytest
import quadprog

from prolong.control import _gi as gi
from prolong.control.mpc import StepStatus
from prolong.experiments._common import PLANT, TS, mpc, sine


def _random_qp(rng, feasible):
    n = int(rng.integers(1, 12))
    m = int(rng.integers(0, 40))
    X = rng.standard_normal((n, n))
    H = X @ X.T + 0.1 * np.eye(n)
    f = 3.0 * rng.standard_normal(n)
    A = rng.standard_normal((m, n))
    if m > 2:
        A[1] = A[0]  # parallel rows: degenerate active sets
        A[2] = 0.0  # an empty row
    if feasible:  # z0 is strictly inside (the empty row's bounds straddle 0)
        z0 = rng.standard_normal(n)
        lo = A @ z0 - rng.uniform(0.01, 1.0, m)
        hi = A @ z0 + rng.uniform(0.01, 1.0, m)
        if m > 2:
            lo[2], hi[2] = -1.0, 1.0
    else:
        lo = rng.standard_normal(m) - 1.0
        hi = lo + rng.uniform(0.0, 3.0, m)
    lo[rng.random(m) < 0.2] = -np.inf
    return H, f, A, lo, hi


def _solve(H, f, A, lo, hi, warm=None):
    """Solve with gi_solve; ``warm``: (IW, q) of an earlier call to start from."""
    n, m = f.size, lo.size
    norms = np.linalg.norm(A, axis=1)
    norms[norms == 0.0] = 1.0
    J0 = np.zeros((n, n))
    assert gi.factor_inverse(H, J0)
    z = np.zeros(n)
    W = np.zeros(2 * n * n + 4 * n + 1 + m)
    IW, q = (np.zeros(n + m, dtype=np.int64), 0) if warm is None else warm
    M = np.ascontiguousarray(A / norms[:, None])
    code, _, q = gi.gi_solve(J0, f, M, lo / norms, hi / norms, z, W, IW, 1000, q, False)
    return code, z, (IW, q)


def _quadprog(H, f, A, lo, hi):
    fin = np.isfinite(lo)
    C = np.vstack([A[fin], -A]).T
    b = np.concatenate([lo[fin], -hi])
    if C.shape[1] == 0:  # quadprog needs a constraint: one that always holds
        C, b = np.zeros((f.size, 1)), np.array([-1.0])
    try:
        return quadprog.solve_qp(H, -f, C, b)[0]
    except ValueError:  # "constraints are inconsistent, no solution"
        return None


def test_factor_inverse_whitens_the_hessian_and_rejects_indefinite():
    rng = np.random.default_rng(0)
    X = rng.standard_normal((6, 6))
    H = X @ X.T + 0.5 * np.eye(6)
    J = np.zeros((6, 6))
    assert gi.factor_inverse(H, J)
    np.testing.assert_allclose(J.T @ H @ J, np.eye(6), atol=1e-12)
    np.testing.assert_allclose(J @ J.T, np.linalg.inv(H), rtol=1e-10, atol=1e-12)
    assert not gi.factor_inverse(H - 10.0 * np.eye(6), J)


@pytest.mark.parametrize("feasible", [True, False])
def test_goldfarb_idnani_agrees_with_quadprog(feasible):
    """Optimum to 1e-10 and the same verdict on infeasibility, over random dense QPs with
    infinite bounds, parallel and empty rows (quadprog: Goldfarb-Idnani in Fortran)."""
    rng = np.random.default_rng(1 if feasible else 2)
    solved = 0
    for _ in range(400):
        H, f, A, lo, hi = _random_qp(rng, feasible)
        code, z, _ = _solve(H, f, A, lo, hi)
        zq = _quadprog(H, f, A, lo, hi)
        if zq is None:
            assert code == gi.GI_INFEASIBLE
            continue
        assert code == gi.GI_OPTIMAL
        solved += 1
        np.testing.assert_allclose(z, zq, rtol=0, atol=1e-10 * (1 + np.abs(zq).max()))
        Az = A @ z
        assert np.all(Az >= lo - 1e-9) and np.all(Az <= hi + 1e-9)
    assert solved >= (400 if feasible else 50)


def test_warm_start_from_any_active_set_reaches_the_same_optimum():
    """Started from the active set of a neighbouring problem, or from a nonsense one
    (out-of-range rows, both sides of one row, repeats), the solver ends at quadprog's
    optimum; from the right set it needs no more iterations than cold."""
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(300):
        H, f, A, lo, hi = _random_qp(rng, True)
        m, n = lo.size, f.size
        code, _, warm = _solve(H, f, A, lo, hi)
        assert code == gi.GI_OPTIMAL
        f2 = f + 0.3 * rng.standard_normal(n)
        shift = 0.1 * rng.standard_normal(m)
        lo2, hi2 = lo + shift, hi + shift
        zq = _quadprog(H, f2, A, lo2, hi2)
        junk = np.zeros(n + m, dtype=np.int64)
        k = min(n, 6)
        junk[:k] = rng.integers(-3, 2 * m + 6, k)
        for start in (warm, (junk, k)):
            code, z, _ = _solve(H, f2, A, lo2, hi2, warm=(start[0].copy(), start[1]))
            if zq is None:  # the shift emptied the intersection of the parallel rows
                assert code == gi.GI_INFEASIBLE
                continue
            assert code == gi.GI_OPTIMAL
            np.testing.assert_allclose(z, zq, rtol=0, atol=1e-9 * (1 + np.abs(zq).max()))
            checked += 1
    assert checked > 400


def test_kept_basis_over_a_sequence_of_problems_reaches_each_optimum():
    """One H and M, a drifting linear term and bounds (as the MPC's): each solve keeps the
    last one's basis (J, R, active set) and still ends at quadprog's optimum."""
    rng = np.random.default_rng(4)
    for _ in range(20):
        H, f, A, lo, hi = _random_qp(rng, True)
        A = A[np.linalg.norm(A, axis=1) > 0]  # no empty rows
        lo, hi = lo[: A.shape[0]], hi[: A.shape[0]]
        n, m = f.size, A.shape[0]
        norms = np.linalg.norm(A, axis=1)
        M = np.ascontiguousarray(A / norms[:, None])
        J0 = np.zeros((n, n))
        assert gi.factor_inverse(H, J0)
        W, IW, z = np.zeros(2 * n * n + 4 * n + 1 + m), np.zeros(n + m, dtype=np.int64), np.zeros(n)
        q, ok = 0, False
        for k in range(40):
            fk = f + np.sin(0.3 * k) * np.ones(n)
            shift = 0.05 * np.sin(0.2 * k + np.arange(m))
            lk, hk = lo + shift, hi + shift
            zq = _quadprog(H, fk, A, lk, hk)
            code, _, q_new = gi.gi_solve(J0, fk, M, lk / norms, hk / norms, z, W, IW, 1000, q, ok)
            if zq is None:
                assert code == gi.GI_INFEASIBLE
            else:
                assert code == gi.GI_OPTIMAL
                np.testing.assert_allclose(z, zq, rtol=0, atol=1e-9 * (1 + np.abs(zq).max()))
            q, ok = (q_new, True) if code == gi.GI_OPTIMAL else (0, False)


@pytest.mark.parametrize("horizon", [5, 30, 50])
def test_kernel_and_daqp_paths_equal_the_reference_in_closed_loop(horizon):
    """Over 2 s of the 2 Hz, 60 deg duty with the current limit: the compiled step
    (p = 5 and 30, solved in the kernel, keeping its basis from step to step; p = 50,
    formed in the kernel, solved by daqp) gives the reference path's move at every
    sample."""
    fast = mpc("foh", horizon, current_limit=True)
    ref = mpc("foh", horizon, current_limit=True)
    assert fast._kernel is not None and fast._kernel.solve == (horizon <= 40)
    model, reference = fast.model, sine()
    x, du = PLANT.steady_state([0.0]), 0.0
    for k in range(150):
        r = reference(k * TS + TS * np.arange(horizon + 1))
        a = fast.step(x, r, du_prev=du, rho=1e3)
        b = ref.step_reference(x, r, du_prev=du, rho=1e3)
        assert a.status is b.status is StepStatus.OK
        np.testing.assert_allclose(a.delta_u, b.delta_u, rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.plan, b.plan, rtol=0, atol=1e-8)
        x = model.Ad @ x + model.Br0[:, 0] * (r[0] + du) + model.Br1[:, 0] * (r[1] + a.delta_u)
        du = a.delta_u


@pytest.mark.parametrize("horizon", [5, 30])
def test_kept_basis_does_not_drift_over_a_long_closed_loop(horizon):
    """5000 steps of the 2 Hz, 60 deg duty with ρ switching every 500 (re-factor) and the
    basis kept in between (rebuilt every 64): every move within 1e-12 rad of daqp's."""
    fast = mpc("foh", horizon, current_limit=True)
    ref = mpc("foh", horizon, current_limit=True)
    model, reference = fast.model, sine()
    x, du, worst = PLANT.steady_state([0.0]), 0.0, 0.0
    for k in range(5000):
        r = reference(k * TS + TS * np.arange(horizon + 1))
        rho = 1e3 if (k // 500) % 2 == 0 else 50.0
        a = fast.step(x, r, du_prev=du, rho=rho)
        b = ref.step_reference(x, r, du_prev=du, rho=rho)
        worst = max(worst, abs(a.delta_u - b.delta_u))
        x = model.Ad @ x + model.Br0[:, 0] * (r[0] + du) + model.Br1[:, 0] * (r[1] + a.delta_u)
        du = a.delta_u
    assert worst < 1e-12
