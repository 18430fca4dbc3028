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

from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.control.guard import GuardedController, GuardedStep
from prolong.control.mpc import SetpointMPC, StepStatus
from prolong.errors import ConfigError, ShapeError
from prolong.simulation.references import Reference
from prolong.supervision.supervisor import LowLevelSupervisor, SupervisorWindow
from prolong.systems.discretize import Hold, discretize, hold_matrices, lift
from prolong.systems.linear import LinearPlant
from prolong.systems.roles import System, as_plant

__all__ = ["ClosedLoopResult", "PlantMode", "Sensor", "run_closed_loop"]

Load = Callable[[FloatArray], FloatArray]
Sensor = Callable[[int, FloatArray], FloatArray | None]


class PlantMode(StrEnum):
    """How the plant is simulated."""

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
        keep = self.t >= t_from - 1e-12
        if np.count_nonzero(keep) < 2:
            raise ConfigError(f"no samples after t = {t_from} s; run longer")
        j = self.index(state) if isinstance(state, str) else state
        sq = self.x[keep, j] ** 2
        if self.mode is PlantMode.DISCRETE:
            return float(np.mean(sq))
        tt = self.t[keep]
        return float(np.trapezoid(sq, tt) / (tt[-1] - tt[0]))


def _knots(Ts: float, p: int, t_k: float) -> FloatArray:
    return t_k + Ts * np.arange(p + 1)


@dataclass(frozen=True, eq=False)
class _Segment:
    """One sample interval: inputs at its first ``ns`` grid points, states at the last ``ns``."""

    r: FloatArray
    du: FloatArray
    u: FloatArray
    v: FloatArray
    x: FloatArray  # (ns, n): states at t_k + dt, ..., t_k + Ts


def setpoint(r: FloatArray, du: FloatArray, limits: tuple[float, float] | None) -> FloatArray:
    """The commanded set-point ``u``: as the guard forms it, the reference saturated to the
    limits plus Δu, saturated again (broadcasting ``r`` against ``du``); ``r + Δu`` with
    no limits. NaN stays NaN."""
    if limits is None:
        return r + du
    lo, hi = limits  # np.minimum/np.maximum: np.clip's overhead matters on the fine grid
    return np.minimum(np.maximum(np.minimum(np.maximum(r, lo), hi) + du, lo), hi)


class _DiscretePlant:
    """The sampled model at Ts: one grid point per sample; r and v held for ZOH."""

    substeps = 1

    def __init__(
        self, plant: LinearPlant, Ts: float, hold: Hold, reference: Reference, load: Load
    ) -> None:
        self.m = discretize(plant, Ts, hold)
        self.Ts, self.hold, self.ref, self.load, self.n_v = Ts, hold, reference, load, plant.n_v

    def advance(
        self,
        x: FloatArray,
        tk: float,
        d0: float,
        d1: float,
        limits: tuple[float, float] | None = None,
    ) -> _Segment:
        times = np.array([tk, tk + self.Ts])
        r = self.ref(times)
        v = _load_at(self.load, times, self.n_v)
        if self.hold is Hold.ZOH:
            r, v = np.full(2, r[0]), np.repeat(v[:1], 2, axis=0)
        u = setpoint(r, np.array([d0, d1]), limits)
        m = self.m
        x1 = m.Ad @ x + m.Br0[:, 0] * u[0] + m.Br1[:, 0] * u[1] + m.Bv0 @ v[0] + m.Bv1 @ v[1]
        return _Segment(r=r[:1], du=np.array([d0]), u=u[:1], v=v[:1], x=x1[None, :])


class _ContinuousPlant:
    """The continuous plant on a fine grid, exact for inputs linear between grid points."""

    def __init__(
        self, plant: LinearPlant, Ts: float, substeps: int, reference: Reference, load: Load
    ) -> None:
        self.substeps = ns = int(substeps)
        self.dt = Ts / ns
        Ad, B0, B1 = hold_matrices(plant.A, np.hstack([plant.B_r, plant.B_v]), self.dt, Hold.FOH)
        self.Sx, self.G = lift(Ad, B0, B1, ns)
        self.ref, self.load, self.n_v, self.n = reference, load, plant.n_v, plant.n_x
        self.frac = np.arange(ns + 1) / ns
        self.steps = np.arange(ns + 1)
        self._w = np.zeros((ns + 1, 1 + plant.n_v))

    def advance(
        self,
        x: FloatArray,
        tk: float,
        d0: float,
        d1: float,
        limits: tuple[float, float] | None = None,
    ) -> _Segment:
        tf = tk + self.dt * self.steps
        r = self.ref(tf)
        v = _load_at(self.load, tf, self.n_v)
        d = d0 + (d1 - d0) * self.frac
        u = setpoint(r, d, limits)
        w = self._w  # [u_0, v_0, u_1, v_1, ...]
        w[:, 0] = u
        w[:, 1:] = v
        X = (self.Sx @ x + self.G @ w.reshape(-1)).reshape(self.substeps, self.n)
        return _Segment(r=r[:-1], du=d[:-1], u=u[:-1], v=v[:-1], x=X)


class _Supervision:
    """Feeds the supervisor every ``period`` samples with what it could see online.

    Keeps the state at the samples and runs the MPC's reference model without adjustment
    (the nominal estimate that η compares against), simulated like the plant: exactly
    on the fine grid in continuous mode, sampled in discrete mode.
    """

    def __init__(
        self,
        supervisor: LowLevelSupervisor,
        model_sim: _DiscretePlant | _ContinuousPlant,
        plant: LinearPlant,
        load: Load,
        x0: FloatArray,
        K: int,
        Ts: float,
    ) -> None:
        self.sup, self.sim, self.load, self.Ts = supervisor, model_sim, load, Ts
        self.gain_v = plant.steady_state_gains()[1]
        self.x = np.zeros((K, plant.n_x))
        self.x_nom = np.zeros((K, plant.n_x))
        self.r = np.zeros(K)
        self.du = np.zeros(K)
        self._nom = x0.copy()

    def rho_at(self, k: int, x: FloatArray, tk: float, reference: Reference) -> float:
        """Record sample ``k``, evaluate the supervisor when due, return ρ for this sample."""
        self.x[k], self.x_nom[k] = x, self._nom
        self.r[k] = reference(np.array([tk]))[0]
        self._nom = self.sim.advance(self._nom, tk, 0.0, 0.0).x[-1]
        N = self.sup.period
        if k > 0 and k % N == 0:
            sl = slice(k - N, k)
            v = _load_at(self.load, np.array([tk]), self.gain_v.shape[1])[0]
            self.sup.evaluate(
                SupervisorWindow(
                    t_end=tk,
                    dt=self.Ts,
                    r=self.r[sl],
                    delta_u=self.du[sl],
                    x=self.x[sl],
                    x_nominal=self.x_nom[sl],
                    steady_offset=self.gain_v @ v,
                )
            )
        return self.sup.rho


def _load_at(load: Load, t: FloatArray, n_v: int) -> FloatArray:
    """The disturbances at the times ``t`` as (len(t), n_v) (a plant may have none)."""
    if n_v == 0:
        return np.zeros((np.size(t), 0))
    return np.asarray(load(t), dtype=float).reshape(np.size(t), n_v)


@dataclass(frozen=True)
class ConstantLoad:
    """Measured disturbances that stay at ``value``: one number (a plant with one
    disturbance, e.g. the EMA's load torque [in*lbf]) or one per disturbance."""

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
    sim = _plant_sim(plant, mode, Ts, h, int(substeps), reference, v_of)
    ns = sim.substeps
    n, N = plant.n_x, K * ns + 1
    x_out, r_out, du_out, u_out = np.zeros((N, n)), np.zeros(N), np.zeros(N), np.zeros(N)
    v_out = np.zeros((N, plant.n_v))
    du_k, iters, rho_k = np.zeros(K), np.zeros(K, dtype=int), np.full(K, float(rho))
    clipped = np.zeros(K, dtype=bool)
    status: list[StepStatus] = []
    x = _initial_state(plant, reference, v_of, x0)
    x_out[0] = x
    sup = None
    if supervisor is not None and mpc is not None:
        # the supervisor's nominal estimate runs the reference model the MPC believes in
        model_sim = _plant_sim(mpc.model.plant, mode, Ts, h, int(substeps), reference, v_of)
        sup = _Supervision(supervisor, model_sim, plant, v_of, x, K, Ts)
    limits = (mpc.limits.u_min, mpc.limits.u_max) if mpc is not None else None
    du_prev = 0.0
    seen = x.copy()  # what the supervisor last measured (it sees the sensor, not the truth)
    for k in range(K):
        tk = k * Ts
        y = sensor(k, x.copy()) if sensor is not None else x
        if y is not None and np.shape(y) == seen.shape and np.isfinite(y).all():
            seen = np.asarray(y, dtype=float)
        if sup is not None:
            rho_k[k] = sup.rho_at(k, seen, tk, reference)
        if guard is None:
            du, st, it = 0.0, StepStatus.NOMINAL, 0
        else:
            res = _control_step(
                guard,
                y,
                reference,
                v_of,
                tk,
                float(rho_k[k]),
                ns if mode is PlantMode.CONTINUOUS else 0,
                plant.n_v,
            )
            du, st, clipped[k] = res.delta_u, res.status, res.clipped
            it = res.mpc.iterations if res.mpc is not None else 0
        du_k[k], iters[k] = du, it
        status.append(st)
        d0 = du if h is Hold.ZOH else du_prev
        if sup is not None:
            sup.du[k] = d0
        seg = sim.advance(x, tk, d0, du, limits)
        sl = slice(k * ns, (k + 1) * ns)
        r_out[sl], du_out[sl], u_out[sl] = seg.r, seg.du, seg.u
        v_out[sl] = seg.v
        x_out[k * ns + 1 : (k + 1) * ns + 1] = seg.x
        x, du_prev = seg.x[-1], du
    t = np.arange(N) * (Ts / ns)
    r_out[-1] = reference(t[-1:])[0]
    du_out[-1] = du_prev
    u_out[-1] = setpoint(r_out[-1:], np.array([du_prev]), limits)[0]
    v_out[-1] = _load_at(v_of, t[-1:], plant.n_v)[0]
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
        delta_u_k=du_k,
        status=tuple(status),
        iterations=iters,
        rho_k=rho_k,
        clipped=clipped,
        state_names=plant.state_names,
        disturbance_names=plant.disturbance_names,
        units=dict(system.roles.units) if system is not None else {},
        tracked=system.roles.tracked if system is not None else None,
        long_names=dict(system.roles.long_names) if system is not None else {},
    )


def _plant_sim(
    plant: LinearPlant,
    mode: PlantMode,
    Ts: float,
    hold: Hold,
    substeps: int,
    reference: Reference,
    load: Load,
) -> _DiscretePlant | _ContinuousPlant:
    if mode is PlantMode.DISCRETE:
        return _DiscretePlant(plant, Ts, hold, reference, load)
    return _ContinuousPlant(plant, Ts, substeps, reference, load)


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


def preview(
    reference: Reference, load: Load, tk: float, Ts: float, p: int, substeps: int, n_v: int
) -> tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None]:
    """The MPC's preview at ``t_k``: reference and load at the knots, and (when the plant is
    simulated on a fine grid of ``substeps`` per sample) the reference's extremes on each
    interval, which keep ``u`` inside its box between samples."""
    tkn = _knots(Ts, p, tk)
    v_knots = _load_at(load, tkn, n_v)
    r_hi = r_lo = None
    if substeps:
        fine = reference(tk + (Ts / substeps) * np.arange(p * substeps + 1))
        # interval j is fine[j ns : (j+1) ns + 1]: its first ns points, then the shared end
        body = fine[:-1].reshape(p, substeps)
        ends = fine[substeps::substeps]
        r_hi = np.maximum(body.max(axis=1), ends)
        r_lo = np.minimum(body.min(axis=1), ends)
    return reference(tkn), v_knots, r_hi, r_lo


def _control_step(
    guard: GuardedController,
    y: FloatArray | None,
    reference: Reference,
    load: Load,
    tk: float,
    rho: float,
    substeps: int,
    n_v: int,
) -> GuardedStep:
    """One guarded MPC step with the reference preview (and its extremes between samples)."""
    r, v, r_hi, r_lo = preview(
        reference, load, tk, guard.mpc.model.Ts, guard.horizon, substeps, n_v
    )
    return guard.step(y, r, v, rho=rho, r_interval_max=r_hi, r_interval_min=r_lo)
