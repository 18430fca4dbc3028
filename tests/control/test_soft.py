"""The relaxed problem of a step whose state limits cannot hold (prolong.control.soft):
the dual method that solves it (the algorithm of the exported C code) against daqp."""

import numpy as np

from prolong.app.builder import build
from prolong.app.scenario import default_scenario
from prolong.control.qp import DaqpSolver, QPStatus
from prolong.control.soft import EPS_HELD, W_SOFT, relaxed_problem


def _relaxed(mpc, qp):
    p = mpc.horizon
    gi = mpc.relaxed_solver()
    return relaxed_problem(qp.H, qp.f, qp.lb, qp.ub, gi.rows, qp.A_lb[:p], qp.A_ub[:p],
                           qp.A_lb[p:], qp.A_ub[p:])  # fmt: skip


def test_the_dual_method_finds_daqps_plan_where_the_current_limit_cannot_hold():
    """X-38 states whose current no adjustment keeps under 20 A (a motor angle off the
    load's): both solvers give one plan, with a positive excess; it is the step's plan."""
    mpc = build(default_scenario()).controller.mpc
    rng = np.random.default_rng(3)
    p, seen = mpc.horizon, 0
    for _ in range(60):
        x = rng.normal(0.0, [1.0, 0.1, 5.0, 0.1, 5.0])
        r = rng.uniform(-0.8, 0.8) + np.zeros(p + 1)
        rho = float(10.0 ** rng.uniform(-2, 5))
        qp = mpc.problem(x, r, du_prev=0.0, rho=rho)
        hard = DaqpSolver(qp.H, qp.A).solve(qp.f, qp.lb, qp.ub, qp.A_lb, qp.A_ub)
        if hard.status is not QPStatus.INFEASIBLE:
            continue
        seen += 1
        rp = _relaxed(mpc, qp)
        ours = mpc.relaxed_solver().solve(rp, rho)
        oracle = DaqpSolver(rp.H, rp.A, primal_tol=1e-10).solve(rp.f, rp.lb, rp.ub, rp.A_lb,
                                                                rp.A_ub)  # fmt: skip
        assert ours.status is QPStatus.SOFT_OPTIMAL and oracle.status is QPStatus.OPTIMAL
        scale = 1.0 + np.abs(oracle.z[:p]).max()
        np.testing.assert_allclose(ours.z, oracle.z[:p], atol=1e-8 * scale)
        assert oracle.z[p] > EPS_HELD  # a row gave way
        step = mpc.step(x, r, rho=rho)
        assert step.status.value == "state_limit_relaxed"
        np.testing.assert_allclose(step.plan, ours.z, atol=1e-9 * scale)
    assert seen >= 10


def test_a_relaxed_problem_whose_rows_hold_gives_the_hard_plan():
    """When the state rows can hold, the relaxed optimum has no excess (below EPS_HELD):
    the plan is the hard problem's and the answer says so (OPTIMAL)."""
    mpc = build(default_scenario()).controller.mpc
    x = np.zeros(5)
    r = np.full(mpc.horizon + 1, 0.2)
    qp = mpc.problem(x, r, du_prev=0.0, rho=1e3)
    hard = DaqpSolver(qp.H, qp.A).solve(qp.f, qp.lb, qp.ub, qp.A_lb, qp.A_ub)
    ours = mpc.relaxed_solver().solve(_relaxed(mpc, qp), 1e3)
    assert hard.status is ours.status is QPStatus.OPTIMAL
    np.testing.assert_allclose(ours.z, hard.z, atol=1e-9)
    assert W_SOFT == 1e4  # docs/mpc.md and docs/embedded.md state it
