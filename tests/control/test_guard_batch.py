"""Stepping S guarded controllers together equals stepping each alone."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prolong.control.guard_batch import GuardedBatch
from prolong.control.mpc import StepStatus
from prolong.errors import ShapeError
from tests.control.test_guard import _guard

DEG = np.pi / 180


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_batch_step_equals_each_controller_alone(plant, weights, limits, hold):
    """Six plants, each with its own faults (NaN rows, implausible and frozen samples),
    shared references that go beyond the limits and a changing ρ: every adjustment,
    command, status and clip equals the lone controller's."""
    cfg = {"measurement_limits": (np.full(5, -500.0), np.full(5, 500.0)), "max_frozen": 2}
    S = 6
    batch = GuardedBatch(_guard(plant, weights, limits, hold, **cfg), S)
    alone = [_guard(plant, weights, limits, hold, **cfg) for _ in range(S)]
    m = alone[0].mpc.model
    rng = np.random.default_rng(8)
    X = np.tile(plant.steady_state([0.0]), (S, 1)) + 0.01 * rng.standard_normal((S, 5))
    du = np.zeros(S)
    du_prev = np.zeros(S)
    frozen = np.zeros(5)
    fast = 0
    for k in range(250):
        r = (60 * DEG) * np.sin(2 * np.pi * 2.0 * 0.02 * (k + np.arange(6)))
        if k % 17 == 4:
            r = r + 0.4  # beyond the 60 deg limit
        for s in range(S):
            u0, u1 = (r[0] + du[s],) * 2 if hold == "zoh" else (r[0] + du_prev[s], r[1] + du[s])
            X[s] = m.Ad @ X[s] + m.Br0[:, 0] * u0 + m.Br1[:, 0] * u1
        Y = X + 1e-4 * rng.standard_normal((S, 5))
        Y[1, 2] = np.nan if k % 5 == 0 else Y[1, 2]
        Y[2, 0] = 900.0 if k % 7 == 0 else Y[2, 0]
        if k % 11 < 4:  # plant 3's sensor freezes for four samples
            frozen = Y[3].copy() if k % 11 == 0 else frozen
            Y[3] = frozen
        rho = 0.0 if k % 9 == 0 else 1e3
        hi = r[1:] + 0.005
        st = batch.step(Y, r, None, rho=rho, r_interval_max=hi)
        for s in range(S):
            one = alone[s].step(Y[s], r, None, rho=rho, r_interval_max=hi)
            assert (st.status[s], bool(st.clipped[s])) == (one.status, one.clipped), (k, s)
            np.testing.assert_allclose(st.delta_u[s], one.delta_u, rtol=0, atol=1e-10)
            np.testing.assert_allclose(st.u_command[s], one.u_command, rtol=0, atol=1e-10)
        fast += int(np.sum(batch._out[:, 0] == 0))
        du_prev, du = du, st.delta_u
    assert fast > 0.6 * 250 * S  # most steps took the batched compiled call


def test_batch_rejects_bad_shapes(plant, weights, limits):
    batch = GuardedBatch(_guard(plant, weights, limits, "foh"), 3)
    with pytest.raises(ShapeError, match="Y has shape"):
        batch.step(np.zeros((2, 5)), np.zeros(6), rho=1.0)
    with pytest.raises(ShapeError, match="at least one"):
        GuardedBatch(_guard(plant, weights, limits, "foh"), 0)


floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
wild = st.one_of(floats, st.floats(-1e3, 1e3), st.just(0.0))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=st.lists(
        st.tuples(
            st.lists(st.lists(wild, min_size=5, max_size=5), min_size=3, max_size=3),  # Y
            st.lists(wild, min_size=6, max_size=6),  # reference preview
            st.one_of(floats, st.floats(0, 1e6)),  # rho
        ),
        min_size=1,
        max_size=15,
    )
)
def test_batch_never_leaves_the_envelope(plant, weights, limits, data):
    batch = GuardedBatch(_guard(plant, weights, limits, "foh"), 3)
    prev = np.zeros(3)
    for Y, r, rho in data:
        st_ = batch.step(np.array(Y), np.array(r), rho=rho)
        assert np.all((limits.du_min <= st_.delta_u) & (st_.delta_u <= limits.du_max))
        step = st_.delta_u - prev
        assert np.all(step >= limits.delta_min - 1e-15) and np.all(step <= limits.delta_max + 1e-15)
        assert np.all((limits.u_min <= st_.u_command) & (st_.u_command <= limits.u_max))
        prev = st_.delta_u


def test_batch_does_not_repeat_the_compiled_attempt(plant, weights, limits):
    """Controllers the batched call could not serve take their own path without trying
    their own compiled step again."""
    batch = GuardedBatch(_guard(plant, weights, limits, "foh"), 3)
    tries = []
    for g in batch.guards:
        compiled = g._step_compiled
        g._step_compiled = lambda *a, c=compiled: tries.append(1) or c(*a)
    Y = np.tile(plant.steady_state([0.0]), (3, 1))
    Y[1, 0] = np.nan  # missing for controller 1
    Y[2, 2] += 300.0  # controller 2: the current limit must give way
    st = batch.step(Y, 0.9 * np.sin(0.1 * np.arange(6)), rho=1e3)
    assert st.status[1] is StepStatus.FALLBACK_MEASUREMENT  # no sample yet to predict from
    assert st.status[2] is StepStatus.STATE_LIMIT_RELAXED
    assert tries == []
