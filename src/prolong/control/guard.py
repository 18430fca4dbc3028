"""The safety envelope around the MPC: what the product promises whatever it is fed.

:class:`GuardedController` wraps a :class:`~prolong.control.mpc.SetpointMPC` and
guarantees, at every step and for any input (NaN, inf, implausible or missing
measurements, references outside the limits, infeasible problems, a solver that fails,
returns garbage or overruns its deadline):

* the adjustment ``Δu`` lies in ``[du_min, du_max]`` and changes by at most
  ``[delta_min, delta_max]`` from the last applied one;
* the commanded set-point ``u = clip(r, u_min, u_max) + Δu`` lies in ``[u_min, u_max]``:
  a reference outside the limits is saturated before the adjustment is added (the MPC
  plans with the saturated preview, so its problem stays feasible and its prediction
  exact), and the step says so; a non-finite reference holds the last valid one;
* on any failure ``Δu`` returns toward 0 (the production controller alone) as fast as
  the rate limit allows, and the step's status says why.

A missing or implausible measurement is replaced by the model's prediction for up to
``max_missing`` consecutive samples (status ``predicted_state``); after that the guard
falls back.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.control import _kernel, _rules
from prolong.control.mpc import (
    _EMPTY,
    MPCStep,
    SetpointMPC,
    StepStatus,
    _f64,
    check_argument,
    name_bad_argument,
    real_number,
)
from prolong.errors import ConfigError, ProlongError, ShapeError
from prolong.systems.discretize import Hold

__all__ = ["GuardConfig", "GuardedController", "GuardedStep"]


@dataclass(frozen=True, kw_only=True)
class GuardConfig:
    """Limits of the safety envelope.

    Attributes
    ----------
    max_missing : int
        Consecutive samples a missing/implausible measurement may be replaced by the
        model's prediction before the guard falls back.
    max_frozen : int
        A measurement bit-identical to the previous one for more than this many samples
        is stale (a frozen sensor) and counts as missing.
    measurement_limits : (array, array) or None
        Plausible range of each measured signal; outside it a sample counts as missing.
    deadline_s : float or None
        Longest allowed solve; a slower step is discarded (fallback). None: no deadline.
    """

    max_missing: int = 3
    max_frozen: int = 5
    measurement_limits: tuple[FloatArray, FloatArray] | None = None
    deadline_s: float | None = None

    def __post_init__(self) -> None:
        for name, least in (("max_missing", 0), ("max_frozen", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < least:
                raise ConfigError(f"{name} must be an integer >= {least}; got {v!r:.40}")
        d = self.deadline_s
        if d is not None:
            number = not isinstance(d, bool) and isinstance(
                d, int | float | np.integer | np.floating
            )
            try:
                seconds = float(d) if number else math.nan
            except OverflowError:
                seconds = math.inf
            if not 0 < seconds < math.inf:
                raise ConfigError(f"deadline_s must be a positive number of seconds; got {d!r:.40}")
        if self.measurement_limits is not None:
            try:
                lo, hi = (np.asarray(a, dtype=float) for a in self.measurement_limits)
            except (TypeError, ValueError):
                raise ConfigError(
                    "measurement_limits must be two arrays (low, high) of numbers; "
                    f"got {self.measurement_limits!r:.80}"
                ) from None
            if np.isnan(lo).any() or np.isnan(hi).any() or not np.all(lo <= hi):
                raise ConfigError(
                    "measurement_limits must hold numbers with low <= high (±inf where a "
                    "signal is unchecked); NaN would switch the plausibility check off"
                )


@dataclass(frozen=True)
class GuardedStep:
    """One guarded step: the adjustment, the commanded set-point, why, and the raw MPC step."""

    delta_u: float
    u_command: float
    status: StepStatus
    clipped: bool
    mpc: MPCStep | None


@dataclass
class GuardedController:
    """The MPC inside its safety envelope (see the module docstring).

    The state estimate comes from measurements of the full state (``C = I``) or, while
    they are missing, from the MPC's own model driven by the commands actually applied.
    """

    mpc: SetpointMPC
    config: GuardConfig = field(default_factory=GuardConfig)
    clock: Callable[[], float] = time.perf_counter
    du_prev: float = 0.0
    _x_pred: FloatArray | None = None
    _missing: int = 0
    _r_last: float = 0.0
    _y_last: FloatArray | None = None
    _frozen: int = 0
    _pending: tuple | None = None  # inputs of the next prediction

    @property
    def hold(self):  # type: ignore[no-untyped-def]
        """The MPC's hold."""
        return self.mpc.hold

    @property
    def predicted_state(self) -> FloatArray | None:
        """The model's prediction of the next sample's state (used if it goes missing)."""
        x = self._predicted()
        return None if x is None else x.copy()

    def _predicted(self) -> FloatArray | None:
        """The prediction, computed only when it is needed (a sample went missing)."""
        if self._pending is not None:
            self._predict(*self._pending)
            self._pending = None
        return self._x_pred

    @property
    def horizon(self) -> int:
        """The MPC's horizon."""
        return self.mpc.horizon

    def _plausible(self, y: ArrayLike | None) -> FloatArray | None:
        if y is None:
            return None
        arr = np.asarray(y, dtype=float)
        if arr.shape != (self.mpc.pred.n_x,) or not np.isfinite(arr).all():
            return None
        lim = self.config.measurement_limits
        if lim is not None and ((arr < lim[0]).any() or (arr > lim[1]).any()):
            return None
        same = self._y_last is not None and bool((arr == self._y_last).all())
        if same and self._at_rest(arr):
            same = False  # a plant at rest, as the model predicts: the sample is genuine
        self._frozen = self._frozen + 1 if same else 0
        self._y_last = arr.copy()
        if self._frozen > self.config.max_frozen:
            return None
        return arr

    def _at_rest(self, y: FloatArray) -> bool:
        """Whether a repeated sample is what the model predicts for it (a noise-free plant
        at rest repeats its samples exactly; a frozen sensor repeats them while the plant
        moves away from the model's prediction)."""
        pred = self._predicted()
        if pred is None:
            return False
        return bool(np.all(np.abs(pred - y) <= 1e-6 * (1.0 + np.abs(y))))

    def _state(self, y: ArrayLike | None) -> tuple[FloatArray | None, bool]:
        """State to use and whether it is a prediction."""
        x = self._plausible(y)
        if x is not None:
            self._missing = 0
            return x, False
        self._missing += 1
        pred = self._predicted()
        if pred is not None and self._missing <= self.config.max_missing:
            return pred, True
        return None, False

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
        """One sample: measurement ``y`` (or None when missing) and the previews.

        The ordinary step (a plausible new measurement, a finite reference, a problem the
        compiled MPC solves) is one compiled call (:func:`prolong.control._kernel.guard_step`);
        everything else takes the path below, which is the reference (tests compare them).
        """
        rho = real_number("rho", rho)
        code = _kernel.GUARD_PATH
        if self._G is not None and y is not None:
            fast, code = self._step_compiled(
                y, r_knots, v_knots, rho, r_interval_max, r_interval_min
            )
            if fast is not None:
                return fast
        tried = code != _kernel.GUARD_PATH
        relax = code == _kernel.GI_INFEASIBLE
        try:
            return self._step_own(
                y, r_knots, v_knots, rho, r_interval_max, r_interval_min, tried, relax=relax
            )
        except ProlongError:
            raise
        except (TypeError, ValueError):
            name_bad_argument(
                self.mpc.horizon,
                y=y,
                r_knots=r_knots,
                v_knots=v_knots,
                rho=rho,
                r_interval_max=r_interval_max,
                r_interval_min=r_interval_min,
            )
            raise

    def _took(self, t0: Any) -> float:
        """Seconds since ``t0`` by the clock; a ConfigError when it does not count seconds
        (a deadline cannot be checked against text or NaN)."""
        try:
            took = float(self.clock() - t0)
        except (TypeError, ValueError):
            took = math.nan
        if not math.isfinite(took):
            raise ConfigError("the clock of GuardedController must return finite seconds")
        return took

    def _step_own(
        self,
        y: ArrayLike | None,
        r_knots: ArrayLike,
        v_knots: ArrayLike | None,
        rho: float,
        r_interval_max: ArrayLike | None,
        r_interval_min: ArrayLike | None,
        kernel_tried: bool,
        *,
        relax: bool = False,
    ) -> GuardedStep:
        """The guard's own path. ``kernel_tried``: the compiled step already ran the MPC
        kernel on this very problem and it could not answer, so the MPC's reference path
        is called directly rather than through the kernel a second time; ``relax``: the
        kernel found the hard problem infeasible (the relaxed problem is solved at once,
        :meth:`SetpointMPC.step_reference <prolong.control.mpc.SetpointMPC.step_reference>`)."""
        solve: Callable[..., MPCStep] = self.mpc.step
        if kernel_tried:
            solve = functools.partial(self.mpc.step_reference, relax=relax)
        lim = self.mpc.limits
        _check_shapes(self.mpc.pred.n_x, self.mpc.horizon, y, r_knots, r_interval_max,
                      r_interval_min)  # fmt: skip
        r_in = np.asarray(r_knots, dtype=float).reshape(-1)
        r = _within(r_in, lim.u_min, lim.u_max)
        x, predicted = self._state(y)
        finite_ref = r.size == self.mpc.horizon + 1 and bool(np.isfinite(r).all())
        hi = None if r_interval_max is None else _within(r_interval_max, lim.u_min, lim.u_max)
        lo = None if r_interval_min is None else _within(r_interval_min, lim.u_min, lim.u_max)
        raw: MPCStep | None = None
        if x is None:
            status = StepStatus.FALLBACK_MEASUREMENT
        elif not finite_ref:
            status = StepStatus.FALLBACK_INPUT
        else:
            t0 = self.clock()
            raw = solve(
                x, r, v_knots, du_prev=self.du_prev, rho=rho, r_interval_max=hi, r_interval_min=lo
            )
            deadline = self.config.deadline_s
            late = deadline is not None and self._took(t0) > deadline
            status = StepStatus.FALLBACK_DEADLINE if late else raw.status
            if predicted and status in (
                StepStatus.OK,
                StepStatus.NOMINAL,
                StepStatus.STATE_LIMIT_RELAXED,
            ):
                status = StepStatus.PREDICTED_STATE
        return self._finish(x, r, r_in, v_knots, raw, status)

    def _finish(
        self,
        x: FloatArray | None,
        r: FloatArray,
        r_in: FloatArray,
        v_knots: ArrayLike | None,
        raw: MPCStep | None,
        status: StepStatus,
    ) -> GuardedStep:
        """Apply the envelope to the MPC's move (toward 0 on a fallback) and keep the state."""
        lim = self.mpc.limits
        fallback = status.value.startswith("fallback")
        target = 0.0 if fallback or raw is None else raw.delta_u
        du = self._envelope(target)
        if r.size and math.isfinite(r[0]):
            self._r_last = float(r[0])
        u = min(max(self._r_last + du, lim.u_min), lim.u_max)
        clipped = bool(r_in.size and not (lim.u_min <= r_in[0] <= lim.u_max)) or (
            self._r_last + du != u
        )
        self._x_pred = None
        self._pending = (
            None if x is None else np.array(x, dtype=float),
            np.array(r, dtype=float),
            None if v_knots is None else np.array(v_knots, dtype=float),
            du,
            self.du_prev,
        )
        self.du_prev = du
        return GuardedStep(delta_u=du, u_command=u, status=status, clipped=clipped, mpc=raw)

    def fresh(self) -> GuardedController:
        """A controller in the initial state with the same MPC set-up and configuration."""
        return GuardedController(self.mpc.fresh(), self.config, self.clock)

    def _step_compiled(
        self,
        y: ArrayLike,
        r_knots: ArrayLike,
        v_knots: ArrayLike | None,
        rho: float,
        r_hi: ArrayLike | None,
        r_lo: ArrayLike | None,
    ) -> tuple[GuardedStep | None, int]:
        """:func:`_kernel.guard_step` and its code; no step when the guard's own path must
        take it."""
        k, G = self.mpc._kernel, self._G
        assert k is not None and G is not None
        if np.iscomplexobj(y) or np.iscomplexobj(r_knots):
            return None, _kernel.GUARD_PATH  # the own path names the argument
        try:
            ya = np.array(y, dtype=np.float64).reshape(-1)  # a copy: kept as the last sample
            v = _EMPTY if v_knots is None else _f64(v_knots).reshape(-1)
            t0 = self.clock()
            code, du, u, clipped, iters = _kernel.guard_step(
                ya,
                _EMPTY if self._y_last is None else self._y_last,
                self._y_last is not None,
                _f64(r_knots).reshape(-1),
                v,
                _EMPTY if r_hi is None else _f64(r_hi),
                _EMPTY if r_lo is None else _f64(r_lo),
                self.du_prev,
                float(rho),
                k.C,
                k.L,
                k.W,
                k.IW,
                G,
            )
        except (TypeError, ValueError):
            return None, _kernel.GUARD_PATH
        if code != 0:
            return None, code
        deadline = self.config.deadline_s
        late = deadline is not None and self._took(t0) > deadline
        r_sat = _kernel.saturated_preview(G, self._layout)
        status = StepStatus.solved(rho)
        raw = MPCStep(
            _kernel.guard_target(G, self._layout),
            k.plan.copy(),
            status,
            iters,
        )
        if late:  # discarded, not retried: the sample itself was fine
            self._took_sample(ya)
            r_in = _f64(r_knots).reshape(-1)
            return self._finish(ya, r_sat, r_in, v_knots, raw, StepStatus.FALLBACK_DEADLINE), code
        self._accept(ya, r_sat, None if v_knots is None else v.copy(), du)
        return GuardedStep(delta_u=du, u_command=u, status=status, clipped=clipped, mpc=raw), code

    @property
    def compiled(self) -> bool:
        """Whether the ordinary step is one compiled call (:func:`_kernel.guard_step`)."""
        return self._G is not None

    @property
    def last_sample(self) -> FloatArray | None:
        """The last plausible measurement (a frozen sensor repeats it)."""
        return self._y_last

    def compiled_data(self) -> tuple[FloatArray, np.ndarray, FloatArray, np.ndarray, FloatArray]:
        """``C, L, W, IW, G`` of :func:`_kernel.guard_step`, for a compiled caller that takes
        ordinary steps itself (:mod:`prolong.simulation._fast`)."""
        k, G = self.mpc._kernel, self._G
        if k is None or G is None:
            raise ConfigError("this controller has no compiled step")
        return k.C, k.L, k.W, k.IW, G

    def took_ordinary_step(
        self, y: ArrayLike, v_knots: ArrayLike | None, delta_u: float, du_before: float
    ) -> None:
        """Leave the guard as its own ordinary step would have: a compiled caller took
        that step with :func:`_kernel.guard_step` on measurement ``y`` and load preview
        ``v_knots``, applied ``delta_u``, and the adjustment before it was ``du_before``."""
        if self._G is None:
            raise ConfigError("this controller has no compiled step")
        self.du_prev = float(du_before)
        v = None if v_knots is None else np.array(v_knots, dtype=float).reshape(-1)
        r_sat = _kernel.saturated_preview(self._G, self._layout)
        self._accept(np.array(y, dtype=float).reshape(-1), r_sat, v, float(delta_u))

    def _took_sample(self, y: FloatArray) -> None:
        """What a plausible sample that differs from the last one does to the counters."""
        self._missing = 0
        self._frozen = 0
        self._y_last = y

    def _accept(self, y: FloatArray, r_sat: FloatArray, v: FloatArray | None, du: float) -> None:
        """The state after an ordinary step (plausible new sample ``y``, saturated preview
        ``r_sat``, load preview ``v``, applied ``du``); the arrays are kept, not copied."""
        self._took_sample(y)
        self._r_last = float(r_sat[0])
        self._x_pred = None
        self._pending = (y, r_sat, v, du, self.du_prev)
        self.du_prev = du

    def _envelope(self, target: float) -> float:
        """``target`` inside the magnitude and rate limits (toward it as far as allowed)."""
        return float(_rules.envelope(float(target), self.du_prev, self.mpc.limits_vector))

    def _predict(
        self,
        x: FloatArray | None,
        r: FloatArray,
        v_knots: ArrayLike | None,
        du: float,
        du_prev: float,
    ) -> None:
        """The model's state at the next sample, for when its measurement goes missing."""
        if x is None or r.size < 2:
            self._x_pred = None
            return
        m = self.mpc.model
        zoh = m.hold is Hold.ZOH
        w = self._w
        w[0] = r[0] + (du if zoh else du_prev)
        w[1] = (r[0] if zoh else r[1]) + du
        if v_knots is None:
            w[2:] = 0.0
        else:
            v = np.asarray(v_knots, dtype=float).reshape(-1)
            n_v = m.plant.n_v
            if v.size < 2 * n_v:
                self._x_pred = None
                return
            w[2:] = v[: 2 * n_v]
        if not (
            np.isfinite(w).all()
            and float(np.abs(w).max()) < _kernel.SQUARE_SAFE
            and float(np.abs(x).max()) < _kernel.SQUARE_SAFE
        ):
            self._x_pred = None
            return
        nxt = np.empty(x.size)
        _rules.advance_state(self._Ad, self._B_all, np.ascontiguousarray(x, dtype=float), w, nxt)
        self._x_pred = nxt if np.isfinite(nxt).all() else None

    def __post_init__(self) -> None:
        if not isinstance(self.mpc, SetpointMPC):
            raise ConfigError(
                f"GuardedController needs a SetpointMPC; got {type(self.mpc).__name__}"
            )
        if not isinstance(self.config, GuardConfig):
            raise ConfigError(
                f"GuardedController's config must be a GuardConfig; got "
                f"{type(self.config).__name__}"
            )
        if not callable(self.clock):
            raise ConfigError("GuardedController's clock must be a function returning seconds")
        lim_m = self.config.measurement_limits
        n = self.mpc.pred.n_x
        if lim_m is not None:
            for side, a in zip(("low", "high"), lim_m, strict=True):
                if np.ndim(a) not in (0, 1) or (np.ndim(a) == 1 and np.size(a) != n):
                    raise ShapeError(
                        f"GuardConfig.measurement_limits ({side}) has shape {np.shape(a)}; "
                        f"expected one number or ({n},), one per measured state"
                    )
        lim = self.mpc.limits
        if not (
            isinstance(self.du_prev, int | float | np.floating)
            and lim.du_min <= self.du_prev <= lim.du_max
        ):
            raise ConfigError(
                f"du_prev = {self.du_prev!r:.40} must be a number inside the adjustment limits "
                f"[{lim.du_min:.6g}, {lim.du_max:.6g}] (the envelope starts from it)"
            )
        m = self.mpc.model
        # x[k+1] = Ad x + [Br0 Br1 Bv0 Bv1] [u_k, u_k+1, v_k, v_k+1]
        self._B_all = np.ascontiguousarray(np.hstack([m.Br0, m.Br1, m.Bv0, m.Bv1]))
        self._Ad = np.ascontiguousarray(m.Ad)
        self._w = np.zeros(2 + 2 * m.plant.n_v)
        k = self.mpc._kernel
        self._layout = _kernel.guard_layout(m.plant.n_x, self.mpc.horizon)
        self._G = (
            _kernel.guard_work(m.plant.n_x, self.mpc.horizon, self.config.measurement_limits)
            if k is not None and k.solve
            else None
        )


def _check_shapes(
    n: int,
    p: int,
    y: ArrayLike | None,
    r_knots: ArrayLike,
    r_interval_max: ArrayLike | None,
    r_interval_min: ArrayLike | None,
) -> None:
    """A ShapeError (or ConfigError) naming the argument of :meth:`GuardedController.step`
    that is not real numbers of its shape: a wrong shape is a caller's mistake, not a
    missing sample or an absurd input (NaN and inf values are those, and keep their
    statuses)."""
    for name, value, shape in (
        ("y", y, (n,)),
        ("r_knots", r_knots, (p + 1,)),
        ("r_interval_max", r_interval_max, (p,)),
        ("r_interval_min", r_interval_min, (p,)),
    ):
        if value is not None:
            check_argument(name, value, shape)


def _within(a: ArrayLike, lo: float, hi: float) -> FloatArray:
    """``a`` clipped to ``[lo, hi]``; no copy when it is already inside (NaN stays NaN)."""
    arr = np.asarray(a, dtype=float)
    if arr.size and lo <= arr.min() and arr.max() <= hi:
        return arr
    return _clip(arr, lo, hi)


def _clip(a: ArrayLike, lo: float, hi: float) -> FloatArray:
    """``np.clip`` without its Python-level overhead (NaN stays NaN)."""
    return np.minimum(np.maximum(a, lo), hi)
