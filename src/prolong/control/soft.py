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
solver gives it: daqp on the reference path, the dual method of the exported C code
(:mod:`prolong.codegen`), whose tests compare the two. One definition, here, for both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prolong._validation import FloatArray

__all__ = ["W_SOFT", "RelaxedProblem", "relaxed_problem", "soft_weight", "unit_rows"]

W_SOFT = 1e4  # a unit of (row-normalized) state excess costs this much more than Δu's dearest


def soft_weight(H: FloatArray) -> float:
    """``w = W_SOFT · max_i H_ii``, the weight of the squared excess."""
    return W_SOFT * float(np.max(np.diag(H)))


def unit_rows(G: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The state rows scaled to unit norm, and ``1 / |g_i|`` (1 for a zero row)."""
    norms = np.linalg.norm(G, axis=1) if G.size else np.zeros(G.shape[0])
    norms = np.where(norms == 0.0, 1.0, norms)
    return G / norms[:, None], 1.0 / norms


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


def relaxed_problem(
    H: FloatArray,
    f: FloatArray,
    lb: FloatArray,
    ub: FloatArray,
    A_rate: FloatArray,
    rate_lb: FloatArray,
    rate_ub: FloatArray,
    G: FloatArray,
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
    A_rate, rate_lb, rate_ub : ndarray
        The rate rows (C.3)-(C.4) and their bounds.
    G, x_lb, x_ub : ndarray
        The state rows ``(ms, p)`` and their bounds (``x_lo - E θ``, ``x_hi - E θ``).
    """
    p, ms = H.shape[0], G.shape[0]
    Gn, inv = unit_rows(G)
    Ha = np.zeros((p + 1, p + 1))
    Ha[:p, :p] = H
    Ha[p, p] = soft_weight(H)
    one = np.ones((ms, 1))
    A = np.block(
        [
            [A_rate, np.zeros((A_rate.shape[0], 1))],
            [Gn, one],
            [Gn, -one],
        ]
    )
    inf = np.full(ms, np.inf)
    with np.errstate(invalid="ignore"):
        lo_s, hi_s = x_lb * inv, x_ub * inv
    return RelaxedProblem(
        H=Ha,
        f=np.concatenate([f, [0.0]]),
        lb=np.concatenate([lb, [0.0]]),
        ub=np.concatenate([ub, [np.inf]]),
        A=A,
        A_lb=np.concatenate([rate_lb, lo_s, -inf]),
        A_ub=np.concatenate([rate_ub, inf, hi_s]),
    )
