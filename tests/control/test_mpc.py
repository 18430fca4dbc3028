"""The set-point MPC: closed form, a second QP solver, fallbacks."""

import numpy as np
import pytest
import quadprog

from prolong.control import DaqpSolver, QPStatus, SetpointLimits, SetpointMPC, StepStatus
from prolong.errors import ConfigError, ShapeError
from prolong.systems import discretize

DEG = np.pi / 180


def _quadprog(qp):
    """Solve the stacked problem M z <= c with quadprog (Goldfarb-Idnani, primal-dual)."""
    M, c = qp.stacked()
    z, *_ = quadprog.solve_qp(qp.H, -qp.f, -M.T, -c, 0)
    return z


def _mpc(plant, weights, limits, hold="foh", cost="samples", p=5, **kw):
    Q, R = weights
    return SetpointMPC(discretize(plant, 0.02, hold), p, Q, R, limits, cost=cost, **kw)


def _random_case(plant, rng, p):
    theta = rng.uniform(-50, 50) * DEG
    x0 = plant.steady_state([theta]) + np.array(
        [rng.normal(0, 3), 0, rng.normal(0, 5), 0, rng.normal(0, 2)]
    )
    r = theta + np.cumsum(rng.normal(0, 2 * DEG, p + 1))
    return x0, r, rng.uniform(-2.5, 2.5) * DEG


@pytest.mark.parametrize(
    "hold,cost",
    [("zoh", "samples"), ("foh", "samples"), ("foh", "integrated"), ("zoh", "integrated")],
)
def test_unconstrained_solution_is_the_closed_form_c22(plant, weights, hold, cost):
    """With no active constraint, Δu* = -H_0⁻¹ b_0 (C.22 with λ = 0)."""
    wide = SetpointLimits.symmetric(1e6, 1e6, 1e6)
    mpc = _mpc(plant, weights, wide, hold=hold, cost=cost)
    rng = np.random.default_rng(1)
    for _ in range(20):
        x0, r, du_prev = _random_case(plant, rng, 5)
        qp = mpc.problem(x0, r, du_prev=du_prev, rho=50.0)
        step = mpc.step(x0, r, du_prev=du_prev, rho=50.0)
        closed = -np.linalg.solve(qp.H, qp.f)
        assert step.status is StepStatus.OK
        np.testing.assert_allclose(step.plan, closed, rtol=1e-7, atol=1e-12)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize("p", [3, 5, 12])
def test_daqp_agrees_with_quadprog_on_constrained_problems(plant, weights, limits, hold, p):
    mpc = _mpc(
        plant,
        weights,
        limits,
        hold=hold,
        p=p,
        state_limits=([-20] + [-np.inf] * 4, [20] + [np.inf] * 4),
    )
    rng = np.random.default_rng(p)
    active = 0
    for _ in range(60):
        x0, r, du_prev = _random_case(plant, rng, p)
        rho = float(10 ** rng.uniform(0, 5))
        qp = mpc.problem(x0, r, du_prev=du_prev, rho=rho)
        step = mpc.step(x0, r, du_prev=du_prev, rho=rho)
        if step.status is not StepStatus.OK:
            continue
        ref = _quadprog(qp)
        np.testing.assert_allclose(step.plan, ref, atol=1e-7)
        M, c = qp.stacked()
        active += int(np.any(np.abs(M @ ref - c) < 1e-9))
    assert active >= 10  # the comparison exercised constraints, not just the closed form


def test_daqp_wrapper_copes_with_strided_arrays():
    """daqp 0.11 misreads non-contiguous arrays; the wrapper makes them contiguous."""
    rng = np.random.default_rng(0)
    n = 6
    G = rng.standard_normal((n, n))
    H = G @ G.T + n * np.eye(n)
    big = rng.standard_normal(2 * n)
    A = np.asfortranarray(np.eye(n) - np.eye(n, k=-1))
    lb, ub = -0.3 * np.ones(2 * n), 0.3 * np.ones(2 * n)
    s1 = DaqpSolver(np.asfortranarray(H), A).solve(big[::2], lb[::2], ub[::2], lb[1::2], ub[1::2])
    s2 = DaqpSolver(H.copy(), np.ascontiguousarray(A)).solve(
        big[::2].copy(), lb[::2].copy(), ub[::2].copy(), lb[1::2].copy(), ub[1::2].copy()
    )
    assert s1.status is QPStatus.OPTIMAL
    np.testing.assert_allclose(s1.z, s2.z, atol=1e-12)
    M = np.vstack([A, -A, np.eye(n), -np.eye(n)])
    c = np.concatenate([ub[1::2], -lb[1::2], ub[::2], -lb[::2]])
    ref, *_ = quadprog.solve_qp(H, -big[::2].copy(), -M.T, -c, 0)
    np.testing.assert_allclose(s1.z, ref, atol=1e-8)


def test_applied_move_is_exactly_inside_the_limits(plant, weights, limits):
    mpc = _mpc(plant, weights, limits)
    rng = np.random.default_rng(3)
    for _ in range(200):
        x0, r, du_prev = _random_case(plant, rng, 5)
        step = mpc.step(x0, r, du_prev=du_prev, rho=1e5)
        assert abs(step.delta_u) <= limits.du_max
        assert limits.delta_min - 1e-15 <= step.delta_u - du_prev <= limits.delta_max + 1e-15
        assert limits.u_min - 1e-15 <= max(r[0], r[1]) + step.delta_u <= limits.u_max + 1e-15


def test_rho_zero_returns_toward_no_adjustment_at_the_rate_limit(plant, weights, limits):
    mpc = _mpc(plant, weights, limits)
    x0 = plant.steady_state([0.2])
    r = np.full(6, 0.2)
    step = mpc.step(x0, r, du_prev=4 * DEG, rho=0.0)
    assert step.status is StepStatus.NOMINAL
    assert step.delta_u == pytest.approx(1.5 * DEG)


def test_infeasible_and_non_finite_inputs_fall_back(plant, weights, limits):
    mpc = _mpc(plant, weights, limits)
    x0 = plant.steady_state([1.0])
    # a reference of 70 deg: no Δu in [-5, 5] deg brings u inside [-60, 60] deg
    far = mpc.step(x0, np.full(6, 70 * DEG), du_prev=0.0, rho=1e4)
    assert far.status is StepStatus.FALLBACK_INFEASIBLE
    assert abs(far.delta_u) <= limits.du_max
    bad = mpc.step(np.full(5, np.nan), np.zeros(6), du_prev=2 * DEG, rho=1e4)
    assert bad.status is StepStatus.FALLBACK_INPUT
    assert bad.delta_u == pytest.approx(0.0)
    with pytest.raises(ShapeError, match="r_knots"):
        mpc.step(x0, np.zeros(3), rho=1.0)
    with pytest.raises(ConfigError, match="cost must be"):
        _mpc(plant, weights, limits, cost="cheap")


@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize("limited", [False, True])
def test_fast_step_equals_the_reference_step(plant, weights, limits, hold, limited):
    """The hot path (`step`: compiled, Goldfarb-Idnani) and the straightforward one
    (`step_reference`: numpy and daqp) agree to the solvers' tolerance on random,
    out-of-range and non-finite inputs, with and without state limits; and the hot path
    really is taken for the ordinary steps."""
    kw = {"state_limits": ([-20.0] + [-np.inf] * 4, [20.0] + [np.inf] * 4)} if limited else {}
    fast, ref = (
        _mpc(plant, weights, limits, hold=hold, **kw),
        _mpc(plant, weights, limits, hold=hold, **kw),
    )
    rng = np.random.default_rng(11)
    for k in range(300):
        x0, r, du_prev = _random_case(plant, rng, 5)
        if k % 7 == 0:
            r = r + rng.choice([0.0, 0.3, np.nan, np.inf])
        if k % 11 == 0:
            x0 = x0 * rng.choice([1.0, 1e6, np.nan])
        rho = float(rng.choice([0.0, 1.0, 1e3, 1e5, -1.0, np.nan]))
        hi = None if k % 3 else r[1:] + 0.01
        a = fast.step(x0, r, du_prev=du_prev, rho=rho, r_interval_max=hi)
        b = ref.step_reference(x0, r, du_prev=du_prev, rho=rho, r_interval_max=hi)
        assert a.status is b.status, (k, a.status, b.status)
        np.testing.assert_allclose(a.delta_u, b.delta_u, rtol=0, atol=1e-9, err_msg=str(k))
        np.testing.assert_allclose(a.plan, b.plan, rtol=0, atol=1e-8, err_msg=str(k))
    calls = []
    fast.step_reference = lambda *a, **kw: calls.append(1)  # type: ignore[method-assign]
    for _ in range(50):
        x0, r, du_prev = _random_case(plant, rng, 5)
        fast.step(x0, r, du_prev=du_prev, rho=1e3)
    assert len(calls) <= 5  # an infeasible draw or a relaxed current limit may go the long way


def test_a_nan_anywhere_falls_back_even_from_a_warm_active_set(plant, weights, limits):
    """Regression: with the last active set pinning every decision, the warm-started solver
    never looks at the linear term, so a NaN must be caught before it (not by max())."""
    mpc = _mpc(plant, weights, limits, hold="zoh")
    x0 = plant.steady_state([0.5])
    r = np.full(6, 0.5) + 0.01 * np.arange(6)
    for _ in range(3):  # drive every move to its limit: a fully active warm set
        mpc.step(x0 + 40.0, r, du_prev=-2.5 * DEG, rho=1e5)
    cases = [
        {"x0": np.where(np.arange(5) == 2, np.nan, x0)},
        {"r_knots": np.where(np.arange(6) == 3, np.nan, r)},
        {"v_knots": np.full(6, np.nan)},
        {"du_prev": np.nan},
    ]
    for case in cases:
        kw = {"x0": x0, "r_knots": r, "du_prev": -2.5 * DEG} | case
        step = mpc.step(kw.pop("x0"), kw.pop("r_knots"), rho=1e5, **kw)
        assert step.status is StepStatus.FALLBACK_INPUT, case
