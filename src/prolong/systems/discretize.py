"""Exact discretization of the linear plant by the matrix exponential.

Two holds describe how an input behaves between the samples ``k Ts`` and ``(k+1) Ts``:

``zoh``
    zero-order hold, the input is constant (Appendix A.1.3). Exact for a digital
    controller's staircase output.
``foh``
    first-order (triangle) hold, the input is the straight line through its samples.
    Exact for piecewise-linear signals and second-order accurate for signals that are
    continuous in time (a reference, a load).

Both give the update

.. math::

    x_{k+1} = A_d x_k + B_{r0} r_k + B_{r1} r_{k+1} + B_{v0} v_k + B_{v1} v_{k+1},

with :math:`B_{\\cdot 1} = 0` for ``zoh``. The matrices come from one matrix
exponential of an augmented matrix (Van Loan's method), so they are exact up to
rounding for any step and for stiff plants; no Euler step is ever taken.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray, check_positive
from prolong.errors import ConfigError, ShapeError
from prolong.systems.linear import LinearPlant

__all__ = [
    "DiscreteLinearPlant",
    "Hold",
    "discretize",
    "hold_matrices",
    "lift",
    "response",
    "simulate",
]


class Hold(StrEnum):
    """How an input is held between samples.

    Attributes
    ----------
    ZOH : str
        ``"zoh"``, zero-order hold: the input is constant between samples (Appendix A.1.3).
    FOH : str
        ``"foh"``, first-order (triangle) hold: the input is the straight line through
        its samples.

    Examples
    --------
    >>> Hold("foh") is Hold.FOH, Hold.ZOH.value
    (True, 'zoh')
    """

    ZOH = "zoh"
    FOH = "foh"


def parse_hold(value: str | Hold) -> Hold:
    """Return ``value`` as a :class:`Hold`, with an error that names the accepted values."""
    try:
        return Hold(value)
    except ValueError:
        options = ", ".join(repr(h.value) for h in Hold)
        raise ConfigError(f"hold must be one of {options}; got {value!r}") from None


def hold_matrices(
    A: ArrayLike, B: ArrayLike, Ts: float, hold: str | Hold = Hold.ZOH
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Exact sampled-data matrices ``(A_d, B_0, B_1)`` of ``x' = A x + B u``.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
        (Or stacks of systems, ``(..., n, n)`` and ``(..., n, m)``: the results keep the
        leading axes.)
    Ts : float
        Sample time [s], > 0.
    hold : {"zoh", "foh"}

    Returns
    -------
    A_d, B_0, B_1 : ndarray
        ``x[k+1] = A_d x[k] + B_0 u[k] + B_1 u[k+1]``; ``B_1`` is zero for ZOH.

    Raises
    ------
    ConfigError
        If ``hold`` is not a hold or ``Ts`` is not positive.
    ShapeError
        If ``A`` is not square or ``B`` does not have as many rows as ``A``.

    Notes
    -----
    With :math:`M = [[A T, B T, 0], [0, 0, I], [0, 0, 0]]`, :math:`e^M` holds
    :math:`\\Phi = e^{AT}`, :math:`\\Gamma = \\int_0^T e^{A s} ds\\, B` and
    :math:`\\Lambda = T^{-1} \\int_0^T e^{A (T-\\tau)} \\tau\\, d\\tau\\, B`; then
    ZOH gives :math:`(\\Phi, \\Gamma, 0)` and FOH :math:`(\\Phi, \\Gamma - \\Lambda, \\Lambda)`.

    Examples
    --------
    An integrator ``x' = u`` sampled at 0.5 s:

    >>> hold_matrices([[0.0]], [[1.0]], 0.5)
    (array([[1.]]), array([[0.5]]), array([[0.]]))
    >>> hold_matrices([[0.0]], [[1.0]], 0.5, "foh")
    (array([[1.]]), array([[0.25]]), array([[0.25]]))
    """
    hold = parse_hold(hold)
    Ts = check_positive("Ts", Ts)
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n = A.shape[-1]
    if A.ndim < 2 or A.shape[-2:] != (n, n):
        raise ShapeError(f"A has shape {A.shape}; expected a square matrix")
    if B.ndim != A.ndim or B.shape[-2] != n or B.shape[:-2] != A.shape[:-2]:
        raise ShapeError(f"B has shape {B.shape}; expected {(*A.shape[:-2], n, 'm')}")
    m = B.shape[-1]
    lead = A.shape[:-2]  # a stack of systems: one expm call for all of them
    M = np.zeros((*lead, n + 2 * m, n + 2 * m))
    M[..., :n, :n] = A * Ts
    M[..., :n, n : n + m] = B * Ts
    M[..., n : n + m, n + m :] = np.eye(m)
    import scipy.linalg

    E = scipy.linalg.expm(M)
    Phi = np.ascontiguousarray(E[..., :n, :n])
    Gamma = E[..., :n, n : n + m]
    Lam = E[..., :n, n + m :]
    if hold is Hold.ZOH:
        return Phi, np.ascontiguousarray(Gamma), np.zeros((*lead, n, m))
    return Phi, np.ascontiguousarray(Gamma - Lam), np.ascontiguousarray(Lam)


@dataclass(frozen=True, kw_only=True, eq=False)
class DiscreteLinearPlant:
    """Sampled-data form of a :class:`LinearPlant` at sample time ``Ts``.

    ``x[k+1] = Ad x[k] + Br0 r[k] + Br1 r[k+1] + Bv0 v[k] + Bv1 v[k+1]``,
    ``y[k] = C x[k] + D_v v[k]``.

    Attributes
    ----------
    plant : LinearPlant
        The continuous-time plant that was sampled.
    Ts : float
        Sample time [s].
    hold : Hold
        How the inputs are held between samples.
    Ad : ndarray, shape (n_x, n_x)
        State transition matrix :math:`e^{A T_s}`.
    Br0, Br1 : ndarray, shape (n_x, n_r)
        Reference gains on ``r[k]`` and ``r[k+1]`` (``Br1`` is zero for ZOH).
    Bv0, Bv1 : ndarray, shape (n_x, n_v)
        Disturbance gains on ``v[k]`` and ``v[k+1]`` (``Bv1`` is zero for ZOH).

    Examples
    --------
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> d = discretize(plant, 0.1)
    >>> d.hold, round(float(d.Ad[0, 0]), 6), round(float(d.B_r[0, 0]), 6)
    (<Hold.ZOH: 'zoh'>, 0.904837, 0.095163)
    """

    plant: LinearPlant
    Ts: float  # sample time [s]
    hold: Hold
    Ad: FloatArray
    Br0: FloatArray
    Br1: FloatArray
    Bv0: FloatArray
    Bv1: FloatArray

    @property
    def C(self) -> FloatArray:
        """Output matrix (unchanged by sampling)."""
        return self.plant.C

    @property
    def D_v(self) -> FloatArray:
        """Disturbance feed-through (unchanged by sampling)."""
        return self.plant.D_v

    @property
    def B_r(self) -> FloatArray:
        """Total reference gain per step ``Br0 + Br1`` (the ZOH matrix when hold is ZOH)."""
        return np.asarray(self.Br0 + self.Br1)

    @property
    def B_v(self) -> FloatArray:
        """Total disturbance gain per step ``Bv0 + Bv1``."""
        return np.asarray(self.Bv0 + self.Bv1)


def discretize(plant: Any, Ts: float, hold: str | Hold = Hold.ZOH) -> DiscreteLinearPlant:
    """Discretize ``plant`` exactly at sample time ``Ts`` with the given hold.

    ``plant`` is a :class:`LinearPlant`, a :class:`~prolong.systems.roles.System` or a
    continuous-time python-control ``StateSpace``. Reference and disturbance inputs are
    discretized together, from one matrix exponential.

    Parameters
    ----------
    plant : LinearPlant, System or control.StateSpace
        The continuous-time plant of Eq. (5.2).
    Ts : float
        Sample time [s], > 0.
    hold : {"zoh", "foh"}
        How the inputs are held between samples (zero-order by default).

    Returns
    -------
    DiscreteLinearPlant
        The sampled-data plant.

    Raises
    ------
    ConfigError
        If ``plant`` is not a plant, ``hold`` is not a hold or ``Ts`` is not positive.

    Examples
    --------
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> d = discretize(plant, 0.1, "foh")
    >>> d.Ts, round(float(d.Br0[0, 0] + d.Br1[0, 0]), 6)
    (0.1, 0.095163)
    """
    from prolong.systems.roles import as_plant

    plant = as_plant(plant)
    hold = parse_hold(hold)
    B = np.hstack([plant.B_r, plant.B_v])
    Ad, B0, B1 = hold_matrices(plant.A, B, Ts, hold)
    n_r = plant.n_r
    return DiscreteLinearPlant(
        plant=plant,
        Ts=float(Ts),
        hold=hold,
        Ad=Ad,
        Br0=np.ascontiguousarray(B0[:, :n_r]),
        Br1=np.ascontiguousarray(B1[:, :n_r]),
        Bv0=np.ascontiguousarray(B0[:, n_r:]),
        Bv1=np.ascontiguousarray(B1[:, n_r:]),
    )


def lift(
    Ad: FloatArray,
    B0: FloatArray,
    B1: FloatArray,
    p: int,
    *,
    end_only: bool = False,
    row: int | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Lift ``x[j+1] = Ad x[j] + B0 w[j] + B1 w[j+1]`` over ``p`` steps.

    Returns ``(S_x, Γ)`` with ``x[1..p] = S_x x[0] + Γ [w[0]; ...; w[p]]``, both stacked
    time-major: ``S_x`` has shape ``(p n, n)`` and ``Γ`` ``(p n, (p+1) m)``.

    ``end_only``: only the map to ``x[p]``, ``(n, n)`` and ``(n, (p+1) m)``; ``row``: only
    state ``row`` of ``x[1..p]``, ``(p, n)`` and ``(p, (p+1) m)``. These two take stacks of
    systems too (leading axes on ``Ad, B0, B1``, kept in the results), from the powers of
    ``Ad``: ``x[i] = Ad^i x[0] + sum_{l<i} Ad^(i-1-l) (B0 w[l] + B1 w[l+1])``.
    """
    n, m = B0.shape[-2:]
    if end_only or row is not None:
        P = np.empty((*Ad.shape[:-2], p + 1, n, n))
        P[..., 0, :, :] = np.eye(n)
        for j in range(p):
            P[..., j + 1, :, :] = Ad @ P[..., j, :, :]
        Pr = P if row is None else P[..., row : row + 1, :]  # (..., p+1, r, n)
        A0 = Pr @ B0[..., None, :, :]  # Ad^i B0, (..., p+1, r, m)
        A1 = Pr @ B1[..., None, :, :]
        i = np.arange(1, p + 1)[:, None] if row is not None else np.array([[p]])
        col = np.arange(p + 1)[None, :]
        # block (i, col): Ad^(i-1-col) B0 for col <= i-1, plus Ad^(i-col) B1 for 1 <= col <= i
        first = np.where(col <= i - 1, i - 1 - col, 0)
        second = np.where(col >= 1, np.clip(i - col, 0, p), 0)
        blocks = A0[..., first, :, :] * (col <= i - 1)[..., None, None]
        blocks = blocks + A1[..., second, :, :] * ((col >= 1) & (col <= i))[..., None, None]
        # (..., rows i, p+1, r, m) -> (..., i, r, (p+1) m)
        G = np.moveaxis(blocks, -2, -3).reshape(*blocks.shape[:-4], i.shape[0], -1, (p + 1) * m)
        if row is None:
            return P[..., p, :, :], G[..., 0, :, :]
        return P[..., 1:, row, :], G[..., 0, :]
    Sx = np.zeros((p * n, n))
    G = np.zeros((p * n, (p + 1) * m))
    X = np.eye(n)
    r_ = np.zeros((n, (p + 1) * m))
    for j in range(p):
        X = Ad @ X
        r_ = Ad @ r_
        r_[:, j * m : (j + 1) * m] += B0
        r_[:, (j + 1) * m : (j + 2) * m] += B1
        Sx[j * n : (j + 1) * n] = X
        G[j * n : (j + 1) * n] = r_
    return Sx, G


def _signal(name: str, value: ArrayLike | None, N: int, width: int) -> FloatArray:
    if value is None or width == 0:
        if value is not None and np.size(value) not in (0, N * width):
            raise ShapeError(f"{name} given but the plant has no such input")
        return np.zeros((N, width))
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1 and width == 1:
        arr = arr[:, None]
    if arr.shape != (N, width):
        raise ShapeError(f"{name} has shape {arr.shape}; expected ({N}, {width})")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} contains NaN or infinite samples")
    return arr


def simulate(
    plant: LinearPlant,
    t: ArrayLike,
    r: ArrayLike,
    v: ArrayLike | None = None,
    x0: ArrayLike | None = None,
    hold: str | Hold = Hold.FOH,
) -> FloatArray:
    """Exact response of ``plant`` on a uniform time grid.

    Parameters
    ----------
    plant : LinearPlant
        The continuous-time plant of Eq. (5.2).
    t : array_like, shape (N,)
        Uniformly spaced, increasing sample times [s].
    r : array_like, shape (N,) or (N, n_r)
        Reference samples.
    v : array_like, shape (N,) or (N, n_v), optional
        Disturbance samples (zero when omitted).
    x0 : array_like, shape (n_x,), optional
        Initial state (zero when omitted).
    hold : {"foh", "zoh"}
        How inputs behave between grid points; ``foh`` (the default) is exact for
        piecewise-linear inputs, like ``scipy.signal.lsim(..., interp=True)``.

    Returns
    -------
    ndarray, shape (N, n_x)
        State trajectory, time-major.

    Raises
    ------
    ShapeError
        If ``t`` has fewer than two samples, or ``r``, ``v`` or ``x0`` has the wrong shape.
    ConfigError
        If ``t`` is not uniformly spaced and increasing, or an input is not finite.

    Examples
    --------
    The step response of the first-order lag ``x' = -x + r``:

    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> simulate(plant, [0.0, 1.0, 2.0], [1.0, 1.0, 1.0]).round(6)
    array([[0.      ],
           [0.632121],
           [0.864665]])
    """
    t_arr = np.asarray(t, dtype=float)
    if t_arr.ndim != 1 or t_arr.size < 2:
        raise ShapeError(f"t has shape {t_arr.shape}; expected (N,) with N >= 2")
    dt = np.diff(t_arr)
    Ts = float(dt[0])
    if Ts <= 0 or not np.allclose(dt, Ts, rtol=1e-9, atol=0.0):
        raise ConfigError("t must be uniformly spaced and increasing")
    N = t_arr.size
    r_arr = _signal("r", r, N, plant.n_r)
    v_arr = _signal("v", v, N, plant.n_v)
    x = np.zeros(plant.n_x) if x0 is None else np.asarray(x0, dtype=float).copy()
    if x.shape != (plant.n_x,):
        raise ShapeError(f"x0 has shape {x.shape}; expected ({plant.n_x},)")
    return response(discretize(plant, Ts, hold), r_arr, v_arr, x)


def response(d: DiscreteLinearPlant, r: FloatArray, v: FloatArray, x0: FloatArray) -> FloatArray:
    """The state of the discretized plant ``d`` driven by ``r`` (N, n_r) and ``v`` (N, n_v)
    from ``x0``, at its own step (shape (N, n_x)); :func:`simulate` checks its arguments
    and discretizes first (for a plant simulated often, discretize once and call this)."""
    u = np.hstack([r, v])
    B0 = np.hstack([d.Br0, d.Bv0])
    B1 = np.hstack([d.Br1, d.Bv1])
    drive = u[:-1] @ B0.T + u[1:] @ B1.T  # (N-1, n_x): input contribution of each step
    out = np.empty((u.shape[0], d.Ad.shape[0]))
    x = np.asarray(x0, dtype=float)
    out[0] = x
    AdT = d.Ad.T
    for k in range(u.shape[0] - 1):
        x = x @ AdT + drive[k]
        out[k + 1] = x
    return out
