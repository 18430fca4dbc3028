"""The relaxed problem of a step whose state limits cannot all hold.

The state rows of the set-point MPC (Table 7.1's motor current, at ``intersample`` points
of every interval) are soft: when no adjustment inside the hard set-point box and rate
limits keeps the predicted states inside them (a reference faster than the actuator),
the MPC solves this problem instead, and its step says ``state_limit_relaxed``:

.. math:: \\min_{z,\\, \\varepsilon \\ge 0} \\tfrac12 z'Hz + f'z + \\tfrac{w}{2} \\varepsilon^2
   \\quad\\text{s.t.}\\quad \\hat l_i - \\varepsilon \\le \\hat g_i z \\le \\hat h_i + \\varepsilon,

the box and rate rows unchanged (hard). ``ĝ_i = g_i / |g_i|`` is state row ``i`` scaled
to unit norm and ``l̂_i, ĥ_i`` its bounds in the same units, so ``ε`` is the largest
excess of any row over its limit (divided by the row's norm): one slack for all the soft
rows, as in MATLAB's MPC Toolbox (its ``ECR`` form), which keeps the problem small (one
variable more, whatever the number of state rows). The weight ``w = W_SOFT · max_i H_ii``
makes a unit of excess cost ``W_SOFT`` times the dearest unit of adjustment. The
solution is unique (the Hessian ``blkdiag(H, w)`` is positive definite), so any exact QP
solver gives it where it is well conditioned. :class:`RelaxedSolver` solves it with the
dual method of the compiled step, the very algorithm of the exported C code
(:mod:`prolong.codegen`), so the two agree also where it is not (ρ = 1e16); the tests
hold it to daqp's answer. One definition, here, for Python and C.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from prolong._validation import FloatArray
from prolong.control._gi import GI_INFEASIBLE, GI_OPTIMAL, factor_inverse, gi_solve
from prolong.control.qp import QPSolution, QPStatus

__all__ = [
    "EPS_HELD",
    "W_SOFT",
    "RelaxedProblem",
    "RelaxedRows",
    "RelaxedSolver",
    "relaxed_hessian",
    "relaxed_problem",
    "relaxed_rows",
    "soft_weight",
    "unit_rows",
]

W_SOFT = 1e4  # a unit of (row-normalized) state excess costs this much more than Δu's dearest
# an excess ε at most this (row-normalized) is none: the state rows held, and the plan is the
# hard problem's (which a solver had found infeasible only by its rounding)
EPS_HELD = 1e-12


def soft_weight(H: FloatArray) -> float:
    """``w = W_SOFT · max_i H_ii``, the weight of the squared excess."""
    return W_SOFT * float(np.max(np.diag(H)))


def unit_rows(G: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The state rows scaled to unit norm, and ``1 / |g_i|`` (1 for a zero row)."""
    norms = np.linalg.norm(G, axis=1) if G.size else np.zeros(G.shape[0])
    norms = np.where(norms == 0.0, 1.0, norms)
    return G / norms[:, None], 1.0 / norms


@dataclass(frozen=True, eq=False)
class RelaxedRows:
    """The rows of the relaxed problem over ``[z, ε]``, which never change: ``A`` (rate
    rows, then ``[ĝ, 1]`` and ``[ĝ, -1]`` for every state row) and ``inv = 1 / |g_i|``."""

    A: FloatArray
    inv: FloatArray


def relaxed_rows(A_rate: FloatArray, G: FloatArray) -> RelaxedRows:
    """The constant rows of the relaxed problem, from the rate rows ``(p, p)`` and the
    state rows ``G`` ``(ms, p)``."""
    ms = G.shape[0]
    Gn, inv = unit_rows(G)
    one = np.ones((ms, 1))
    A = np.vstack(
        [
            np.hstack([A_rate, np.zeros((A_rate.shape[0], 1))]),
            np.hstack([Gn, one]),
            np.hstack([Gn, -one]),
        ]
    )
    return RelaxedRows(A=A, inv=inv)


@dataclass(frozen=True, eq=False)
class RelaxedProblem:
    """The relaxed QP over ``[z, ε]``: ``min ½ y'Hy + f'y``, ``lb <= y <= ub``,
    ``A_lb <= A y <= A_ub`` (rows: rate, lower state rows, upper state rows)."""

    H: FloatArray
    f: FloatArray
    lb: FloatArray
    ub: FloatArray
    A: FloatArray
    A_lb: FloatArray
    A_ub: FloatArray


def relaxed_hessian(H: FloatArray) -> FloatArray:
    """``blkdiag(H, w)`` with ``w`` of :func:`soft_weight`."""
    p = H.shape[0]
    Ha = np.zeros((p + 1, p + 1))
    Ha[:p, :p] = H
    Ha[p, p] = soft_weight(H)
    return Ha


def relaxed_problem(
    H: FloatArray,
    f: FloatArray,
    lb: FloatArray,
    ub: FloatArray,
    rows: RelaxedRows,
    rate_lb: FloatArray,
    rate_ub: FloatArray,
    x_lb: FloatArray,
    x_ub: FloatArray,
) -> RelaxedProblem:
    """The relaxed problem of a step (module docstring).

    Parameters
    ----------
    H, f : ndarray
        The step's Hessian ``(p, p)`` and linear term ``(p,)``.
    lb, ub : ndarray, shape (p,)
        The set-point box (C.11)-(C.12).
    rows : RelaxedRows
        :func:`relaxed_rows` of the MPC's rate and state rows.
    rate_lb, rate_ub : ndarray
        The bounds of the rate rows (C.3)-(C.4).
    x_lb, x_ub : ndarray
        The bounds of the state rows (``x_lo - E θ``, ``x_hi - E θ``).

    Returns
    -------
    RelaxedProblem
        Over ``[z, ε]``.
    """
    ms = rows.inv.size
    inf = np.full(ms, np.inf)
    with np.errstate(invalid="ignore"):
        lo_s, hi_s = x_lb * rows.inv, x_ub * rows.inv
    return RelaxedProblem(
        H=relaxed_hessian(H),
        f=np.concatenate([f, [0.0]]),
        lb=np.concatenate([lb, [0.0]]),
        ub=np.concatenate([ub, [np.inf]]),
        A=rows.A,
        A_lb=np.concatenate([rate_lb, lo_s, -inf]),
        A_ub=np.concatenate([rate_ub, inf, hi_s]),
    )


class RelaxedSolver:
    """The relaxed problem solved by the dual method of :mod:`prolong.control._gi` (the
    solver of the compiled step, ported line for line to the exported C code), so Python
    and C answer alike whatever the conditioning. daqp is its oracle in the tests.

    Parameters
    ----------
    rows : RelaxedRows
        :func:`relaxed_rows` of the MPC's rate and state rows.
    horizon : int
        ``p``: the problem is over ``[z (p), ε]``.

    Attributes
    ----------
    rows : RelaxedRows
        The rows it was made from.
    M : ndarray, shape (m, p + 1)
        The rows ``[I; rows.A]`` (the box of ``[z, ε]`` first) at unit norm.
    inv : ndarray, shape (m,)
        1 / each row's norm (bounds are scaled by it).
    max_iterations : int
        The iteration cap, ``5 (m + p + 1) + 50``.

    Examples
    --------
    See :meth:`SetpointMPC.step_reference <prolong.control.mpc.SetpointMPC.step_reference>`.
    """

    def __init__(self, rows: RelaxedRows, horizon: int) -> None:
        n = horizon + 1
        self.rows = rows
        A = np.vstack([np.eye(n), rows.A])
        norms = np.linalg.norm(A, axis=1)
        norms[norms == 0.0] = 1.0
        self.M = np.ascontiguousarray(A / norms[:, None])
        self.inv = 1.0 / norms
        m = self.M.shape[0]
        self.max_iterations = 5 * (m + n) + 50
        self._J0 = np.zeros((n, n))
        self._rho = math.nan
        self._W = np.zeros(2 * n * n + 4 * n + 1 + m)
        self._IW = np.zeros(n + m, dtype=np.int64)

    def solve(self, rp: RelaxedProblem, rho: float) -> QPSolution:
        """The plan ``z`` of ``rp``: ``SOFT_OPTIMAL``, or ``OPTIMAL`` when its excess is at
        most :data:`EPS_HELD` (the state rows held after all); ``INFEASIBLE`` when even the hard
        rows cannot hold, ``FAILED`` on a Hessian that is not positive definite or the
        iteration cap. The factor of ``rp.H`` is kept while ``rho`` stays."""
        with np.errstate(invalid="ignore"):
            lo = np.concatenate([rp.lb, rp.A_lb]) * self.inv
            hi = np.concatenate([rp.ub, rp.A_ub]) * self.inv
        return self.solve_scaled(rp.H, rp.f, lo, hi, rho)

    def from_kernel(
        self, H: FloatArray, f: FloatArray, lo: FloatArray, hi: FloatArray, rho: float
    ) -> QPSolution:
        """:meth:`solve` on the data the compiled step left (``H`` of ``ρ``, the linear
        term, the bounds ``[box, rate, state]`` already in row-normalized units:
        :meth:`KernelData.scaled_qp <prolong.control._kernel.KernelData.scaled_qp>`),
        laid out as the exported C code lays them, so both compute the same numbers."""
        p, ms = f.size, lo.size - 2 * f.size
        n = p + 1
        s = self.inv[n + p :]
        inf = np.full(ms, np.inf)
        with np.errstate(invalid="ignore"):
            slo = np.concatenate([lo[:p], [0.0], lo[p : 2 * p], lo[2 * p :] * s[:ms], -inf])
            shi = np.concatenate([hi[:p], [np.inf], hi[p : 2 * p], inf, hi[2 * p :] * s[ms:]])
        return self.solve_scaled(relaxed_hessian(H), np.concatenate([f, [0.0]]), slo, shi, rho)

    def solve_scaled(
        self, H: FloatArray, f: FloatArray, lo: FloatArray, hi: FloatArray, rho: float
    ) -> QPSolution:
        """The relaxed problem of Hessian ``H`` (of ``ρ``: its factor is kept while ρ
        stays) and linear term ``f`` with the bounds of :attr:`M`'s rows ``lo``, ``hi``."""
        n = self.M.shape[1]
        if rho != self._rho:
            if not (np.isfinite(H).all() and factor_inverse(H, self._J0)):
                self._rho = math.nan
                return QPSolution(np.zeros(n - 1), QPStatus.FAILED, 0, -100)
            self._rho = rho
        z = np.zeros(n)
        code, it, _ = gi_solve(self._J0, np.ascontiguousarray(f), self.M, lo, hi, z,
                               self._W, self._IW, self.max_iterations, 0, False)  # fmt: skip
        if code == GI_OPTIMAL and np.isfinite(z).all():
            held = z[-1] <= EPS_HELD  # no row had to give way: the hard problem's own plan
            status = QPStatus.OPTIMAL if held else QPStatus.SOFT_OPTIMAL
            return QPSolution(z[:-1].copy(), status, int(it), 1 if held else 2)
        status = QPStatus.INFEASIBLE if code == GI_INFEASIBLE else QPStatus.FAILED
        return QPSolution(np.zeros(n - 1), status, int(it), -1)
