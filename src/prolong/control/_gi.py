"""A dense QP solver in machine code: the dual method of Goldfarb and Idnani [1]_.

``min ½ z'Hz + f'z`` subject to ``lo <= M z <= hi``, for the small, strictly convex QPs
of the set-point MPC. The Hessian enters as ``J0 = L^{-T}`` (``H = L L'``, computed once
per ρ by :func:`factor_inverse`); each active set is kept as ``J' N = [R; 0]`` and
updated by Givens rotations. A solve can start from the previous solve's active set
(:func:`gi_solve`'s ``q_warm``). quadprog implements the same method in Fortran; the
tests compare the two.

References
----------
.. [1] D. Goldfarb and A. Idnani, "A numerically stable dual method for solving strictly
   convex quadratic programs", Mathematical Programming 27 (1983) 1-33.
"""

from __future__ import annotations

import math

import numpy as np

from prolong._jit import njit
from prolong._validation import FloatArray

__all__ = ["GI_INFEASIBLE", "GI_LIMIT", "GI_OPTIMAL", "factor_inverse", "gi_solve"]

GI_OPTIMAL = 0
GI_INFEASIBLE = 1
GI_LIMIT = 2  # iteration limit or a numerical breakdown

_FEAS_TOL = 1e-10  # violation tolerated by the active-set method, in row-normalized units


@njit()
def factor_inverse(H: FloatArray, J: FloatArray) -> bool:
    """``J = L^{-T}`` with ``H = L L'`` (so ``J' H J = I``); False if H is not positive definite."""
    n = H.shape[0]
    for i in range(n):
        for j in range(n):
            J[i, j] = 0.0
    # Cholesky, lower factor kept in J's lower triangle for the moment
    Lf = np.empty((n, n))
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= Lf[j, k] * Lf[j, k]
        if not s > 0.0:
            return False
        Lf[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            s = H[i, j]
            for k in range(j):
                s -= Lf[i, k] * Lf[j, k]
            Lf[i, j] = s / Lf[j, j]
    # Y = L^{-1} by forward substitution, column by column; J = Y'
    for c in range(n):
        for i in range(c, n):
            s = 1.0 if i == c else 0.0
            for k in range(c, i):
                s -= Lf[i, k] * J[c, k]
            J[c, i] = s / Lf[i, i]
    return True


@njit()
def _drop(drop, q, n, J, R, u, act, isact):  # type: ignore[no-untyped-def]
    """Remove active constraint ``drop``; restore R upper triangular by Givens rotations."""
    isact[act[drop] // 2] = 0
    for j in range(drop, q - 1):
        act[j] = act[j + 1]
        for i in range(n):
            R[i, j] = R[i, j + 1]
    for j in range(drop, q):
        u[j] = u[j + 1]
    q -= 1
    for j in range(drop, q):
        a = R[j, j]
        b = R[j + 1, j]
        h = math.hypot(a, b)
        if h == 0.0:
            continue
        c = a / h
        s = b / h
        for k in range(j, q):
            t1 = R[j, k]
            t2 = R[j + 1, k]
            R[j, k] = c * t1 + s * t2
            R[j + 1, k] = -s * t1 + c * t2
        R[j + 1, j] = 0.0
        for i in range(n):
            t1 = J[i, j]
            t2 = J[i, j + 1]
            J[i, j] = c * t1 + s * t2
            J[i, j + 1] = -s * t1 + c * t2
    return q


@njit()
def _add(q, n, d, J, R):  # type: ignore[no-untyped-def]
    """Add the constraint whose ``d = J' n`` is given: rotate d[q+1:] into d[q]."""
    for j in range(n - 1, q, -1):
        a = d[j - 1]
        b = d[j]
        if b == 0.0:
            continue
        h = math.hypot(a, b)
        c = a / h
        s = b / h
        d[j - 1] = h
        d[j] = 0.0
        for i in range(n):
            t1 = J[i, j - 1]
            t2 = J[i, j]
            J[i, j - 1] = c * t1 + s * t2
            J[i, j] = -s * t1 + c * t2
    for i in range(q + 1):
        R[i, q] = d[i]


@njit()
def _normal_in_basis(J, M, i, sgn, q, d):  # type: ignore[no-untyped-def]
    """``d = J' n`` for the normal ``n = sgn M[i]``; returns ``(|d|², |d[q:]|²)`` (the
    second is 0 when n depends on the ``q`` active normals)."""
    n = d.size
    dd = 0.0
    for j in range(n):
        s = 0.0
        for k in range(n):
            s += J[k, j] * M[i, k]
        d[j] = sgn * s
        dd += d[j] * d[j]
    zz = 0.0
    for k in range(q, n):
        zz += d[k] * d[k]
    return dd, zz


@njit()
def _readd(q_warm, n, J, R, M, lo, hi, d, bS, act, isact):  # type: ignore[no-untyped-def]
    """Add the still-bounded, independent constraints of an old active set to the basis
    (``J = J0``, nothing active yet); returns how many."""
    q = np.int64(0)
    for c in range(q_warm):
        code = act[c]  # c >= q: reading ahead of what is written
        i = code // 2
        if i < 0 or i >= M.shape[0]:
            continue
        sgn = 1.0 if code % 2 == 0 else -1.0
        b = lo[i] if sgn > 0.0 else -hi[i]
        if isact[i] or not math.isfinite(b) or q >= n:
            continue
        dd, zz = _normal_in_basis(J, M, i, sgn, q, d)
        if not zz > 1e-12 * dd:  # dependent on those already taken
            continue
        _add(q, n, d, J, R)
        act[q] = code
        isact[i] = 1
        bS[q] = b
        q += 1
    return q


@njit()
def _rebound(q, lo, hi, bS, act, isact):  # type: ignore[no-untyped-def]
    """The new bounds of the active set kept from the last solve (whose J and R still
    hold); False if one of them is no longer finite."""
    for c in range(q):
        i = act[c] // 2
        b = lo[i] if act[c] % 2 == 0 else -hi[i]
        if not math.isfinite(b):
            return False
        bS[c] = b
        isact[i] = 1
    return True


@njit()
def _eqp(q, n, J, R, f, z, d, y, bS, u, act, isact):  # type: ignore[no-untyped-def]
    """The minimizer on the active constraints as equalities, dropping those with negative
    multipliers until none is left: a dual-feasible start; returns the active count."""
    while True:
        # R' y1 = b_S, z = J1 y1 - J2 g2 with g = J' f
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += J[k, j] * f[k]
            d[j] = s
        for i in range(q):
            s = bS[i]
            for k in range(i):
                s -= R[k, i] * y[k]
            y[i] = s / R[i, i]
        for i in range(n):
            s = 0.0
            for k in range(q):
                s += J[i, k] * y[k]
            for k in range(q, n):
                s -= J[i, k] * d[k]
            z[i] = s
        # multipliers u = R^{-1} (y1 + g1); drop the most negative until none is
        worst = 0.0
        drop = np.int64(-1)
        for i in range(q - 1, -1, -1):
            s = y[i] + d[i]
            for k in range(i + 1, q):
                s -= R[i, k] * u[k]
            u[i] = s / R[i, i]
            if u[i] < worst:
                worst = u[i]
                drop = np.int64(i)
        if drop < 0:
            return q
        for j in range(drop, q - 1):
            bS[j] = bS[j + 1]
        q = _drop(drop, q, n, J, R, u, act, isact)


@njit()
def _cold(J0, f, M, lo, hi, z, J, R, d, zd, rd, u, act, isact, q_warm):  # type: ignore[no-untyped-def]
    """Start from ``J = J0``: the unconstrained minimum, or the old active set re-added
    one by one; returns the active count."""
    n = f.size
    for i in range(n):
        for j in range(n):
            J[i, j] = J0[i, j]
    if q_warm > 0:
        q = _readd(q_warm, n, J, R, M, lo, hi, d, rd, act, isact)
        return _eqp(q, n, J, R, f, z, d, zd, rd, u, act, isact)
    for j in range(n):  # z = -J J' f (J0 is upper triangular)
        s = 0.0
        for k in range(j + 1):
            s += J[k, j] * f[k]
        d[j] = s
    for i in range(n):
        s = 0.0
        for k in range(i, n):
            s += J[i, k] * d[k]
        z[i] = -s
    return np.int64(0)


@njit()
def gi_solve(J0, f, M, lo, hi, z, W, IW, maxit, q_warm, reuse):  # type: ignore[no-untyped-def]
    """``min ½ z'Hz + f'z`` s.t. ``lo <= M z <= hi``, by the dual method of Goldfarb-Idnani.

    ``J0 = L^{-T}`` for ``H = L L'`` (:func:`factor_inverse`); the rows of M should have
    unit norm (the feasibility tolerance is absolute). ``W`` is float work of at least
    ``2 n² + 4 n + 1 + m`` entries, ``IW`` int work of ``n + m``; its first ``q_warm``
    entries may hold a previous active set (as left by the last call) to start from.
    Writes the minimizer into ``z`` and returns ``(code, iterations, active)``, ``active``
    being the size of the final active set (the ``q_warm`` for the next call).

    The warm start takes the old active constraints that still have a finite bound and
    are independent, solves the equality-constrained problem on them and drops those with
    negative multipliers until all are >= 0: that is a dual-feasible start, so the method
    then proceeds as from the unconstrained minimum and ends at the same optimum. With
    ``reuse`` the basis ``J``, ``R`` left in ``W`` by the last call is kept instead of
    re-adding the constraints one by one: valid only if that call ended optimal with
    this ``q_warm`` and H and M have not changed since.
    """
    n = f.size
    m = lo.size
    J = W[: n * n].reshape(n, n)
    R = W[n * n : 2 * n * n].reshape(n, n)
    d = W[2 * n * n : 2 * n * n + n]
    zd = W[2 * n * n + n : 2 * n * n + 2 * n]
    rd = W[2 * n * n + 2 * n : 2 * n * n + 3 * n]
    u = W[2 * n * n + 3 * n : 2 * n * n + 4 * n + 1]
    Mx = W[2 * n * n + 4 * n + 1 : 2 * n * n + 4 * n + 1 + m]
    act = IW[:n]
    isact = IW[n : n + m]
    for i in range(n):
        if not math.isfinite(f[i]):
            return GI_LIMIT, 0, 0
    for i in range(m):
        isact[i] = 0
    if reuse and q_warm > 0 and _rebound(q_warm, lo, hi, rd, act, isact):
        q = _eqp(q_warm, n, J, R, f, z, d, zd, rd, u, act, isact)
    else:
        for i in range(m):
            isact[i] = 0
        q = _cold(J0, f, M, lo, hi, z, J, R, d, zd, rd, u, act, isact, q_warm)
    it = 0
    while True:
        # step 1: the most violated constraint
        best = _FEAS_TOL
        ip = -1
        sp = 1.0
        for i in range(m):  # (a loop: a BLAS call costs more than it saves at these sizes)
            s = 0.0
            for k in range(n):
                s += M[i, k] * z[k]
            Mx[i] = s
        for i in range(m):
            if isact[i]:
                continue
            s = Mx[i]
            if lo[i] - s > best:
                best = lo[i] - s
                ip = i
                sp = 1.0
            if s - hi[i] > best:
                best = s - hi[i]
                ip = i
                sp = -1.0
        if ip < 0:
            return GI_OPTIMAL, it, q
        bound = lo[ip] if sp > 0.0 else -hi[ip]
        u[q] = 0.0
        while True:
            # step 2: directions in primal (zd) and dual (rd) space
            it += 1
            if it > maxit:
                return GI_LIMIT, it, 0
            dd, zz = _normal_in_basis(J, M, ip, sp, q, d)
            for i in range(n):
                s = 0.0
                for k in range(q, n):
                    s += J[i, k] * d[k]
                zd[i] = s
            for i in range(q - 1, -1, -1):
                s = d[i]
                for k in range(i + 1, q):
                    s -= R[i, k] * rd[k]
                rd[i] = s / R[i, i]
            t1 = np.inf
            lb = np.int64(-1)
            for j in range(q):
                if rd[j] > 0.0:
                    tt = u[j] / rd[j]
                    if tt < t1:
                        t1 = tt
                        lb = np.int64(j)
            s = 0.0
            for k in range(n):
                s += M[ip, k] * z[k]
            slack = sp * s - bound  # < 0: still violated
            full = zz > 1e-14 * dd
            t2 = -slack / zz if full else np.inf
            if t1 == np.inf and t2 == np.inf:
                return GI_INFEASIBLE, it, 0
            if not (dd > 0.0) or not math.isfinite(dd):
                return GI_LIMIT, it, 0
            if not full:  # a step in dual space only, then drop the blocking constraint
                for j in range(q):
                    u[j] -= t1 * rd[j]
                u[q] += t1
                q = _drop(lb, q, n, J, R, u, act, isact)
                continue
            t = min(t1, t2)
            if slack >= 0.0:  # numerically satisfied already
                t = 0.0
            for i in range(n):
                z[i] += t * zd[i]
            for j in range(q):
                u[j] -= t * rd[j]
            u[q] += t
            if t2 <= t1 or slack >= 0.0:
                _add(q, n, d, J, R)
                act[q] = 2 * ip + (0 if sp > 0.0 else 1)
                isact[ip] = 1
                q += 1
                break
            q = _drop(lb, q, n, J, R, u, act, isact)
