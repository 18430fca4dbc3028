"""Whole missions of a scenario, counted (issue 13; docs/missions.md).

Each mission draws a true actuator and runs it by the two-time-scale scheme of
:mod:`prolong.simulation.two_scale` — fast windows of the closed loop on the drifting
plant (:mod:`prolong.app.mission_window`), jumps of hours between them — until it fails,
once without and once with reconfiguration, on worker processes when asked; the report
counts survival at the mission's end, reads failure-time quantiles off the Kaplan-Meier
curve and scores the PHM's predictions against the true failure times (ProgPy's metrics).
"""

from __future__ import annotations

import dataclasses
import math
import os
import signal
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong._environ import environment
from prolong._validation import FloatArray
from prolong.analysis.survival import (
    alpha_lambda,
    kaplan_meier,
    prognostic_horizon,
    relative_accuracy,
    survival_at,
)
from prolong.app.mission_window import (
    COPPER_PER_K,
    KT_LOSS,
    Sensors,
    _draw,
    _Mission,
    _Truth,
    check_missions,
)
from prolong.app.scenario import Scenario
from prolong.errors import ConfigError
from prolong.simulation.two_scale import MissionTrace, Spacing, simulate_mission

__all__ = ["COPPER_PER_K", "KT_LOSS", "MissionReport", "Sensors", "run_missions"]


@dataclass(frozen=True)
class MissionReport:
    """Counted survival of ``missions`` paired missions, nominal and reconfigured, and
    the two-time-scale scheme's error measured on the first (``scheme_error``)."""

    missions: int
    t_mission_h: float
    beta: float
    estimator: str
    nominal: tuple[MissionTrace, ...]
    reconfigured: tuple[MissionTrace, ...]
    scheme_error: float = math.nan

    def to_json(self) -> dict[str, Any]:
        """The keys of ``prolong mission --json`` (docs/missions.md)."""
        T = self.t_mission_h
        out: dict[str, Any] = {
            "missions": self.missions, "t_mission_h": T, "beta": self.beta,
            "estimator": self.estimator,
        }  # fmt: skip
        both = {"nominal": self.nominal, "reconfigured": self.reconfigured}
        for name, traces in both.items():
            failed = [tr.failed for tr in traces]
            times = [tr.t_failure_h for tr in traces]
            c = survival_at(T, failed, times)
            km = kaplan_meier(failed, times)
            out[f"survival_{name}"] = c.fraction
            out[f"survival_ci_{name}"] = list(c.ci)
            out[f"failure_time_quantiles_{name}_h"] = [
                _num(km.quantile(q)) for q in (0.05, 0.5, 0.95)
            ]
        every = (*self.nominal, *self.reconfigured)
        for name, traces in (*both.items(), ("", every)):
            out["rul_coverage" + (f"_{name}" if name else "")] = _coverage(traces)
        out.update(_metrics(every))
        est = [(tr.damage_estimate - tr.damage, tr.damage_estimate_std) for tr in every]
        err = np.concatenate([e for e, _ in est]) if est else np.zeros(0)
        sd = np.concatenate([s for _, s in est]) if est else np.zeros(0)
        ok = np.isfinite(err)
        out["damage_error_rms"] = _num(float(np.sqrt(np.mean(err[ok] ** 2)))) if ok.any() else None
        within = np.abs(err[ok]) <= 2.0 * sd[ok]
        out["damage_within_2sigma"] = float(np.mean(within)) if ok.any() and sd[ok].any() else None
        out["windows_per_mission"] = float(np.mean([tr.windows for tr in every]))
        out["lost_samples"] = int(sum(int(tr.lost_samples.sum()) for tr in every))
        out["guard_fallbacks"] = int(sum(int(tr.fallbacks.sum()) for tr in every))
        out["two_scale_error"] = _num(self.scheme_error)
        out["theorem_5_3"] = _bounds(every, "prediction_error")
        out["theorem_5_2"] = _bounds(every, "observer_error")
        return out


def _bounds(traces: tuple[MissionTrace, ...], name: str) -> dict[str, Any] | None:
    """How a theorem's bounds fared against the simulated errors (``name``: a trace's
    (windows, 3) array of simulated, printed, corrected): the share of windows where each
    held, and the largest simulated error over each bound (None where none was computed)."""
    e = np.concatenate([getattr(tr, name) for tr in traces]) if traces else np.zeros((0, 3))
    e = e[np.all(np.isfinite(e), axis=1)]
    if not e.size:
        return None
    tiny = 1e-8 * max(float(np.max(e[:, 0])), 1e-300)  # rounding: a drift-free window holds

    def ratio(b: FloatArray) -> float | None:
        ok = b > tiny
        return float(np.max(e[ok, 0] / b[ok])) if ok.any() else None

    return {
        "windows": int(e.shape[0]),
        "printed_held": float(np.mean(e[:, 0] <= e[:, 1] + tiny)),
        "corrected_held": float(np.mean(e[:, 0] <= e[:, 2] + tiny)),
        "simulated_over_printed_max": ratio(e[:, 1]),
        "simulated_over_corrected_max": ratio(e[:, 2]),
    }


def _coverage(traces: tuple[MissionTrace, ...]) -> float | None:
    """The fraction of predictions, in missions whose failure was seen, whose
    ``[t_RUL(lb), t_RUL(ub)]`` holds the true remaining life."""
    covered = [
        (lb <= true <= ub)
        for tr in traces
        for lb, ub, true in zip(tr.t_rul_lb_h, tr.t_rul_ub_h, tr.true_rul_h, strict=True)
        if math.isfinite(true) and math.isfinite(lb)
    ]
    return float(np.mean(covered)) if covered else None


def _metrics(traces: tuple[MissionTrace, ...], lam: float = 0.5) -> dict[str, Any]:
    """ProgPy's prediction metrics over the missions whose failure was seen: the α-λ pass
    fraction (α = 0.2, λ = 0.5 of the life), the mean relative accuracy at λ, the median
    prognostic horizon (α = 0.2, β = 0.5) [h] and the fraction of missions that have one."""
    passed, ra, ph = [], [], []
    for tr in traces:
        if not tr.failed or tr.windows < 2:
            continue
        toe = [tr.t_h[j] + row[np.isfinite(row)] for j, row in enumerate(tr.rul_samples_h)]
        if not all(len(x) for x in toe) or tr.t_h[-1] < lam * tr.t_failure_h:
            continue
        t_lam = lam * tr.t_failure_h
        passed.append(alpha_lambda(tr.t_h, toe, tr.t_failure_h, lambda_time=t_lam))
        ra.append(relative_accuracy(tr.t_h, toe, tr.t_failure_h, lambda_time=t_lam))
        ph.append(prognostic_horizon(tr.t_h, toe, tr.t_failure_h))
    have = [p for p in ph if math.isfinite(p)]
    return {
        "metrics_missions": len(passed),
        "alpha_lambda": float(np.mean(passed)) if passed else None,
        "relative_accuracy": float(np.mean(ra)) if ra else None,
        "prognostic_horizon_h": float(np.median(have)) if have else None,
        "prognostic_horizon_found": float(len(have) / len(ph)) if ph else None,
    }


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def spacing_of(s: Scenario) -> Spacing:
    """The scheme's jumps for ``s``: ``[population] jump_fraction`` of the life the current
    rate leaves, within [0.2 %, 5 %] of the mission."""
    T = float(s.config.mission.t_mission_h)
    return Spacing(fraction=s.config.population.jump_fraction, min_step_h=0.002 * T,
                   max_step_h=0.05 * T)  # fmt: skip


def one_mission(
    s: Scenario, truth: _Truth, reconfigure: bool, rng: np.random.Generator, *,
    spacing: Spacing | None = None, t_end_h: float | None = None,
) -> MissionTrace:  # fmt: skip
    """One drawn actuator ``truth`` (:func:`~prolong.app.mission_window._draw`) through the
    mission of ``s``, until it fails or ``t_end_h`` (default ``[population] horizon_factor``
    × the mission)."""
    T = float(s.config.mission.t_mission_h)
    end = float(s.config.population.horizon_factor) * T if t_end_h is None else t_end_h
    return simulate_mission(
        _Mission(s, truth, reconfigure, rng), threshold=truth.threshold, t_end_h=end,
        spacing=spacing or spacing_of(s), damage0=float(s.config.prognostics.initial_damage),
    )  # fmt: skip


def _pair(args: tuple[Scenario, np.random.Generator, bool]) -> tuple[Any, ...]:
    """One drawn actuator, once without and once with reconfiguration (the workers' job;
    its generator is the mission's own, so results do not depend on the workers)."""
    s, rng, check = args
    truth = _draw(rng, s)
    out = [one_mission(s, truth, flag, rng) for flag in (False, True)]
    err = math.nan
    if check:  # the scheme's error: the nominal actuator to failure, jumps as set and halved
        T, sp = float(s.config.mission.t_mission_h), spacing_of(s)
        half = dataclasses.replace(sp, fraction=sp.fraction / 2, min_step_h=sp.min_step_h / 2)
        ends = [one_mission(s, truth, False, np.random.default_rng(0), spacing=x,
                            t_end_h=50.0 * T) for x in (sp, half)]  # fmt: skip
        if all(tr.failed for tr in ends) and ends[1].t_failure_h > 0.0:
            err = abs(ends[0].t_failure_h - ends[1].t_failure_h) / ends[1].t_failure_h
    return out[0], out[1], err


def run_missions(
    s: Scenario,
    missions: int,
    rng: np.random.Generator,
    *,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> MissionReport:
    """``missions`` paired missions of ``s``: each drawn actuator once without and once
    with reconfiguration, simulated until failure or ``[population] horizon_factor`` × the
    mission (windows of ``window_periods``, jumps of ``jump_fraction``: the scenario's), on
    ``workers`` processes (each mission draws from its own child of ``rng``, so the result
    does not depend on ``workers``). ``progress(done, total)`` is called as missions end."""
    if not (isinstance(missions, int) and 1 <= missions <= 100_000):
        raise ConfigError(f"--missions must be a whole number in [1, 100000]; got {missions!r}")
    cpus = os.cpu_count() or 1
    if not (isinstance(workers, int) and 1 <= workers <= cpus):
        raise ConfigError(
            f"--workers must be a whole number in [1, {cpus}] (the CPUs here); got {workers!r}"
        )
    check_missions(s)
    T = float(s.config.mission.t_mission_h)
    jobs = [(s, child, i == 0) for i, child in enumerate(rng.spawn(missions))]
    results = _map(_pair, jobs, workers, progress)
    return MissionReport(
        missions, T, float(s.config.prognostics.beta), str(s.config.prognostics.estimator),
        tuple(r[0] for r in results), tuple(r[1] for r in results), results[0][2],
    )  # fmt: skip


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


def _map(fn: Callable[[Any], Any], jobs: list[Any], workers: int,
         progress: Callable[[int, int], None] | None) -> list[Any]:  # fmt: skip
    """``[fn(j) for j in jobs]``, on ``workers`` processes (spawned: a worker inherits no
    state of this one) when more than one."""
    n = len(jobs)
    if workers == 1 or n == 1:
        out = []
        for i, j in enumerate(jobs):
            out.append(fn(j))
            if progress:
                progress(i + 1, n)
        return out
    # one thread of BLAS/OpenMP per worker: the missions' small matrices gain nothing from
    # more, and two workers' threads fighting over two cores ran 3x slower (workers read
    # these when they start, which may be at any submission; a value the user set is kept)
    with environment(dict.fromkeys(_THREAD_VARS, "1"), keep_given=True):
        return _pool(fn, jobs, workers, progress)


def _pool(fn: Callable[[Any], Any], jobs: list[Any], workers: int,
          progress: Callable[[int, int], None] | None) -> list[Any]:  # fmt: skip
    import concurrent.futures as cf
    import multiprocessing as mp

    n = len(jobs)
    ex = cf.ProcessPoolExecutor(
        min(workers, n), mp_context=mp.get_context("spawn"), initializer=_worker_init
    )
    term = _on_term()
    try:
        futures = {ex.submit(fn, j): i for i, j in enumerate(jobs)}
        res: list[Any] = [None] * n
        for done, f in enumerate(cf.as_completed(futures), 1):
            res[futures[f]] = f.result()
            if progress:
                progress(done, n)
    except BaseException:  # Ctrl-C, SIGTERM, a worker's error: stop the others now
        procs = list((getattr(ex, "_processes", None) or {}).values())  # shutdown forgets
        ex.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.terminate()
        for proc in procs:
            proc.join(timeout=5.0)
        raise
    finally:
        if term is not None:
            signal.signal(signal.SIGTERM, term)
    ex.shutdown()
    return res


def _worker_init() -> None:
    """A worker leaves Ctrl-C to the parent (which stops it) and dies on SIGTERM."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _on_term() -> Any:
    """In the main thread: SIGTERM exits through the clean-up (exit code 143); returns the
    handler it replaced (None elsewhere)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def stop(signum: int, frame: Any) -> None:
        raise SystemExit(128 + signum)

    return signal.signal(signal.SIGTERM, stop)
