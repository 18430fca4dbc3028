"""Speed measured against peers in the same run (``prolong bench``, ``benchmarks/``).

* controller step latency (the whole ``SetpointMPC.step``; and the guarded step as the
  closed loop calls it) at p = 5, 10, 20, 50, beside the bare daqp update+solve on the
  same data (the floor), the same QP through cvxpy
  (OSQP, parametrized, warm-started; optional extra ``bench``) and through
  ``scipy.optimize.minimize`` (SLSQP);
* Monte Carlo RUL to failure for 1000 uncertain actuators, with its error against
  step-by-step integration;
* closed-loop throughput on the continuous plant (simulated seconds per wall second);
* the exported C step (:mod:`prolong.codegen.bench`) beside the numba step and DAQP's C
  solve, and its code size.

Numbers are medians on this machine; ratios compare peers measured in the same run.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from prolong.experiments._common import PLANT, TS, mpc, sine

__all__ = ["bench_controller", "bench_rul", "bench_throughput", "run_bench"]


@dataclass(frozen=True, eq=False)
class _Recorded:
    """One step's QP data and the inputs that produced it."""

    f: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    x: np.ndarray
    r: np.ndarray
    du: float


def _record(p: int, steps: int) -> tuple[Any, list[_Recorded], np.ndarray]:
    """Run the product's MPC (FOH, current limit) on its sampled model; record every QP."""
    m = mpc("foh", p, current_limit=True)
    model = m.model
    ref = sine()
    x = PLANT.steady_state([0.0])
    du = 0.0
    qps, times = [], np.empty(steps)
    for k in range(steps):
        t = k * TS
        r = ref(t + TS * np.arange(p + 1))
        t0 = time.perf_counter_ns()
        st = m.step(x, r, du_prev=du, rho=1e3)
        times[k] = time.perf_counter_ns() - t0
        qp = m.problem(x, r, du_prev=du, rho=1e3)
        lower = np.concatenate([qp.lb, qp.A_lb])
        upper = np.concatenate([qp.ub, qp.A_ub])
        qps.append(_Recorded(qp.f, lower, upper, x.copy(), r.copy(), du))
        x = model.Ad @ x + model.Br0[:, 0] * (r[0] + du) + model.Br1[:, 0] * (r[1] + st.delta_u)
        du = st.delta_u
    return m, qps, times


def _floor(m: Any, qps: list[_Recorded]) -> float:
    import daqp

    d = daqp.Model()
    sense = m._solver._sense
    q0 = qps[0]
    d.setup(
        np.ascontiguousarray(m.hessian(1e3)),
        q0.f,
        np.ascontiguousarray(m._A),
        q0.upper,
        q0.lower,
        sense,
    )
    out = np.empty(len(qps))
    for k, q in enumerate(qps):
        t0 = time.perf_counter_ns()
        d.update(f=q.f, bupper=q.upper, blower=q.lower)
        d.solve()
        out[k] = time.perf_counter_ns() - t0
    return float(np.median(out)) / 1e3


def _cvxpy(m: Any, qps: list[_Recorded], steps: int) -> float | None:
    try:
        import cvxpy as cp
    except ImportError:
        return None
    p = m.horizon
    H = m.hessian(1e3)
    A = m._A
    z = cp.Variable(p)
    f = cp.Parameter(p)
    lb, ub = cp.Parameter(p), cp.Parameter(p)
    alb, aub = cp.Parameter(A.shape[0]), cp.Parameter(A.shape[0])
    prob = cp.Problem(
        cp.Minimize(0.5 * cp.quad_form(z, cp.psd_wrap(H)) + f @ z),
        [z >= lb, z <= ub, A @ z >= alb, A @ z <= aub],
    )
    out = []
    for q in qps[:steps]:
        t0 = time.perf_counter_ns()
        qp = m.problem(q.x, q.r, du_prev=q.du, rho=1e3)  # the obvious way: build, then solve
        f.value, lb.value, ub.value = qp.f, qp.lb, qp.ub
        alb.value = np.maximum(qp.A_lb, -1e9)
        aub.value = np.minimum(qp.A_ub, 1e9)
        prob.solve(solver=cp.OSQP, warm_start=True, eps_abs=1e-7, eps_rel=1e-7)
        out.append(time.perf_counter_ns() - t0)
    return float(np.median(out)) / 1e3


def _slsqp(m: Any, qps: list[_Recorded], steps: int) -> float:
    from scipy.optimize import minimize

    H, A = m.hessian(1e3), m._A
    out = []
    z0 = np.zeros(m.horizon)
    for q in qps[:steps]:
        t0 = time.perf_counter_ns()
        qp = m.problem(q.x, q.r, du_prev=q.du, rho=1e3)
        lo, hi = np.maximum(qp.A_lb, -1e9), np.minimum(qp.A_ub, 1e9)
        f = qp.f

        def above(z: np.ndarray, lo: np.ndarray = lo) -> np.ndarray:
            return A @ z - lo

        def below(z: np.ndarray, hi: np.ndarray = hi) -> np.ndarray:
            return hi - A @ z

        cons = [
            {"type": "ineq", "fun": above, "jac": lambda z: A},
            {"type": "ineq", "fun": below, "jac": lambda z: -A},
        ]
        res = minimize(
            lambda z, f=f: 0.5 * z @ H @ z + f @ z,
            z0,
            jac=lambda z, f=f: H @ z + f,
            bounds=list(zip(qp.lb, qp.ub, strict=True)),
            constraints=cons,
            method="SLSQP",
            options={"ftol": 1e-10, "maxiter": 200},
        )
        z0 = res.x
        out.append(time.perf_counter_ns() - t0)
    return float(np.median(out)) / 1e3


def bench_controller(horizons: tuple[int, ...], steps: int, peer_steps: int) -> dict[str, Any]:
    """Step latency [µs] of prolong's MPC and of its peers on the same problems."""
    rep: dict[str, Any] = {}
    for p in horizons:
        m, qps, times = _record(p, steps)
        ours = float(np.median(times[min(100, steps // 10) :])) / 1e3
        rep[f"mpc_step_us_p{p}"] = ours
        rep[f"qp_floor_us_p{p}"] = _floor(m, qps)
        rep[f"mpc_step_over_floor_p{p}"] = ours / rep[f"qp_floor_us_p{p}"]
        cv = _cvxpy(m, qps, peer_steps)
        if cv is not None:
            rep[f"cvxpy_step_us_p{p}"] = cv
            rep[f"mpc_step_speedup_vs_cvxpy_p{p}"] = cv / ours
        sl = _slsqp(m, qps, max(10, peer_steps // 2) if p <= 10 else 5)  # ~1 s/solve at p = 50
        rep[f"slsqp_step_us_p{p}"] = sl
        rep[f"mpc_step_speedup_vs_slsqp_p{p}"] = sl / ours
    return rep


def bench_rul(samples: int = 1000, repeats: int = 5) -> dict[str, Any]:
    """Monte Carlo RUL to failure: wall time and error against brute-force integration."""
    from prolong.plants.ema_studies import rul_monte_carlo
    from prolong.prognostics.batch import life_batch_h
    from prolong.prognostics.winding import HOUR, WindingInsulationModel, WindingParameters, preset

    params = preset("dissertation_table_7_3")
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = rul_monte_carlo(np.random.default_rng(0), samples=samples, params=params)
        best = min(best, time.perf_counter() - t0)
    # brute force for a few samples: step through one hour of the duty and compare damage
    errs = []
    for s in range(3):
        amp = float(res.amplitude_A[s])
        M = 200
        dt = 0.5 / M
        t = np.arange(int(HOUR / dt) + 1) * dt
        i2 = (amp * np.sin(2 * np.pi * 2.0 * t)) ** 2
        model = WindingInsulationModel(params)
        _, L, _ = model.simulate(i2, dt, 300.0)
        prm = {k: np.array([getattr(params, k)]) for k in WindingParameters.__dataclass_fields__}
        life = float(life_batch_h(i2[None, :M], 0.5, 300.0, prm)[0])
        errs.append(abs(L[-1] - 1.0 / life) / (1.0 / life))
    return {
        "rul_mc_1000_s": best,
        "rul_mc_samples": samples,
        "rul_mc_error_vs_brute_force": float(max(errs)),
        "rul_mc_t_lb_h": res.estimate.t_lb,
        "rul_mc_t_ub_h": res.estimate.t_ub,
    }


def bench_progpy(samples: int) -> dict[str, Any]:
    """The same Monte Carlo to failure through NASA ProgPy's MonteCarlo predictor (optional).

    ProgPy cannot step the 7.5 s thermal state over thousands of hours, so it gets the
    hand-made cycle average: each sample's mean damage rate (from prolong's periodic orbit)
    as a constant state, integrated with one-day steps until L = 1.
    """
    try:
        from progpy import PrognosticsModel
        from progpy.predictors import MonteCarlo
        from progpy.uncertain_data import UnweightedSamples
    except ImportError:
        return {}
    from prolong.plants.ema_studies import rul_monte_carlo
    from prolong.prognostics.winding import HOUR, preset

    t0 = time.perf_counter()
    ours = rul_monte_carlo(
        np.random.default_rng(0), samples=samples, params=preset("dissertation_table_7_3")
    )
    t_ours = time.perf_counter() - t0

    class Winding(PrognosticsModel):
        inputs: ClassVar[list[str]] = []
        states: ClassVar[list[str]] = ["L", "k"]
        outputs: ClassVar[list[str]] = ["L"]
        events: ClassVar[list[str]] = ["insulation_failure"]
        default_parameters: ClassVar[dict[str, Any]] = {"x0": {"L": 0.0, "k": 1e-8}}

        def dx(self, x: Any, u: Any) -> Any:
            return self.StateContainer(np.array([[x["k"]], [0.0]]))

        def output(self, x: Any) -> Any:
            return self.OutputContainer(np.array([[x["L"]]]))

        def event_state(self, x: Any) -> dict[str, float]:
            return {"insulation_failure": max(0.0, 1.0 - x["L"])}

        def threshold_met(self, x: Any) -> dict[str, bool]:
            return {"insulation_failure": x["L"] >= 1.0}

    model = Winding(process_noise=0)
    rates = 1.0 / (ours.lives_h * HOUR)
    start = UnweightedSamples([{"L": 0.0, "k": float(r)} for r in rates])
    t0 = time.perf_counter()
    res = MonteCarlo(model).predict(
        start, lambda t, x=None: model.InputContainer({}), dt=86400.0, save_freq=1e12, horizon=1e12
    )
    t_progpy = time.perf_counter() - t0
    toe_h = np.array([e["insulation_failure"] for e in res.time_of_event]) / HOUR
    return {
        "progpy_mc_s": t_progpy,
        "progpy_samples": samples,
        "rul_mc_speedup_vs_progpy": t_progpy / t_ours,
        "progpy_max_relative_difference": float(np.max(np.abs(toe_h / ours.lives_h - 1))),
    }


def bench_throughput(duration_s: float = 10.0, repeats: int = 5) -> dict[str, Any]:
    """Simulated seconds per wall second of the guarded MPC on the continuous plant
    (X-38, 100 fine steps per sample, the whole result on the fine grid): the median of
    ``repeats`` runs of one controller set-up (fresh copies), beside the nominal loop."""
    from prolong.control.guard import GuardedController
    from prolong.simulation.closed_loop import run_closed_loop

    guard = GuardedController(mpc("foh"))
    run_closed_loop(PLANT, sine(), duration=0.1, Ts=TS, controller=guard.fresh(), rho=1e3)

    def wall(controller: Any) -> float:
        t0 = time.perf_counter()
        run_closed_loop(PLANT, sine(), duration=duration_s, Ts=TS, controller=controller, rho=1e3)
        return time.perf_counter() - t0

    guarded = float(np.median([wall(guard.fresh()) for _ in range(repeats)]))
    nominal = float(np.median([wall(None) for _ in range(repeats)]))
    return {
        "closed_loop_sim_s_per_wall_s": duration_s / guarded,
        "nominal_loop_sim_s_per_wall_s": duration_s / nominal,
    }


def bench_guarded(horizon: int = 5, steps: int = 10_000) -> dict[str, Any]:
    """Latency [µs] of the whole guarded step (safety envelope around the MPC) in the
    closed loop's own use: measurement, preview with interval extremes, ρ."""
    from prolong.simulation.closed_loop import _Schedule, _zero_load

    guard = _guarded_factory()
    model, ref = guard.mpc.model, sine()
    x, du = PLANT.steady_state([0.0]), 0.0
    times = np.empty(steps)
    sched = _Schedule.over(ref, _zero_load, TS, 20, steps, horizon, 1)
    for k in range(steps):
        r, v, r_hi, r_lo = sched.preview(k)
        t0 = time.perf_counter_ns()
        st = guard.step(x, r, v, rho=1e3, r_interval_max=r_hi, r_interval_min=r_lo)
        times[k] = time.perf_counter_ns() - t0
        x = model.Ad @ x + model.Br0[:, 0] * (r[0] + du) + model.Br1[:, 0] * (r[1] + st.delta_u)
        du = st.delta_u
    return {f"guarded_step_us_p{horizon}": float(np.median(times[100:])) / 1e3}


def _guarded_factory() -> Any:
    from prolong.control.guard import GuardedController

    return GuardedController(mpc("foh", current_limit=True))


def bench_batch(plants: int, duration_s: float, workers: int) -> dict[str, Any]:
    """Uncertain plants in closed loop at once (:func:`prolong.simulation.batch.run_batch`)."""
    from prolong.plants.ema import EMAParameterBatch, sample_parameters
    from prolong.simulation.batch import run_batch

    batch = sample_parameters(np.random.default_rng(0), plants)

    def run(b: EMAParameterBatch, duration: float, w: int) -> float:
        t0 = time.perf_counter()
        run_batch(
            b,
            sine(),
            duration=duration,
            Ts=TS,
            controller_factory=_guarded_factory,
            rho=1e3,
            workers=w,
        )
        return time.perf_counter() - t0

    run(EMAParameterBatch(names=batch.names, values=batch.values[:2]), 0.1, 1)  # warm up
    wall = run(batch, duration_s, workers)
    return {
        "batch_plants": plants,
        "batch_duration_s": duration_s,
        "batch_workers": workers,
        "batch_wall_s": wall,
        "batch_plant_s_per_wall_s": plants * duration_s / wall,
        "batch_1000x10s_estimate_s": 1000 * 10.0 / (plants * duration_s / wall),
        **({"batch_1000x10s_s": wall} if (plants, duration_s) == (1000, 10.0) else {}),
    }


def bench_sweep(points: int = 16) -> dict[str, Any]:
    """A sweep of ``points`` default X-38 runs (frequency x amplitude) on a Dask
    ``LocalCluster`` of 1 and of 2 worker processes: the wall time from submission to the
    last result (the cluster's start, a constant cost, is reported beside it)."""
    import tempfile
    from pathlib import Path

    from prolong.app.sweep import compute_points, dask_client, parse_sweep

    n_f = 4 if points >= 16 else 2
    n_a = max(1, points // n_f)
    spec = {
        "grid": {
            "reference.frequency_hz": [1.0 + 0.5 * i for i in range(n_f)],
            "reference.amplitude_deg": [30.0 + 30.0 * k / max(1, n_a - 1) for k in range(n_a)],
        }
    }
    sweep = parse_sweep(spec, source="<bench>", base_dir=Path(tempfile.gettempdir()))
    walls, starts = {}, {}
    for n in (1, 2):
        t0 = time.perf_counter()
        client, cluster = dask_client(None, n)  # the sweep's own local cluster
        try:
            starts[n] = time.perf_counter() - t0
            client.run(_warm_worker)
            t1 = time.perf_counter()
            compute_points(client, sweep.points, lambda res: None)
            walls[n] = time.perf_counter() - t1
        finally:
            client.close()
            cluster.close()
    return {
        "sweep_points": len(sweep.points),
        "sweep_1_worker_s": walls[1],
        "sweep_2_workers_s": walls[2],
        "sweep_speedup_2_workers": walls[1] / walls[2],
        "sweep_cluster_start_s": starts[2],
    }


def _warm_worker() -> None:
    """Imports and compiled kernels loaded on a worker before the clock starts."""
    from prolong.app.runner import run_scenario
    from prolong.app.scenario import parse_scenario

    s = parse_scenario({"simulation": {"duration_s": 0.5, "steady_from_s": 0.2}})
    run_scenario(s)


def bench_import(repeats: int = 5) -> dict[str, Any]:
    """Wall time of ``python -c "import prolong"`` and of ``prolong --help`` (fresh
    interpreters, median of ``repeats``)."""
    import subprocess
    import sys

    def wall(args: list[str]) -> float:
        out = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            subprocess.run(args, check=True, capture_output=True)
            out.append(time.perf_counter() - t0)
        return float(np.median(out))

    help_code = "import sys; from prolong.cli import main; sys.argv = ['prolong', '--help']; main()"
    return {
        "import_s": wall([sys.executable, "-c", "import prolong"]),
        "help_s": wall([sys.executable, "-c", help_code]),
    }


def bench_hierarchy(duration_s: float = 30.0) -> dict[str, Any]:
    """The tiers of §4.2 on the two-rudder case (examples/two_rudders, right rudder at
    0.45 damage: mission adaptation): the nominal split's runs and their forecasts, one
    escalation decision on them (a redistribution and a mission-adaptation plan, no new
    simulation), the whole supervised run, and beside them the single-channel run."""
    import json

    from prolong.app import parse_scenario, run_scenario
    from prolong.app.hierarchy import run_hierarchy, tiers_of
    from prolong.supervision.redistribution import adapt_mission
    from prolong.supervision.search import Plan, SimulatedLives
    from prolong.supervision.tiers import _Runner

    data = json.loads(json.dumps(_TWO_RUDDERS))
    data["simulation"] = {"duration_s": duration_s, "steady_from_s": duration_s - 2.0}
    s = parse_scenario(data)
    t0 = time.perf_counter()
    out = run_hierarchy(s)
    whole = time.perf_counter() - t0
    one = {k: v for k, v in data.items() if k != "channels"}
    one["mission"] = {"t_mission_h": s.config.mission.t_mission_h}
    t0 = time.perf_counter()
    run_scenario(parse_scenario(one))
    single = time.perf_counter() - t0
    run = _Runner(
        *tiers_of(s),
        s.config.mission.t_mission_h,
        s.config.simulation.duration_s,
    )
    store = SimulatedLives(run.channels, run.phases, run.widest(), run.run_one)
    scales = np.ones(len(s.hierarchy.phases))
    t0 = time.perf_counter()
    store.simulate(Plan(run.nominal, scales))
    forecast = time.perf_counter() - t0
    phases = [p.phase for p in s.hierarchy.phases]
    t0 = time.perf_counter()
    run.allocate(store, scales)
    adapt_mission(phases, lambda sigma: run.allocate(store, sigma), run.T)
    decision = time.perf_counter() - t0
    return {
        "hierarchy_level": out.level,
        "hierarchy_run_s": whole,
        "hierarchy_single_channel_run_s": single,
        "hierarchy_run_over_single": whole / single,
        "hierarchy_nominal_runs_s": forecast,
        "hierarchy_decision_s": decision,
    }


def hot_mission_case() -> tuple[Any, Any]:
    """The hot case of the scheme's check: the default X-38 setup whose true actuator loses
    45 % of k_t and k_e at L = 1 and heats four times as much (its damage rate grows ~40x
    over the life), drawn from seed 3, time-compressed 1e3-fold (a life of ~2 h)."""
    import dataclasses

    from prolong.app import default_scenario
    from prolong.app.missions import mission_setup
    from prolong.plants.ema import COPPER_PER_K
    from prolong.prognostics.faults import ArrheniusThermal
    from prolong.simulation.continuous import compressed
    from prolong.simulation.population import ParameterDrift

    setup = mission_setup(default_scenario())
    drift = (ParameterDrift(parameter="R_tt", per_kelvin=COPPER_PER_K),
             *(ParameterDrift(parameter=p, per_damage=-0.45, damage_cap=1.0)
               for p in ("k_t", "k_e")))  # fmt: skip
    setup = dataclasses.replace(setup, population=dataclasses.replace(setup.population,
                                                                      drift=drift))  # fmt: skip
    truth = setup.population.draw(np.random.default_rng(3))
    fault = truth.fault
    assert isinstance(fault, ArrheniusThermal)
    hot = dataclasses.replace(fault, gain_K_per_unit2=4.0 * fault.gain_K_per_unit2)
    return setup, compressed(dataclasses.replace(truth, fault=hot), 1e3)


def default_mission_case() -> tuple[Any, Any]:
    """The default case of the scheme's check: the default X-38 setup's actuator drawn
    from seed 3, time-compressed 2e4-fold (a life of ~0.8 h)."""
    from prolong.app import default_scenario
    from prolong.app.missions import mission_setup
    from prolong.simulation.continuous import compressed

    setup = mission_setup(default_scenario())
    return setup, compressed(setup.population.draw(np.random.default_rng(3)), 2e4)


def bench_missions(pairs: int = 100, workers: int = 2) -> dict[str, Any]:
    """``prolong mission`` on the default X-38 case: one mission on one core, ``pairs``
    paired missions on ``workers`` Dask processes (and the 1,000 pairs of the issue's
    target, extrapolated), and the two-time-scale scheme against the continuous run to
    failure (:mod:`prolong.simulation.continuous`) of a time-compressed default and hot
    case, from cold."""
    from prolong.app import default_scenario
    from prolong.app.missions import mission_setup, run_mission_study
    from prolong.simulation.continuous import scheme_against_continuous
    from prolong.simulation.missions import one_mission

    s = default_scenario()
    setup = mission_setup(s)
    run_mission_study(s, 1, 0)  # compile and warm
    truths = [setup.population.draw(np.random.default_rng(k)) for k in range(4)]
    t0 = time.perf_counter()
    for k, truth in enumerate(truths):  # 8 missions, each to failure or 3 x the mission
        for flag in (False, True):
            one_mission(setup, truth, flag, np.random.default_rng(k))
    one = (time.perf_counter() - t0) / 8.0
    t0 = time.perf_counter()
    run_mission_study(s, pairs, 2, workers=workers)
    many = time.perf_counter() - t0
    default = scheme_against_continuous(*default_mission_case(), t_end_h=10.0)
    hot = scheme_against_continuous(*hot_mission_case(), t_end_h=20.0)
    return {
        "mission_one_s": one,
        "missions_pairs": pairs,
        "missions_workers": workers,
        "missions_pairs_s": many,
        "missions_1000_pairs_estimate_s": many / pairs * 1000.0,
        "two_scale_error_vs_continuous": default.error,
        "two_scale_error_vs_continuous_hot": hot.error,
        "two_scale_windows_vs_periods": [default.windows, default.periods],
    }


_TWO_RUDDERS: dict[str, Any] = {
    "reference": {"kind": "sine", "frequency_hz": 2.0, "amplitude_deg": 40.0},
    "mission": {
        "t_mission_h": 5000.0,
        "phases": [
            {"name": "cruise", "fraction": 0.7, "priority": 1},
            {"name": "training", "fraction": 0.3, "priority": 2, "amplitude_deg": 45.0,
             "min_scale": 0.5},
        ],
    },
    "supervisor": {"law": "inflection"},
    "channels": [{"name": "left"}, {"name": "right", "initial_damage": 0.45}],
}  # fmt: skip


def _bench_c(quick: bool) -> dict[str, Any]:
    from prolong.codegen.bench import bench_c

    return bench_c(2000 if quick else 10_000, 2 if quick else 5)


def run_bench(
    quick: bool = False, progress: Callable[[str, int, int], None] | None = None
) -> dict[str, Any]:
    """All benchmarks; ``quick`` uses fewer steps (the ratios are noisier).

    ``progress(name, done, total)`` before each part; Ctrl-C raises
    :class:`~prolong.errors.Interrupted` holding the numbers measured so far."""
    from prolong.errors import Interrupted

    horizons = (5, 10, 20, 50)
    parts: list[tuple[str, Callable[[], dict[str, Any]]]] = [
        (
            "controller",
            lambda: bench_controller(
                horizons, steps=2000 if quick else 10_000, peer_steps=50 if quick else 300
            ),
        ),
        ("guarded step", lambda: bench_guarded(steps=2000 if quick else 10_000)),
        ("C export", lambda: _bench_c(quick)),
        ("RUL Monte Carlo", lambda: bench_rul(repeats=2 if quick else 5)),
        ("ProgPy", lambda: bench_progpy(100 if quick else 1000)),
        ("closed loop", lambda: bench_throughput(2.0 if quick else 10.0)),
        (
            "batch",
            lambda: bench_batch(100, 2.0, 1) if quick else bench_batch(1000, 10.0, 2),
        ),
        ("sweep", lambda: bench_sweep(4 if quick else 16)),
        ("hierarchy", lambda: bench_hierarchy(10.0 if quick else 30.0)),
        ("missions", lambda: bench_missions(6 if quick else 100, 2)),
        ("import", bench_import),
    ]
    rep: dict[str, Any] = {"quick": quick}
    try:
        for i, (name, part) in enumerate(parts):
            if progress is not None:
                progress(name, i, len(parts))
            rep.update(part())
        if progress is not None:
            progress("done", len(parts), len(parts))
    except KeyboardInterrupt:
        rep["complete"] = False
        raise Interrupted(rep, "benchmark interrupted") from None
    rep["complete"] = True
    return rep
