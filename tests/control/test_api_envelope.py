"""The envelope at every entry point of the API (#15, item 6): SetpointMPC.step, the guarded
controller, the batch and their constructors, fed anything. A bad argument is a ConfigError
or ShapeError that names it; whatever is accepted keeps Table 7.1.

``PROLONG_FUZZ_STEPS`` sets the controller steps of the long fuzz (bare MPC + guarded +
16 batch rows per round; default 60,000; the README's figure is from 1,000,000)."""

from __future__ import annotations

import math
import os
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prolong.app.builder import build_controller
from prolong.app.scenario import default_scenario
from prolong.control.guard import GuardConfig, GuardedController
from prolong.control.guard_batch import GuardedBatch
from prolong.errors import ProlongError

GUARD, LIMITS, _ = build_controller(default_scenario())
MPC = GUARD.mpc
P, N = MPC.horizon, MPC.pred.n_x
TOL = 1e-12
WEIRD = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e100, 0.0, 5e-324, -0.0]

anything = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**70), 2**70),
    st.text(max_size=5),
    st.none(),
    st.booleans(),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=8),
    st.lists(st.lists(st.floats(-10, 10), max_size=3), max_size=3),
)


def _in_box(du: float) -> bool:
    return math.isfinite(du) and LIMITS.du_min - TOL <= du <= LIMITS.du_max + TOL


def _rate_ok(du: float, du_prev: float) -> bool:
    return LIMITS.delta_min - TOL <= du - du_prev <= LIMITS.delta_max + TOL


NAMED = re.compile(r"\b(x0|r_knots|v_knots|du_prev|rho|r_interval_max|r_interval_min|Y|y|size)\b")


def _named(exc: ProlongError) -> None:
    """The message names an argument as a word (not merely contains its letters)."""
    assert NAMED.search(str(exc)), str(exc)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(x0=anything, r=anything, v=anything, du_prev=anything, rho=anything)
def test_setpoint_mpc_step_names_a_bad_argument_or_keeps_the_box(x0, r, v, du_prev, rho):
    try:
        st_ = MPC.step(x0, r, v, du_prev=du_prev, rho=rho)
    except ProlongError as exc:
        _named(exc)
        return
    assert _in_box(st_.delta_u)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    du_prev=anything,
    max_missing=anything,
    max_frozen=anything,
    deadline=anything,
    size=anything,
)
def test_constructors_accept_only_what_keeps_the_envelope(
    du_prev, max_missing, max_frozen, deadline, size
):
    """Every constructor either refuses with a ProlongError or builds a controller whose
    first steps (here: a NaN measurement, then an ordinary one) keep the limits."""
    try:
        cfg = GuardConfig(max_missing=max_missing, max_frozen=max_frozen, deadline_s=deadline)
    except ProlongError:
        cfg = GuardConfig()
    try:
        g = GuardedController(MPC, cfg, du_prev=du_prev)
    except ProlongError:
        return
    assert _in_box(g.du_prev)
    start = g.du_prev
    s1 = g.step(np.full(N, np.nan), np.zeros(P + 1), rho=1e4)
    assert _in_box(s1.delta_u) and _rate_ok(s1.delta_u, start)
    try:
        b = GuardedBatch(g, size)
    except ProlongError as exc:
        _named(exc)
        return
    out = b.step(np.zeros((b.size, N)), np.full(P + 1, 0.5), rho=1e4)
    assert all(_in_box(d) for d in np.asarray(out.delta_u))


@pytest.mark.parametrize(
    ("make", "word"),
    [
        (lambda: GuardedController("mpc"), "SetpointMPC"),
        (lambda: GuardedController(MPC, "cfg"), "GuardConfig"),
        (lambda: GuardedController(MPC, clock=3.0), "clock"),
        (lambda: GuardedController(MPC, du_prev=1.0), "du_prev"),
        (lambda: GuardedController(MPC, du_prev=math.inf), "du_prev"),
        (lambda: GuardConfig(max_missing=math.nan), "max_missing"),
        (lambda: GuardConfig(max_frozen=math.inf), "max_frozen"),
        (lambda: GuardConfig(deadline_s="1"), "deadline_s"),
        (lambda: GuardConfig(measurement_limits=(np.nan, 1.0)), "measurement_limits"),
        (lambda: GuardedBatch(GUARD, 0), "size"),
        (lambda: GuardedBatch(GUARD, math.nan), "size"),
        (lambda: GuardedBatch(GUARD, 10**13), "memory budget"),
        (lambda: GuardedBatch("g", 2), "GuardedController"),
        (lambda: MPC.step("text", np.zeros(P + 1), rho=1.0), "x0"),
        (lambda: MPC.step(np.zeros(N), np.zeros(P + 1), du_prev="x", rho=1.0), "du_prev"),
        (lambda: MPC.step(np.zeros(N), np.zeros(P + 1), rho=[1.0, 2.0]), "rho"),
        (lambda: GuardedBatch(GUARD, 2).step(np.zeros((2, N)), "r", rho=1.0), "r_knots"),
        (lambda: GuardedBatch(GUARD, 2).step([["a"] * N] * 2, np.zeros(P + 1), rho=1.0), "Y"),
    ],
)
def test_each_bad_argument_is_named(make, word):
    with pytest.raises(ProlongError, match=word):
        make()


def _value(rng: np.random.Generator, scale: float) -> float:
    return WEIRD[rng.integers(len(WEIRD))] if rng.random() < 0.1 else rng.normal() * scale


def _array(rng: np.random.Generator, shape: tuple[int, ...], scale: float) -> np.ndarray:
    a = rng.normal(size=shape) * scale
    if rng.random() < 0.2:
        a.flat[rng.integers(a.size)] = WEIRD[rng.integers(len(WEIRD))]
    return a


@pytest.mark.campaign
def test_a_long_fuzz_of_every_step_keeps_table_7_1(full_campaigns):
    """Random and absurd measurements, references, loads, ρ and Δu_prev through the bare MPC,
    a guarded controller (fresh ones, with random starting Δu, every 500 steps) and a batch
    of 16: every commanded Δu in its box, every guarded one within the rate limit of the
    previous, every set-point within [u_min, u_max]. 60,000 steps (18,000 in the short form;
    ``PROLONG_FUZZ_STEPS`` sets another number)."""
    steps = int(os.environ.get("PROLONG_FUZZ_STEPS", "60000" if full_campaigns else "18000"))
    rng = np.random.default_rng(15)
    batch = GuardedBatch(GUARD, 16)
    counts = {"mpc": 0, "guard": 0, "batch": 0}
    g, prev = GUARD, 0.0
    for k in range(steps // 18):
        if k % 500 == 0:
            prev = float(rng.uniform(LIMITS.du_min, LIMITS.du_max))
            g = GuardedController(MPC, du_prev=prev)
        r = _array(rng, (P + 1,), 1.0)
        v = _array(rng, (P + 1,), 10.0)
        rho = abs(_value(rng, 1e4))
        du_prev = _value(rng, 0.05)
        m = MPC.step(_array(rng, (N,), 10.0), r, v, du_prev=du_prev, rho=rho)
        assert _in_box(m.delta_u)
        y = None if rng.random() < 0.05 else _array(rng, (N,), 10.0)
        s = g.step(y, r, v, rho=rho)
        assert _in_box(s.delta_u) and _rate_ok(s.delta_u, prev), (s, prev)
        assert LIMITS.u_min - TOL <= s.u_command <= LIMITS.u_max + TOL
        prev = s.delta_u
        b = batch.step(_array(rng, (16, N), 10.0), r, v, rho=rho)
        assert all(_in_box(d) for d in np.asarray(b.delta_u))
        counts["mpc"] += 1
        counts["guard"] += 1
        counts["batch"] += 16
    assert sum(counts.values()) == 18 * (steps // 18)
    print(counts)
