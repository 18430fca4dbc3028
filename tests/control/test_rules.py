"""The rules both paths share (prolong.control._rules) against plain formulas written here,
runtime limits, and faults injected into the compiled solve.

The plain formulas below are the textbook forms of (C.11)-(C.13) and the guard's envelope,
written with numpy independently of the module (scipy keeps its naive versions in tests).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prolong.control import _rules
from prolong.control.constraints import SetpointLimits
from prolong.control.guard import GuardConfig, GuardedController
from prolong.control.mpc import StepStatus
from prolong.errors import ConfigError
from prolong.experiments._common import PLANT, TS, mpc, sine
from prolong.simulation.closed_loop import run_closed_loop

LIM = SetpointLimits.symmetric(np.radians(60.0), np.radians(5.0), np.radians(2.5))
finite = st.floats(-3.0, 3.0, allow_nan=False)


def _plain_project(v, du_prev, lim, r_hi, r_lo):
    lo = max(lim.u_min - r_lo, lim.du_min)
    hi = min(lim.u_max - r_hi, lim.du_max)
    if lo > hi:
        return float(np.clip(0.0, lim.du_min, lim.du_max))
    v = float(np.clip(v, du_prev + lim.delta_min, du_prev + lim.delta_max))
    return float(np.clip(v, lo, hi))


def _plain_envelope(t, du_prev, lim):
    t = t if np.isfinite(t) else 0.0
    v = np.clip(t, du_prev + lim.delta_min, du_prev + lim.delta_max)
    v = np.clip(v, lim.du_min, lim.du_max)
    return float(np.clip(v, du_prev + lim.delta_min, du_prev + lim.delta_max))


def _plain_extremes(r, foh, rhi=None, rlo=None):
    p = r.size - 1
    if not foh:
        return (r[:p] if rhi is None else rhi), (r[:p] if rlo is None else rlo)
    hi_i = np.maximum(r[:-1], r[1:]) if rhi is None else rhi
    lo_i = np.minimum(r[:-1], r[1:]) if rlo is None else rlo
    return (
        np.maximum(hi_i, np.append(hi_i[1:], r[-1])),
        np.minimum(lo_i, np.append(lo_i[1:], r[-1])),
    )


@settings(max_examples=300, deadline=None)
@given(v=finite, prev=st.floats(-0.08, 0.08), r_hi=finite, width=st.floats(0.0, 1.0))
def test_projection_and_envelope_equal_the_plain_formulas(v, prev, r_hi, width):
    r_lo = r_hi - width
    assert LIM.project(v, prev, r_hi, r_lo) == _plain_project(v, prev, LIM, r_hi, r_lo)
    vec = LIM.vector()
    assert _rules.envelope(v, prev, vec) == _plain_envelope(v, prev, LIM)
    assert _rules.envelope(np.nan, prev, vec) == _plain_envelope(np.nan, prev, LIM)
    lb, ub = LIM.box(np.array([r_hi]), np.array([r_lo]))
    assert lb[0] == max(LIM.u_min - r_lo, LIM.du_min)
    assert ub[0] == min(LIM.u_max - r_hi, LIM.du_max)


@pytest.mark.parametrize("foh", [False, True])
@pytest.mark.parametrize("given_intervals", [False, True])
def test_reference_extremes_equal_the_plain_formula(foh, given_intervals):
    rng = np.random.default_rng(3)
    for _ in range(200):
        p = int(rng.integers(1, 12))
        r = rng.standard_normal(p + 1)
        rhi = rlo = None
        if given_intervals:
            rhi = np.maximum(r[:-1], r[1:]) + rng.uniform(0, 0.1, p)
            rlo = np.minimum(r[:-1], r[1:]) - rng.uniform(0, 0.1, p)
        he, le = np.empty(p), np.empty(p)
        empty = np.zeros(0)
        _rules.reference_extremes(
            r, empty if rhi is None else rhi, empty if rlo is None else rlo, foh, he, le
        )
        want_hi, want_lo = _plain_extremes(r, foh, rhi, rlo)
        np.testing.assert_array_equal(he, want_hi)
        np.testing.assert_array_equal(le, want_lo)


def test_theta_layout_is_state_reference_load_then_last_adjustment():
    m = mpc("foh", 5)
    p, n, n_v = 5, PLANT.n_x, PLANT.n_v
    x, r, v = np.arange(n) + 1.0, np.arange(p + 1) + 10.0, np.arange((p + 1) * n_v) + 100.0
    th = m.pred.theta(x, r, v, 0.5)
    np.testing.assert_array_equal(th, np.concatenate([x, r, v, [0.5]]))


def test_new_limits_hold_on_both_paths_and_stay_with_one_controller():
    """set_limits (the supervisor's e+ step): the compiled and the reference step respect
    the new Δu bound; a fresh copy made before keeps the old ones."""
    a, b = mpc("foh", 5), mpc("foh", 5)
    other = a.fresh()
    x, r = PLANT.steady_state([0.0]), sine()(TS * np.arange(6))
    narrow = SetpointLimits.symmetric(LIM.u_max, np.radians(0.5), LIM.delta_max)
    a.set_limits(narrow)
    b.set_limits(narrow)
    np.testing.assert_array_equal(a._kernel.limits, narrow.vector(a.limits_vector[-1]))
    du = 0.0
    for _ in range(40):  # ρ high: the MPC wants more than the narrow bound
        s, t = a.step(x, r, du_prev=du, rho=1e4), b.step_reference(x, r, du_prev=du, rho=1e4)
        assert s.status is t.status is StepStatus.OK
        assert abs(s.delta_u) <= narrow.du_max
        np.testing.assert_allclose(s.delta_u, t.delta_u, rtol=0, atol=1e-9)
        du = s.delta_u
    assert abs(du) == pytest.approx(narrow.du_max)  # the bound is reached, not merely kept
    assert abs(other.step(x, r, du_prev=0.0, rho=1e4).delta_u) > narrow.du_max
    with pytest.raises(ConfigError, match="SetpointLimits"):
        a.set_limits((0.0, 1.0))  # type: ignore[arg-type]


@pytest.mark.parametrize("fault", ["infeasible", "iteration_limit", "not_positive_definite"])
def test_a_fault_injected_into_the_compiled_solve_is_taken_over_by_the_reference(fault):
    """The compiled step fails (as the dual method would); the step the caller gets is the
    reference path's, and the kernel's fault count is used up: the fault reached it. An
    "infeasible" verdict goes to the relaxed problem (there are current rows), whose
    excess is none here: the hard plan, ok."""
    rows = fault == "infeasible"
    a, b = mpc("foh", 5, current_limit=rows), mpc("foh", 5, current_limit=rows)
    x, r = PLANT.steady_state([0.0]), sine()(TS * np.arange(6))
    a.inject_compiled_fault(fault, steps=3)
    for _ in range(3):
        s, t = a.step(x, r, rho=50.0), b.step_reference(x, r, rho=50.0)
        assert s.status is t.status is StepStatus.OK
        np.testing.assert_allclose(s.delta_u, t.delta_u, rtol=0, atol=1e-9)
    assert a._kernel.faults_pending == 0
    with pytest.raises(ConfigError, match="fault must be one of"):
        a.inject_compiled_fault("nonsense")


def test_an_infeasible_verdict_without_state_rows_stands():
    """No state row to relax: when the compiled step finds the problem infeasible, the
    step falls back (the exported C code's rule), rather than asking daqp, whose
    tolerance would accept a problem infeasible by 1e-6."""
    a = mpc("foh", 5)
    x, r = PLANT.steady_state([0.0]), sine()(TS * np.arange(6))
    a.inject_compiled_fault("infeasible", steps=1)
    assert a.step(x, r, rho=50.0).status is StepStatus.FALLBACK_INFEASIBLE
    assert a.step(x, r, rho=50.0).status is StepStatus.OK


def test_faults_injected_into_the_compiled_closed_loop_leave_the_run_unchanged():
    """A run whose compiled stretches meet injected solver faults (each hands its step to
    the plain path: the guard, then the reference MPC) equals the run without them."""

    def run(inject):
        g = GuardedController(mpc("foh", 5, current_limit=True), GuardConfig())
        if inject:
            g.mpc.inject_compiled_fault("iteration_limit", steps=40)
        res = run_closed_loop(
            PLANT, sine(), duration=2.0, Ts=TS, controller=g, rho=50.0, substeps=10
        )
        return res, g

    clean, _ = run(False)
    faulty, g = run(True)
    assert g.mpc._kernel.faults_pending == 0  # all 40 were met by the compiled path
    np.testing.assert_allclose(faulty.delta_u, clean.delta_u, rtol=0, atol=1e-9)
    assert faulty.status_counts() == clean.status_counts()


def test_a_solve_at_an_ill_conditioned_rho_does_not_poison_the_next_ones():
    """daqp kept a working set from a solve at ρ = 1e12 and answered later problems
    'optimal' with a plan breaking a row (a hostile reviewer's finding): every plan is
    checked against its rows, and a solver that errs starts afresh."""
    a, b = mpc("foh", 5, current_limit=True), mpc("foh", 5, current_limit=True)
    x = np.zeros(PLANT.n_x)
    r = lambda k: np.radians(60.0) * np.sin(2 * np.pi * 2 * TS * (k + np.arange(6)))  # noqa: E731
    a.inject_compiled_fault("not_positive_definite", 1)  # to daqp, at a huge ρ
    a.step(x, r(0), du_prev=0.0, rho=1e12)
    a.inject_compiled_fault("infeasible", 1)  # daqp again, ordinary ρ
    got, want = a.step(x, r(3), rho=1e4), b.step(x, r(3), rho=1e4)
    assert got.status is want.status is StepStatus.OK
    np.testing.assert_allclose(got.delta_u, want.delta_u, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.plan, want.plan, rtol=0, atol=1e-8)
