"""Many guarded controllers of one set-up, stepped together (for batch simulation).

:class:`GuardedBatch` holds S independent :class:`~prolong.control.guard.GuardedController`
copies (one per simulated plant, all built on the same nominal model) and steps them on
the same reference and load preview. The ordinary steps of all S go through one compiled
call (:func:`prolong.control._kernel.guard_step_batch`); every controller whose step is
not ordinary (a missing, frozen or implausible sample, a problem the kernel leaves to the
reference path) takes its own :meth:`GuardedController.step`, so each controller ends up
exactly where stepping it alone would have put it (a test compares them).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from prolong._memory import check_budget
from prolong._validation import FloatArray
from prolong.control import _kernel
from prolong.control.guard import GuardedController, GuardedStep
from prolong.control.mpc import _EMPTY, StepStatus, _f64, name_bad_argument, real_number
from prolong.errors import ConfigError, ShapeError

__all__ = ["BatchStep", "GuardedBatch"]


def _work_size(prototype: GuardedController) -> int:
    """Numbers each controller of a batch keeps for the compiled step (its QP's work rows)."""
    k, G = prototype.mpc._kernel, prototype._G
    if k is None or G is None:
        return 0
    return int(k.W.size + k.IW.size + G.size)


@dataclass(frozen=True, eq=False)
class BatchStep:
    """One step of S controllers: adjustments, commanded set-points, statuses, clips, and
    how many steps ended in each status."""

    delta_u: FloatArray
    u_command: FloatArray
    status: list[StepStatus]
    clipped: np.ndarray
    counts: dict[str, int]


class GuardedBatch:
    """``size`` controllers: ``prototype`` and fresh copies of it.

    Parameters
    ----------
    prototype : GuardedController
        The first controller (used as it is); the others are its :meth:`fresh` copies.
    size : int
        Number of controllers S.
    """

    def __init__(self, prototype: GuardedController, size: int) -> None:
        if not isinstance(prototype, GuardedController):
            raise ConfigError(
                f"GuardedBatch needs a GuardedController prototype; got {type(prototype).__name__}"
            )
        if isinstance(size, bool) or not isinstance(size, int | np.integer) or size < 1:
            raise ShapeError(
                f"a batch needs at least one controller (a whole number); got size {size!r:.40}"
            )
        check_budget(  # per controller: its rows, its work arrays and a guard when it needs one
            8.0 * int(size) * (4 * prototype.mpc.pred.n_x + 2 * _work_size(prototype) + 16),
            f"a batch of {int(size):,} guarded controllers",
            "the batch size",
        )
        # fresh copies are made when a controller first needs its own step (or
        # :attr:`guards` is read): until then the batch's rows are its whole state
        self._prototype = prototype
        self._guards: list[GuardedController | None] = [prototype] + [None] * (int(size) - 1)
        k, G = prototype.mpc._kernel, prototype._G
        # a deadline is a per-step wall-time check: then every controller steps alone
        self._kernel = (
            k if k is not None and G is not None and prototype.config.deadline_s is None else None
        )
        n = prototype.mpc.pred.n_x
        if self._kernel is not None and G is not None:
            self._W = np.tile(self._kernel.W, (int(size), 1))
            self._IW = np.tile(self._kernel.IW, (int(size), 1))
            self._G = np.tile(G, (int(size), 1))
        self._Y_last = np.zeros((int(size), n))
        self._has_last = np.zeros(int(size), dtype=bool)
        self._du_prev = np.zeros(int(size))
        self._out = np.zeros((int(size), 5))
        # the controllers whose last steps were the batch's ordinary ones are brought up
        # to date only when they are needed (their own step, or :attr:`guards`)
        self._stale = np.zeros(int(size), dtype=bool)
        self._r_sat = np.zeros((int(size), prototype.mpc.horizon + 1))
        self._v_last: FloatArray | None = None
        self._du_before = np.zeros(int(size))

    @property
    def size(self) -> int:
        """Number of controllers."""
        return len(self._guards)

    @property
    def prototype(self) -> GuardedController:
        """The first controller, whose set-up every other copies."""
        return self._prototype

    def _guard(self, s: int) -> GuardedController:
        g = self._guards[s]
        if g is None:
            g = self._guards[s] = self._prototype.fresh()
        return g

    @property
    def guards(self) -> list[GuardedController]:
        """The controllers, each as stepping it alone would have left it."""
        for s in np.flatnonzero(self._stale):
            self._sync(int(s))
        return [self._guard(s) for s in range(self.size)]

    def compiled_rows(
        self,
    ) -> tuple[
        FloatArray,
        np.ndarray,
        FloatArray,
        np.ndarray,
        FloatArray,
        FloatArray,
        np.ndarray,
        FloatArray,
    ]:
        """``C, L`` and the per-controller rows ``W, IW, G``, last samples, their flags and
        Δu_prev, for a compiled caller that takes ordinary steps itself
        (:func:`prolong.simulation._fast.run_batch_guarded`); it writes them in place."""
        k = self._kernel
        if k is None:
            raise ShapeError("these controllers have no compiled step")
        return k.C, k.L, self._W, self._IW, self._G, self._Y_last, self._has_last, self._du_prev

    def took_ordinary_steps(self, which: np.ndarray, du_before: FloatArray, v: FloatArray) -> None:
        """Controllers ``which`` ended on an ordinary step a compiled caller took (the last
        sample is in the rows, the saturated preview in ``G``); ``du_before``: the Δu
        before that step, ``v``: its load preview. They are brought up to date when needed."""
        self._stale[which] = True
        self._du_before[which] = du_before
        for s in np.flatnonzero(which):
            self._r_sat[s] = _kernel.saturated_preview(self._G[s], self._prototype._layout)
        if self._v_last is None:
            self._v_last = np.zeros((self.size, v.shape[-1]))
        self._v_last[which] = v

    def step_one(
        self,
        s: int,
        y: FloatArray,
        r_knots: FloatArray,
        v_knots: FloatArray | None,
        *,
        rho: float,
        r_interval_max: FloatArray | None,
        r_interval_min: FloatArray | None,
        kernel_tried: bool,
    ) -> GuardedStep:
        """Controller ``s`` takes its guard's own step (the compiled attempt already failed
        when ``kernel_tried``); its last sample is kept in the rows, Δu_prev is not."""
        if self._stale[s]:
            self._sync(s)
        g = self._guard(s)
        st = g._step_own(y, r_knots, v_knots, rho, r_interval_max, r_interval_min, kernel_tried)
        self._has_last[s] = g._y_last is not None
        if g._y_last is not None:
            self._Y_last[s] = g._y_last
        return st

    def _sync(self, s: int) -> None:
        g = self._guard(s)
        g.du_prev = float(self._du_before[s])
        v = None if self._v_last is None else self._v_last[s].copy()
        g._accept(self._Y_last[s].copy(), self._r_sat[s].copy(), v, float(self._du_prev[s]))
        self._stale[s] = False

    def step(
        self,
        Y: ArrayLike,
        r_knots: ArrayLike,
        v_knots: ArrayLike | None = None,
        *,
        rho: float,
        r_interval_max: ArrayLike | None = None,
        r_interval_min: ArrayLike | None = None,
    ) -> BatchStep:
        """One sample for every controller: measurements ``Y`` (S, n_x), shared previews.

        A row with a NaN is a missing sample for that controller (it is implausible, so
        the guard uses its model's prediction, as for ``y = None``)."""
        S = self.size
        p = self._prototype.mpc.horizon
        try:
            Ya = np.array(Y, dtype=np.float64, order="C")  # a copy: rows are kept as last samples
        except (TypeError, ValueError):
            raise ConfigError(f"Y must be numbers, one row per controller; got {Y!r:.60}") from None
        rho = real_number("rho", rho)
        if Ya.shape != self._Y_last.shape:
            raise ShapeError(f"Y has shape {Ya.shape}; expected {self._Y_last.shape}")
        try:
            r = _f64(r_knots).reshape(-1)
            v = None if v_knots is None else np.array(v_knots, dtype=np.float64).reshape(-1)
            hi = _EMPTY if r_interval_max is None else _f64(r_interval_max)
            lo = _EMPTY if r_interval_min is None else _f64(r_interval_min)
        except (TypeError, ValueError):
            name_bad_argument(
                p,
                r_knots=r_knots,
                v_knots=v_knots,
                r_interval_max=r_interval_max,
                r_interval_min=r_interval_min,
            )
            raise
        codes = np.full(S, float(_kernel.GUARD_PATH))
        k, out = self._kernel, self._out
        if k is not None:
            _kernel.guard_step_batch(
                Ya,
                self._Y_last,
                self._has_last,
                r,
                _EMPTY if v is None else v,
                hi,
                lo,
                self._du_prev,
                float(rho),
                k.C,
                k.L,
                self._W,
                self._IW,
                self._G,
                out,
            )
            codes = out[:, 0]
        du, u = out[:, 1].copy(), out[:, 2].copy()
        clipped = out[:, 3] != 0.0
        solved = StepStatus.solved(rho)
        status = [solved] * S
        counts: Counter[str] = Counter()
        for s in np.flatnonzero(codes != 0):
            g = self._guard(int(s))
            if self._stale[s]:
                self._sync(int(s))
            if k is None:
                st = g.step(
                    Ya[s],
                    r,
                    v,
                    rho=rho,
                    r_interval_max=r_interval_max,
                    r_interval_min=r_interval_min,
                )
            else:  # the batch already made the compiled attempt: the guard's own path
                tried = codes[s] != _kernel.GUARD_PATH
                st = g._step_own(Ya[s], r, v, rho, r_interval_max, r_interval_min, tried)
            du[s], u[s], clipped[s], status[s] = st.delta_u, st.u_command, st.clipped, st.status
            counts[st.status.value] += 1
            self._has_last[s] = g._y_last is not None
            if g._y_last is not None:
                self._Y_last[s] = g._y_last
        ok = codes == 0
        n_ok = int(np.count_nonzero(ok))
        if n_ok:
            counts[solved.value] += n_ok
            self._stale[ok] = True
            self._du_before[ok] = self._du_prev[ok]
            self._r_sat[ok] = _kernel.saturated_preview(
                self._G[int(np.argmax(ok))], self._prototype._layout
            )
            if v is not None:
                if self._v_last is None:
                    self._v_last = np.zeros((S, v.size))
                self._v_last[ok] = v
        self._Y_last[ok] = Ya[ok]
        self._has_last[ok] = True
        self._du_prev[:] = du
        return BatchStep(
            delta_u=du, u_command=u, status=status, clipped=clipped, counts=dict(counts)
        )
