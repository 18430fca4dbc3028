"""Prediction matrices of the set-point MPC, Eq. (6.1)-(6.3) and Appendix C.1.

The sampled model (any hold) is written over the *knots* ``t_k + j Ts``,
``j = 0..p``, of its inputs ``w`` (reference, adjustment, disturbance):

.. math:: x_{j+1} = A_d x_j + B_0 w_j + B_1 w_{j+1},

with ``B_1 = 0`` for ZOH. Lifting over the horizon gives

.. math:: x_p = S_x x_0 + \\Gamma\\, [w_0; \\dots; w_p],

of which ``S_u`` (C.1) is the part driven by the decisions and ``H_vx`` the part
driven by the measured disturbance. For ZOH the decision ``j`` is the adjustment
held on interval ``j`` (the dissertation's form); for FOH it is the adjustment at
knot ``j + 1``, reached by a ramp from the previous knot, so that the applied
adjustment is continuous in time and the knot ``0`` is the last applied value.

:func:`interval_cost_matrix` gives the exact integral of a quadratic state cost
over one sample interval, for the cost "integrated" between samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from prolong._validation import FloatArray
from prolong.control import _rules
from prolong.errors import ConfigError, ShapeError
from prolong.systems.discretize import DiscreteLinearPlant, Hold, hold_matrices, lift

__all__ = ["Prediction", "build_prediction", "interval_cost_matrix"]


@dataclass(frozen=True, eq=False)
class Prediction:
    """Lifted prediction ``x_{1..p} = K θ + S_u z``.

    The parameters are ``θ = [x_0, r_{0..p}, v_{0..p}, Δu_prev]``.

    Attributes
    ----------
    hold : Hold
        The hold of the model and of the adjustment.
    horizon : int
        Prediction horizon ``p``.
    n_x : int
        Number of states.
    Sx, Su, Gr, Gv, g_prev : ndarray
        Blocks of (6.3): ``x_p = Sx x0 + Gr r_knots + Gv v_knots + g_prev Δu_prev + Su z``.
    K : ndarray, shape (p n_x, n_θ)
        ``[Sx, Gr, Gv, g_prev]``: the free response as one matrix.
    Z : ndarray, shape ((p+1), p)
        Adjustment at each knot as a function of the decisions (plus ``z_prev`` times Δu_prev).
    z_prev : ndarray, shape (p+1,)
        Weight of ``Δu_prev`` in the adjustment at each knot.

    Examples
    --------
    >>> from prolong.systems import LinearPlant, discretize
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> pred = build_prediction(discretize(plant, 0.1), 3)
    >>> pred.n_theta, pred.K.shape, round(float(pred.Su[0, 0]), 6)
    (6, (3, 6), 0.095163)
    """

    hold: Hold
    horizon: int
    n_x: int
    Sx: FloatArray
    Su: FloatArray
    Gr: FloatArray
    Gv: FloatArray
    g_prev: FloatArray
    K: FloatArray
    Z: FloatArray
    z_prev: FloatArray

    @property
    def n_theta(self) -> int:
        """Length of the parameter vector θ."""
        return int(self.K.shape[1])

    @property
    def n_v(self) -> int:
        """Number of measured disturbances."""
        return int(self.Gv.shape[1] // (self.horizon + 1))

    def theta(
        self, x0: FloatArray, r_knots: FloatArray, v_knots: FloatArray, du_prev: float
    ) -> FloatArray:
        """Stack the parameter vector ``θ`` (:func:`prolong.control._rules.stack_theta`)."""
        th = np.empty(self.n_theta)
        v = np.ascontiguousarray(v_knots, dtype=float).reshape(-1)
        x, r = (np.ascontiguousarray(a, dtype=float).reshape(-1) for a in (x0, r_knots))
        if x.size + r.size + v.size + 1 != th.size:
            raise ShapeError(
                f"theta needs {th.size} values (x, r knots, v knots, du_prev); got "
                f"{x.size + r.size + v.size + 1}"
            )
        _rules.stack_theta(x, r, v, float(du_prev), th)
        return th

    def state_at_knot(self, j: int) -> tuple[FloatArray, FloatArray]:
        """``x_j = E θ + D z`` for ``j = 0..p``, as ``(E, D)``."""
        n, p = self.n_x, self.horizon
        if j == 0:
            return np.eye(n, self.n_theta), np.zeros((n, p))
        rows = slice((j - 1) * n, j * n)
        return self.K[rows], self.Su[rows]

    def input_at_knot(self, j: int) -> tuple[FloatArray, FloatArray]:
        """``[u_j; v_j] = E θ + D z`` (set-point ``u = r + Δu`` and disturbance), as ``(E, D)``."""
        n, p, n_v = self.n_x, self.horizon, self.n_v
        E = np.zeros((1 + n_v, self.n_theta))
        D = np.zeros((1 + n_v, p))
        E[0, n + j] = 1.0  # r_j
        E[0, -1] = self.z_prev[j]  # Δu_prev where it is knot j's adjustment
        D[0] = self.Z[j]
        for i in range(n_v):
            E[1 + i, n + p + 1 + j * n_v + i] = 1.0
        return E, D

    def interval_signals(self, j: int) -> tuple[FloatArray, FloatArray]:
        """``ξ_j = [x_j; w_j; w_{j+1}] = E θ + D z`` on interval ``j`` (``w = [u; v]``).

        For ZOH the input is held, so its end value is its start value.
        """
        Ex, Dx = self.state_at_knot(j)
        Ea, Da = self.input_at_knot(j)
        Eb, Db = self.input_at_knot(j + 1) if self.hold is Hold.FOH else (Ea, Da)
        return np.vstack([Ex, Ea, Eb]), np.vstack([Dx, Da, Db])

    def states_between_samples(
        self, model: DiscreteLinearPlant, fractions: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """States at ``t_j + f Ts`` for every interval ``j`` and fraction ``f`` in (0, 1].

        Returns ``(E, D)`` stacked time-major (interval, then fraction), each block ``n_x``
        rows, from the exact response of the continuous plant to the hold's input.
        """
        plant = model.plant
        B = np.hstack([plant.B_r, plant.B_v])
        blocks_E, blocks_D = [], []
        for j in range(self.horizon):
            E, D = self.interval_signals(j)
            for f in fractions:
                Phi, B0, B1 = hold_matrices(plant.A, B, f * model.Ts, Hold.FOH)
                # the input on [t_j, t_j + f Ts] is the part of the interval's ramp up to f
                n, m = self.n_x, B.shape[1]
                T = np.hstack([Phi, B0 + (1 - f) * B1, f * B1])
                if self.hold is Hold.ZOH:
                    T = np.hstack([Phi, B0 + B1, np.zeros((n, m))])
                blocks_E.append(T @ E)
                blocks_D.append(T @ D)
        return np.vstack(blocks_E), np.vstack(blocks_D)


def build_prediction(model: DiscreteLinearPlant, horizon: int) -> Prediction:
    """Prediction matrices of (C.1) for ``model`` (single reference input).

    Parameters
    ----------
    model : DiscreteLinearPlant
        The sampled reference model (its hold is the hold of the adjustment).
    horizon : int
        Prediction horizon ``p`` [samples], >= 1.

    Returns
    -------
    Prediction
        The lifted prediction over the horizon.

    Raises
    ------
    ConfigError
        If the horizon is not a positive integer or the model has several references.

    Examples
    --------
    >>> from prolong.systems import LinearPlant, discretize
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> build_prediction(discretize(plant, 0.1), 3).Su.round(6)
    array([[0.095163, 0.      , 0.      ],
           [0.086107, 0.095163, 0.      ],
           [0.077913, 0.086107, 0.095163]])
    """
    if int(horizon) != horizon or horizon < 1:
        raise ConfigError(f"horizon must be a positive integer; got {horizon!r}")
    p = int(horizon)
    if model.plant.n_r != 1:
        raise ConfigError(f"the set-point MPC supports one reference input; got {model.plant.n_r}")
    n, n_v = model.plant.n_x, model.plant.n_v
    Sx, Gr = lift(model.Ad, model.Br0, model.Br1, p)
    if n_v:
        _, Gv = lift(model.Ad, model.Bv0, model.Bv1, p)
    else:
        Gv = np.zeros((p * n, 0))
    # adjustment at the knots: ZOH knot j = decision j (j < p); FOH knot 0 = Δu_prev, j = z_j
    Z = np.zeros((p + 1, p))
    z_prev = np.zeros(p + 1)
    if model.hold is Hold.ZOH:
        Z[:p] = np.eye(p)
    else:
        Z[1:] = np.eye(p)
        z_prev[0] = 1.0
    Su = Gr @ Z
    g_prev = Gr @ z_prev
    K = np.hstack([Sx, Gr, Gv, g_prev[:, None]])
    return Prediction(
        hold=model.hold,
        horizon=p,
        n_x=n,
        Sx=Sx,
        Su=np.ascontiguousarray(Su),
        Gr=Gr,
        Gv=Gv,
        g_prev=g_prev,
        K=np.ascontiguousarray(K),
        Z=Z,
        z_prev=z_prev,
    )


def interval_cost_matrix(A: FloatArray, B: FloatArray, Ts: float, Q: FloatArray) -> FloatArray:
    """``W`` with ``∫_0^Ts x(t)' Q x(t) dt = ξ' W ξ``, ``ξ = [x(0); w(0); w(Ts)]``.

    The input ``w`` is linear between its two samples (FOH). Van Loan's block
    exponential overflows for stiff plants (it contains ``exp(-A' Ts)``), so it is
    evaluated on ``Ts / 2^k`` with ``k`` chosen to keep ``|λ| Ts / 2^k <= 1/4`` and
    then doubled exactly: ``W(2h) = W(h) + Φ(h)' W(h) Φ(h)``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix of the continuous plant.
    B : ndarray, shape (n, m)
        Input matrix of the continuous plant (all inputs ``w``).
    Ts : float
        Length of the interval [s].
    Q : ndarray, shape (n, n)
        State weight.

    Returns
    -------
    ndarray, shape (n + 2 m, n + 2 m)
        The symmetric matrix ``W``.

    Examples
    --------
    For ``x' = 0`` the state is constant, so ``∫_0^2 x' x dt = 2 x(0)^2``:

    >>> interval_cost_matrix(np.zeros((1, 1)), np.zeros((1, 0)), 2.0, np.eye(1))
    array([[2.]])
    """
    n, m = B.shape
    N = n + 2 * m
    Ab = np.zeros((N, N))
    Ab[:n, :n] = A
    Ab[:n, n : n + m] = B
    Ab[n : n + m, n + m :] = np.eye(m)  # state [x, w, dw/dt]
    Qb = np.zeros((N, N))
    Qb[:n, :n] = Q
    radius = float(np.max(np.abs(np.linalg.eigvals(A)))) if n else 0.0
    k = max(0, int(np.ceil(np.log2(max(radius * Ts / 0.25, 1.0)))))
    h = Ts / 2**k
    M = np.zeros((2 * N, 2 * N))
    M[:N, :N] = -Ab.T
    M[:N, N:] = Qb
    M[N:, N:] = Ab
    E = scipy.linalg.expm(M * h)
    Phi = E[N:, N:]
    W = Phi.T @ E[:N, N:]
    for _ in range(k):
        W = W + Phi.T @ W @ Phi
        Phi = Phi @ Phi
    # [x0, w0, w1] -> [x0, w0, (w1 - w0) / Ts]
    T = np.zeros((N, N))
    T[:n, :n] = np.eye(n)
    T[n : n + m, n : n + m] = np.eye(m)
    T[n + m :, n : n + m] = -np.eye(m) / Ts
    T[n + m :, n + m :] = np.eye(m) / Ts
    W = T.T @ W @ T
    return np.asarray(0.5 * (W + W.T))
