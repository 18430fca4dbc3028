"""The sampled-data closed loop: plant (with its production controller) and the MPC.

The plant is driven by ``u = r + Δu`` (5.4); the MPC samples it every ``Ts``.

``discrete`` plant mode
    the plant is the MPC's own sampled model at ``Ts`` (the dissertation's matched
    case): the reference is sampled and held like the adjustment.
``continuous`` plant mode
    the continuous-time plant with the continuous reference and load, simulated
    exactly (matrix exponential, inputs linear between the points of a fine grid of
    ``Ts / substeps``): what a real actuator sees. ``Δu`` is applied as the MPC's hold
    says: a staircase (``zoh``) or a ramp reaching each new value at the next sample
    (``foh``).
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from prolong._memory import check_budget
from prolong._validation import FloatArray, check_positive
from prolong.control.guard import GuardedController
from prolong.control.mpc import SetpointMPC, StepStatus
from prolong.control.observer import LuenbergerObserver
from prolong.errors import ConfigError, ShapeError
from prolong.simulation._fast import advance, fine_states, free_run, run_guarded, setpoint_ufunc
from prolong.simulation.references import Reference
from prolong.supervision.supervisor import LowLevelSupervisor, SupervisorWindow
from prolong.systems.discretize import Hold, discretize, hold_matrices, lift
from prolong.systems.linear import LinearPlant
from prolong.systems.roles import System, as_plant

__all__ = ["ClosedLoopResult", "PlantMode", "Sensor", "run_closed_loop"]

Load = Callable[[FloatArray], FloatArray]
Sensor = Callable[[int, FloatArray], FloatArray | None]
Preview = tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None]


class PlantMode(StrEnum):
    """How the plant is simulated.

    Attributes
    ----------
    DISCRETE : str
        ``"discrete"``: the plant is the MPC's own sampled model at ``Ts`` (the matched
        case); the reference is sampled and held like the adjustment.
    CONTINUOUS : str
        ``"continuous"``: the continuous-time plant, simulated exactly on a fine grid of
        ``Ts / substeps``.

    Examples
    --------
    >>> PlantMode("discrete") is PlantMode.DISCRETE
    True
    """

    DISCRETE = "discrete"
    CONTINUOUS = "continuous"


@dataclass(frozen=True, eq=False)
class ClosedLoopResult:
    """Trajectories of one closed-loop run (time-major), with the names of its signals.

    ``t, x, r, delta_u, u, v`` are on the simulation grid (the samples in ``discrete``
    mode, the fine grid in ``continuous`` mode); ``x`` is (N, n_x), ``v`` (N, n_v) (every
    disturbance); ``t_k, delta_u_k, status`` are per MPC sample. ``state_names``,
    ``disturbance_names``, ``units`` and ``tracked`` (the state that follows the set-point,
    when the run was given a :class:`~prolong.systems.roles.System`) say what the columns are.

    Attributes
    ----------
    mode : PlantMode
        How the plant was simulated.
    hold : Hold
        The hold of ``Δu`` (the controller's, else the nominal run's).
    Ts : float
        MPC sample time [s].
    t : ndarray, shape (N,)
        The simulation grid [s].
    x : ndarray, shape (N, n_x)
        The plant's states, in their units (:attr:`units`).
    r, delta_u, u : ndarray, shape (N,)
        Reference, adjustment and commanded set-point ``u = r + Δu`` [set-point unit].
    v : ndarray, shape (N, n_v)
        Measured disturbances (the EMA's load torque [in*lbf]).
    t_k : ndarray, shape (K,)
        Times of the MPC samples [s].
    delta_u_k : ndarray, shape (K,)
        The adjustment decided at each sample [set-point unit].
    status : tuple of StepStatus
        Outcome of each MPC step.
    iterations : ndarray of int, shape (K,)
        QP iterations of each step.
    rho_k : ndarray, shape (K,)
        ρ of each step [-].
    clipped : ndarray of bool, shape (K,)
        Per sample: the commanded set-point hit ``[u_min, u_max]``.
    state_names, disturbance_names : tuple of str
        Names of the columns of ``x`` and ``v``.
    units : mapping of str to str
        Unit of each named signal (empty without a System).
    tracked : str or None
        The state that follows the set-point (None without a System).
    long_names : mapping of str to str
        Descriptions of the signals (empty without a System).
    unrecorded : Unrecorded or None
        Extremes of a long run's start that was not kept on the fine grid.
    x_hat_k : ndarray, shape (K, n_x)
        The observer's estimates at the samples (empty without an observer).

    Examples
    --------
    >>> from prolong.simulation.references import Ramp
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> res = run_closed_loop(plant, Ramp(1.0), duration=1.0, Ts=0.1, mode="discrete")
    >>> res.x.shape, res.t_k.shape, res.status_counts()
    ((11, 1), (10,), {'nominal': 10})
    >>> round(res.max_abs("x0"), 6)
    0.335747
    """

    mode: PlantMode
    hold: Hold
    Ts: float
    t: FloatArray
    x: FloatArray
    r: FloatArray
    delta_u: FloatArray
    u: FloatArray
    v: FloatArray
    t_k: FloatArray
    delta_u_k: FloatArray
    status: tuple[StepStatus, ...]
    iterations: np.ndarray
    rho_k: FloatArray
    clipped: np.ndarray  # per sample: the commanded set-point hit [u_min, u_max]
    state_names: tuple[str, ...] = ()
    disturbance_names: tuple[str, ...] = ()
    units: Mapping[str, str] = field(default_factory=dict)
    tracked: str | None = None
    long_names: Mapping[str, str] = field(default_factory=dict)
    unrecorded: Unrecorded | None = None  # a long run's start, kept as extremes only
    x_hat_k: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))  # observer's x̂

    def to_pandas(self) -> Any:
        """The signals on the simulation grid as a ``pandas.DataFrame`` indexed by time [s]
        (``df.attrs["units"]`` holds the units); see :mod:`prolong.simulation.export`."""
        from prolong.simulation.export import to_pandas

        return to_pandas(self)

    def to_xarray(self) -> Any:
        """A CF-style ``xarray.Dataset`` (units and long names on every variable, the step
        statuses as flagged integer codes); see :mod:`prolong.simulation.export`."""
        from prolong.simulation.export import to_xarray

        return to_xarray(self)

    def plot(self, signals: Sequence[str] | None = None) -> Any:
        """A matplotlib figure of the run: set-point, Δu and the states (or ``signals``);
        see :func:`prolong.plotting.plot_result`."""
        from prolong.plotting.closed_loop import plot_result

        return plot_result(self, signals)

    def state(self, name: str) -> FloatArray:
        """The trajectory of state ``name`` on the simulation grid, shape (N,)."""
        return np.asarray(self.x[:, self._column(name, self.state_names, "state")])

    def disturbance(self, name: str) -> FloatArray:
        """The trajectory of disturbance ``name``, shape (N,)."""
        return np.asarray(self.v[:, self._column(name, self.disturbance_names, "disturbance")])

    @staticmethod
    def _column(name: str, names: Sequence[str], what: str) -> int:
        try:
            return list(names).index(name)
        except ValueError:
            raise ConfigError(
                f"{name!r} is not a {what} of this run; {what}s: {', '.join(names) or 'none'}"
            ) from None

    @property
    def points_per_sample(self) -> int:
        """Fine-grid points per MPC sample (1 in discrete mode): ``x[::points_per_sample]``
        are the states at the samples."""
        return max(1, round(self.Ts / float(self.t[1] - self.t[0]))) if self.t.size > 1 else 1

    def max_abs(self, state: int | str) -> float:
        """Largest ``|x[:, state]|`` over the whole run (its unrecorded start included)."""
        j = self.index(state) if isinstance(state, str) else state
        peak = float(np.abs(self.x[:, j]).max())
        if self.unrecorded is not None:
            peak = max(peak, float(self.unrecorded.x_abs_max[j]))
        return peak

    def max_abs_error(self, state: int | str) -> float:
        """Largest ``|r - x[:, state]|`` over the whole run (the tracking error)."""
        j = self.index(state) if isinstance(state, str) else state
        peak = float(np.abs(self.r - self.x[:, j]).max())
        if self.unrecorded is not None:
            peak = max(peak, float(self.unrecorded.error_abs_max[j]))
        return peak

    def index(self, name: str) -> int:
        """Column of state ``name`` in ``x``."""
        return self._column(name, self.state_names, "state")

    def status_counts(self) -> dict[str, int]:
        """How many MPC steps ended in each status (and how many set-points were clipped)."""
        counts = dict(Counter(s.value for s in self.status))
        if np.any(self.clipped):
            counts["setpoint_clipped"] = int(np.count_nonzero(self.clipped))
        return counts

    def mean_square(self, state: int | str, t_from: float = 0.0) -> float:
        """Time average of ``x[:, state]²`` (a column or a state's name) from ``t_from`` on.

        Continuous mode: the trapezoidal integral over the fine grid divided by the time
        span; discrete mode: the mean over the samples (the sampled cost of (7.2)).
        """
        j = self.index(state) if isinstance(state, str) else state
        return self._time_mean(self.x[:, j] ** 2, t_from)

    def tracking_mean_square(self, t_from: float = 0.0) -> float:
        """Time average of ``(x_tracked - r)²`` from ``t_from`` on, as :meth:`mean_square`
        takes it: the tracking loss against the reference of the run."""
        if self.tracked is None:
            raise ConfigError("the run has no tracked state (it was not given a System)")
        return self._time_mean((self.state(self.tracked) - self.r) ** 2, t_from)

    def _time_mean(self, values: FloatArray, t_from: float) -> float:
        """The time average of ``values`` on the grid from ``t_from`` on (trapezoids on the
        fine grid; the mean of the samples in discrete mode)."""
        keep = self.t >= t_from - 1e-12
        if np.count_nonzero(keep) < 2:
            raise ConfigError(f"no samples after t = {t_from} s; run longer")
        sq = values[keep]
        if self.mode is PlantMode.DISCRETE:
            return float(np.mean(sq))
        tt = self.t[keep]
        return float(np.trapezoid(sq, tt) / (tt[-1] - tt[0]))


def setpoint(r: FloatArray, du: FloatArray, limits: tuple[float, float] | None) -> FloatArray:
    """The commanded set-point ``u``: as the guard forms it, the reference saturated to the
    limits plus Δu, saturated again (broadcasting ``r`` against ``du``); ``r + Δu`` with
    no limits. NaN stays NaN. One definition with the compiled loop's
    (:func:`prolong.simulation._fast.command`)."""
    if limits is None:
        return np.asarray(r + du)
    return np.asarray(setpoint_ufunc(r, du, limits[0], limits[1]))


@dataclass(frozen=True, eq=False)
class _Schedule:
    """The reference and the load on the whole run's grid, evaluated at once (both are
    known in advance), and every sample's preview read off it.

    The grid is ``t_i = i Ts / ns`` (``ns = 1``: the samples) up to ``p`` samples past the
    end, so that the last previews are there too. Row ``k`` of ``R, V`` is the preview at
    ``t_k``: the reference and the loads (flattened) at the knots ``t_k .. t_{k+p}``; of
    ``HI, LO`` (on a fine grid; no columns on the samples) the reference's extremes on
    each of the ``p`` intervals between them.
    """

    ns: int
    p: int
    n_v: int
    r: FloatArray  # (M,) with M = (K + p) ns + 1
    v: FloatArray  # (M, n_v)
    R: FloatArray  # (K, p+1)
    V: FloatArray  # (K, (p+1) n_v)
    HI: FloatArray  # (K, p) or (K, 0)
    LO: FloatArray

    @classmethod
    def over(
        cls,
        reference: Reference,
        load: Load,
        Ts: float,
        ns: int,
        K: int,
        p: int,
        n_v: int,
        k0: int = 0,
    ) -> _Schedule:
        # samples k0 .. k0+K (a block of a long run): the same grid points as the whole run's
        t = np.arange(k0 * ns, (k0 + K + p) * ns + 1) * (Ts / ns)
        r = np.asarray(reference(t), dtype=float).reshape(-1)
        v = _load_at(load, t, n_v)
        win = np.lib.stride_tricks.sliding_window_view
        R = np.ascontiguousarray(win(r[::ns], p + 1)[:K])
        V = np.ascontiguousarray(win(v[::ns], p + 1, axis=0)[:K].transpose(0, 2, 1))
        V = V.reshape(K, (p + 1) * n_v)
        if ns == 1 or p == 0:
            HI = LO = np.zeros((K, 0))
        else:
            body, ends = r[:-1].reshape(K + p, ns), r[ns::ns]
            hi = np.maximum(body.max(axis=1), ends)
            lo = np.minimum(body.min(axis=1), ends)
            HI = np.ascontiguousarray(win(hi, p)[:K])
            LO = np.ascontiguousarray(win(lo, p)[:K])
        return cls(ns, p, n_v, r, v, R, V, HI, LO)

    def preview(self, k: int) -> Preview:
        """Reference and loads (p+1, n_v) at the knots, the reference's extremes between."""
        hi = self.HI[k] if self.HI.shape[1] else None
        lo = self.LO[k] if self.LO.shape[1] else None
        return self.R[k], self.V[k].reshape(self.p + 1, self.n_v), hi, lo


class _Loop:
    """One run's plant side, from sample to sample: on interval ``k`` the set-point on its
    grid points is ``U[k] = setpoint(RS[k], d)`` with ``d`` linear from ``d0`` to ``d1``
    (``frac``), and the state at its end ``Ad x + Gu U[k] + XV[k]`` (``XV``: the load's
    share). :meth:`step` is all the loop needs (the compiled stretches of
    :func:`prolong.simulation._fast.run_guarded` do the same); :meth:`trajectories` fills
    the simulation grid afterwards."""

    def __init__(
        self,
        sched: _Schedule,
        limits: tuple[float, float] | None,
        Ad: FloatArray,
        Gu: FloatArray,
        RS: FloatArray,
        XV: FloatArray,
        frac: FloatArray,
    ) -> None:
        self.sched, self.limits, self.frac = sched, limits, frac
        self.Ad, self.Gu = np.ascontiguousarray(Ad), np.ascontiguousarray(Gu)
        self.RS, self.XV = np.ascontiguousarray(RS), np.ascontiguousarray(XV)
        self.U = np.zeros(RS.shape)

    def step(self, k: int, x: FloatArray, d0: float, d1: float) -> FloatArray:
        u = self.U[k]
        u[:] = setpoint(self.RS[k], d0 + (d1 - d0) * self.frac, self.limits)
        return np.asarray(advance(np.ascontiguousarray(x, dtype=float), self.Ad, self.Gu, u,
                                  self.XV[k], np.empty(x.size)))  # fmt: skip

    def free_run(self, x0: FloatArray) -> FloatArray:
        """The states at the samples (K+1, n) with no adjustment (Δu = 0) from ``x0``, as
        :meth:`step` would give them, in one compiled call (:func:`_fast.free_run`);
        ``U`` is filled on the way."""
        self.U[:] = setpoint(self.RS, np.zeros(1), self.limits)
        out = np.empty((len(self.U) + 1, np.size(x0)))
        return np.asarray(
            free_run(np.asarray(x0, dtype=float), self.Ad, self.Gu, self.U, self.XV, out)
        )

    def trajectories(
        self, xk: FloatArray, d0: FloatArray, d1: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """``x, r, Δu, u, v`` on the simulation grid, from the states at the samples ``xk``
        (K+1, n) and each interval's adjustments at its ends ``d0, d1`` (K,)."""
        raise NotImplementedError


class _DiscretePlant:
    """The sampled model at Ts: one grid point per sample; r and v held for ZOH."""

    substeps = 1

    def __init__(self, plant: LinearPlant, Ts: float, hold: Hold) -> None:
        self.m = discretize(plant, Ts, hold)
        self.hold = hold

    def loop(self, sched: _Schedule, K: int, limits: tuple[float, float] | None) -> _Loop:
        m, zoh = self.m, self.hold is Hold.ZOH
        r, v = sched.r[: K + 1], sched.v[: K + 1]
        RS = np.stack([r[:-1], r[:-1] if zoh else r[1:]], axis=1)
        v1 = v[:-1] if zoh else v[1:]
        XV = v[:-1] @ m.Bv0.T + v1 @ m.Bv1.T
        Gu = np.hstack([m.Br0, m.Br1])
        return _DiscreteLoop(sched, limits, m.Ad, Gu, RS, XV, np.array([0.0, 1.0]))


class _DiscreteLoop(_Loop):
    def trajectories(
        self, xk: FloatArray, d0: FloatArray, d1: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        K = d0.size
        r = np.append(self.RS[:, 0], self.sched.r[K])
        du = np.append(d0, d1[-1])
        u = np.append(self.U[:, 0], setpoint(r[K:], d1[-1:], self.limits))
        return xk, r, du, u, self.sched.v[: K + 1].copy()


class _ContinuousPlant:
    """The continuous plant on a fine grid, exact for inputs linear between grid points."""

    def __init__(self, plant: LinearPlant, Ts: float, substeps: int) -> None:
        self.substeps = ns = int(substeps)
        self.dt = Ts / ns
        self.Ad, self.B0, self.B1 = (
            np.ascontiguousarray(a)
            for a in hold_matrices(plant.A, np.hstack([plant.B_r, plant.B_v]), self.dt, Hold.FOH)
        )
        self.n_v, self.n = plant.n_v, plant.n_x
        self.frac = np.arange(ns + 1) / ns

    def end_map(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The state at an interval's end from its start and the inputs on its grid points:
        ``Ad`` (n, n), and the gains of ``u`` (n, ns+1) and of ``v`` (n, ns+1, n_v)."""
        ns, n = self.substeps, self.n
        Ad, G = lift(self.Ad, self.B0, self.B1, ns, end_only=True)
        end = G.reshape(n, ns + 1, 1 + self.n_v)
        return Ad, end[:, :, 0], end[:, :, 1:]

    def loop(self, sched: _Schedule, K: int, limits: tuple[float, float] | None) -> _Loop:
        return _ContinuousLoop(self, sched, K, limits)


def _intervals(a: FloatArray, ns: int, K: int) -> FloatArray:
    """The grid points of each interval, ``a[k ns : (k+1) ns + 1]``, stacked: (K, ns+1, ...)."""
    win = np.lib.stride_tricks.sliding_window_view(a, ns + 1, axis=0)[::ns]
    return np.ascontiguousarray(np.moveaxis(win, -1, 1)[:K])


class _ContinuousLoop(_Loop):
    """The fine grid's response to one interval is linear in the state at its start and
    the inputs on its grid points (:func:`~prolong.systems.discretize.lift`): the loop
    keeps only the map to the interval's end; the load's share of it, and the states
    inside the intervals, are computed for all intervals at once."""

    def __init__(
        self,
        sim: _ContinuousPlant,
        sched: _Schedule,
        K: int,
        limits: tuple[float, float] | None,
    ) -> None:
        ns = sim.substeps
        Ad, Gu, Gv = sim.end_map()
        self.sim, self.ns = sim, ns
        self.vseg = _intervals(sched.v[: K * ns + 1], ns, K)  # (K, ns+1, n_v)
        XV = np.einsum("nic,kic->kn", Gv, self.vseg)
        RS = _intervals(sched.r[: K * ns + 1], ns, K)
        super().__init__(sched, limits, Ad, Gu, RS, XV, sim.frac)

    def trajectories(
        self, xk: FloatArray, d0: FloatArray, d1: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        ns, sim, K = self.ns, self.sim, d0.size
        N = K * ns + 1
        x = fine_states(xk, self.U, self.vseg, sim.Ad, sim.B0, sim.B1)
        du = np.empty(N)
        du[:-1] = (d0[:, None] + (d1 - d0)[:, None] * sim.frac[None, :-1]).reshape(-1)
        du[-1] = d1[-1]
        u = np.empty(N)
        u[:-1] = self.U[:, :-1].reshape(-1)
        r = self.sched.r[:N].copy()
        u[-1] = setpoint(r[-1:], du[-1:], self.limits)[0]
        return x, r, du, u, self.sched.v[:N].copy()


class _Supervision:
    """Feeds the supervisor every ``period`` samples with what it could see online.

    Keeps the state at the samples and runs the MPC's reference model without adjustment
    (the nominal estimate that η compares against), simulated like the plant: exactly
    on the fine grid in continuous mode, sampled in discrete mode. Beside it, the model's
    response to the applied adjustment alone, Δx̂ of Theorem 5.4 (5.27), exact at the
    samples for the hold (``Δx̂[k+1] = Ad Δx̂[k] + Br0 Δu(t_k) + Br1 Δu(t_k+1)``): the
    state the model predicts for the adjusted duty is ``x_nom + Δx̂``.
    """

    def __init__(
        self,
        supervisor: LowLevelSupervisor,
        controller: GuardedController,
        plant: LinearPlant,
        x0: FloatArray,
        K: int,
        Ts: float,
        n_v: int,
    ) -> None:
        self.sup, self.controller, self.Ts, self.n_v = supervisor, controller, Ts, n_v
        self.gain_v = plant.steady_state_gains()[1]
        self.x = np.zeros((K, plant.n_x))
        self.du = np.zeros(K)
        self.r = np.zeros(K)  # the reference at the samples
        self.v = np.zeros((K + 1, n_v))  # the loads at the samples
        self.x_nom = np.zeros((K, plant.n_x))  # the model without adjustment
        self._x_nom_next = np.asarray(x0, dtype=float).copy()
        m = controller.mpc.model
        self._Ad, self._B0, self._B1 = m.Ad, m.Br0[:, 0], m.Br1[:, 0]
        self.dx_hat = np.zeros((K, plant.n_x))  # Theorem 5.4's Δx̂ at the samples
        self._dx_done = 1  # Δx̂[0] = 0: the run starts without adjustment

    def block(self, model: _Loop, sched: _Schedule, k0: int, k1: int) -> None:
        """Samples ``k0 .. k1`` are next: their reference, loads and the model's nominal run
        (known in advance), continued from the last block's end."""
        self.r[k0:k1] = sched.R[: k1 - k0, 0]
        self.v[k0 : k1 + 1] = sched.v[:: sched.ns][: k1 - k0 + 1]
        run = model.free_run(self._x_nom_next)
        self.x_nom[k0:k1] = run[: k1 - k0]
        self._x_nom_next = run[k1 - k0].copy()

    def rho_at(self, k: int, x: FloatArray) -> float:
        """Record sample ``k``, evaluate the supervisor when due, return ρ for this sample."""
        self.x[k] = x
        N, H = self.sup.period, self.sup.horizon or self.sup.period
        if k >= H and k % N == 0:
            sl = slice(k - H, k)
            self._extend_dx_hat(k)
            self.sup.evaluate(
                SupervisorWindow(
                    t_end=k * self.Ts,
                    dt=self.Ts,
                    r=self.r[sl],
                    delta_u=self.du[sl],
                    x=self.x[sl],
                    x_nominal=self.x_nom[sl],
                    steady_offset=self.gain_v @ self.v[k],
                    recent=N,
                    x_predicted=self.x_nom[sl] + self.dx_hat[sl],
                )
            )
            lim = self.sup.limits  # new e_min+/e_max+ (Fig. 4.5) from the next sample on
            if lim is not None and lim != self.controller.mpc.limits:
                self.controller.mpc.set_limits(lim)
        return self.sup.rho

    def _extend_dx_hat(self, k: int) -> None:
        """Δx̂ up to sample ``k - 1`` (interval ``j`` runs from Δu at sample ``j`` to Δu at
        ``j + 1``, both known once sample ``k - 1`` was taken)."""
        dx, du, Ad, B0, B1 = self.dx_hat, self.du, self._Ad, self._B0, self._B1
        for j in range(self._dx_done - 1, k - 1):
            dx[j + 1] = Ad @ dx[j] + B0 * du[j] + B1 * du[j + 1]
        self._dx_done = max(self._dx_done, k)


def _load_at(load: Load, t: FloatArray, n_v: int) -> FloatArray:
    """The disturbances at the times ``t`` as (len(t), n_v) (a plant may have none)."""
    if n_v == 0:
        return np.zeros((np.size(t), 0))
    return np.asarray(load(t), dtype=float).reshape(np.size(t), n_v)


@dataclass(frozen=True)
class ConstantLoad:
    """Measured disturbances that stay at ``value``: one number (a plant with one
    disturbance, e.g. the EMA's load torque [in*lbf]) or one per disturbance.

    Attributes
    ----------
    value : float or tuple of float
        The disturbance(s), in their units (the EMA's load torque [in*lbf]).

    Examples
    --------
    >>> ConstantLoad(2.0)(np.zeros(3))
    array([2., 2., 2.])
    >>> ConstantLoad((1.0, 2.0))(np.zeros(2))
    array([[1., 2.],
           [1., 2.]])
    """

    value: float | tuple[float, ...]

    def __call__(self, t: FloatArray) -> FloatArray:
        if isinstance(self.value, int | float):
            return np.full(np.shape(t), float(self.value))
        vals = np.asarray(self.value, dtype=float)
        return np.broadcast_to(vals, (*np.shape(t), vals.size)).copy()


_zero_load = ConstantLoad(0.0)


def _as_load(load: Load | float | Sequence[float] | None) -> Load:
    """A load function: callables as they are, numbers (one per disturbance) as constants."""
    if load is None:
        return _zero_load
    if callable(load):
        return load
    if isinstance(load, int | float):
        return ConstantLoad(float(load))
    values = tuple(float(v) for v in load)
    return ConstantLoad(values[0] if len(values) == 1 else values)


def _count(n: float) -> str:
    """``12,345`` for counts a reader can take in, ``1.23e+15`` beyond."""
    return f"{int(n):,}" if n < 1e9 else f"{n:.3g}"


def _checked(
    mode: str | PlantMode, Ts: float, duration: float, substeps: int, controller: SetpointMPC | None
) -> tuple[PlantMode, float, int]:
    try:
        mode = PlantMode(mode)
    except ValueError:
        raise ConfigError(f"plant mode must be 'continuous' or 'discrete'; got {mode!r}") from None
    Ts = check_positive("Ts", Ts)
    K = round(check_positive("duration", duration) / Ts)
    if K < 1:
        raise ConfigError(f"duration {duration} s is shorter than one sample Ts = {Ts} s")
    if int(substeps) != substeps or substeps < 1:
        raise ConfigError(f"substeps must be a positive integer; got {substeps!r}")
    if controller is not None and abs(controller.model.Ts - Ts) > 1e-12 * Ts:
        raise ConfigError(f"controller Ts = {controller.model.Ts} differs from Ts = {Ts}")
    return mode, Ts, K


class _Stretches:
    """The guarded loop's ordinary steps in compiled stretches
    (:func:`prolong.simulation._fast.run_guarded`), when the guard has a compiled step and
    no deadline to watch; the guard is left as its own steps would have left it."""

    def __init__(self, guard: GuardedController | None, loop: _Loop, sched: _Schedule, h: Hold):
        self.ok = guard is not None and guard.compiled and guard.config.deadline_s is None
        self.guard, self.loop, self.sched, self.zoh = guard, loop, sched, h is Hold.ZOH
        self.y_last = np.zeros(loop.Ad.shape[0])

    def run(
        self,
        k: int,
        K: int,
        x: FloatArray,
        xk: FloatArray,
        du_prev: float,
        rho: float,
        du_k: FloatArray,
        d0_k: FloatArray,
        iters: np.ndarray,
        clipped: np.ndarray,
    ) -> tuple[int, float]:
        """Steps from ``k`` on until one the guard must take (returned) or ``K``."""
        g = self.guard
        if not self.ok or g is None:
            return k, du_prev
        lo, hi = g.mpc.limits.u_min, g.mpc.limits.u_max
        has_last = g.last_sample is not None
        if has_last:
            self.y_last[:] = g.last_sample
        s, lp, xs = self.sched, self.loop, x.copy()
        k_end, du = run_guarded(
            k, K, self.zoh, xs, xk, du_prev, rho, self.y_last, has_last,
            s.R, s.V, s.HI, s.LO, lp.RS, lp.Ad, lp.Gu, lp.XV, lp.frac, lo, hi,
            *g.compiled_data(), du_k, d0_k, iters, clipped, lp.U,
        )  # fmt: skip
        if k_end > k:  # the guard's state after its last ordinary step
            before = du_k[k_end - 2] if k_end - 1 > k else du_prev
            g.took_ordinary_step(xk[k_end - 1], s.preview(k_end - 1)[1], du, before)
        return int(k_end), float(du)


@dataclass(frozen=True)
class Unrecorded:
    """What a long run's unrecorded start held (see ``record_from`` of
    :func:`run_closed_loop`): its extremes, so that every limit is still checked at every
    grid point."""

    t_end: float  # the recorded grid starts here [s]
    u_min: float
    u_max: float
    delta_u_min: float
    delta_u_max: float
    x_abs_max: FloatArray  # (n_x,)
    error_abs_max: FloatArray  # (n_x,): the largest |r - x_j|


class _Recorder:
    """The blocks of samples a run is simulated in and what it keeps of their fine grid.

    A run of at most :attr:`BLOCK_POINTS` fine points, or one asked to keep everything
    (``record_from=None``), is one block, kept whole. A longer one is simulated in blocks
    of that many points (schedule, loop and trajectories exist for one block at a time),
    and only the blocks that reach past ``record_from`` are kept; of the others, their
    extremes (:class:`Unrecorded`)."""

    BLOCK_POINTS = 2**21

    def __init__(self, K: int, ns: int, Ts: float, record_from: float | None) -> None:
        self.K, self.ns, self.Ts, self.record_from = K, ns, Ts, record_from
        whole = record_from is None or K * ns + 1 <= self.BLOCK_POINTS
        self.size = K if whole else max(1, self.BLOCK_POINTS // ns)
        self.parts: list[tuple[int, tuple[FloatArray, ...]]] = []
        self.early: list[tuple[float, ...]] = []
        self.x_abs: FloatArray | None = None
        self.err_abs: FloatArray | None = None

    @staticmethod
    def points(K: int, ns: int, Ts: float, record_from: float | None) -> int:
        """Fine points held at once: the kept part and one block."""
        if record_from is None or K * ns + 1 <= _Recorder.BLOCK_POINTS:
            return K * ns + 1
        size = max(1, _Recorder.BLOCK_POINTS // ns)
        first = min(K - 1, int(record_from / Ts) // size * size)
        return (K - first) * ns + 1 + size * ns

    def blocks(self) -> list[tuple[int, int]]:
        return [(k0, min(self.K, k0 + self.size)) for k0 in range(0, self.K, self.size)]

    def add(self, k0: int, k1: int, *traj: FloatArray) -> None:
        """A block's fine-grid trajectories (x, r, Δu, u, v): kept, or reduced to extremes."""
        if self.record_from is None or k1 * self.Ts > self.record_from or k1 == self.K:
            self.parts.append((k0, traj))
            return
        x, r, du, u, _v = traj
        self.early.append((float(u.min()), float(u.max()), float(du.min()), float(du.max())))
        ax, ae = np.abs(x).max(axis=0), np.abs(r[:, None] - x).max(axis=0)
        self.x_abs = ax if self.x_abs is None else np.maximum(self.x_abs, ax)
        self.err_abs = ae if self.err_abs is None else np.maximum(self.err_abs, ae)

    def result(self) -> tuple[FloatArray, ...]:
        """``t`` and the kept trajectories, blocks joined at their shared grid points."""
        k_first = self.parts[0][0]
        t = np.arange(k_first * self.ns, self.K * self.ns + 1) * (self.Ts / self.ns)
        if len(self.parts) == 1:
            return (t, *self.parts[0][1])
        cols = zip(*(traj for _, traj in self.parts), strict=True)
        joined = [np.concatenate([*(a[:-1] for a in arrays[:-1]), arrays[-1]]) for arrays in cols]
        return (t, *joined)

    def unrecorded(self) -> Unrecorded | None:
        if not self.early or self.x_abs is None or self.err_abs is None:
            return None
        e = np.array(self.early)
        return Unrecorded(
            t_end=self.parts[0][0] * self.Ts,
            u_min=float(e[:, 0].min()),
            u_max=float(e[:, 1].max()),
            delta_u_min=float(e[:, 2].min()),
            delta_u_max=float(e[:, 3].max()),
            x_abs_max=self.x_abs,
            error_abs_max=self.err_abs,
        )


class _Samples:
    """One run's sample-level record (states at the samples, adjustments, ρ, statuses) and
    the sample loop that fills it, block by block (:class:`_Recorder`); the state, the last
    adjustment and what the supervisor last saw carry over from one block to the next."""

    def __init__(
        self,
        K: int,
        x0: FloatArray,
        rho: float,
        guard: GuardedController | None,
        h: Hold,
        sensor: Sensor | None,
        observer: LuenbergerObserver | None = None,
        limits: tuple[float, float] | None = None,
    ) -> None:
        self.guard, self.h, self.sensor = guard, h, sensor
        self.observer, self.limits = observer, limits
        self.x_hat_k = np.zeros((K, x0.size) if observer is not None else (0, x0.size))
        self.xk = np.zeros((K + 1, x0.size))
        self.xk[0] = x0
        self.du_k, self.d0_k = np.zeros(K), np.zeros(K)
        self.iters, self.rho_k = np.zeros(K, dtype=int), np.full(K, float(rho))
        self.clipped = np.zeros(K, dtype=bool)
        self.status: list[StepStatus] = []
        self.x, self.du_prev = x0.copy(), 0.0
        self.seen = x0.copy()  # what the supervisor last measured (the sensor, not the truth)
        self.K = K

    def block(
        self, k0: int, k1: int, sched: _Schedule, loop: _Loop, sup: _Supervision | None
    ) -> tuple[FloatArray, ...]:
        """Samples ``k0 .. k1`` on the block's schedule and loop (local index ``j`` is
        sample ``k0 + j``); returns the block's fine-grid trajectories."""
        guard, h = self.guard, self.h
        xb, dub, d0b = self.xk[k0 : k1 + 1], self.du_k[k0:k1], self.d0_k[k0:k1]
        itb, rhb, clb = self.iters[k0:k1], self.rho_k[k0:k1], self.clipped[k0:k1]
        obs = self.observer
        plain = self.sensor is None and obs is None  # the controller sees the true state
        fast = _Stretches(guard, loop, sched, h) if plain else None
        Kb, j, x, du_prev = k1 - k0, 0, self.x, self.du_prev
        if guard is None and plain:  # the production loop alone: known inputs
            xb[:] = loop.free_run(x)
            self.status += [StepStatus.NOMINAL] * Kb
            j, x = Kb, xb[Kb].copy()
        while j < Kb:
            k = k0 + j
            y = self.sensor(k, x.copy()) if self.sensor is not None else x
            meas = y
            if obs is not None:  # (5.12): the controller and the supervisor see the estimate
                if self.sensor is None:
                    meas = obs.model.C @ x
                y = obs.estimate(meas)
                self.x_hat_k[k] = y
            stop = Kb
            if sup is not None:
                if y is not None and np.shape(y) == self.seen.shape and np.isfinite(y).all():
                    self.seen = np.asarray(y, dtype=float)
                rhb[j] = sup.rho_at(k, self.seen)
                stop = min(self.K, (k // sup.sup.period + 1) * sup.sup.period, k1) - k0
            if fast is not None:
                rho_now = float(rhb[j])
                j_end, du_prev = fast.run(j, stop, x, xb, du_prev, rho_now, dub, d0b, itb, clb)
                if j_end > j:
                    self.status.extend([StepStatus.solved(rho_now)] * (j_end - j))
                    rhb[j:j_end] = rho_now
                    if sup is not None:  # what it saw at the samples in between
                        sup.du[k : k0 + j_end] = d0b[j:j_end]
                        sup.x[k + 1 : k0 + j_end] = xb[j + 1 : j_end]
                    j, x = j_end, xb[j_end].copy()
                    continue
            du, st = 0.0, StepStatus.NOMINAL
            if guard is not None:
                r_kn, v_kn, r_hi, r_lo = sched.preview(j)
                res = guard.step(
                    y, r_kn, v_kn, rho=float(rhb[j]), r_interval_max=r_hi, r_interval_min=r_lo
                )
                du, st, clb[j] = res.delta_u, res.status, res.clipped
                itb[j] = res.mpc.iterations if res.mpc is not None else 0
            dub[j] = du
            self.status.append(st)
            d0 = du if h is Hold.ZOH else du_prev
            d0b[j] = d0
            if sup is not None:
                sup.du[k] = d0
            if obs is not None:  # (a controller is there: run_closed_loop checks)
                self._observe(obs, meas, r_kn, v_kn, d0, du)
            x = loop.step(j, x, d0, du)
            xb[j + 1] = x
            du_prev = du
            j += 1
        self.x, self.du_prev = x, du_prev
        return loop.trajectories(xb, d0b, dub)

    def _observe(self, obs: LuenbergerObserver, meas: Any, r_kn: FloatArray,
                 v_kn: FloatArray, d0: float, d1: float) -> None:  # fmt: skip
        """Advance the observer over the interval whose preview the controller was given
        (``r_kn``, ``v_kn``): the set-point at its knots as applied (the reference plus Δu
        from ``d0`` to ``d1``, limited), the loads."""
        u = np.array([r_kn[0] + d0, r_kn[1] + d1])
        if self.limits is not None:
            u = np.clip(u, *self.limits)
        obs.advance(meas, np.concatenate([u[:1], v_kn[0]]), np.concatenate([u[1:], v_kn[1]]))


def run_closed_loop(
    plant: LinearPlant | System | Any,
    reference: Reference,
    *,
    duration: float,
    Ts: float,
    mode: str | PlantMode = PlantMode.CONTINUOUS,
    controller: SetpointMPC | GuardedController | None = None,
    rho: float = 0.0,
    load: Load | float | Sequence[float] | None = None,
    substeps: int = 100,
    hold: str | Hold | None = None,
    x0: FloatArray | None = None,
    supervisor: LowLevelSupervisor | None = None,
    sensor: Sensor | None = None,
    observer: LuenbergerObserver | None = None,
    record_from: float | None = None,
) -> ClosedLoopResult:
    """Simulate the plant with (or, with ``controller=None``, without) the MPC.

    Parameters
    ----------
    plant : LinearPlant, System or control.StateSpace
        The plant with its production controller, continuous time; a
        :class:`~prolong.systems.roles.System` also names the tracked state and the units
        in the result.
    reference : Reference
        Set-point ``r(t)``.
    duration, Ts : float
        Length of the run and MPC sample time [s].
    mode : {"continuous", "discrete"}
        How the plant is simulated (:class:`PlantMode`).
    controller : SetpointMPC or GuardedController, optional
        ``None`` runs the nominal loop (``Δu ≡ 0``). A bare MPC is put inside the safety
        envelope (:class:`~prolong.control.guard.GuardedController`) with its defaults;
        the commanded set-point is limited to ``[u_min, u_max]`` at every grid point.
    rho : float
        Adaptation parameter passed to every MPC step.
    load : callable, number or sequence of numbers, optional
        Measured disturbances ``v(t)`` (for the EMA the load torque [in*lbf]): a function of
        time, or constant values, one per disturbance.
    substeps : int
        Fine steps per sample in continuous mode.
    hold : {"zoh", "foh"}, optional
        Hold of the nominal run (default: the controller's, else ZOH).
    x0 : array_like, optional
        Initial state; default: the equilibrium (7.18) for ``r(0)`` and ``v(0)``, so that
        a run starts at rest where the reference starts.
    supervisor : LowLevelSupervisor, optional
        Decides ρ every ``supervisor.period`` samples (Fig. 4.5); ``rho`` is then ignored
        and the run starts without reconfiguration (ρ = 0).
    sensor : callable, optional
        ``sensor(k, x) -> y or None``: what the controller measures at sample ``k``
        (default: the true state). For fault injection: dropouts, NaN bursts, stale data.
        With an ``observer``, ``y`` is the observer's outputs (its model's ``C x`` when no
        sensor is given).
    observer : LuenbergerObserver, optional
        Partial state measurement: the sampled observer (5.12) on the controller's model
        turns ``y`` into ``x̂``, which the controller and the supervisor see; it starts
        from the run's initial state (a loop at rest is known) and only predicts through a
        lost sample. The estimates are ``ClosedLoopResult.x_hat_k``.
    record_from : float, optional
        For long runs: the fine grid before this time [s] need not be kept. A run of more
        than 2**21 fine points is then simulated in blocks of that many, and the blocks
        that end before ``record_from`` are reduced to their extremes
        (``ClosedLoopResult.unrecorded``); the samples (Δu, ρ, statuses) are kept whole.
        Default: keep the whole fine grid.

    Returns
    -------
    ClosedLoopResult
        The trajectories of the run and the MPC's per-sample record.

    Raises
    ------
    ConfigError
        If the mode, ``Ts``, ``duration`` or ``substeps`` is invalid, the controller's
        ``Ts`` differs, or a supervisor or observer is given without a controller.
    ShapeError
        If the controller's or the observer's model does not match the plant.

    Examples
    --------
    The nominal loop (no controller) of a first-order lag following a sine, in continuous
    mode on 100 fine steps per sample:

    >>> from prolong.simulation.references import Sine
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> res = run_closed_loop(plant, Sine(1.0, 0.5), duration=1.0, Ts=0.1)
    >>> res.t.shape, res.points_per_sample, res.mode
    ((1001,), 100, <PlantMode.CONTINUOUS: 'continuous'>)
    >>> round(res.mean_square("x0"), 6)
    0.082115
    """
    system = plant if isinstance(plant, System) else None
    plant = system.plant if system is not None else as_plant(plant)
    guard = (
        controller
        if isinstance(controller, GuardedController) or controller is None
        else GuardedController(controller)
    )
    mpc = guard.mpc if guard is not None else None
    mode, Ts, K = _checked(mode, Ts, duration, substeps, mpc)
    ns_est = 1 if mode is PlantMode.DISCRETE else int(substeps)
    # the fine-grid trajectories (states, r, Δu, u, loads), the per-interval work arrays
    # and what a scenario run makes of them (both loops, the PHM's window): measured at
    # 33-38 bytes per fine point and signal for `prolong run` of the X-38 case
    check_budget(
        40.0 * _Recorder.points(K, ns_est, Ts, record_from) * (plant.n_x + 6 + 3 * plant.n_v),
        f"a closed-loop run of {_count(K)} samples x {_count(ns_est)} fine steps",
        "the duration, the substeps or raise Ts ([simulation] duration_s, [plant] substeps, "
        "[mpc] Ts)",
    )
    if mpc is not None:
        model = mpc.model.plant
        if (model.n_x, model.n_v) != (plant.n_x, plant.n_v):
            raise ShapeError(
                f"the controller's model has {model.n_x} states and {model.n_v} disturbances; "
                f"the plant has {plant.n_x} and {plant.n_v}"
            )
    if supervisor is not None and guard is None:
        raise ConfigError("a supervisor needs a controller to adapt")
    h = mpc.hold if mpc is not None else Hold(hold or Hold.ZOH)
    v_of: Load = _as_load(load)
    sim = _plant_sim(plant, mode, Ts, h, int(substeps))
    ns = sim.substeps
    p = guard.horizon if guard is not None else 0
    limits = (mpc.limits.u_min, mpc.limits.u_max) if mpc is not None else None
    x = _initial_state(plant, reference, v_of, x0)
    if observer is not None:
        if guard is None:
            raise ConfigError("an observer estimates the state for a controller; give one")
        if observer.model.plant.n_x != plant.n_x:
            raise ShapeError(
                f"the observer's model has {observer.model.plant.n_x} states; the plant has "
                f"{plant.n_x}"
            )
        observer = dataclasses.replace(observer, x_hat=x.copy())
    run = _Samples(K, x, rho, guard, h, sensor, observer, limits)
    sup = model_sim = None
    if supervisor is not None and mpc is not None and guard is not None:
        # the supervisor's nominal estimate runs the reference model the MPC believes in
        model_sim = _plant_sim(mpc.model.plant, mode, Ts, h, int(substeps))
        sup = _Supervision(supervisor, guard, plant, x, K, Ts, plant.n_v)
    keep = _Recorder(K, ns, Ts, record_from)
    for k0, k1 in keep.blocks():
        sched = _Schedule.over(reference, v_of, Ts, ns, k1 - k0, p, plant.n_v, k0)
        loop = sim.loop(sched, k1 - k0, limits)
        if sup is not None and model_sim is not None:
            sup.block(model_sim.loop(sched, k1 - k0, None), sched, k0, k1)
        keep.add(k0, k1, *run.block(k0, k1, sched, loop, sup))
    t, x_out, r_out, du_out, u_out, v_out = keep.result()
    return ClosedLoopResult(
        mode=mode,
        hold=h,
        Ts=Ts,
        t=t,
        x=x_out,
        r=r_out,
        delta_u=du_out,
        u=u_out,
        v=v_out,
        t_k=Ts * np.arange(K),
        delta_u_k=run.du_k,
        status=tuple(run.status),
        iterations=run.iters,
        rho_k=run.rho_k,
        clipped=run.clipped,
        x_hat_k=run.x_hat_k,
        state_names=plant.state_names,
        disturbance_names=plant.disturbance_names,
        units=dict(system.roles.units) if system is not None else {},
        tracked=system.roles.tracked if system is not None else None,
        long_names=dict(system.roles.long_names) if system is not None else {},
        unrecorded=keep.unrecorded(),
    )


def _plant_sim(
    plant: LinearPlant, mode: PlantMode, Ts: float, hold: Hold, substeps: int
) -> _DiscretePlant | _ContinuousPlant:
    if mode is PlantMode.DISCRETE:
        return _DiscretePlant(plant, Ts, hold)
    return _ContinuousPlant(plant, Ts, substeps)


def _initial_state(
    plant: LinearPlant, reference: Reference, load: Load, x0: FloatArray | None
) -> FloatArray:
    if x0 is not None:
        x = np.asarray(x0, dtype=float).copy()
        if x.shape != (plant.n_x,) or not np.all(np.isfinite(x)):
            raise ShapeError(
                f"x0 has shape {x.shape} or non-finite entries; expected ({plant.n_x},) finite"
            )
        return x
    v0 = _load_at(load, np.zeros(1), plant.n_v)[0]
    return plant.steady_state(reference(np.zeros(1)), v0)
