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
    _load_at,
    _zero_load,
    preview,
    setpoint,
)
from prolong.simulation.references import Reference
from prolong.systems.discretize import Hold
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
    # each plant on the fine grid exactly as the single closed loop has it, stacked
    sims = [_ContinuousPlant(pl, Ts, substeps, reference, load) for pl in plants]
    Sx = np.stack([sim.lifted[0] for sim in sims])  # (S, ns n, n)
    G = np.stack([sim.lifted[1] for sim in sims])  # (S, ns n, (ns+1)(1+n_v))
    S, n, ns, dt, frac = len(plants), plants[0].n_x, sims[0].substeps, sims[0].dt, sims[0].frac
    n_v = plants[0].n_v
    K = round(duration / Ts)
    ctrls = GuardedBatch(factory(), S)
    first = ctrls.guards[0]
    p = first.horizon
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
        tk = k * Ts
        r_knots, v_knots, r_hi, r_lo = preview(reference, load, tk, Ts, p, ns, n_v)
        st = ctrls.step(x, r_knots, v_knots, rho=rho, r_interval_max=r_hi, r_interval_min=r_lo)
        du = st.delta_u
        counts.update(s.value for s in st.status)
        counts["setpoint_clipped"] += int(st.clipped.sum())
        tf = tk + dt * np.arange(ns + 1)
        d0 = du if hold_zoh else du_prev
        d = d0[:, None] + (du - d0)[:, None] * frac[None, :]  # (S, ns+1)
        u = setpoint(reference(tf)[None, :], d, (lim.u_min, lim.u_max))
        v_f = np.broadcast_to(_load_at(load, tf, n_v)[None], (S, ns + 1, n_v))
        w = np.concatenate([u[:, :, None], v_f], axis=2).reshape(S, -1)
        X = (np.einsum("sij,sj->si", Sx, x) + np.einsum("sij,sj->si", G, w)).reshape(S, ns, n)
        if tk >= t_from - 1e-12:
            i0 = np.concatenate([x[:, None, j], X[:, :, j]], axis=1)  # (S, ns+1)
            acc += np.trapezoid(i0**2, dx=dt, axis=1)
        x = X[:, -1]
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
