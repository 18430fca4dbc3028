"""The safety envelope: whatever the guarded controller is fed, the limits hold."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prolong.control import SetpointMPC, StepStatus
from prolong.control.guard import GuardConfig, GuardedController
from prolong.control.qp import QPSolution, QPStatus
from prolong.errors import ConfigError
from prolong.systems import discretize

DEG = np.pi / 180
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
wild = st.one_of(floats, st.floats(-1e3, 1e3), st.just(0.0))


def _guard(plant, weights, limits, hold="foh", **cfg):
    Q, R = weights
    mpc = SetpointMPC(
        discretize(plant, 0.02, hold),
        5,
        Q,
        R,
        limits,
        state_limits=([-20.0] + [-np.inf] * 4, [20.0] + [np.inf] * 4),
    )
    return GuardedController(mpc, GuardConfig(**cfg))


def _assert_envelope(step, du_prev, limits):
    assert limits.du_min <= step.delta_u <= limits.du_max
    assert limits.delta_min - 1e-15 <= step.delta_u - du_prev <= limits.delta_max + 1e-15
    assert limits.u_min <= step.u_command <= limits.u_max
    assert math.isfinite(step.u_command)


# sequences of (measurement, reference preview, load preview, rho) for a 5-state, p = 5
# controller: NaN, infinities, huge values, missing samples (tests/codegen uses them too)
input_sequences = st.lists(
    st.tuples(
        st.one_of(st.none(), st.lists(wild, min_size=5, max_size=5)),  # measurement
        st.lists(wild, min_size=6, max_size=6),  # reference preview
        st.one_of(st.none(), st.lists(wild, min_size=6, max_size=6)),  # load preview
        st.one_of(floats, st.floats(0, 1e6)),  # rho
    ),
    min_size=1,
    max_size=25,
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=input_sequences, hold=st.sampled_from(["zoh", "foh"]))
def test_envelope_holds_for_any_input_sequence(plant, weights, limits, data, hold):
    guard = _guard(plant, weights, limits, hold)
    for y, r, v, rho in data:
        prev = guard.du_prev
        step = guard.step(
            None if y is None else np.array(y),
            np.array(r),
            None if v is None else np.array(v),
            rho=rho,
        )
        _assert_envelope(step, prev, limits)


def test_missing_samples_use_the_prediction_then_fall_back(plant, weights, limits):
    guard = _guard(plant, weights, limits, hold="zoh", max_missing=2)
    m = guard.mpc.model
    x = plant.steady_state([0.3])
    r = np.full(6, 0.3)
    first = guard.step(x, r, rho=1e3)
    assert first.status is StepStatus.OK
    x_next = m.Ad @ x + m.Br0[:, 0] * (0.3 + first.delta_u)  # what the plant does
    np.testing.assert_allclose(guard.predicted_state, x_next, rtol=1e-12, atol=1e-15)
    second = guard.step(None, r, rho=1e3)
    assert second.status is StepStatus.PREDICTED_STATE
    assert guard.step(None, r, rho=1e3).status is StepStatus.PREDICTED_STATE
    assert guard.step(None, r, rho=1e3).status is StepStatus.FALLBACK_MEASUREMENT


def test_frozen_and_implausible_measurements(plant, weights, limits):
    lim = (np.full(5, -100.0), np.full(5, 100.0))
    guard = _guard(plant, weights, limits, max_frozen=2, max_missing=0, measurement_limits=lim)
    r = np.full(6, 0.5)  # a set-point step: the model predicts the plant moves
    x = np.zeros(5)
    statuses = [guard.step(x, r, rho=1.0).status for _ in range(4)]
    assert statuses[:3] == [StepStatus.OK] * 3 and statuses[3] is StepStatus.FALLBACK_MEASUREMENT
    # a plant at rest where the model says it stays repeats its samples exactly: genuine
    # (issue 15: a constant reference made a noise-free simulation look frozen)
    rest = _guard(plant, weights, limits, max_frozen=2, max_missing=0, measurement_limits=lim)
    at_rest = [rest.step(x, np.zeros(6), rho=1.0).status for _ in range(10)]
    assert at_rest == [StepStatus.OK] * 10
    r = np.zeros(6)
    spike = np.array([1e4, 0, 0, 0, 0])
    assert guard.step(spike, r, rho=1.0).status is StepStatus.FALLBACK_MEASUREMENT


def test_deadline_and_garbage_solver(plant, weights, limits):
    Q, R = weights

    class Liar:
        def __init__(self, H, A, soft):
            pass

        def set_hessian(self, H):
            pass

        def solve(self, f, lb, ub, A_lb, A_ub):
            return QPSolution(np.full(f.size, 7.0), QPStatus.OPTIMAL, 1, 1)

    mpc = SetpointMPC(discretize(plant, 0.02, "foh"), 5, Q, R, limits, solver_factory=Liar)
    liar = GuardedController(mpc)
    step = liar.step(plant.steady_state([0.1]), np.full(6, 0.1), rho=1e3)
    assert step.status is StepStatus.FALLBACK_SOLVER and step.delta_u == 0.0
    ticks = iter(np.arange(0.0, 100.0, 0.75))
    slow = GuardedController(
        _guard(plant, weights, limits).mpc,
        GuardConfig(deadline_s=0.5),
        clock=lambda: float(next(ticks)),
    )
    assert slow.step(np.zeros(5), np.zeros(6), rho=1.0).status is StepStatus.FALLBACK_DEADLINE
    with pytest.raises(ConfigError, match="deadline_s must be a positive number"):
        GuardConfig(deadline_s=-1.0)


def test_reference_beyond_the_limits_is_saturated_and_reported(plant, weights, limits):
    guard = _guard(plant, weights, limits)
    x = plant.steady_state([limits.u_max])
    for _ in range(5):
        step = guard.step(x, np.full(6, 80 * DEG), rho=1e3)
        assert step.clipped and step.u_command <= limits.u_max
        assert step.status is StepStatus.OK  # the saturated problem is feasible
    nan_ref = guard.step(x, np.full(6, np.nan), rho=1e3)
    assert nan_ref.status is StepStatus.FALLBACK_INPUT
    assert nan_ref.u_command == pytest.approx(limits.u_max + nan_ref.delta_u)  # last valid r


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_compiled_guard_step_equals_the_guards_own_path(plant, weights, limits, hold):
    """The one-call ordinary step and the guard's Python path give identical steps and
    leave identical state, over sequences mixing good samples with missing, frozen,
    implausible and non-finite ones, references beyond the limits and a varying ρ."""
    cfg = {"measurement_limits": (np.full(5, -500.0), np.full(5, 500.0)), "max_frozen": 2}
    fast, slow = (
        _guard(plant, weights, limits, hold, **cfg),
        _guard(plant, weights, limits, hold, **cfg),
    )
    slow._G = None  # the guard's own path only
    compiled = fast._step_compiled
    taken = []

    def counting(*args):
        out = compiled(*args)
        taken.append(out[0] is not None)
        return out

    fast._step_compiled = counting
    rng = np.random.default_rng(5)
    m = fast.mpc.model
    x = plant.steady_state([0.0])
    du = du_prev = 0.0
    for k in range(400):
        r = (60 * DEG) * np.sin(2 * np.pi * 2.0 * 0.02 * (k + np.arange(6)))
        u0, u1 = (r[0] + du, r[0] + du) if hold == "zoh" else (r[0] + du_prev, r[1] + du)
        x = m.Ad @ x + m.Br0[:, 0] * u0 + m.Br1[:, 0] * u1 + 1e-3 * rng.standard_normal(5)
        y = x.copy()
        kind = k % 13
        if kind == 1:
            y = None
        elif kind == 2:
            y[1] = np.nan
        elif kind == 3:
            y[0] = 800.0  # implausible
        if kind == 4:
            r = r + 0.5  # beyond the 60 deg limit
        elif kind == 5:
            r[2] = np.inf
        hi = None if k % 2 else r[1:] + 0.01
        rho = [1e3, 1e3, 0.0, 50.0][k % 4]
        reps = 4 if kind == 6 else 1  # the same sample again: a frozen sensor
        for _ in range(reps):
            a = fast.step(y, r, None, rho=rho, r_interval_max=hi)
            b = slow.step(y, r, None, rho=rho, r_interval_max=hi)
            assert (a.status, a.clipped) == (b.status, b.clipped), k
            assert a.delta_u == b.delta_u and a.u_command == b.u_command, k
            assert fast._missing == slow._missing and fast._frozen == slow._frozen, k
            pa, pb = fast.predicted_state, slow.predicted_state
            assert (pa is None) == (pb is None), k
            if pa is not None:
                np.testing.assert_array_equal(pa, pb)
        du_prev, du = du, a.delta_u
    assert 0.5 * len(taken) < sum(taken) < len(taken)  # both paths were exercised


def test_fresh_copies_are_independent_and_equal_a_new_controller(plant, weights, limits):
    """A fresh copy steps exactly like a controller built from scratch, and stepping it
    leaves the original untouched (the batch simulation gives every plant one)."""
    built = _guard(plant, weights, limits)
    original = _guard(plant, weights, limits)
    original.step(plant.steady_state([0.1]), np.full(6, 0.1), rho=1e3)
    copy = original.fresh()
    assert copy.du_prev == 0.0 and copy.mpc._kernel.W is not original.mpc._kernel.W
    before = original.mpc._kernel.W.copy()
    x = plant.steady_state([0.0])
    for k in range(30):
        r = 0.8 * np.sin(0.25 * (k + np.arange(6)))
        a, b = copy.step(x, r, rho=1e3), built.step(x, r, rho=1e3)
        assert (a.delta_u, a.status) == (b.delta_u, b.status)
        x = x + 0.01
    np.testing.assert_array_equal(original.mpc._kernel.W, before)


class _Clock:
    """Advances 1 s per call on the steps marked late, 1 µs otherwise."""

    def __init__(self):
        self.t, self.late = 0.0, False

    def __call__(self):
        self.t += 1.0 if self.late else 1e-6
        return self.t


def test_compiled_step_that_overruns_its_deadline_is_discarded_like_the_guards_own(
    plant, weights, limits
):
    """A late compiled step falls back at once (it is not retried on the slow path), with
    the same adjustment and state as the guard's own path gives a late step."""
    clocks = (_Clock(), _Clock())
    fast, slow = (_guard(plant, weights, limits, "foh", deadline_s=0.5) for _ in range(2))
    fast.clock, slow.clock = clocks
    slow._G = None
    x = plant.steady_state([0.0])
    statuses = set()
    for k in range(60):
        for c in clocks:
            c.late = k % 4 == 3
        r = (60 * DEG) * np.sin(2 * np.pi * 2.0 * 0.02 * (k + np.arange(6)))
        a, b = fast.step(x, r, rho=1e3), slow.step(x, r, rho=1e3)
        assert (a.status, a.delta_u, a.u_command) == (b.status, b.delta_u, b.u_command), k
        assert fast._frozen == slow._frozen and fast._missing == slow._missing
        np.testing.assert_array_equal(fast.predicted_state, slow.predicted_state)
        statuses.add(a.status)
        x = x + 0.001
    assert {StepStatus.OK, StepStatus.FALLBACK_DEADLINE} <= statuses


def test_a_step_the_kernel_cannot_answer_is_not_solved_twice(plant, weights, limits):
    """A current limit no Δu can meet (soft rows must give way): the compiled step tries
    the kernel once, then the guard goes straight to the reference MPC (daqp), not back
    through the kernel; the result is the guard's own path's."""
    fast, slow = _guard(plant, weights, limits), _guard(plant, weights, limits)
    slow._G = None
    calls = []
    step = fast.mpc.step
    fast.mpc.step = lambda *a, **kw: calls.append(1) or step(*a, **kw)  # type: ignore[method-assign]
    x = plant.steady_state([0.0]) + np.array([0.0, 0.0, 300.0, 0.0, 0.0])  # a violent state
    r = 0.9 * np.sin(0.1 * np.arange(6))
    a, b = fast.step(x, r, rho=1e3), slow.step(x, r, rho=1e3)
    assert a.status is b.status is StepStatus.STATE_LIMIT_RELAXED
    assert (a.delta_u, a.u_command) == (b.delta_u, b.u_command)
    assert calls == []


def test_the_envelope_holds_from_construction_and_bad_arguments_are_named():
    """Issue 15 (API): a starting du_prev outside the limits, or not finite, is refused at
    construction (it used to give a first move of 54.8 deg, or inf); NaN plausibility limits
    are refused (they switched the check off); non-numeric or wrong-shaped step arguments
    are errors naming the argument, while a bad measurement or reference stays a fallback."""
    from prolong.control.guard import GuardConfig, GuardedController
    from prolong.errors import ConfigError, ShapeError
    from prolong.experiments._common import PLANT, mpc

    for bad in (1.0, float("inf"), float("nan"), "0.0"):
        with pytest.raises(ConfigError, match="du_prev"):
            GuardedController(mpc("foh"), du_prev=bad)
    with pytest.raises(ConfigError, match="measurement_limits must be two arrays"):
        GuardConfig(measurement_limits=float("nan"))
    with pytest.raises(ConfigError, match="NaN"):
        GuardConfig(measurement_limits=(np.full(5, np.nan), np.ones(5)))
    with pytest.raises(ConfigError, match="low <= high"):
        GuardConfig(measurement_limits=(np.ones(5), np.zeros(5)))
    g = GuardedController(mpc("foh"))
    x, r, v = PLANT.steady_state([0.0]), np.zeros(6), np.zeros((6, 1))
    for kwargs, err, name in (
        (dict(y=["a"] * 5, r_knots=r), ConfigError, "y"),
        (dict(y=x, r_knots=["a"] * 6), ConfigError, "r_knots"),
        (dict(y=x, r_knots=r, v_knots="abc"), ConfigError, "v_knots"),
        (dict(y=x, r_knots=r, rho="a"), ConfigError, "rho"),
        (dict(y=x, r_knots=r, r_interval_max=np.zeros(2)), ShapeError, "r_interval_max"),
    ):
        kwargs.setdefault("v_knots", v)
        kwargs.setdefault("rho", 1e3)
        y, rk = kwargs.pop("y"), kwargs.pop("r_knots")
        with pytest.raises(err, match=name):
            g.fresh().step(y, rk, **kwargs)
    # a wrong shape is the caller's mistake, named; a NaN is a sample gone bad (a status)
    with pytest.raises(ShapeError, match=r"y has shape \(3,\)"):
        g.fresh().step(np.zeros(3), r, v, rho=1e3)
    with pytest.raises(ShapeError, match=r"r_knots has shape \(4,\)"):
        g.fresh().step(x, np.zeros(4), v, rho=1e3)
    with pytest.raises(ShapeError, match="r_interval_max"):
        g.fresh().step(x, r, v, rho=1e3, r_interval_max=np.zeros(2))
    with pytest.raises(ConfigError, match="rho must be a real number"):
        g.fresh().step(None, r, v, rho="1")
    assert g.fresh().step(np.full(5, np.nan), r, v, rho=1e3).status.value != "ok"
