"""Many uncertain plants at once: the closed loop vectorized over a leading sample axis.

S perturbed plants (any :class:`~prolong.systems.linear.LinearPlant` with the same signals,
or a :class:`~prolong.systems.linear.PlantStack` of their matrices, or anything with a
``stack()`` that gives one, such as the EMAs drawn by
:func:`prolong.plants.ema.sample_parameters`) are driven by the
same reference and load, each with its own guarded MPC built on the *nominal* model
(the unmatched case of §5.3). The plants are independent: one compiled call
(:func:`prolong.simulation._fast.run_batch_guarded`) runs each plant's whole loop, the
plants shared among ``workers`` threads: its guard's ordinary steps, the exact advance
on the fine grid to the next sample, and the fine-grid integral of the driver's square.
A step its guard must take itself (the controllers are fresh copies of one set-up,
:class:`~prolong.control.guard_batch.GuardedBatch`) is taken on the guard's own path and
the plant goes back into the compiled call.

The result equals running :func:`prolong.simulation.closed_loop.run_closed_loop` plant by
plant (a test compares them).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from prolong._memory import check_budget
from prolong._validation import FloatArray
from prolong.control._kernel import GUARD_PATH
from prolong.control.guard import GuardedController
from prolong.control.guard_batch import GuardedBatch
from prolong.control.mpc import StepStatus
from prolong.errors import ConfigError
from prolong.simulation._fast import run_batch_guarded
from prolong.simulation.closed_loop import (
    _intervals,
    _Schedule,
    _zero_load,
)
from prolong.simulation.references import Reference
from prolong.systems.discretize import Hold, hold_matrices, lift
from prolong.systems.linear import LinearPlant, PlantStack, Stackable

__all__ = ["BatchResult", "run_batch"]

ControllerFactory = Callable[[], GuardedController]


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Per plant: the state at the samples (S, K+1, n), the adjustments (S, K), the time
    average of ``x[state]²`` over ``t >= t_from`` on the fine grid (S,), step-status counts."""

    t_k: FloatArray
    x_k: FloatArray
    delta_u_k: FloatArray
    mean_square: FloatArray
    state: int
    counts: dict[str, int]


def _run_chunk(args: tuple) -> BatchResult:
    (st, reference, load, duration, Ts, factory, rho, substeps, t_from, j) = args
    # each plant on the fine grid as the single closed loop has it, stacked: the map to
    # an interval's end, and (for the mean square) the fine-grid rows of state j
    S, n, n_v = st.A.shape[0], st.A.shape[1], st.B_v.shape[2]
    ns = int(substeps)
    K = round(duration / Ts)
    check_budget(  # states and adjustments per plant and sample, the shared grids, the maps
        8.0 * (S * (K + 1) * (n + 2) + 4 * K * (ns + 1) * (2 + n_v) + 6 * S * ns * (ns + 1) * n),
        f"a batch of {S:,} plants x {K:,} samples",
        "the number of plants, the duration or the substeps",
    )
    dt = Ts / ns
    Ad_f, B0, B1 = hold_matrices(st.A, np.concatenate([st.B_r, st.B_v], axis=2), dt, Hold.FOH)
    frac = np.arange(ns + 1) / ns
    Sj, Gj = lift(Ad_f, B0, B1, ns, row=j)  # (S, ns, n), (S, ns, (ns+1)(1+n_v))
    Gj = Gj.reshape(S, ns, ns + 1, 1 + n_v)
    Ad, G_end = lift(Ad_f, B0, B1, ns, end_only=True)
    G_end = G_end.reshape(S, n, ns + 1, 1 + n_v)
    flat = (S, -1, (ns + 1) * n_v)
    Gu, Gv = np.ascontiguousarray(G_end[..., 0]), np.ascontiguousarray(G_end[..., 1:]).reshape(flat)
    Gju, Gjv = np.ascontiguousarray(Gj[..., 0]), np.ascontiguousarray(Gj[..., 1:]).reshape(flat)
    ctrls = GuardedBatch(factory(), S)
    first = ctrls.prototype
    p, lim = first.horizon, first.mpc.limits
    sched = _Schedule.over(reference, load, Ts, ns, K, p, n_v)
    RS = _intervals(sched.r[: K * ns + 1], ns, K)
    VS = _intervals(sched.v[: K * ns + 1], ns, K).reshape(K, (ns + 1) * n_v)
    if not VS.any():  # no load: its terms are zeros, skipped (their gains get no columns)
        VS, Gv, Gjv = VS[:, :0], Gv[..., :0], Gjv[..., :0]
    X = st.steady_states(float(sched.r[0]), sched.v[0])
    XK = np.empty((S, K + 1, n))
    XK[:, 0] = X
    DU = np.zeros((S, K))
    acc, n_ok, n_clip = np.zeros(S), np.zeros(S, dtype=np.int64), 0
    clip = np.zeros(S, dtype=np.int64)
    k_start, stop = np.zeros(S, dtype=np.int64), np.zeros(S, dtype=np.int64)
    code_out = np.zeros(S, dtype=np.int64)
    du_given = np.full(S, np.nan)
    k_from = next((k for k in range(K) if _counted(k, Ts, t_from)), K)
    counts: Counter[str] = Counter()
    C, L, W, IW, G, Y_last, has_last, du_prev = ctrls.compiled_rows()
    while True:
        run_batch_guarded(
            k_start, K, first.hold is Hold.ZOH, X, XK, du_prev, du_given, float(rho),
            Y_last, has_last, sched.R, sched.V, sched.HI, sched.LO, RS, VS, frac,
            lim.u_min, lim.u_max, C, L, W, IW, G, Ad, Gu, Gv, Sj, Gju, Gjv, j, k_from, dt,
            DU, acc, n_ok, clip, stop, code_out,
        )  # fmt: skip
        last = stop - 1  # each plant's last step in this call, if it took one
        kernel_last = (stop > k_start) & ~((last == k_start) & np.isfinite(du_given))
        if kernel_last.any():
            before = np.where(last >= 1, DU[np.arange(S), np.maximum(last - 1, 0)], 0.0)
            ctrls.took_ordinary_steps(kernel_last, before, sched.V[np.maximum(last, 0)])
        pending = np.flatnonzero(stop < K)
        if not pending.size:
            break
        du_given[:] = np.nan
        k_start[:] = K
        for s in pending:
            k = int(stop[s])
            r_kn, v_kn, r_hi, r_lo = sched.preview(k)
            st = ctrls.step_one(
                int(s), X[s].copy(), r_kn, v_kn, rho=float(rho), r_interval_max=r_hi,
                r_interval_min=r_lo, kernel_tried=code_out[s] != GUARD_PATH,
            )  # fmt: skip
            counts[st.status.value] += 1
            n_clip += int(st.clipped)
            du_given[s], k_start[s] = st.delta_u, k
    counts[StepStatus.solved(float(rho)).value] += int(n_ok.sum())
    counts["setpoint_clipped"] += n_clip + int(clip.sum())
    counts = Counter({k: v for k, v in counts.items() if v})
    span = duration - t_from
    return BatchResult(
        t_k=Ts * np.arange(K + 1),
        x_k=XK,
        delta_u_k=DU,
        mean_square=acc / span,
        state=j,
        counts=dict(counts),
    )


def _counted(k: int, Ts: float, t_from: float) -> bool:
    """Whether interval ``k`` counts toward the mean square (it starts at or after t_from)."""
    return k * Ts >= t_from - 1e-12


def run_batch(
    batch: PlantStack | Stackable | Sequence[LinearPlant],
    reference: Reference,
    *,
    duration: float,
    Ts: float,
    controller_factory: ControllerFactory,
    rho: float,
    load: Callable[[FloatArray], FloatArray] | None = None,
    substeps: int = 20,
    t_from: float = 0.0,
    workers: int = 1,
    state: int | str = 0,
) -> BatchResult:
    """Simulate every plant of ``batch`` in closed loop with its own guarded MPC.

    ``batch`` is a sequence of plants with the same signals, their stacked matrices
    (:class:`~prolong.systems.linear.PlantStack`) or an object whose ``stack()`` gives them
    (EMA parameter sets).
    ``controller_factory`` makes one controller (built on the nominal model); every plant
    gets its own :meth:`~GuardedController.fresh` copy of it. ``workers``: threads of the
    compiled kernel (the plants are independent; each thread takes its share of them).
    ``state`` (a column or a state's name) is the one whose mean square is reported (the
    fault's driver).
    """
    ld = load or _zero_load
    st = PlantStack.of(batch)
    names = st.names
    j = names.index(state) if isinstance(state, str) and state in names else state
    if not isinstance(j, int) or not 0 <= j < len(names):
        raise ConfigError(f"state {state!r} is not a state of the plants: {', '.join(names)}")
    if int(workers) != workers or workers < 1:
        raise ConfigError(f"workers must be a positive integer; got {workers!r}")
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(workers), numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    try:
        return _run_chunk(
            (st, reference, ld, duration, Ts, controller_factory, rho, substeps, t_from, j)
        )
    finally:
        numba.set_num_threads(before)
