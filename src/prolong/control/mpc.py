"""The set-point reconfiguration MPC, Chapter 6 and Appendix C.

Placed in front of a closed production loop, it adjusts only the set-point:
``u = r + Δu`` (5.4). Each sample it minimizes (6.6), (C.7)

.. math:: J = \\rho\\, x_p' Q_p x_p + Δu_p' R_p Δu_p

subject to the box, rate and (optional) state limits of Appendix C.3, and applies
the first move (receding horizon). Everything that does not change with ``k`` is
built once; each step forms the linear term and the bounds and calls daqp.

Two holds (see :mod:`prolong.control.prediction`):

``zoh``
    the dissertation's form: ``Δu`` is a staircase, the prediction is the ZOH model.
``foh``
    ``Δu`` is a ramp between samples that reaches the computed value at the next
    sample; the prediction is the FOH model. On a continuous plant this avoids the
    kick that every ZOH step gives the fast current loop.

Two state costs: ``samples`` (the sum over predicted samples, (6.6)) and
``integrated`` (the exact integral of ``x' Q x`` over the horizon, divided by ``Ts``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray, check_positive
from prolong.control import _kernel, _rules
from prolong.control.constraints import SetpointLimits, rate_matrix, stack_constraints
from prolong.control.prediction import Prediction, build_prediction, interval_cost_matrix
from prolong.control.qp import DaqpSolver, QPSolution, QPStatus
from prolong.control.soft import RelaxedSolver, relaxed_problem, relaxed_rows
from prolong.errors import ConfigError, ProlongError, ShapeError
from prolong.systems.discretize import DiscreteLinearPlant, Hold

__all__ = ["MPCStep", "QPProblem", "QPSolver", "SetpointMPC", "StateCost", "StepStatus"]

_EMPTY = np.zeros(0)
# Up to this horizon the compiled dual method (warm-started from the last active set and
# basis) solves the QP; beyond, daqp on the kernel's data is faster (measured crossover
# p ≈ 45 on the benchmark's duty: at p = 50, 103 against 122 µs).
_KERNEL_SOLVE_MAX_HORIZON = 40


def check_argument(name: str, value: Any, shape: tuple[int, ...] | None = None) -> None:
    """A ConfigError naming the step argument ``name`` unless ``value`` is real numbers, a
    ShapeError unless it has ``shape`` (when given). One rule for every step
    (:meth:`SetpointMPC.step`, ``GuardedController.step``, ``GuardedBatch.step``)."""
    try:
        arr = np.asarray(value)
    except Exception:
        raise ConfigError(f"{name} must be real numbers; got {value!r:.60}") from None
    if arr.dtype.kind not in "iuf":
        raise ConfigError(f"{name} must be real numbers; got {value!r:.60}")
    if shape is not None and arr.shape != shape:
        raise ShapeError(f"{name} has shape {arr.shape}; expected {shape}")


def name_bad_argument(horizon: int, **args: Any) -> None:
    """Raise the error that names the argument of a step that is not real numbers of its
    shape; returns when every argument is (called when the step failed on one)."""
    shapes = {"r_interval_max": (horizon,), "r_interval_min": (horizon,), "rho": (),
              "du_prev": ()}  # fmt: skip
    for name, value in args.items():
        if value is not None:
            check_argument(name, value, shapes.get(name))


def real_number(name: str, value: Any) -> float:
    """``value`` as a float when it is one real number (an integer beyond any float becomes
    ±inf: absurd input, a fallback, not an error); a ConfigError naming ``name`` for text,
    bytes, None, booleans, complex numbers, arrays of more than one number."""
    if type(value) is float:  # the common case, checked first
        return value
    if isinstance(value, bool | str | bytes) or value is None:
        raise ConfigError(f"{name} must be a real number; got {value!r:.40}")
    if isinstance(value, int):
        try:
            return float(value)
        except OverflowError:
            return math.inf if value > 0 else -math.inf
    try:
        arr = np.asarray(value)
    except Exception:
        raise ConfigError(f"{name} must be a real number; got {value!r:.40}") from None
    if arr.ndim != 0 or arr.dtype.kind not in "iuf":
        raise ConfigError(f"{name} must be one real number; got {value!r:.40}")
    return float(arr)


def _f64(a: ArrayLike) -> FloatArray:
    return np.ascontiguousarray(a, dtype=np.float64)


class QPSolver(Protocol):
    """What the MPC needs of a QP solver (see :class:`DaqpSolver`)."""

    def set_hessian(self, H: FloatArray) -> None:
        """Replace the Hessian."""
        ...

    def solve(
        self, f: FloatArray, lb: FloatArray, ub: FloatArray, A_lb: FloatArray, A_ub: FloatArray
    ) -> QPSolution:
        """Solve with a new linear term and bounds."""
        ...


SolverFactory = Callable[[FloatArray, FloatArray, np.ndarray], QPSolver]


class StateCost(StrEnum):
    """How the state cost is measured over the horizon.

    Attributes
    ----------
    SAMPLES : str
        ``"samples"``: the sum of ``x' Q x`` over the predicted samples, (6.6).
    INTEGRATED : str
        ``"integrated"``: the exact integral of ``x' Q x`` over the horizon, divided by
        ``Ts``.

    Examples
    --------
    >>> StateCost("integrated") is StateCost.INTEGRATED
    True
    """

    SAMPLES = "samples"
    INTEGRATED = "integrated"


class StepStatus(StrEnum):
    """Outcome of one controller step.

    Attributes
    ----------
    OK : str
        ``"ok"``: the QP was solved.
    STATE_LIMIT_RELAXED : str
        The predicted states could not all stay inside their (soft) limits.
    NOMINAL : str
        ``rho = 0``: no reconfiguration requested (``Δu`` driven back to 0).
    FALLBACK_INFEASIBLE : str
        The QP was infeasible; the fallback move was applied.
    FALLBACK_SOLVER : str
        The solver failed; the fallback move was applied.
    FALLBACK_INPUT : str
        A non-finite measurement or preview; the fallback move was applied.
    FALLBACK_MEASUREMENT : str
        No usable measurement for too long; the fallback move was applied.
    FALLBACK_DEADLINE : str
        The solve took longer than allowed; the fallback move was applied.
    PREDICTED_STATE : str
        A sample was missing: the model's prediction was used as the state.

    Examples
    --------
    >>> StepStatus.solved(0.0), StepStatus.solved(1.0)
    (<StepStatus.NOMINAL: 'nominal'>, <StepStatus.OK: 'ok'>)
    """

    OK = "ok"
    STATE_LIMIT_RELAXED = "state_limit_relaxed"  # the predicted states could not all stay inside
    NOMINAL = "nominal"  # rho = 0: no reconfiguration requested (Δu driven back to 0)
    FALLBACK_INFEASIBLE = "fallback_infeasible"
    FALLBACK_SOLVER = "fallback_solver"
    FALLBACK_INPUT = "fallback_input"  # non-finite measurement or preview
    FALLBACK_MEASUREMENT = "fallback_measurement"  # no usable measurement for too long
    FALLBACK_DEADLINE = "fallback_deadline"  # the solve took longer than allowed
    PREDICTED_STATE = "predicted_state"  # a sample was missing: the model's prediction was used

    @staticmethod
    def solved(rho: float) -> StepStatus:
        """The status of a step solved normally: ``nominal`` at ρ = 0, else ``ok``."""
        return StepStatus.OK if rho > 0 else StepStatus.NOMINAL


@dataclass(frozen=True, eq=False)
class QPProblem:
    """The QP of one step: ``min ½ z'Hz + f'z``, ``lb <= z <= ub``, ``A_lb <= A z <= A_ub``.

    ``r_hi``/``r_lo`` are the reference extremes each decision is added to.
    """

    H: FloatArray
    f: FloatArray
    lb: FloatArray
    ub: FloatArray
    A: FloatArray
    A_lb: FloatArray
    A_ub: FloatArray
    r_hi: FloatArray
    r_lo: FloatArray

    def stacked(self) -> tuple[FloatArray, FloatArray]:
        """One-sided ``M z <= c`` (C.14)-(C.15), rows with infinite bounds dropped."""
        return stack_constraints(self.lb, self.ub, self.A, self.A_lb, self.A_ub)


@dataclass(frozen=True)
class MPCStep:
    """One step of the controller.

    Attributes
    ----------
    delta_u : float
        The move to apply: for ``zoh`` the adjustment held from now to the next sample,
        for ``foh`` the adjustment reached (by a ramp) at the next sample.
    plan : ndarray, shape (p,)
        The whole optimal sequence ``Δu_p`` (zeros on fallback).
    status : StepStatus
        Outcome of the step (solved, nominal, or which fallback).
    iterations : int
        Active-set iterations of the QP.

    Examples
    --------
    At ``rho = 0`` the MPC asks for no adjustment:

    >>> from prolong.systems import LinearPlant, discretize
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> mpc = SetpointMPC(discretize(plant, 0.1), 5, [[1.0]], 1.0,
    ...                   SetpointLimits.symmetric(1, 0.1, 0.05))
    >>> step = mpc.step([0.5], np.zeros(6), rho=0.0)
    >>> step.delta_u == 0.0, step.plan.shape, bool(np.all(step.plan == 0.0)), step.status
    (True, (5,), True, <StepStatus.NOMINAL: 'nominal'>)
    """

    delta_u: float
    plan: FloatArray
    status: StepStatus
    iterations: int


class SetpointMPC:
    """Set-point reconfiguration MPC for a single reference input.

    Parameters
    ----------
    model : DiscreteLinearPlant
        The sampled reference model; its hold (ZOH or FOH) is the hold of ``Δu``.
    horizon : int
        Prediction horizon ``p``.
    Q : array_like, shape (n_x, n_x)
        State weight (normalized by (7.7), see :func:`prolong.control.weights.normalized_weights`).
    R : float
        Adjustment weight.
    limits : SetpointLimits
        Table 7.1's box and rate limits.
    state_limits : (array_like, array_like), optional
        Lower and upper limits of the predicted states at the knots (``±inf`` where
        free), e.g. Table 7.1's motor current. They are soft: when the plant would exceed
        them whatever the adjustment (a reference too fast for the actuator), the MPC
        solves the relaxed problem of :mod:`prolong.control.soft` (the squared excess at
        a high weight), and the step says so (``state_limit_relaxed``); the set-point
        limits are always hard.
    intersample : int
        State limits apply at this many evenly spaced points of every sample interval
        (its end included), from the exact response between samples.
    solver_factory : callable, optional
        ``factory(H, A, soft) -> solver`` with the methods of :class:`DaqpSolver`
        (``set_hessian``, ``solve``); default daqp. For another QP solver or fault injection.
    cost : {"samples", "integrated"}
        How the state cost is measured over the horizon (:class:`StateCost`).

    Raises
    ------
    ConfigError
        If ``cost`` is not a state cost, ``R`` is not positive, the horizon is not a positive
        integer, the state limits are not ``lower < upper`` or ``intersample`` is not a
        positive integer.
    ShapeError
        If ``Q`` is not ``(n_x, n_x)``.

    Examples
    --------
    A first-order lag away from zero: the MPC pulls the set-point down as fast as the rate
    limit (0.05 per sample) allows:

    >>> from prolong.systems import LinearPlant, discretize
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> mpc = SetpointMPC(discretize(plant, 0.1), 5, [[1.0]], 1.0,
    ...                   SetpointLimits.symmetric(1, 0.1, 0.05))
    >>> step = mpc.step([0.5], np.zeros(6), rho=1.0)
    >>> round(step.delta_u, 6), step.status
    (-0.05, <StepStatus.OK: 'ok'>)
    """

    def __init__(
        self,
        model: DiscreteLinearPlant,
        horizon: int,
        Q: ArrayLike,
        R: float,
        limits: SetpointLimits,
        *,
        state_limits: tuple[ArrayLike, ArrayLike] | None = None,
        cost: str | StateCost = StateCost.SAMPLES,
        intersample: int = 4,
        solver_factory: SolverFactory | None = None,
    ) -> None:
        try:
            self.cost = StateCost(cost)
        except ValueError:
            raise ConfigError(f"cost must be 'samples' or 'integrated'; got {cost!r}") from None
        self.model = model
        self.limits = limits
        self.pred: Prediction = build_prediction(model, horizon)
        p, n = self.pred.horizon, model.plant.n_x
        Qm = np.atleast_2d(np.asarray(Q, dtype=float))
        if Qm.shape != (n, n):
            raise ShapeError(f"Q has shape {Qm.shape}; expected ({n}, {n})")
        self.Q = Qm
        self.R = check_positive("R", float(R))
        self.Hq, self.F = self._state_cost_terms()
        self.Rp = self.R * np.eye(p)
        self._E_x, G, self._x_lo, self._x_hi = self._state_rows(state_limits, intersample)
        self._A = np.ascontiguousarray(np.vstack([rate_matrix(p), G]))
        self._rho = 0.0
        # every row hard: when the state rows cannot hold, the relaxed problem of
        # prolong.control.soft is solved instead (one definition with the exported C code)
        soft = np.zeros(p + G.shape[0], dtype=bool)
        self._factory: SolverFactory = solver_factory or DaqpSolver
        self._soft = soft
        self._solver = self._factory(self.hessian(0.0), self._A, soft)
        self._lim = limits.vector(_garbage_tol(limits))
        self._kernel = None if solver_factory is not None else self._pack_kernel()
        self._relaxed_gi: RelaxedSolver | None = None  # made when first needed

    def fresh(self) -> SetpointMPC:
        """An independent controller with the same set-up: it shares the constant
        matrices (built once) and has its own solver and work arrays."""
        new = copy.copy(self)
        new._solver = self._factory(self.hessian(0.0), self._A, self._soft)
        new._rho = 0.0
        new._kernel = None if self._kernel is None else self._kernel.fresh()
        new._relaxed_gi = None
        return new

    def set_limits(self, limits: SetpointLimits) -> None:
        """Take ``limits`` from the next step on (the supervisor's adoption of new
        ``e_min+``/``e_max+``, (4.13)-(4.14)); nothing else of the set-up changes. A
        :class:`~prolong.control.guard_batch.GuardedBatch` made from this controller
        keeps the limits it was made with."""
        if not isinstance(limits, SetpointLimits):
            raise ConfigError(f"limits must be SetpointLimits; got {type(limits).__name__}")
        self.limits = limits
        self._lim = limits.vector(_garbage_tol(limits))
        if self._kernel is not None:
            self._kernel.limits[:] = self._lim

    @property
    def limits_vector(self) -> FloatArray:
        """The limits as both paths read them (:data:`prolong.control._rules.LIMIT_FIELDS`)."""
        return self._lim

    def inject_compiled_fault(self, fault: str, steps: int = 1) -> None:
        """Make the next ``steps`` compiled solves fail with ``fault`` ("infeasible",
        "iteration_limit" or "not_positive_definite"), for tests of what takes over (the
        reference path, the guard, the closed loop's plain path). A controller without
        the compiled path (a ``solver_factory`` of the caller's) has nothing to inject."""
        if self._kernel is None:
            raise ConfigError("this controller has no compiled path (a solver_factory was given)")
        if not isinstance(fault, str) or fault not in _kernel.FAULTS:
            raise ConfigError(f"fault must be one of {sorted(_kernel.FAULTS)}; got {fault!r:.40}")
        if not isinstance(steps, int) or isinstance(steps, bool) or not 0 <= steps <= 10**9:
            raise ConfigError(f"steps must be a whole number in [0, 1e9]; got {steps!r:.40}")
        self._kernel.inject(fault, steps)

    # ---------------------------------------------------------------- setup
    @property
    def horizon(self) -> int:
        """Prediction horizon ``p``."""
        return self.pred.horizon

    @property
    def hold(self) -> Hold:
        """How ``Δu`` is held between samples."""
        return self.model.hold

    def hessian(self, rho: float) -> FloatArray:
        """``H_0 = 2 (ρ S_u' Q_p S_u + R_p)`` of (C.8) (or its integrated-cost analogue)."""
        return np.ascontiguousarray(2.0 * (rho * self.Hq + self.Rp))

    def linear_term(self, rho: float, theta: FloatArray) -> FloatArray:
        """``b_0 = 2 ρ S_u' Q_p k_x`` of (C.8), with ``k_x`` (C.6) from the parameters θ."""
        return np.asarray(2.0 * rho * (self.F @ theta))

    def _state_cost_terms(self) -> tuple[FloatArray, FloatArray]:
        pr, p, _n = self.pred, self.pred.horizon, self.pred.n_x
        if self.cost is StateCost.SAMPLES:
            Qp = np.kron(np.eye(p), self.Q)
            return pr.Su.T @ Qp @ pr.Su, pr.Su.T @ Qp @ pr.K
        # integrated: sum over intervals of xi_j' W xi_j / Ts, xi_j = [x_j, w_j, w_{j+1}]
        plant = self.model.plant
        B = np.hstack([plant.B_r, plant.B_v])
        W = interval_cost_matrix(plant.A, B, self.model.Ts, self.Q) / self.model.Ts
        Hq = np.zeros((p, p))
        F = np.zeros((p, pr.n_theta))
        for j in range(p):
            E, D = pr.interval_signals(j)
            Hq += D.T @ W @ D
            F += D.T @ W @ E
        return 0.5 * (Hq + Hq.T), F

    def _state_rows(
        self, state_limits: tuple[ArrayLike, ArrayLike] | None, points: int
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Rows ``lo <= E θ + D z <= hi`` for the limited states at ``points`` per interval."""
        n, p = self.pred.n_x, self.pred.horizon
        if state_limits is None:
            return np.zeros((0, self.pred.n_theta)), np.zeros((0, p)), np.zeros(0), np.zeros(0)
        lo = np.broadcast_to(np.asarray(state_limits[0], dtype=float), (n,))
        hi = np.broadcast_to(np.asarray(state_limits[1], dtype=float), (n,))
        if np.any(lo >= hi) or np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
            raise ConfigError("state limits need lower < upper for every state")
        if int(points) != points or points < 1:
            raise ConfigError(f"intersample must be a positive integer; got {points!r}")
        idx = np.flatnonzero(np.isfinite(lo) | np.isfinite(hi))
        fractions = np.arange(1, int(points) + 1) / int(points)
        E, D = self.pred.states_between_samples(self.model, fractions)
        blocks = E.shape[0] // n
        rows = (np.arange(blocks)[:, None] * n + idx[None, :]).ravel()
        return E[rows], D[rows], np.tile(lo[idx], blocks), np.tile(hi[idx], blocks)

    def _pack_kernel(self) -> _kernel.KernelData:
        return _kernel.pack(
            horizon=self.horizon,
            n_x=self.pred.n_x,
            n_theta=self.pred.n_theta,
            n_v_knots=self.pred.n_v * (self.horizon + 1),
            foh=self.hold is Hold.FOH,
            limits=self._lim,
            Hq=self.Hq,
            R=self.R,
            F2=2.0 * self.F,
            E_x=self._E_x,
            x_lo=self._x_lo,
            x_hi=self._x_hi,
            A=self._A,
            solve=self.horizon <= _KERNEL_SOLVE_MAX_HORIZON,
        )

    # ----------------------------------------------------------------- step
    def _reference_extremes(
        self, r_knots: FloatArray, r_hi: FloatArray | None, r_lo: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """Highest / lowest reference each decision is added to (for the box):
        :func:`prolong.control._rules.reference_extremes`."""
        hi, lo = np.empty(self.horizon), np.empty(self.horizon)
        _rules.reference_extremes(
            np.ascontiguousarray(r_knots, dtype=float),
            _EMPTY if r_hi is None else np.ascontiguousarray(r_hi, dtype=float).reshape(-1),
            _EMPTY if r_lo is None else np.ascontiguousarray(r_lo, dtype=float).reshape(-1),
            self.hold is Hold.FOH,
            hi,
            lo,
        )
        return hi, lo

    def _inputs(
        self, x0: ArrayLike, r_knots: ArrayLike, v_knots: ArrayLike | None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        p, n_v = self.horizon, self.model.plant.n_v
        x = np.asarray(x0, dtype=float)
        r = np.asarray(r_knots, dtype=float)
        v = np.zeros((p + 1, n_v)) if v_knots is None else np.asarray(v_knots, dtype=float)
        if v.size == (p + 1) * n_v:
            v = v.reshape(p + 1, n_v)
        if x.shape != (self.pred.n_x,) or r.shape != (p + 1,) or v.shape != (p + 1, n_v):
            raise ShapeError(
                f"step needs x0 ({self.pred.n_x},), r_knots ({p + 1},), v_knots ({p + 1}, "
                f"{n_v}); got {x.shape}, {r.shape}, {v.shape}"
            )
        return x, r, v

    def problem(
        self,
        x0: ArrayLike,
        r_knots: ArrayLike,
        v_knots: ArrayLike | None = None,
        *,
        du_prev: float = 0.0,
        rho: float,
        r_interval_max: ArrayLike | None = None,
        r_interval_min: ArrayLike | None = None,
    ) -> QPProblem:
        """The QP (6.7) with constraints (C.14) of one step; see :meth:`step` for the arguments."""
        x, r, v = self._inputs(x0, r_knots, v_knots)
        hi, lo = self._reference_extremes(
            r,
            None if r_interval_max is None else np.asarray(r_interval_max, dtype=float),
            None if r_interval_min is None else np.asarray(r_interval_min, dtype=float),
        )
        theta = self.pred.theta(x, r, v, du_prev)
        box_lb, box_ub = self.limits.box(hi, lo)
        rate_lb, rate_ub = self.limits.rate(du_prev, self.horizon)
        if self._x_lo.size:
            free = self._E_x @ theta
            A_lb = np.concatenate([rate_lb, self._x_lo - free])
            A_ub = np.concatenate([rate_ub, self._x_hi - free])
        else:
            A_lb, A_ub = rate_lb, rate_ub
        return QPProblem(
            H=self.hessian(rho),
            f=self.linear_term(rho, theta),
            lb=box_lb,
            ub=box_ub,
            A=self._A,
            A_lb=A_lb,
            A_ub=A_ub,
            r_hi=hi,
            r_lo=lo,
        )

    def step(
        self,
        x0: ArrayLike,
        r_knots: ArrayLike,
        v_knots: ArrayLike | None = None,
        *,
        du_prev: float = 0.0,
        rho: float,
        r_interval_max: ArrayLike | None = None,
        r_interval_min: ArrayLike | None = None,
    ) -> MPCStep:
        """Solve the MPC problem at one sample and return the move to apply.

        Parameters
        ----------
        x0 : array_like, shape (n_x,)
            State estimate at this sample.
        r_knots : array_like, shape (p+1,)
            Reference preview ``r(t_k + j Ts)``, ``j = 0..p``.
        v_knots : array_like, shape (p+1,) or (p+1, n_v), optional
            Measured-disturbance preview (zero when omitted).
        du_prev : float
            The adjustment applied at the last sample (the rate limit is relative to it).
        rho : float
            Adaptation parameter ρ >= 0 (0: no reconfiguration).
        r_interval_max, r_interval_min : array_like, shape (p,), optional
            The reference's extremes on each interval, to keep ``u`` inside its box
            between samples; default: from the knots.

        Notes
        -----
        The hot path is one compiled call (:mod:`prolong.control._kernel`): it forms θ,
        the bounds and the linear term in preallocated arrays and solves the QP with the
        Goldfarb-Idnani dual active-set method. Anything unusual (wrong shapes,
        non-finite values, an infeasible problem where the soft state rows must give way,
        a solver factory of the caller's) goes through :meth:`step_reference` (daqp),
        which is the reference: tests compare the two.
        """

        rho, du_prev = real_number("rho", rho), real_number("du_prev", du_prev)
        k = self._kernel
        relax = False
        if k is not None:
            try:
                code, du, iters = _kernel.mpc_step(
                    _f64(x0),
                    _f64(r_knots),
                    _EMPTY if v_knots is None else _f64(v_knots).reshape(-1),
                    _EMPTY if r_interval_max is None else _f64(r_interval_max),
                    _EMPTY if r_interval_min is None else _f64(r_interval_min),
                    float(du_prev),
                    float(rho),
                    k.C,
                    k.L,
                    k.W,
                    k.IW,
                    k.solve,
                )
            except Exception:  # not numbers (numba's TypingError too): the reference says why
                code = _kernel.UNUSUAL
            if code == _kernel.PREPARED:
                code, du, iters = self._solve_prepared(k, float(du_prev), float(rho))
            if code == 0:
                return MPCStep(du, k.plan.copy(), StepStatus.solved(rho), iters)
            relax = code == _kernel.GI_INFEASIBLE
        return self.step_reference(
            x0,
            r_knots,
            v_knots,
            du_prev=du_prev,
            rho=rho,
            r_interval_max=r_interval_max,
            r_interval_min=r_interval_min,
            relax=relax,
        )

    def _solve_prepared(
        self, k: _kernel.KernelData, du_prev: float, rho: float
    ) -> tuple[int, float, int]:
        """daqp on the QP the kernel formed; ``(code, Δu, iterations)`` as the kernel's."""
        solver = self._solver
        assert isinstance(solver, DaqpSolver)  # a kernel exists only with the default solver
        self._sync_hessian(rho)
        # the kernel's bounds are [box, rate rows, state rows]: daqp's packed order
        sol = solver.solve_packed(k.f, k.lower, k.upper)
        if sol.status is not QPStatus.OPTIMAL:
            return _kernel.UNUSUAL, 0.0, 0  # the reference path redoes it and says why
        lb0, ub0 = float(k.lower[0]), float(k.upper[0])
        if self._garbage(sol.z, lb0, ub0, du_prev):
            return _kernel.UNUSUAL, 0.0, 0
        k.plan[:] = sol.z
        du = self.limits.project(float(sol.z[0]), du_prev, float(k.r_hi[0]), float(k.r_lo[0]))
        return 0, du, sol.iterations

    def step_reference(
        self,
        x0: ArrayLike,
        r_knots: ArrayLike,
        v_knots: ArrayLike | None = None,
        *,
        du_prev: float = 0.0,
        rho: float,
        r_interval_max: ArrayLike | None = None,
        r_interval_min: ArrayLike | None = None,
        relax: bool = False,
    ) -> MPCStep:
        """Solve the MPC problem at one sample: the straightforward implementation.

        :meth:`step` computes the same result in one compiled call (tests compare the two
        on random, infeasible and non-finite inputs); this one builds the
        :class:`QPProblem` with numpy, solves it with daqp and is the reference; every
        step the compiled path does not handle ends here. Parameters as for :meth:`step`;
        ``relax``: the compiled step found the hard problem infeasible, so the relaxed
        problem of :mod:`prolong.control.soft` is solved without asking daqp again, or,
        with no state rows, the step falls back (``fallback_infeasible``): the rule the
        exported C code follows (on an ill-conditioned problem, a huge ρ on a stiff plant,
        daqp may fail where the dual method finds it infeasible, and its tolerance accepts
        a problem infeasible by 1e-6).
        Arguments that are not numbers of the right shape raise a ConfigError or ShapeError
        naming them.
        """
        try:
            x, r, v = self._inputs(x0, r_knots, v_knots)
            du_prev, rho = real_number("du_prev", du_prev), real_number("rho", rho)
            if r_interval_max is not None or r_interval_min is not None:
                name_bad_argument(
                    self.horizon, r_interval_max=r_interval_max, r_interval_min=r_interval_min
                )
        except ProlongError:
            raise
        except (TypeError, ValueError):
            name_bad_argument(
                self.horizon, x0=x0, r_knots=r_knots, v_knots=v_knots, du_prev=du_prev, rho=rho
            )
            raise
        # the kernel's rule (_kernel.ABSURD): non-finite or absurdly large inputs are not data
        ordinary = all(
            bool(np.all(np.abs(a) < _kernel.ABSURD)) for a in (x, r, v, du_prev, rho)
        ) and bool(rho >= 0)
        if not ordinary:
            hi, lo = self._reference_extremes(np.nan_to_num(r), None, None)
            return self._fallback(du_prev, hi, lo, StepStatus.FALLBACK_INPUT)
        with np.errstate(over="ignore", invalid="ignore"):
            qp = self.problem(
                x,
                r,
                v,
                du_prev=du_prev,
                rho=rho,
                r_interval_max=r_interval_max,
                r_interval_min=r_interval_min,
            )
        if not (
            np.all(np.isfinite(qp.H))
            and np.all(np.isfinite(qp.f))
            and not np.any(np.isnan(qp.A_lb))
            and not np.any(np.isnan(qp.A_ub))
        ):
            # finite but absurd inputs (1e300 A, ρ = 1e308) overflow the problem data
            return self._fallback(du_prev, qp.r_hi, qp.r_lo, StepStatus.FALLBACK_INPUT)
        self._sync_hessian(float(rho), qp.H)
        if relax and not self._x_lo.size and self._kernel_qp(qp) is not None:
            # no state row to relax: the compiled step's verdict stands (daqp's tolerance
            # would accept a problem infeasible by 1e-6; the exported C code does not)
            return self._fallback(du_prev, qp.r_hi, qp.r_lo, StepStatus.FALLBACK_INFEASIBLE)
        kernel_qp = self._kernel_qp(qp) if relax and self._x_lo.size else None
        if kernel_qp is not None:
            # the compiled step found this very problem infeasible: the relaxed problem on
            # the data it formed (the exported C code's numbers)
            H, f, lo, hi = kernel_qp
            sol = self.relaxed_solver().from_kernel(H, f, lo, hi, float(rho))
            if sol.status is QPStatus.INFEASIBLE:
                return self._fallback(du_prev, qp.r_hi, qp.r_lo, StepStatus.FALLBACK_INFEASIBLE)
        else:
            sol = self._solver.solve(qp.f, qp.lb, qp.ub, qp.A_lb, qp.A_ub)
        if sol.status is QPStatus.INFEASIBLE and self._x_lo.size:
            sol = self._solve_relaxed(qp, float(rho))
        if sol.status not in (QPStatus.OPTIMAL, QPStatus.SOFT_OPTIMAL):
            status = (
                StepStatus.FALLBACK_INFEASIBLE
                if sol.status is QPStatus.INFEASIBLE
                else StepStatus.FALLBACK_SOLVER
            )
            return self._fallback(du_prev, qp.r_hi, qp.r_lo, status)
        if self._garbage(sol.z, float(qp.lb[0]), float(qp.ub[0]), du_prev):
            return self._fallback(du_prev, qp.r_hi, qp.r_lo, StepStatus.FALLBACK_SOLVER)
        # the solver's tolerance aside, the applied move is exactly inside the limits
        du = self.limits.project(float(sol.z[0]), du_prev, float(qp.r_hi[0]), float(qp.r_lo[0]))
        ok = StepStatus.solved(rho)
        if sol.status is QPStatus.SOFT_OPTIMAL:
            ok = StepStatus.STATE_LIMIT_RELAXED
        return MPCStep(du, sol.z, ok, sol.iterations)

    def _kernel_qp(self, qp: QPProblem) -> tuple[FloatArray, ...] | None:
        """The QP the compiled step last formed (:meth:`KernelData.scaled_qp`), if it is
        ``qp``'s (the same linear term, box and rate bounds, to 1e-9): a batch of
        controllers forms its QPs in work arrays of its own, and then this one's are stale."""
        if self._kernel is None:
            return None
        H, f, lo, hi = self._kernel.scaled_qp()
        p = self.horizon
        scale = self._kernel.row_scale[: 2 * p]
        mine = np.concatenate([f, lo[: 2 * p], hi[: 2 * p]])
        with np.errstate(invalid="ignore", over="ignore"):
            want = np.concatenate([qp.f, np.concatenate([qp.lb, qp.A_lb[:p]]) * scale,
                                   np.concatenate([qp.ub, qp.A_ub[:p]]) * scale])  # fmt: skip
        tol = 1e-9 * (1.0 + np.abs(want[np.isfinite(want)]).max(initial=0.0))
        same = mine.shape == want.shape and bool(np.all(np.abs(mine - want) <= tol))
        return (H, f, lo, hi) if same else None

    def relaxed_solver(self) -> RelaxedSolver:
        """The solver of this controller's relaxed problem (:mod:`prolong.control.soft`),
        made when first needed; :mod:`prolong.codegen` exports its rows."""
        if self._relaxed_gi is None:
            p = self.horizon
            self._relaxed_gi = RelaxedSolver(relaxed_rows(self._A[:p], self._A[p:]), p)
        return self._relaxed_gi

    def _solve_relaxed(self, qp: QPProblem, rho: float) -> QPSolution:
        """The relaxed problem of :mod:`prolong.control.soft` (the state rows give way, at
        the cost of their largest squared excess); SOFT_OPTIMAL when it is solved, its
        plan ``z``. With a solver factory of the caller's, that solver solves it."""
        p = self.horizon
        gi = self.relaxed_solver()
        H = qp.H
        if self._kernel is not None:  # the compiled step's Hessian, formed as it forms it
            H = 2.0 * rho * self.Hq
            H[np.diag_indices(p)] += 2.0 * self.R
        rp = relaxed_problem(H, qp.f, qp.lb, qp.ub, gi.rows, qp.A_lb[:p], qp.A_ub[:p],
                             qp.A_lb[p:], qp.A_ub[p:])  # fmt: skip
        if self._kernel is not None:
            return gi.solve(rp, rho)
        solver = self._factory(rp.H, rp.A, np.zeros(rp.A.shape[0], dtype=bool))
        sol = solver.solve(rp.f, rp.lb, rp.ub, rp.A_lb, rp.A_ub)
        if sol.status is not QPStatus.OPTIMAL:
            return QPSolution(np.zeros(p), sol.status, sol.iterations, sol.exitflag)
        return QPSolution(sol.z[:p].copy(), QPStatus.SOFT_OPTIMAL, sol.iterations, 2)

    def _sync_hessian(self, rho: float, H: FloatArray | None = None) -> None:
        """Give the solver the Hessian of ``rho`` (``H`` if already formed) when ρ changed."""
        if rho != self._rho:
            self._solver.set_hessian(self.hessian(rho) if H is None else H)
            self._rho = rho

    def _garbage(self, z: FloatArray, lb0: float, ub0: float, du_prev: float) -> bool:
        """A "solution" that is not finite, or whose first move (the one applied) breaks the
        box or the rate limit beyond the solver's tolerance, is garbage."""
        if z.shape != (self.horizon,) or not np.isfinite(z).all():
            return True
        return bool(_rules.first_move_garbage(float(z[0]), du_prev, lb0, ub0, self._lim))

    def _fallback(
        self, du_prev: float, hi: FloatArray, lo: FloatArray, status: StepStatus
    ) -> MPCStep:
        """Back toward Δu = 0 (the production controller alone) within the limits."""
        prev = float(du_prev) if np.isfinite(du_prev) else 0.0
        h = float(hi[0]) if np.isfinite(hi[0]) else 0.0
        lw = float(lo[0]) if np.isfinite(lo[0]) else 0.0
        du = self.limits.project(0.0, prev, h, lw)
        return MPCStep(du, np.zeros(self.horizon), status, 0)


def _garbage_tol(limits: SetpointLimits) -> float:
    """How far beyond the limits a solver's first move may land and still be taken
    (then projected): the solver's tolerance, at least 1e-5."""
    return max(1e-5, 1e-4 * limits.du_max)
