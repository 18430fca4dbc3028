"""The proof that the exported C step equals the Python step.

:func:`prove_equal` runs the guarded controller in closed loop with a plant (continuous by
default) while a tee hands every step's inputs to the Python controller and to the C one
(:class:`~prolong.codegen.load.CController`) and records both answers. The inputs are
made hostile on purpose: lost, NaN, implausible and frozen measurements, previews with
NaN, infinite and absurd values and references beyond the set-point limits, ρ changed at
random over twelve decades (and sometimes to a value that is not one), the limits
narrowed and widened inside the exported envelope; every change moves the solver's
active set, so the warm starts start from whatever the last step left.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.codegen.load import CController
from prolong.control.constraints import SetpointLimits
from prolong.control.guard import GuardedController, GuardedStep
from prolong.simulation.closed_loop import run_closed_loop
from prolong.simulation.references import Reference

__all__ = ["Equality", "prove_equal"]


@dataclass(frozen=True)
class Equality:
    """Python's and C's answers over a run of :func:`prove_equal`.

    Attributes
    ----------
    steps : int
        Steps compared.
    max_delta_u_error, max_u_error : float
        Largest ``|Δu_py - Δu_c|`` and ``|u_py - u_c|`` over the steps.
    status_mismatches : int
        Steps whose statuses differ.
    first_mismatch : int or None
        The first step (in run order) whose answers differ by more than 1e-9 or whose
        statuses differ.
    statuses : dict
        How many steps ended in each (Python) status: the faults the run met.
    worst_iterations : int
        The most QP iterations the C step took.
    """

    steps: int
    max_delta_u_error: float
    max_u_error: float
    status_mismatches: int
    first_mismatch: int | None
    statuses: dict[str, int] = field(default_factory=dict)
    worst_iterations: int = 0

    def holds(self, tol: float = 1e-9) -> bool:
        """Whether every set-point agreed to ``tol`` and every status was the same."""
        return (
            self.status_mismatches == 0
            and self.max_delta_u_error <= tol
            and self.max_u_error <= tol
        )


class _Tee(GuardedController):
    """A guarded controller (the Python one) that hands every step to the C one too,
    after making its inputs hostile; the closed loop goes on with Python's answer."""

    def setup(
        self,
        c: CController,
        rng: np.random.Generator,
        exported: SetpointLimits,
        rho_range: tuple[float, float],
    ) -> None:
        self.c, self.rng, self.exported, self.rho_range = c, rng, exported, rho_range
        self.rho_now = 1.0
        self.rows: list[tuple[float, float, float, float, str, str, int]] = []

    @property
    def compiled(self) -> bool:  # the closed loop must ask for every step
        return False

    def _hostile(self, r: FloatArray, hi: Any, lo: Any) -> tuple[FloatArray, Any, Any]:
        rng, u = self.rng, self.mpc.limits
        roll = rng.random()
        r = np.array(r, dtype=float)
        if roll < 0.003:
            r[rng.integers(r.size)] = np.nan
        elif roll < 0.006:
            r[rng.integers(r.size)] = rng.choice([np.inf, -np.inf, 1e200, -1e300])
        elif roll < 0.03:  # beyond the set-point limits, for a while
            r = r + rng.choice([-1.0, 1.0]) * (u.u_max - u.u_min) * rng.uniform(0.5, 2.0)
        if hi is not None and rng.random() < 0.002:
            hi = np.array(hi, dtype=float)
            hi[0] = np.nan
        return r, hi, lo

    def _rho(self) -> float:
        rng = self.rng
        if rng.random() < 0.02:
            pick = rng.random()
            if pick < 0.1:
                self.rho_now = 0.0
            elif pick < 0.12:
                self.rho_now = float(rng.choice([np.nan, -1.0, np.inf, 1e100]))
            else:
                lo, hi = np.log10(self.rho_range)
                self.rho_now = float(10.0 ** rng.uniform(lo, hi))
        return self.rho_now

    def _limits(self) -> None:
        rng, e = self.rng, self.exported
        roll = rng.random()
        if roll < 0.002:
            f = rng.uniform(0.2, 1.0, 3)
            lim = SetpointLimits(
                u_min=e.u_min * f[0] if e.u_min < 0 else e.u_min,
                u_max=e.u_max * f[0] if e.u_max > 0 else e.u_max,
                du_min=e.du_min * f[1],
                du_max=e.du_max * f[1],
                delta_min=e.delta_min * f[2],
                delta_max=e.delta_max * f[2],
            )
        elif roll < 0.012:  # (narrowed a sixth of the time)
            lim = e
        else:
            return
        self.mpc.set_limits(lim)
        self.c.set_limits(lim)

    def step(
        self,
        y: ArrayLike | None,
        r_knots: ArrayLike,
        v_knots: ArrayLike | None = None,
        *,
        rho: float,
        r_interval_max: ArrayLike | None = None,
        r_interval_min: ArrayLike | None = None,
    ) -> GuardedStep:
        self._limits()
        r, hi, lo = self._hostile(np.asarray(r_knots, dtype=float), r_interval_max,
                                 r_interval_min)  # fmt: skip
        rho = self._rho()
        a = super().step(y, r, v_knots, rho=rho, r_interval_max=hi, r_interval_min=lo)
        b = self.c.step(y, r, v_knots, rho=rho, r_interval_max=hi, r_interval_min=lo)
        its = b.mpc.iterations if b.mpc is not None else 0
        self.rows.append((a.delta_u, b.delta_u, a.u_command, b.u_command, a.status.value,
                          b.status.value, its))  # fmt: skip
        return a


def _sensor(rng: np.random.Generator, noise: float, limits: Any) -> Any:
    """Lost, NaN, implausible and frozen samples among noisy (or exact) ones."""
    state: dict[str, Any] = {"last": None, "frozen": 0}
    high = None if limits is None else np.asarray(limits[1], dtype=float)

    def sensor(k: int, x: FloatArray) -> FloatArray | None:
        if state["frozen"] > 0 and state["last"] is not None:
            state["frozen"] -= 1
            return np.array(state["last"])
        roll = rng.random()
        if roll < 0.01:
            return None
        y = x + noise * rng.standard_normal(x.size) if noise else x.copy()
        if roll < 0.015:
            y[rng.integers(y.size)] = np.nan
        elif roll < 0.02 and high is not None and np.isfinite(high).any():
            i = int(np.flatnonzero(np.isfinite(high))[0])
            y[i] = 2.0 * high[i] + 1.0
        elif roll < 0.025:
            state["frozen"] = int(rng.integers(3, 12))
        state["last"] = y.copy()
        return y

    return sensor


def prove_equal(
    system: Any,
    reference: Reference,
    guard: GuardedController,
    c: CController,
    *,
    steps: int,
    seed: int = 0,
    chunk: int = 5000,
    mode: str = "continuous",
    substeps: int = 10,
    load: Any = None,
    rho_range: tuple[float, float] = (1e-4, 1e8),
) -> Equality:
    """Run ``guard`` and ``c`` side by side in closed loop over ``steps`` hostile steps.

    Parameters
    ----------
    system : System or LinearPlant
        The plant (with its production loop) the controller was made for.
    reference : Reference
        The command (each run of ``chunk`` steps starts at rest where it starts).
    guard : GuardedController
        The Python controller (a fresh copy runs; ``guard`` is not changed).
    c : CController
        The exported controller of ``guard`` (:func:`prolong.codegen.load`); reset for
        every run.
    steps, seed, chunk : int
        Steps in all, the seed of every fault, steps per closed-loop run (every other
        run has measurement noise, the others exact samples: a plant at rest repeats its
        samples bit for bit, which the frozen-sensor rule must tell apart).
    mode, substeps, load
        As for :func:`~prolong.simulation.closed_loop.run_closed_loop`.
    rho_range : (float, float)
        ρ is drawn log-uniformly from this range (and now and then 0, or a value that is
        no ρ).

    Returns
    -------
    Equality
        Both answers compared, step by step.
    """
    rng = np.random.default_rng(seed)
    Ts = guard.mpc.model.Ts
    exported = guard.mpc.limits
    rows: list[tuple[float, float, float, float, str, str, int]] = []
    done, run = 0, 0
    while done < steps:
        n = min(chunk, steps - done)
        tee = _Tee(guard.mpc.fresh(), guard.config)
        tee.mpc.set_limits(exported)
        tee.setup(c, rng, exported, rho_range)
        c.reset()
        c.set_limits(exported)
        noise = 0.0 if run % 2 else 1e-3 * float(np.max(np.abs(exported.vector()[:2])))
        run_closed_loop(
            system,
            reference,
            duration=n * Ts,
            Ts=Ts,
            mode=mode,
            controller=tee,
            substeps=substeps,
            load=load,
            sensor=_sensor(rng, noise, guard.config.measurement_limits),
        )
        rows += tee.rows[:n]
        done += n
        run += 1
    a = np.array([(r[0], r[1], r[2], r[3]) for r in rows])
    du_err = np.abs(a[:, 0] - a[:, 1])
    u_err = np.abs(a[:, 2] - a[:, 3])
    same = np.array([r[4] == r[5] for r in rows])
    bad = np.flatnonzero((du_err > 1e-9) | (u_err > 1e-9) | ~same)
    return Equality(
        steps=len(rows),
        max_delta_u_error=float(du_err.max()),
        max_u_error=float(u_err.max()),
        status_mismatches=int((~same).sum()),
        first_mismatch=int(bad[0]) if bad.size else None,
        statuses=dict(Counter(r[4] for r in rows)),
        worst_iterations=max(r[6] for r in rows),
    )
