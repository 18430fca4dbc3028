"""The limit front (#28, item 6): the best any adjustment within the limits can do.

Its figures are checked against a run of its own plan through the simulator (another
code path: the closed loop's fine-grid integration, started from rest); its optimality
against feasible perturbations of the plan; its bound against the set-point MPC at
several fixed rho."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from prolong.analysis.limit import AdjustedCommand, limit_front
from prolong.control import SetpointLimits
from prolong.control.builder import setpoint_mpc
from prolong.errors import ConfigError
from prolong.simulation import Aperiodic, Sine, run_closed_loop
from tests._plants import pd_motor

TS = 0.01


_motor = pd_motor


LIMITS = SetpointLimits.symmetric(0.35, 0.05, 0.01)
RUN = dict(duration=25.0, Ts=TS, load=(0.002,))
T0, T1 = 24.0, 25.0  # the loop's slowest mode (~1 s) has died out from rest


def _front(system, ref, *, mode="continuous", hold="foh", substeps=10, **kw):
    return limit_front(
        system, ref, kw.pop("limits", LIMITS), driver="i", Ts=TS, t_from=T0, t_to=T1,
        hold=hold, mode=mode, substeps=substeps, load=RUN["load"], **kw,
    )  # fmt: skip


def _figures(res, ref, t0=T0):
    """Tracking and driver RMS of a run against the original command (the run's grid)."""
    keep = res.t >= t0 - 1e-12
    e2, i2, tt = (
        (res.state("theta") - ref(res.t))[keep] ** 2,
        res.state("i")[keep] ** 2,
        res.t[keep],
    )
    if res.mode.value == "discrete":
        return math.sqrt(e2.mean()), math.sqrt(i2.mean())
    span = tt[-1] - tt[0]
    return math.sqrt(np.trapezoid(e2, tt) / span), math.sqrt(np.trapezoid(i2, tt) / span)


@pytest.mark.parametrize(
    ("mode", "hold"), [("continuous", "foh"), ("continuous", "zoh"), ("discrete", "zoh")]
)
def test_its_figures_are_those_of_a_run_of_its_plan(mode, hold):
    """The QP's tracking loss and driver RMS equal a simulation of its plan (the production
    loop alone on r + Δu, from rest) to 1e-5, at both ends of the front and between; the plan
    holds every limit on the run's grid."""
    system, ref = _motor(), Sine(0.3, 2.0)
    front = _front(system, ref, mode=mode, hold=hold)
    for lam in (0.0, 3e-3, math.inf):
        p = front.solve(lam)
        assert p.status.value == "optimal"
        cmd = front.command(p, ref)
        res = run_closed_loop(system, cmd, mode=mode, substeps=10, hold=hold, **RUN)
        track, drv = _figures(res, ref)
        # a held plan jumps at the samples; the run of it as a command smears each jump over
        # one grid step (the QP itself holds it exactly as the MPC's hold does)
        rtol = 3e-4 if (mode, hold) == ("continuous", "zoh") else 1e-6
        np.testing.assert_allclose([p.tracking_rms, p.driver_rms], [track, drv], rtol=rtol)
        per = front.knots_per_sample
        assert np.all(np.abs(p.knots) <= LIMITS.du_max * (1 + 1e-6))
        rate = np.abs(np.diff(np.append(p.knots, p.knots[0])))
        assert np.all(rate <= LIMITS.delta_max / per * (1 + 1e-6))
        assert np.all(np.abs(p.u) <= LIMITS.u_max * (1 + 1e-9))


def test_the_front_is_monotone_and_its_budgets_are_met():
    """Along the front the driver falls as the tracking loss grows; at_driver_rms returns the
    least tracking loss within the budget (the budget met, a smaller loss only with more
    driver), at_tracking_rms the least driver within a loss."""
    front = _front(_motor(), Sine(0.3, 2.0))
    pts = front.sweep(6)
    drv, trk = [p.driver_rms for p in pts], [p.tracking_rms for p in pts]
    assert all(a >= b - 1e-12 for a, b in itertools.pairwise(drv))
    assert all(a <= b + 1e-12 for a, b in itertools.pairwise(trk))
    mid = 0.5 * (drv[0] + drv[-1])
    p = front.at_driver_rms(mid)
    assert p.driver_rms <= mid and p.driver_rms == pytest.approx(mid, rel=2e-5)
    q = front.at_tracking_rms(p.tracking_rms)
    assert q.driver_rms == pytest.approx(mid, rel=1e-4)


def test_no_feasible_change_of_its_plan_does_better():
    """Optimality, checked from outside the solver: random small changes of the optimal plan
    that keep every limit never lower its objective."""
    system, ref = _motor(), Sine(0.3, 2.0)
    wide = SetpointLimits.symmetric(2.0, 0.6, 0.1)  # some knots held, most free
    front = _front(system, ref, limits=wide)
    lam = 0.05
    p = front.solve(lam)
    J0 = p.tracking_rms**2 + lam * p.driver_rms**2
    rng = np.random.default_rng(0)
    tried = 0
    per = front.knots_per_sample
    # the knots held by no limit (off their range, between rates that are not at theirs):
    # small changes of those keep the plan feasible; a descent among them would show
    k = p.knots
    rate_at = np.abs(np.diff(np.append(k, k[0]))) >= wide.delta_max / per * (1 - 1e-6)
    free = (np.abs(k) < wide.du_max * (1 - 1e-6)) & ~rate_at & ~np.roll(rate_at, 1)
    assert free.sum() >= 20
    for _ in range(400):
        d = rng.normal(size=k.size) * 1e-5 * free
        knots = k + d
        rate = np.diff(np.append(knots, knots[0]))
        if np.any(np.abs(knots) > wide.du_max) or np.any(np.abs(rate) > wide.delta_max / per):
            continue
        cmd = AdjustedCommand(ref, T0, front.span, front.knot_t, knots, front.hold)
        res = run_closed_loop(system, cmd, substeps=10, **RUN)
        if np.any(np.abs(res.u) > wide.u_max):
            continue
        track, drv = _figures(res, ref)
        assert track**2 + lam * drv**2 >= J0 * (1 - 1e-6)
        tried += 1
        if tried == 25:
            break
    assert tried == 25


def test_the_set_point_mpc_lies_above_it():
    """The guarded class's own member: the MPC at several fixed rho (each run from rest, the
    figures over its steady window) never tracks better than the front at its driver RMS."""
    system, ref = _motor(), Sine(0.3, 2.0)
    front = _front(system, ref)
    mpc = setpoint_mpc(system, Ts=TS, horizon=20, hold="foh", limits=LIMITS,
                       weights={"i": 1.0}, state_max={"i": 2.0})  # fmt: skip
    for rho in (1.0, 30.0, 1e3, 1e5):
        res = run_closed_loop(system, ref, controller=mpc, rho=rho, substeps=10, **RUN)
        track, drv = _figures(res, ref)
        assert track >= front.at_driver_rms(drv).tracking_rms * (1 - 1e-3)


def test_a_state_limit_is_held_on_the_grid():
    """A current limit that cuts the least-tracking plan: the plan keeps |i| within it at every
    grid point (constraint generation), and costs tracking for it; one that no adjustment
    within |Δu| <= du_max can keep is reported infeasible, not answered with a plan."""
    system, ref = _motor(), Sine(0.3, 2.0)
    free = _front(system, ref).solve(0.0)
    peak = float(np.abs(_front(system, ref).states(free)[:, 2]).max())
    front = _front(system, ref, state_limits={"i": 0.95 * peak})
    p = front.solve(0.0)
    assert p.status.value == "optimal"
    assert np.abs(front.states(p)[:, 2]).max() <= 0.95 * peak * (1 + 1e-7)
    assert p.tracking_rms > free.tracking_rms
    tight = _front(system, ref, state_limits={"i": 0.5 * peak}).solve(0.0)
    assert tight.status.value == "infeasible"


def test_an_aperiodic_duty_is_bounded_over_its_window():
    """A band-limited aperiodic command: the window's first state is free (a relaxation of
    any history), so the MPC from rest still lies above the front."""
    system = _motor()
    ref = Aperiodic(amplitude=0.25, bandwidth_hz=1.0, seed=3)
    front = _front(system, ref)
    assert not front.periodic
    mpc = setpoint_mpc(system, Ts=TS, horizon=20, hold="foh", limits=LIMITS,
                       weights={"i": 1.0}, state_max={"i": 2.0})  # fmt: skip
    for rho in (1.0, 1e3):
        res = run_closed_loop(system, ref, controller=mpc, rho=rho, substeps=10, **RUN)
        track, drv = _figures(res, ref)
        assert track >= front.at_driver_rms(drv).tracking_rms * (1 - 1e-3)


def test_windows_it_cannot_take_are_refused():
    system = _motor()
    assert _front(system, Sine(0.3, 3.0)).knot_t.size >= 100  # 33.3 samples: three periods
    with pytest.raises(ConfigError, match="orbit in whole samples"):
        _front(system, Sine(0.3, 1 / 0.01234567))  # 1.2345... samples: never whole
    with pytest.raises(ConfigError, match="knots and"):
        limit_front(system, Aperiodic(amplitude=0.2, bandwidth_hz=1.0), LIMITS, driver="i",
                    Ts=TS, t_from=0.0, t_to=200.0)  # fmt: skip
    with pytest.raises(ConfigError, match="not a state"):
        limit_front(system, Sine(0.3, 2.0), LIMITS, driver="x", Ts=TS, t_from=0, t_to=1)
