"""Many uncertain plants at once: the closed loop vectorized over a leading sample axis.

S perturbed plants (any :class:`~prolong.systems.linear.LinearPlant` with the same signals,
e.g. EMAs drawn by :func:`prolong.plants.ema.sample_parameters`) are driven by the
same reference and load, each with its own guarded MPC built on the *nominal* model
(the unmatched case of §5.3). The continuous plants are propagated together, exactly on
a fine grid (one batched matrix product per sample interval, shape (S, ...)); the
controllers (fresh copies of one set-up, :class:`~prolong.control.guard_batch.GuardedBatch`)
take their ordinary steps together in one compiled call. ``workers > 1`` splits the
batch over processes.

The result equals running :func:`prolong.simulation.closed_loop.run_closed_loop` plant by
plant (a test compares them).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from prolong._validation import FloatArray
from prolong.control.guard import GuardedController
from prolong.control.guard_batch import GuardedBatch
from prolong.errors import ConfigError
from prolong.plants.ema import EMAParameterBatch, ema_plant
from prolong.simulation.closed_loop import (
    _ContinuousPlant,
    _initial_state,
    _Schedule,
    _zero_load,
    setpoint,
)
from prolong.simulation.references import Reference
from prolong.systems.discretize import Hold, lift
from prolong.systems.linear import LinearPlant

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
    (plants, reference, load, duration, Ts, factory, rho, substeps, t_from, j) = args
    # each plant on the fine grid as the single closed loop has it, stacked: the map to
    # an interval's end, and (for the mean square) the fine-grid rows of state j
    sims = [_ContinuousPlant(pl, Ts, substeps) for pl in plants]
    S, n, ns, dt, frac = len(plants), plants[0].n_x, sims[0].substeps, sims[0].dt, sims[0].frac
    n_v = plants[0].n_v
    Ad_f, B0, B1 = (np.stack([getattr(sim, a) for sim in sims]) for a in ("Ad", "B0", "B1"))
    Sx, G = lift(Ad_f, B0, B1, ns, row=j)  # (S, ns, n), (S, ns, (ns+1)(1+n_v))
    G = G.reshape(S, ns, ns + 1, 1 + n_v)
    Gj_u = np.ascontiguousarray(G[..., 0])  # (S, ns, ns+1)
    Gj_v = np.ascontiguousarray(G[..., 1:]).reshape(S, ns, (ns + 1) * n_v)
    Ad, G_end = lift(Ad_f, B0, B1, ns, end_only=True)
    G_end = G_end.reshape(S, n, ns + 1, 1 + n_v)
    Gu = np.ascontiguousarray(G_end[..., 0])  # (S, n, ns+1)
    Gv = np.ascontiguousarray(G_end[..., 1:]).reshape(S, n, (ns + 1) * n_v)
    K = round(duration / Ts)
    ctrls = GuardedBatch(factory(), S)
    first = ctrls.guards[0]
    p = first.horizon
    sched = _Schedule.over(reference, load, Ts, ns, K, p, n_v)
    x = np.stack([_initial_state(pl, reference, load, None) for pl in plants])
    xs = np.empty((S, K + 1, n))
    xs[:, 0] = x
    dus = np.zeros((S, K))
    du_prev: np.ndarray = np.zeros(S)
    acc = np.zeros(S)
    counts: Counter[str] = Counter()
    lim = first.mpc.limits
    hold_zoh = first.hold is Hold.ZOH
    for k in range(K):
        r_knots, v_knots, r_hi, r_lo = sched.preview(k)
        st = ctrls.step(x, r_knots, v_knots, rho=rho, r_interval_max=r_hi, r_interval_min=r_lo)
        du = st.delta_u
        counts.update(st.counts)
        counts["setpoint_clipped"] += int(st.clipped.sum())
        grid = slice(k * ns, (k + 1) * ns + 1)
        d0 = du if hold_zoh else du_prev
        d = d0[:, None] + (du - d0)[:, None] * frac[None, :]  # (S, ns+1)
        u = setpoint(sched.r[grid][None, :], d, (lim.u_min, lim.u_max))
        v = sched.v[grid]  # (ns+1, n_v), the same for every plant
        vf = v.reshape(-1)
        if _counted(k, Ts, t_from):
            xj = (Sx @ x[:, :, None] + Gj_u @ u[:, :, None])[..., 0] + Gj_v @ vf  # (S, ns)
            i0 = np.concatenate([x[:, j : j + 1], xj], axis=1)  # (S, ns+1)
            acc += np.trapezoid(i0**2, dx=dt, axis=1)
        x = (Ad @ x[:, :, None] + Gu @ u[:, :, None])[..., 0] + Gv @ vf
        xs[:, k + 1] = x
        dus[:, k] = du
        du_prev = du
    counts = Counter({k: v for k, v in counts.items() if v})
    span = duration - t_from
    return BatchResult(
        t_k=Ts * np.arange(K + 1),
        x_k=xs,
        delta_u_k=dus,
        mean_square=acc / span,
        state=j,
        counts=dict(counts),
    )


def _counted(k: int, Ts: float, t_from: float) -> bool:
    """Whether interval ``k`` counts toward the mean square (it starts at or after t_from)."""
    return k * Ts >= t_from - 1e-12


def run_batch(
    batch: EMAParameterBatch | Sequence[LinearPlant],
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

    ``batch`` is a sequence of plants with the same signals, or EMA parameter sets.
    ``controller_factory`` makes one controller (built on the nominal model), called once
    per worker; every plant gets its own :meth:`~GuardedController.fresh` copy of it. With
    ``workers > 1`` it must be picklable (a module-level function). ``state`` (a column or
    a state's name) is the one whose mean square is reported (the fault's driver).
    """
    ld = load or _zero_load
    plants = (
        [ema_plant(batch.at(i)) for i in range(batch.size)]
        if isinstance(batch, EMAParameterBatch)
        else list(batch)
    )
    if not plants:
        raise ConfigError("run_batch needs at least one plant")
    names = plants[0].state_names
    if any(p.state_names != names or p.n_v != plants[0].n_v for p in plants):
        raise ConfigError("every plant of a batch must have the same states and disturbances")
    j = names.index(state) if isinstance(state, str) and state in names else state
    if not isinstance(j, int) or not 0 <= j < len(names):
        raise ConfigError(f"state {state!r} is not a state of the plants: {', '.join(names)}")
    chunks = np.array_split(np.arange(len(plants)), max(1, min(workers, len(plants))))
    args = [
        (
            [plants[i] for i in c],
            reference,
            ld,
            duration,
            Ts,
            controller_factory,
            rho,
            substeps,
            t_from,
            j,
        )
        for c in chunks
        if c.size
    ]
    if len(args) == 1:
        parts = [_run_chunk(args[0])]
    else:
        with ProcessPoolExecutor(max_workers=len(args)) as pool:
            parts = list(pool.map(_run_chunk, args))
    counts: Counter[str] = Counter()
    for part in parts:
        counts.update(part.counts)
    return BatchResult(
        t_k=parts[0].t_k,
        x_k=np.concatenate([q.x_k for q in parts]),
        delta_u_k=np.concatenate([q.delta_u_k for q in parts]),
        mean_square=np.concatenate([q.mean_square for q in parts]),
        state=j,
        counts=dict(counts),
    )
