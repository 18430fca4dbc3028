"""Fault-injection campaign: the safety envelope under sensor, input and solver faults.

Each run drives the EMA with a random reference (some beyond Table 7.1's ±60°), load and
ρ, through :class:`~prolong.control.guard.GuardedController`, while injecting

* sensor dropouts (no sample), NaN bursts, implausible spikes and frozen (stale) samples;
* a QP solver that fails every k-th call, or returns garbage marked "optimal" (on half
  the runs; the other half run the product's own solver path: the compiled step);
* deadline overruns (a clock that jumps past the deadline on some steps);
* non-finite ρ from a broken supervisor;

and checks Table 7.1's limits at every grid point. The counts of each step status are
what the README reports.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from prolong.analysis.efficiency import check_constraints
from prolong.control.guard import GuardConfig, GuardedController
from prolong.control.qp import DaqpSolver, QPSolution, QPStatus
from prolong.errors import Interrupted
from prolong.experiments._common import DEG, LIMITS, PLANT, mpc
from prolong.plants.ema import EMA_PLAUSIBLE_RANGE
from prolong.simulation.closed_loop import ConstantLoad, run_closed_loop
from prolong.simulation.references import Aperiodic, Reference, Sine

__all__ = ["FaultCampaignConfig", "FaultCampaignResult", "FaultySolver", "run"]


class FaultySolver:
    """daqp that fails on every ``fail_every``-th call and lies on every ``garbage_every``-th."""

    def __init__(
        self, H: np.ndarray, A: np.ndarray, soft: np.ndarray, *, fail_every: int, garbage_every: int
    ) -> None:
        self.inner = DaqpSolver(H, A, soft)
        self.calls = 0
        self.fail_every, self.garbage_every = fail_every, garbage_every

    def set_hessian(self, H: np.ndarray) -> None:
        self.inner.set_hessian(H)

    def solve(
        self, f: np.ndarray, lb: np.ndarray, ub: np.ndarray, A_lb: np.ndarray, A_ub: np.ndarray
    ) -> QPSolution:
        self.calls += 1
        if self.fail_every and self.calls % self.fail_every == 0:
            return QPSolution(np.zeros(f.size), QPStatus.FAILED, 0, -4)
        sol = self.inner.solve(f, lb, ub, A_lb, A_ub)
        if self.garbage_every and self.calls % self.garbage_every == 0:
            return QPSolution(np.full(f.size, 1e3), QPStatus.OPTIMAL, 1, 1)
        return sol


class _JumpingClock:
    """A clock that advances 1 µs per call, and 1 s on every ``every``-th step."""

    def __init__(self, every: int) -> None:
        self.t, self.calls, self.every = 0.0, 0, every

    def __call__(self) -> float:
        self.calls += 1
        jump = self.every and (self.calls // 2) % self.every == 0 and self.calls % 2 == 0
        self.t += 1.0 if jump else 1e-6
        return self.t


class _Sensor:
    """Dropouts, NaN bursts, implausible spikes and frozen samples, from one rng."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.p_drop = rng.uniform(0.0, 0.15)
        self.p_burst = rng.uniform(0.0, 0.02)
        self.p_spike = rng.uniform(0.0, 0.02)
        self.p_freeze = rng.uniform(0.0, 0.01)
        self.burst = 0
        self.frozen = 0
        self.last: np.ndarray | None = None

    def __call__(self, k: int, x: np.ndarray) -> np.ndarray | None:
        u = self.rng.uniform(size=4)
        if self.burst == 0 and u[0] < self.p_burst:
            self.burst = int(self.rng.integers(1, 12))
        if self.frozen == 0 and u[1] < self.p_freeze:
            self.frozen = int(self.rng.integers(2, 20))
        if self.burst:
            self.burst -= 1
            return np.full_like(x, np.nan) if u[2] < 0.5 else np.full_like(x, np.inf)
        if self.frozen and self.last is not None:
            self.frozen -= 1
            return self.last.copy()
        if u[2] < self.p_drop:
            return None
        y = x.copy()
        if u[3] < self.p_spike:
            y[0] += 1e4  # an implausible current
        self.last = y
        return y


@dataclass(frozen=True)
class FaultCampaignConfig:
    """How many runs of how many samples, and on which plant mode."""

    runs: int = 40
    steps_per_run: int = 2500
    mode: str = "discrete"


@dataclass(frozen=True)
class FaultCampaignResult:
    """Steps simulated, status counts, and the worst excess over any limit (0 = none)."""

    steps: int
    counts: dict[str, int]
    worst_violation: float
    runs_with_violation: int
    runs: int  # runs finished (fewer than asked for when interrupted)
    complete: bool = True


def _reference(rng: np.random.Generator) -> Reference:
    if rng.uniform() < 0.7:
        return Sine(
            amplitude=rng.uniform(5, 80) * DEG,
            frequency_hz=rng.uniform(0.2, 6.0),
            phase=rng.uniform(0, 2 * np.pi),
        )
    return Aperiodic(
        amplitude=rng.uniform(10, 80) * DEG,
        bandwidth_hz=rng.uniform(0.5, 4.0),
        seed=int(rng.integers(0, 2**31)),
    )


def run(
    config: FaultCampaignConfig,
    rng: np.random.Generator,
    progress: Callable[[int], None] | None = None,
) -> FaultCampaignResult:
    """Run the campaign; every random choice comes from ``rng``. ``progress(runs_done)``
    after each run; Ctrl-C raises :class:`~prolong.errors.Interrupted` holding the result
    of the runs that finished."""
    plant, limits = PLANT, LIMITS
    hold = "zoh" if config.mode == "discrete" else "foh"
    counts: Counter[str] = Counter()
    worst, bad_runs, steps = 0.0, 0, 0
    done = 0

    def result(complete: bool) -> FaultCampaignResult:
        return FaultCampaignResult(
            steps=steps,
            counts=dict(counts),
            worst_violation=worst,
            runs_with_violation=bad_runs,
            runs=done,
            complete=complete,
        )

    try:
        for run_index in range(config.runs):
            # odd runs keep the product's own solver path (compiled step, daqp for the soft
            # rows); even runs inject solver faults, which takes every step down the
            # reference path
            injected = run_index % 2 == 0
            fail_every = int(rng.integers(3, 60))
            garbage_every = int(rng.integers(5, 80))

            def factory(
                H: np.ndarray,
                A: np.ndarray,
                soft: np.ndarray,
                fe: int = fail_every,
                ge: int = garbage_every,
            ) -> FaultySolver:
                return FaultySolver(H, A, soft, fail_every=fe, garbage_every=ge)

            guard = GuardedController(
                mpc(hold, current_limit=True, solver_factory=factory if injected else None),
                GuardConfig(deadline_s=0.5, measurement_limits=EMA_PLAUSIBLE_RANGE),
                clock=_JumpingClock(int(rng.integers(20, 200))),
            )
            load = ConstantLoad(float(rng.uniform(0.0, 60.0)))

            rho = float(10 ** rng.uniform(0, 5)) if rng.uniform() < 0.95 else float("nan")
            res = run_closed_loop(
                plant,
                _reference(rng),
                duration=0.02 * config.steps_per_run,
                Ts=0.02,
                mode=config.mode,
                controller=guard,
                rho=rho,
                load=load,
                sensor=_Sensor(rng),
            )
            rep = check_constraints(res, limits, tol=1e-12)
            worst = max(worst, rep.violation)
            bad_runs += int(not rep.ok)
            counts.update(res.status_counts())
            steps += res.t_k.size
            done += 1
            if progress is not None:
                progress(done)
    except KeyboardInterrupt:
        raise Interrupted(result(False), "fault campaign interrupted") from None
    return result(True)
