"""The limit front: the best trade-off between tracking and the fault's driver that any
set-point policy can reach within the same limits (``prolong compare``'s ``limit``).

A policy here knows the whole command in advance and the plant's own model. Over one
period of a periodic duty (periodic boundary conditions: the orbit the loop settles on)
or over the steady window of an aperiodic one (the state at its start free), the
adjustment ``Δu`` is a free sequence of knots, linear between them (``foh``, ``m`` knots
per sample) or held over each sample (``zoh``), added to the command as the guarded MPC
adds its own. The production loop and the plant are linear in it, so the tracking
loss and the driver's mean square, taken on the simulation's own grid exactly as a run's
figures are, are quadratic in the knots. One QP

    min  mean((x_tracked - r)^2) + lambda mean(x_driver^2)

subject to Table 7.1's limits (the set-point range, the adjustment's range and rate, at
the knots and at every grid point) and the state limits, gives for each ``lambda`` a point
of the front; every causal policy in the same class (the set-point MPC at any ``rho``,
with or without a supervisor) lies on or above it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.control.constraints import SetpointLimits
from prolong.control.qp import DaqpSolver, QPStatus
from prolong.errors import ConfigError
from prolong.simulation.references import Prefiltered, Reference, Sine
from prolong.systems.discretize import Hold, hold_matrices
from prolong.systems.roles import System

__all__ = ["AdjustedCommand", "LimitFront", "LimitPoint", "duty_period", "limit_front"]

MAX_KNOTS = 2000  # decision variables of one QP (a dense Hessian of 32 MB)
CLASS_KNOTS = 256  # knots between samples are added while the window holds fewer than this
MAX_GRID = 400_000  # grid points over the window (the rows kept per weighted state)
MAX_PERIODS = 20  # a period of the command in whole samples, over at most this many periods
BISECTION_STEPS = 80  # on log(lambda), at most
PRECISION = 1e-5  # relative: a point of the front at a budget is found to this
GENERATION_ROUNDS = 30  # of constraint generation, at most (then the point is FAILED)


def duty_period(reference: Reference) -> float | None:
    """The period of a periodic duty [s]: a sine's (a constant one's too), a pre-filtered
    sine's (its orbit, once the filter's start has died out); None for any other command."""
    if isinstance(reference, Sine):
        return 1.0 / float(reference.frequency_hz)
    if isinstance(reference, Prefiltered):
        return duty_period(reference.reference)
    return None


def _whole_periods(period: float, Ts: float) -> int | None:
    """The fewest periods that hold a whole number of samples (the sampled loop's orbit
    repeats after them), up to :data:`MAX_PERIODS`; None beyond."""
    for n in range(1, MAX_PERIODS + 1):
        samples = n * period / Ts
        if abs(samples - round(samples)) <= 1e-6 * samples and round(samples) >= 1:
            return n
    return None


@dataclass(frozen=True, eq=False)
class LimitPoint:
    """One point of the front (:meth:`LimitFront.solve`).

    Attributes
    ----------
    lam : float
        The driver's weight ``lambda`` it was solved at (``inf``: the least driver).
    knots : ndarray, shape (M,)
        The adjustment ``Δu`` at the knots [set-point unit].
    t : ndarray, shape (J+1,)
        The window's grid [s] (from the steady window's start).
    r, delta_u, u : ndarray, shape (J+1,)
        The command, the adjustment and the set-point on it.
    x0 : ndarray, shape (n,)
        The plant's state at the window's start (:meth:`LimitFront.states` gives them all).
    tracking_rms, driver_rms : float
        RMS of the tracked state's error against the command, and of the driver, over the
        window (as a run's figures are taken).
    status : QPStatus
        The QP's outcome.
    """

    lam: float
    knots: FloatArray
    t: FloatArray
    r: FloatArray
    delta_u: FloatArray
    u: FloatArray
    x0: FloatArray
    tracking_rms: float
    driver_rms: float
    status: QPStatus


@dataclass(frozen=True, eq=False)
class AdjustedCommand:
    """The command plus a periodic adjustment, ``r(t) + Δu(t)``: a limit point's set-point
    as a reference, to run it through the production loop alone (a check by simulation).

    ``Δu`` repeats with ``period`` from ``t0`` on (and before it), linear between the
    knots ``knot_t`` (``zoh``: held from each knot to the next).
    """

    reference: Reference
    t0: float
    period: float
    knot_t: FloatArray
    knots: FloatArray
    hold: Hold = Hold.FOH

    @property
    def max_frequency_hz(self) -> float:
        """Up to the knots' Nyquist frequency."""
        step = float(self.knot_t[1] - self.knot_t[0]) if self.knot_t.size > 1 else self.period
        return max(float(self.reference.max_frequency_hz), 0.5 / step)

    def __call__(self, t: ArrayLike) -> FloatArray:
        """Evaluate at ``t``."""
        tt = np.asarray(t, dtype=float)
        phase = np.mod(tt - self.t0, self.period)
        if self.hold is Hold.ZOH:
            i = np.searchsorted(self.knot_t, phase + 1e-12 * self.period, side="right") - 1
            du = self.knots[np.clip(i, 0, self.knots.size - 1)]
        else:
            du = np.interp(
                phase, np.append(self.knot_t, self.period), np.append(self.knots, self.knots[0])
            )
        return np.asarray(self.reference(tt) + du)


@dataclass(frozen=True, eq=False)
class _Window:
    """The QP's data over the window: the decision ``y`` (the knots; with a free first
    state, that state and the knots), the grid's affine maps from it, the weights."""

    T: FloatArray  # z = [x0; knots] = T y + t0
    t0: FloatArray
    knot_of_y: FloatArray  # (M, ny): the knots in y
    CL: FloatArray  # (J+1, M): the adjustment at each grid point as a step's start sees it
    CR: FloatArray  # (J+1, M): ... as its end sees it (a held value keeps its sample's)
    rows: Mapping[int, tuple[FloatArray, FloatArray]]  # state -> rows (J+1, nz), offsets
    w: FloatArray  # the run's mean on its grid, as weights (sum 1)
    steps: tuple[FloatArray, FloatArray, FloatArray, FloatArray]  # Ad, b0, b1, load term


@dataclass(frozen=True, eq=False)
class LimitFront:
    """The front's QP, set up once (:func:`limit_front`): :meth:`solve` gives the point
    of a driver weight, :meth:`at_driver_rms` the least tracking loss within a driver
    budget, :meth:`at_tracking_rms` the least driver within a tracking loss.

    Attributes
    ----------
    periodic : bool
        One period of a periodic duty (else the steady window, its first state free).
    hold : Hold
        The adjustment between knots.
    knots_per_sample : int
        Knots per controller sample.
    knot_t : ndarray, shape (M,)
        The knots' times from the window's start [s].
    t, r : ndarray, shape (J+1,)
        The window's grid [s] and the command on it.
    limits : SetpointLimits
    state_limits : mapping of int to float
    tracked, driver : int
        The columns of the tracked state and of the fault's driver.
    """

    periodic: bool
    hold: Hold
    knots_per_sample: int
    knot_t: FloatArray
    t: FloatArray
    r: FloatArray
    r_sat: FloatArray
    limits: SetpointLimits
    state_limits: Mapping[int, float]
    tracked: int
    driver: int
    window: _Window = field(repr=False)
    _forms: tuple[tuple[FloatArray, FloatArray, float], ...] = field(init=False, repr=False)
    _checks: tuple[tuple[FloatArray, FloatArray, FloatArray], ...] = field(init=False, repr=False)
    _bounds: tuple[FloatArray, FloatArray] = field(init=False, repr=False)
    _rows: tuple[FloatArray, FloatArray, FloatArray] = field(init=False, repr=False)
    _cache: dict[float, LimitPoint] = field(init=False, repr=False, default_factory=dict)
    _solver: dict[int, DaqpSolver] = field(init=False, repr=False, default_factory=dict)

    def __post_init__(self) -> None:
        win = self.window
        forms = (self._form(self.tracked, True), self._form(self.driver, False))
        # what the constraint generation checks, as (a, alpha, cap): the set-point at both
        # ends of every step, u_min <= a y + alpha <= u_max (cap NaN), and each limited
        # state, |a y + alpha| <= cap
        checks: list[tuple[FloatArray, FloatArray, FloatArray]] = [
            (C @ win.knot_of_y, self.r_sat, np.full(self.r.size, np.nan)) for C in (win.CL, win.CR)
        ]
        for j, cap in self.state_limits.items():
            a, alpha = self._affine(j)
            checks.append((a, alpha, np.full(alpha.size, cap)))
        object.__setattr__(self, "_forms", forms)
        object.__setattr__(self, "_checks", tuple(checks))
        # the knots' range (a free first state unbounded) and their rate, per knot interval
        # (a change linear over a sample spreads evenly over its knots)
        lim, K = self.limits, win.knot_of_y
        ny, M = K.shape[1], K.shape[0]
        lb, ub = np.full(ny, -1e30), np.full(ny, 1e30)
        cols = np.flatnonzero(K.any(axis=0))
        lb[cols], ub[cols] = lim.du_min, lim.du_max
        D = np.zeros((M if self.periodic else M - 1, M))
        for i in range(D.shape[0]):
            D[i, (i + 1) % M] += 1.0
            D[i, i] -= 1.0
        share = 1.0 / self.knots_per_sample
        rows = (D @ K, np.full(D.shape[0], lim.delta_min * share),
                np.full(D.shape[0], lim.delta_max * share))  # fmt: skip
        object.__setattr__(self, "_bounds", (lb, ub))
        object.__setattr__(self, "_rows", rows)

    def _affine(self, state: int) -> tuple[FloatArray, FloatArray]:
        """State ``state`` on the grid as ``a y + alpha``."""
        rows, off = self.window.rows[state]
        return rows @ self.window.T, rows @ self.window.t0 + off

    def _form(self, state: int, error: bool) -> tuple[FloatArray, FloatArray, float]:
        """The mean square of the state (``error``: of its error against the command) as
        ``y'G y + 2 g'y + c``."""
        a, alpha = self._affine(state)
        if error:
            alpha = alpha - self.r
        wa = a * self.window.w[:, None]
        return a.T @ wa, wa.T @ alpha, float(alpha @ (self.window.w * alpha))

    def solve(self, lam: float) -> LimitPoint:
        """The point of the front at driver weight ``lam >= 0`` (``inf``: the least driver
        the limits allow, the tracking loss least among those)."""
        lam = float(lam)
        if not lam >= 0:
            raise ConfigError(f"the limit's weight lambda must be >= 0; got {lam!r}")
        hit = self._cache.get(lam)
        if hit is not None:
            return hit
        (Gt, gt, _), (Gd, gd, _) = self._forms
        if math.isinf(lam):
            H, f = Gd + 1e-9 * Gt, gd + 1e-9 * gt
        else:
            H, f = Gt + lam * Gd, gt + lam * gd
        point = self._qp(H, f, lam)
        self._cache[lam] = point
        return point

    def _qp(self, H: FloatArray, f: FloatArray, lam: float) -> LimitPoint:
        ny = H.shape[0]
        H = H + H.T  # 2 x the symmetric part: the QP is 0.5 y'Hy + f'y
        H = H + np.eye(ny) * (1e-12 * float(np.abs(np.diag(H)).max(initial=0.0)) + 1e-300)
        lb, ub = self._bounds
        status, y = QPStatus.FAILED, np.zeros(ny, dtype=float)
        broken: tuple[FloatArray, FloatArray, FloatArray] | None = None
        for _ in range(GENERATION_ROUNDS):  # constraint generation
            A, lo, hi = self._rows
            solver = self._solver.get(A.shape[0])
            if solver is None:  # new rows: a new workspace (else warm, from the last plan)
                self._solver.clear()
                solver = self._solver[A.shape[0]] = DaqpSolver(H, A)
            else:
                solver.set_hessian(H)
            sol = solver.solve(2.0 * f, lb, ub, lo, hi)
            status, y = sol.status, sol.z
            if status not in (QPStatus.OPTIMAL, QPStatus.SOFT_OPTIMAL):
                break
            broken = self._broken(y)
            if broken is None:
                break
            # the grid points this plan broke join the QP for every later solve too (they
            # are the problem's own constraints: a plan at another lambda breaks the same)
            nA, nlo, nhi = broken
            object.__setattr__(
                self,
                "_rows",
                (np.vstack([A, nA]), np.concatenate([lo, nlo]), np.concatenate([hi, nhi])),
            )
        if status in (QPStatus.OPTIMAL, QPStatus.SOFT_OPTIMAL) and broken is not None:
            status = QPStatus.FAILED  # not settled within the rounds: say so, never a bad plan
        return self._point(lam, y, status)

    def _broken(self, y: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        """Rows of the grid points where plan ``y`` leaves the set-point range or a state
        limit (beyond round-off), to add to the QP."""
        lim = self.limits
        span = lim.u_max - lim.u_min
        parts: list[tuple[FloatArray, FloatArray, FloatArray]] = []
        for a, alpha, cap in self._checks:
            v = a @ y + alpha
            if np.isnan(cap[0]):  # the set-point's range
                bad = np.flatnonzero((v > lim.u_max + 1e-9 * span) | (v < lim.u_min - 1e-9 * span))
                lo, hi = lim.u_min - alpha[bad], lim.u_max - alpha[bad]
            else:
                bad = np.flatnonzero(np.abs(v) > cap * (1 + 1e-9))
                lo, hi = -cap[bad] - alpha[bad], cap[bad] - alpha[bad]
            if bad.size:
                parts.append((a[bad], lo, hi))
        if not parts:
            return None
        return (
            np.vstack([p[0] for p in parts]),
            np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]),
        )

    def _point(self, lam: float, y: FloatArray, status: QPStatus) -> LimitPoint:
        win = self.window
        knots = win.knot_of_y @ y
        z = win.T @ y + win.t0
        du = win.CL @ knots
        (Gt, gt, ct), (Gd, gd, cd) = self._forms
        track = float(y @ Gt @ y + 2 * gt @ y + ct)
        drv = float(y @ Gd @ y + 2 * gd @ y + cd)
        return LimitPoint(
            lam=lam,
            knots=knots,
            t=self.t,
            r=self.r,
            delta_u=du,
            u=np.clip(self.r_sat + du, self.limits.u_min, self.limits.u_max),
            x0=z[: z.size - knots.size],
            tracking_rms=math.sqrt(max(track, 0.0)),
            driver_rms=math.sqrt(max(drv, 0.0)),
            status=status,
        )

    @property
    def span(self) -> float:
        """The window's length [s] (whole periods of a periodic duty)."""
        return float(self.t[-1] - self.t[0])

    def command(self, point: LimitPoint, reference: Reference) -> AdjustedCommand:
        """``point``'s set-point as a command for the production loop alone (``reference``
        the command the front was set up on), repeating with the window from its start."""
        return AdjustedCommand(reference, float(self.t[0]), self.span, self.knot_t,
                               point.knots, self.hold)  # fmt: skip

    def states(self, point: LimitPoint) -> FloatArray:
        """The plant's states on the window's grid under ``point``'s plan, (J+1, n)."""
        Ad, b0, b1, gv = self.window.steps
        uL = self.r_sat + self.window.CL @ point.knots
        uR = np.append(self.r_sat[1:], self.r_sat[-1]) + self.window.CR @ point.knots
        x = np.empty((self.t.size, point.x0.size))
        x[0] = point.x0
        for j in range(self.t.size - 1):
            x[j + 1] = Ad @ x[j] + b0 * uL[j] + b1 * uR[j] + gv
        return x

    def at_driver_rms(self, value: float) -> LimitPoint:
        """The least tracking loss with the driver's RMS at most ``value``: the front's
        point there (bisection on ``lambda``; the least-tracking point when it is within
        the budget, the least-driver point when nothing is)."""
        free = self.solve(0.0)
        if free.driver_rms <= value:
            return free
        least = self.solve(math.inf)
        if least.driver_rms >= value:
            return least
        return self._bisect(lambda p: p.driver_rms > value, lambda p: p.driver_rms / value)

    def at_tracking_rms(self, value: float) -> LimitPoint:
        """The least driver RMS with the tracking loss at most ``value`` (bisection on
        ``lambda``; the least-driver point when it is within that loss, the least-tracking
        point when nothing is)."""
        least = self.solve(math.inf)
        if least.tracking_rms <= value:
            return least
        free = self.solve(0.0)
        if free.tracking_rms >= value:
            return free
        return self._bisect(lambda p: p.tracking_rms <= value, lambda p: p.tracking_rms / value)

    def _bisect(
        self, grow: Callable[[LimitPoint], bool], ratio: Callable[[LimitPoint], float]
    ) -> LimitPoint:
        """Bisection on log lambda: ``grow(point)`` is True where lambda must grow; returns
        the feasible end (the side where ``grow`` is False), once its figure is within
        :data:`PRECISION` of the target (``ratio``: the figure over the target)."""
        (Gt, _, _), (Gd, _, _) = self._forms
        d = float(np.trace(Gd))
        scale = float(np.trace(Gt)) / d if d > 0 else 1.0
        lo, hi = -12.0, 12.0
        best = self.solve(scale * 10.0**hi)
        for _ in range(BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            p = self.solve(scale * 10.0**mid)
            if grow(p):
                lo = mid
            else:
                hi, best = mid, p
                if abs(ratio(p) - 1.0) <= PRECISION:
                    break
            if hi - lo < 1e-9:
                break
        return best

    def sweep(self, points: int = 12) -> tuple[LimitPoint, ...]:
        """``points`` points of the front from the least tracking loss to the least driver,
        evenly spaced in the driver's RMS."""
        free, least = self.solve(0.0), self.solve(math.inf)
        targets = np.linspace(free.driver_rms, least.driver_rms, max(2, int(points)))
        return (free, *(self.at_driver_rms(float(v)) for v in targets[1:-1]), least)


def _knots(ns: int, per_sample: int) -> int:
    """Knots per sample: the largest divisor of the grid's substeps up to ``per_sample``."""
    for m in range(min(per_sample, ns), 0, -1):
        if ns % m == 0:
            return m
    return 1


def limit_front(
    system: System,
    reference: Reference,
    limits: SetpointLimits,
    *,
    driver: str,
    Ts: float,
    t_from: float,
    t_to: float,
    hold: str | Hold = Hold.FOH,
    mode: str = "continuous",
    substeps: int = 100,
    load: Sequence[float] = (),
    state_limits: Mapping[str, float] | None = None,
    knots_per_sample: int = 4,
) -> LimitFront:
    """Set up the limit front of ``system`` on ``reference`` (see the module's text).

    Parameters
    ----------
    system : System
        The plant with its production loop (its own model: no mismatch).
    reference : Reference
        The command; a sine is a periodic duty (one period from ``t_from``), any other the
        window ``[t_from, t_to]`` with its first state free.
    limits : SetpointLimits
        Table 7.1's limits.
    driver : str
        The fault's driver (a state's name).
    Ts : float
        The controller's sample time [s].
    t_from, t_to : float
        The steady window the figures are taken over [s].
    hold : {"foh", "zoh"}
        The adjustment's hold (the controller's).
    mode : {"continuous", "discrete"}
        The plant as the runs simulate it (its grid: ``substeps`` points per sample, or the
        samples).
    substeps : int
        Grid points per sample in continuous mode.
    load : sequence of float
        Constant disturbances, one per disturbance of the plant.
    state_limits : mapping of str to float, optional
        ``|x_name| <= limit`` at every grid point.
    knots_per_sample : int
        Knots of a ``foh`` adjustment per sample, at most (a divisor of ``substeps``, and
        fewer when the window would hold more than :data:`CLASS_KNOTS`): the class holds
        every adjustment linear between samples (the MPC's), and approaches a continuous
        one (a derated or filtered command) as it grows.

    Returns
    -------
    LimitFront

    Raises
    ------
    ConfigError
        A window too long for one QP (more than :data:`MAX_KNOTS` knots or
        :data:`MAX_GRID` grid points), a driver that is not a state, a plant whose orbit is
        not unique (a pole on the unit circle over the period).
    """
    plant = system.plant
    h = Hold(hold)
    if driver not in plant.state_names:
        raise ConfigError(f"driver {driver!r} is not a state of the plant")
    continuous = str(mode) == "continuous"
    ns = int(substeps) if continuous else 1
    period = duty_period(reference)
    periodic = period is not None
    span = float(t_to - t_from)
    if period is not None:
        n = _whole_periods(period, Ts)
        if n is None:
            raise ConfigError(
                f"the limit front needs the loop's orbit in whole samples: the command's "
                f"period {period:g} s is {period / Ts:.6g} samples of Ts = {Ts:g} s, and no "
                f"{MAX_PERIODS} periods or fewer hold a whole number"
            )
        span = n * period
    samples = round(span / Ts)
    if not periodic and (samples < 1 or abs(samples * Ts - span) > 1e-6 * span):
        samples = max(1, int(span / Ts))
        span = samples * Ts
    per = max(1, min(int(knots_per_sample), CLASS_KNOTS // max(samples, 1)))
    m = 1 if h is Hold.ZOH or not continuous else _knots(ns, per)
    q = ns // m  # grid steps per knot interval
    M = samples * m
    J = samples * ns
    if M > MAX_KNOTS or J + 1 > MAX_GRID:
        raise ConfigError(
            f"the limit front's window has {M} knots and {J + 1} grid points (at most "
            f"{MAX_KNOTS} and {MAX_GRID}): a shorter steady window or period, or fewer "
            "[plant] substeps"
        )
    dt = Ts / ns
    B = np.hstack([plant.B_r, plant.B_v]) if plant.n_v else plant.B_r
    if continuous:
        Ad, B0, B1 = hold_matrices(plant.A, B, dt, Hold.FOH)
    else:
        Ad, B0, B1 = hold_matrices(plant.A, B, Ts, h)
    loads = np.asarray(tuple(load) or (0.0,) * plant.n_v, dtype=float)
    gv = (B0[:, 1:] + B1[:, 1:]) @ loads if plant.n_v else np.zeros(plant.n_x)
    b0, b1 = B0[:, 0], B1[:, 0]
    t = t_from + np.arange(J + 1) * dt
    r = np.asarray(reference(t), dtype=float)
    r_sat = np.clip(r, limits.u_min, limits.u_max)
    CL, CR = _adjustment_maps(J, M, q, h, periodic)
    n = plant.n_x
    weighted = sorted({system.tracked_index, plant.state_names.index(driver)}
                      | {plant.state_names.index(s) for s in (state_limits or {})})  # fmt: skip
    rows, P, p = _propagate((Ad, b0, b1, gv), CL, CR, r_sat, n, weighted)
    if periodic:
        T, z0 = _orbit(P, p, n, M)
        knot_of_y = np.eye(M)
    else:  # the window's first state free
        T, z0 = np.eye(n + M), np.zeros(n + M)
        knot_of_y = np.hstack([np.zeros((M, n)), np.eye(M)])
    w = _weights(J, continuous, periodic, max(1, round((t_to - t_from) / span)))
    return LimitFront(
        periodic=periodic,
        hold=h,
        knots_per_sample=m,
        knot_t=np.arange(M) * (Ts / m),
        t=t,
        r=r,
        r_sat=r_sat,
        limits=limits,
        state_limits={
            plant.state_names.index(s): float(v) for s, v in (state_limits or {}).items()
        },
        tracked=system.tracked_index,
        driver=plant.state_names.index(driver),
        window=_Window(
            T=T,
            t0=z0,
            knot_of_y=knot_of_y,
            CL=CL,
            CR=CR,
            rows=rows,
            w=w,
            steps=(Ad, b0, b1, gv),
        ),
    )


def _adjustment_maps(
    J: int, M: int, q: int, hold: Hold, periodic: bool
) -> tuple[FloatArray, FloatArray]:
    """The adjustment at the ``J + 1`` grid points from the ``M`` knots (``q`` grid steps
    per knot interval), as each step's start (CL) and end (CR) see it: linear between knots
    (foh), or held over each one (zoh: a step's end keeps its own knot's value)."""
    CL, CR = np.zeros((J + 1, M)), np.zeros((J + 1, M))

    def knot(i: int) -> int:
        return i % M if periodic else min(i, M - 1)

    for g in range(J + 1):
        if hold is Hold.ZOH:
            CL[g, knot(g // q)] = CR[g, knot(g // q)] = 1.0
            continue
        for point, C in ((g, CL), (g + 1, CR)):
            i, rem = divmod(point, q)
            C[g, knot(i)] += 1.0 - rem / q
            C[g, knot(i + 1)] += rem / q
    return CL, CR


def _propagate(
    steps: tuple[FloatArray, FloatArray, FloatArray, FloatArray], CL: FloatArray,
    CR: FloatArray, r_sat: FloatArray, n: int, states: Sequence[int],
) -> tuple[dict[int, tuple[FloatArray, FloatArray]], FloatArray, FloatArray]:  # fmt: skip
    """``x_g = P_g z + p_g`` over the grid, ``z = [x0; knots]``: each of ``states``' rows of
    ``P_g`` and ``p_g`` at every grid point, and the map to the window's end."""
    Ad, b0, b1, gv = steps
    J1, M = CL.shape
    rows: dict[int, tuple[FloatArray, FloatArray]] = {
        j: (np.zeros((J1, n + M)), np.zeros(J1)) for j in states
    }
    P: FloatArray = np.zeros((n, n + M))
    P[:, :n] = np.eye(n)
    p: FloatArray = np.zeros(n)
    for g in range(J1):
        for j in states:
            rows[j][0][g], rows[j][1][g] = P[j], p[j]
        if g == J1 - 1:
            break
        P = Ad @ P
        P[:, n:] += np.outer(b0, CL[g]) + np.outer(b1, CR[g])
        p = Ad @ p + b0 * r_sat[g] + b1 * r_sat[g + 1] + gv
    return rows, P, p


def _orbit(P: FloatArray, p: FloatArray, n: int, M: int) -> tuple[FloatArray, FloatArray]:
    """``z = T knots + z0`` on the periodic orbit: ``x0`` solves ``x_J = x0``."""
    I_Phi = np.eye(n) - P[:, :n]
    if np.linalg.cond(I_Phi) > 1e12:
        raise ConfigError(
            "the loop's orbit over a period is not unique (a mode that does not decay over "
            "the period): the limit front needs a stable production loop"
        )
    T = np.vstack([np.linalg.solve(I_Phi, P[:, n:]), np.eye(M)])
    return T, np.concatenate([np.linalg.solve(I_Phi, p), np.zeros(M)])


def _weights(J: int, continuous: bool, periodic: bool, orbits: int) -> FloatArray:
    """The run's mean over the window as weights on its ``J + 1`` grid points: trapezoids
    (continuous; of a periodic signal, the first point stands for the last), the samples'
    mean with both ends (discrete; over ``orbits`` orbits the first sample counts once
    more)."""
    if continuous:
        w = np.full(J + 1, 1.0 / J)
        if periodic:
            w[J] = 0.0
        else:
            w[[0, J]] = 0.5 / J
        return w
    if not periodic:
        return np.full(J + 1, 1.0 / (J + 1))
    k = orbits
    w = np.full(J + 1, k / (k * J + 1))
    w[0], w[J] = (k + 1) / (k * J + 1), 0.0
    return w
