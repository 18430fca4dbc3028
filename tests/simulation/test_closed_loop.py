"""The sampled-data closed loop: against scipy, the limits, Theorem 5.1, Fig. 7.6, §7.2.3.2."""

import numpy as np
import pytest
import scipy.signal

from prolong.analysis import check_constraints, efficiency
from prolong.control import SetpointMPC
from prolong.simulation import Aperiodic, Sine, run_closed_loop
from prolong.systems import discretize

DEG = np.pi / 180
SINE_2HZ = Sine(60 * DEG, 2.0)


CURRENT_LIMIT = ([-20.0] + [-np.inf] * 4, [20.0] + [np.inf] * 4)


def _mpc(plant, weights, limits, hold, state_limits=CURRENT_LIMIT, **kw):
    Q, R = weights
    return SetpointMPC(
        discretize(plant, 0.02, hold), 5, Q, R, limits, state_limits=state_limits, **kw
    )


def _pair(plant, mpc, ref, mode, rho, duration=3.0, load=None):
    kw = dict(duration=duration, Ts=0.02, mode=mode, load=load)
    nominal = run_closed_loop(plant, ref, hold=mpc.hold, **kw)
    return nominal, run_closed_loop(plant, ref, controller=mpc, rho=rho, **kw)


def test_nominal_continuous_loop_agrees_with_scipy_lsim(plant):
    def load(t):
        return 10.0 * (np.asarray(t) > 0.5)

    res = run_closed_loop(
        plant, SINE_2HZ, duration=1.0, Ts=0.02, mode="continuous", load=load, substeps=200
    )
    sys = scipy.signal.StateSpace(
        plant.A, np.hstack([plant.B_r, plant.B_v]), plant.C, np.zeros((5, 2))
    )
    u = np.column_stack([SINE_2HZ(res.t), load(res.t)])
    _, _, x_ref = scipy.signal.lsim(sys, u, res.t, interp=True)
    scale = np.abs(x_ref).max(axis=0)
    np.testing.assert_allclose(res.x / scale, x_ref / scale, atol=1e-8)


@pytest.mark.parametrize(
    "mode,hold",
    [("discrete", "zoh"), ("discrete", "foh"), ("continuous", "zoh"), ("continuous", "foh")],
)
@pytest.mark.parametrize(
    "ref",
    [SINE_2HZ, Sine(60 * DEG, 0.5), Aperiodic(60 * DEG, 3.0, seed=2)],
    ids=["sine2", "sine0.5", "aperiodic"],
)
def test_every_limit_holds_at_every_step_and_theorem_5_1(plant, weights, limits, mode, hold, ref):
    """Table 7.1 at every grid point. The dissertation's ZOH on the continuous plant may break
    the current limit (each step of Δu kicks the current loop; 42 A spikes at 2 Hz)."""
    mpc = _mpc(plant, weights, limits, hold)
    nominal, rec = _pair(plant, mpc, ref, mode, rho=1e5)
    setpoint = check_constraints(rec, limits, tol=1e-12)
    assert setpoint.ok, setpoint
    with_current = check_constraints(rec, limits, state=0, state_limit=20.0, tol=1e-12)
    if not (mode == "continuous" and hold == "zoh"):
        assert with_current.ok, with_current
    assert setpoint.max_abs_delta_u > 0.9 * limits.du_max  # the limits are used
    assert set(rec.status_counts()) <= {"ok", "state_limit_relaxed"}
    # Theorem 5.1: the output moves by no more than the adjustment bound
    shift = np.abs(rec.x[:, 3] - nominal.x[:, 3]).max()
    assert shift <= limits.du_max * (1 + 1e-9)


def test_discrete_matched_case_reproduces_section_7_2_3_2(plant, weights, limits):
    """§7.2.3.2 / Fig. 7.6: 2 Hz, 60 deg, p = 5, Ts = 0.02 s, high rho: eta_high = 0.19."""
    mpc = _mpc(plant, weights, limits, "zoh")
    nominal, rec = _pair(plant, mpc, SINE_2HZ, "discrete", rho=1e5)
    assert efficiency(nominal, rec, state=0, t_from=1.0) == pytest.approx(0.19, abs=0.01)


def test_continuous_plant_zoh_heats_foh_helps(plant, weights, limits):
    """On the continuous plant ZOH steps of Δu kick the current loop; FOH does not. η (on the
    samples) is negative with ZOH, and the mean-square current over the fine grid, which the
    kicks between the samples dominate, rises by more than 10 %."""
    eta, fine, peak = {}, {}, {}
    for hold in ("zoh", "foh"):
        nominal, rec = _pair(
            plant, _mpc(plant, weights, limits, hold), SINE_2HZ, "continuous", rho=1e4
        )
        eta[hold] = efficiency(nominal, rec, state=0, t_from=1.0)
        fine[hold] = 1.0 - rec.mean_square(0, 1.0) / nominal.mean_square(0, 1.0)
        peak[hold] = np.abs(rec.x[:, 0]).max()
    assert eta["zoh"] < 0.0 and fine["zoh"] < -0.1
    assert eta["foh"] >= 0.15 and fine["foh"] >= 0.15
    assert peak["zoh"] > 20.0 > peak["foh"]


@pytest.mark.parametrize("mode,hold", [("discrete", "zoh"), ("continuous", "foh")])
@pytest.mark.parametrize("f", [0.5, 2.0, 8.0])
def test_eta_does_not_decrease_with_rho(plant, weights, limits, mode, hold, f):
    """Fig. 7.6: dη/dρ >= 0 and η saturates; tolerance 2e-3 in η between neighbours."""
    mpc = _mpc(plant, weights, limits, hold, state_limits=None)  # Fig. 7.6 has no current limit
    ref = Sine(60 * DEG, f)
    nominal = run_closed_loop(plant, ref, duration=3.0, Ts=0.02, mode=mode, hold=hold)
    etas = []
    for rho in [0.0, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5]:
        rec = run_closed_loop(plant, ref, duration=3.0, Ts=0.02, mode=mode, controller=mpc, rho=rho)
        etas.append(efficiency(nominal, rec, state=0, t_from=1.0))
    assert etas[0] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(etas) >= -2e-3), etas
    assert etas[-1] > 0.05
    assert abs(etas[-1] - etas[-2]) < 0.01  # saturated


def test_load_feed_forward_keeps_limits(plant, weights, limits):
    def load(t):
        return np.full(np.shape(t), 50.0)

    # start at the crest (zero slope): a sine switched on at full slope under 50 in*lbf drives
    # the nominal loop to 22.8 A in the first millisecond, before the MPC can act
    cosine = Sine(60 * DEG, 2.0, phase=np.pi / 2)
    mpc = _mpc(plant, weights, limits, "foh")
    nominal, rec = _pair(plant, mpc, cosine, "continuous", rho=1e4, load=load)
    assert check_constraints(rec, limits, state=0, state_limit=20.0, tol=1e-12).ok
    # §7.8: the load offsets the current by ~7.56 A and lowers eta (0.056 at 50 in*lbf)
    assert np.mean(nominal.x[nominal.t > 1.0, 0]) == pytest.approx(7.56, abs=0.05)
    eta = efficiency(nominal, rec, state=0, t_from=1.0)
    assert (
        0.0
        < eta
        < efficiency(*_pair(plant, mpc, cosine, "continuous", rho=1e4), state=0, t_from=1.0)
    )


def _passthrough(k, x):
    return x  # a sensor that changes nothing, but takes every step off the compiled path


@pytest.mark.parametrize("mode", ["continuous", "discrete"])
@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_compiled_stretches_equal_the_plain_steps(plant, weights, limits, mode, hold):
    """The compiled stretches (simulation._fast.run_guarded) against the plain path, which
    every step takes when a sensor is given: the same run, to round-off."""
    ref = Sine(amplitude=30 * DEG, frequency_hz=2.0)
    kw = dict(duration=1.5, Ts=0.02, mode=mode, rho=1e3, load=10.0, substeps=20)
    fast = run_closed_loop(plant, ref, controller=_mpc(plant, weights, limits, hold), **kw)
    plain = run_closed_loop(
        plant, ref, controller=_mpc(plant, weights, limits, hold), sensor=_passthrough, **kw
    )
    assert fast.status == plain.status
    np.testing.assert_allclose(fast.delta_u_k, plain.delta_u_k, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.x, plain.x, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(fast.u, plain.u, rtol=0, atol=1e-12)


def test_a_stretch_hands_over_to_the_guard_and_back(plant, weights, limits):
    """A reference with NaN gaps sends single steps to the guard (fallback_input) in the
    middle of compiled stretches: the guard must resume from the state the stretch left
    it in (rate limit, last sample), exactly as when every step is plain."""

    class Gappy:
        max_frequency_hz = 2.0

        def __call__(self, t):
            r = 30 * DEG * np.sin(2 * np.pi * 2.0 * np.asarray(t, dtype=float))
            return np.where((np.asarray(t) > 0.5) & (np.asarray(t) < 0.53), np.nan, r)

    kw = dict(duration=1.5, Ts=0.02, rho=1e4, substeps=20)
    fast = run_closed_loop(plant, Gappy(), controller=_mpc(plant, weights, limits, "foh"), **kw)
    plain = run_closed_loop(
        plant, Gappy(), controller=_mpc(plant, weights, limits, "foh"), sensor=_passthrough, **kw
    )
    assert "fallback_input" in fast.status_counts()
    assert fast.status == plain.status
    np.testing.assert_allclose(fast.delta_u_k, plain.delta_u_k, rtol=0, atol=1e-12)
    du = np.diff(np.concatenate([[0.0], fast.delta_u_k]))
    assert np.all(np.abs(du) <= limits.delta_max + 1e-12)


def test_supervised_stretches_equal_the_plain_steps():
    """With a supervisor the compiled stretches stop at each evaluation; the run equals the
    plain one (every step in Python, forced by a sensor that changes nothing): the same ρ
    decisions, statuses and trajectories."""
    from prolong.app import builder as runner
    from prolong.app.scenario import default_scenario
    from prolong.supervision.supervisor import LowLevelSupervisor

    s = default_scenario()
    cfg = s.config.supervisor
    runs = []
    for sensor in (None, _passthrough):
        guard, _, _ = runner.build_controller(s)
        sup = LowLevelSupervisor(
            law=runner.build_law(cfg),
            phm=runner.build_phm(s),
            t_mission_h=s.config.mission.t_mission_h,
            period=25,
            rho0=cfg.rho0,
            cost_state=0,
            rng=np.random.default_rng(0),
        )
        runs.append(
            run_closed_loop(
                s.system,
                runner.build_reference(s),
                duration=8.0,
                Ts=0.02,
                controller=guard,
                supervisor=sup,
                sensor=sensor,
                substeps=20,
            )
        )
    fast, plain = runs
    assert len(set(fast.rho_k)) > 3  # the supervisor did move ρ
    np.testing.assert_array_equal(fast.rho_k, plain.rho_k)
    assert fast.status == plain.status
    np.testing.assert_allclose(fast.x, plain.x, rtol=1e-9, atol=1e-10)


def test_a_run_that_would_not_fit_in_memory_is_refused_before_it_allocates(plant, monkeypatch):
    """Issue 15 (memory budget): Ts = 1e-6 over 60 s, or 100,000 substeps, used to ask for
    tens to hundreds of GiB and die; now a named error, at once."""
    from prolong.errors import ConfigError

    with pytest.raises(ConfigError, match=r"memory budget.*duration, the substeps or raise Ts"):
        run_closed_loop(plant, SINE_2HZ, duration=60.0, Ts=1e-6)
    with pytest.raises(ConfigError, match="100,000 fine steps"):
        run_closed_loop(plant, SINE_2HZ, duration=5.0, Ts=0.02, substeps=100_000)
    monkeypatch.setenv("PROLONG_MEMORY_BUDGET_GB", "0.001")
    with pytest.raises(ConfigError, match="budget of 0.0 GiB"):
        run_closed_loop(plant, SINE_2HZ, duration=5.0, Ts=0.02)
    monkeypatch.setenv("PROLONG_MEMORY_BUDGET_GB", "lots")
    with pytest.raises(ConfigError, match="PROLONG_MEMORY_BUDGET_GB"):
        run_closed_loop(plant, SINE_2HZ, duration=1.0, Ts=0.02)


@pytest.mark.parametrize(
    ("mode", "supervised"),
    [("continuous", True), ("continuous", False), ("discrete", True), ("continuous", None)],
)
def test_a_long_run_in_blocks_equals_the_whole_run_where_it_is_kept(monkeypatch, mode, supervised):
    """#15, item 2: a run past BLOCK_POINTS is simulated block by block and keeps only the
    fine grid from record_from on. Against the same run kept whole: the kept grid, every
    sample, every status and ρ are identical, and the extremes of the dropped start are the
    whole run's."""
    import prolong.simulation.closed_loop as cl
    from prolong.app.builder import build_controller, build_phm, build_reference
    from prolong.app.scenario import parse_scenario
    from prolong.supervision.adaptation import InflectionSearch
    from prolong.supervision.supervisor import LowLevelSupervisor

    sc = parse_scenario({"plant": {"mode": mode, "substeps": 20}, "supervisor": {"law": "off"}})

    def run(record_from):
        guard, _, _ = build_controller(sc)
        if supervised is None:  # the production loop alone
            guard = None
        sup = None
        if supervised:
            sup = LowLevelSupervisor(
                law=InflectionSearch(rho_min=1.0, rho_max=1e5, gain=1.0, variance=1e-2,
                                     threshold=1e-3),
                phm=build_phm(sc), t_mission_h=4700.0, period=25,
                rng=np.random.default_rng(0), cost_state=0,
            )  # fmt: skip
        return cl.run_closed_loop(
            sc.system, build_reference(sc), duration=3.0, Ts=0.02, mode=mode,
            controller=guard, rho=1e4, load=0.0, substeps=20, supervisor=sup,
            record_from=record_from,
        )  # fmt: skip

    whole = run(None)
    points = 200 if mode == "continuous" else 16  # blocks of 10 and 16 samples
    monkeypatch.setattr(cl._Recorder, "BLOCK_POINTS", points)
    part = run(2.0)
    block_s = points // (20 if mode == "continuous" else 1) * 0.02
    assert part.unrecorded is not None and part.t[0] <= 2.0 < part.t[0] + block_s + 1e-9
    n0 = whole.t.size - part.t.size
    np.testing.assert_array_equal(part.t, whole.t[n0:])
    for name in ("x", "r", "delta_u", "u", "v"):
        np.testing.assert_array_equal(getattr(part, name), getattr(whole, name)[n0:], name)
    for name in ("delta_u_k", "rho_k", "iterations", "clipped"):
        np.testing.assert_array_equal(getattr(part, name), getattr(whole, name), name)
    assert part.status == whole.status
    for j in range(whole.x.shape[1]):
        assert part.max_abs(j) == float(np.abs(whole.x[:, j]).max())
        assert part.max_abs_error(j) == float(np.abs(whole.r - whole.x[:, j]).max())
    assert part.unrecorded.u_max == float(whole.u[: n0 + 1].max())
