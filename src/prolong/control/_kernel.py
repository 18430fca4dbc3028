"""Compiled hot path of the set-point MPC: one call per controller step.

``mpc_step`` does, in machine code, what :meth:`SetpointMPC.step_reference` does with
numpy and daqp: it stacks the parameter vector θ, forms the bounds of (C.9)-(C.13) and
the state rows, the linear term of (C.8), solves the QP with the dual active-set method
of Goldfarb and Idnani [1]_ (the method daqp and quadprog also build on), and projects
the first move onto the limits; each solve starts from the last one's active set. It
handles the common case only. Whenever anything is
unusual (a shape, a non-finite or huge value, an infeasible problem, which is where the
soft state rows have to give way, a Hessian that is not positive definite, the
iteration limit) it returns a non-zero code and the caller takes the reference path, so
every unusual step gets exactly the reference's treatment.

The constant data travel in one float array ``C`` and the work arrays in ``W`` and
``IW``, with offsets in ``L`` (see :func:`pack`): a compiled call costs about 0.1 µs per
array argument, so fewer arrays are faster.

References
----------
.. [1] D. Goldfarb and A. Idnani, "A numerically stable dual method for solving strictly
   convex quadratic programs", Mathematical Programming 27 (1983) 1-33.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from prolong._validation import FloatArray

__all__ = [
    "GI_INFEASIBLE",
    "GI_LIMIT",
    "GI_OPTIMAL",
    "PREPARED",
    "KernelData",
    "factor_inverse",
    "gi_solve",
    "mpc_step",
    "pack",
]

GI_OPTIMAL = 0
GI_INFEASIBLE = 1
GI_LIMIT = 2  # iteration limit or a numerical breakdown
PREPARED = 3  # mpc_step(solve=False): the QP data are ready in the work array
UNUSUAL = 10  # mpc_step: inputs the kernel does not handle (the caller takes the reference)
NOT_PD = 11  # mpc_step: the Hessian is not positive definite

# indices into the layout array L: sizes, then offsets into C, then offsets into W
(_P, _NX, _NTH, _MS, _NVK, _HOLD, _MAXIT) = range(7)
(_LIM, _HQ, _F2, _EX, _XLO, _XHI, _M, _SCALE, _RW) = range(7, 16)
(_W_THETA, _W_LO, _W_HI, _W_F, _W_Z, _W_J0, _W_GI, _W_HE, _W_LE, _W_H, _W_RHO) = range(16, 27)
_L_SIZE = 27

_FEAS_TOL = 1e-10  # violation tolerated by the active-set method, in row-normalized units


@numba.njit(cache=True)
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


@numba.njit(cache=True)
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


@numba.njit(cache=True)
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


@numba.njit(cache=True)
def _warm_start(q_warm, n, J, R, f, M, lo, hi, z, d, y, bS, u, act, isact):  # type: ignore[no-untyped-def]
    """Dual-feasible start from the active set of the last solve; returns its size."""
    q = 0
    for c in range(q_warm):
        code = act[c]  # c >= q: reading ahead of what is written
        i = code // 2
        if i < 0 or i >= M.shape[0]:
            continue
        sgn = 1.0 if code % 2 == 0 else -1.0
        b = lo[i] if sgn > 0.0 else -hi[i]
        if isact[i] or not math.isfinite(b) or q >= n:
            continue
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
        if not zz > 1e-12 * dd:  # dependent on those already taken
            continue
        _add(q, n, d, J, R)
        act[q] = code
        isact[i] = 1
        bS[q] = b
        q += 1
    while True:
        # the minimizer on {n_j' z = b_j, j active}: R' y1 = b_S, z = J1 y1 - J2 g2, g = J' f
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
        drop = -1
        for i in range(q - 1, -1, -1):
            s = y[i] + d[i]
            for k in range(i + 1, q):
                s -= R[i, k] * u[k]
            u[i] = s / R[i, i]
            if u[i] < worst:
                worst = u[i]
                drop = i
        if drop < 0:
            return q
        for j in range(drop, q - 1):
            bS[j] = bS[j + 1]
        q = _drop(drop, q, n, J, R, u, act, isact)


@numba.njit(cache=True)
def gi_solve(J0, f, M, lo, hi, z, W, IW, maxit, q_warm):  # type: ignore[no-untyped-def]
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
    then proceeds as from the unconstrained minimum and ends at the same optimum.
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
        for j in range(n):
            J[i, j] = J0[i, j]
    # unconstrained minimum z = -J J' f
    for j in range(n):
        s = 0.0
        for k in range(j + 1):  # J0 is upper triangular
            s += J[k, j] * f[k]
        d[j] = s
    for i in range(n):
        s = 0.0
        for k in range(i, n):
            s += J[i, k] * d[k]
        z[i] = -s
    for i in range(m):
        isact[i] = 0
    q = 0
    if q_warm > 0:
        q = _warm_start(q_warm, n, J, R, f, M, lo, hi, z, d, zd, rd, u, act, isact)
    it = 0
    while True:
        # step 1: the most violated constraint
        best = _FEAS_TOL
        ip = -1
        sp = 1.0
        if m:
            np.dot(M, z, Mx)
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
            dd = 0.0
            for j in range(n):
                s = 0.0
                for k in range(j + 1):
                    s += J[k, j] * M[ip, k]
                for k in range(j + 1, n):
                    s += J[k, j] * M[ip, k]
                d[j] = sp * s
                dd += d[j] * d[j]
            zz = 0.0
            for k in range(q, n):
                zz += d[k] * d[k]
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
            lb = -1
            for j in range(q):
                if rd[j] > 0.0:
                    tt = u[j] / rd[j]
                    if tt < t1:
                        t1 = tt
                        lb = j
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


@dataclass(frozen=True, eq=False)
class KernelData:
    """Everything ``mpc_step`` needs, packed by :func:`pack`; views of its results."""

    C: FloatArray
    L: np.ndarray
    W: FloatArray
    IW: np.ndarray
    plan: FloatArray  # the optimal plan z
    f: FloatArray  # linear term
    lower: FloatArray  # [box, rate, state] lower bounds
    upper: FloatArray
    r_hi: FloatArray  # reference extremes each decision is added to
    r_lo: FloatArray
    solve: bool  # solve in the kernel (else: PREPARED, for daqp)

    @classmethod
    def over(cls, C: FloatArray, L: np.ndarray, W: FloatArray, solve: bool) -> KernelData:
        """The data with views into ``W`` (and a new int work array)."""
        p, m = int(L[_P]), 2 * int(L[_P]) + int(L[_MS])

        def view(k: int, size: int) -> FloatArray:
            return W[L[k] : L[k] + size]

        return cls(
            C=C,
            L=L,
            W=W,
            IW=np.zeros(p + m + 1, dtype=np.int64),  # active set, row flags, its size
            plan=view(_W_Z, p),
            f=view(_W_F, p),
            lower=view(_W_LO, m),
            upper=view(_W_HI, m),
            r_hi=view(_W_HE, p),
            r_lo=view(_W_LE, p),
            solve=solve,
        )

    def fresh(self) -> KernelData:
        """Independent work arrays over the same constants (for another controller)."""
        return KernelData.over(self.C, self.L, self.W.copy(), self.solve)


def pack(
    *,
    horizon: int,
    n_x: int,
    n_theta: int,
    n_v_knots: int,
    foh: bool,
    limits: tuple[float, ...],
    Hq: FloatArray,
    R: float,
    F2: FloatArray,
    E_x: FloatArray,
    x_lo: FloatArray,
    x_hi: FloatArray,
    A: FloatArray,
    solve: bool = True,
) -> KernelData:
    """Pack the MPC's constant data and allocate its work arrays.

    ``limits`` is ``(u_min, u_max, du_min, du_max, delta_min, delta_max, garbage_tol)``;
    ``A`` the general rows (rate rows, then state rows); the box rows are added here.
    """
    p, ms = horizon, E_x.shape[0]
    M = np.vstack([np.eye(p), A])
    norms = np.linalg.norm(M, axis=1)
    norms[norms == 0.0] = 1.0
    m = M.shape[0]
    consts = [
        np.asarray(limits, dtype=float),
        np.asarray(Hq, dtype=float).ravel(),
        np.asarray(F2, dtype=float).ravel(),
        np.asarray(E_x, dtype=float).ravel(),
        np.asarray(x_lo, dtype=float),
        np.asarray(x_hi, dtype=float),
        (M / norms[:, None]).ravel(),
        1.0 / norms,
        np.array([float(R)]),
    ]
    off = np.concatenate([[0], np.cumsum([c.size for c in consts])]).astype(np.int64)
    # theta, lo, hi, f, z, J0, active-set work, he, le, H, rho
    work_sizes = [n_theta, m, m, p, p, p * p, 2 * p * p + 4 * p + 1 + m, p, p, p * p, 1]
    woff = np.concatenate([[0], np.cumsum(work_sizes)]).astype(np.int64)
    L = np.zeros(_L_SIZE, dtype=np.int64)
    L[_P], L[_NX], L[_NTH], L[_MS], L[_NVK] = p, n_x, n_theta, ms, n_v_knots
    L[_HOLD] = 1 if foh else 0
    L[_MAXIT] = 5 * (m + p) + 50
    L[_LIM : _RW + 1] = off[:9]
    L[_W_THETA : _W_RHO + 1] = woff[:11]
    W = np.zeros(int(woff[-1]))
    W[L[_W_RHO]] = np.nan  # no factor yet
    return KernelData.over(np.concatenate(consts), L, W, solve)


@numba.njit(cache=True)
def mpc_step(x, r, v, rhi, rlo, du_prev, rho, C, L, W, IW, solve):  # type: ignore[no-untyped-def]
    """One MPC step; returns ``(code, Δu, iterations)``, the plan is left in ``W``.

    ``v``, ``rhi``, ``rlo`` may be empty (absent). Code 0: Δu is the projected first move
    of the optimal plan. With ``solve`` False the kernel stops after forming the QP and
    returns ``PREPARED``: the linear term and the bounds (``[box, rate, state]``, in the
    rows' own units) are left in ``W`` for another solver. Anything else: take the
    reference path.
    """
    p = L[_P]
    n = L[_NX]
    nth = L[_NTH]
    ms = L[_MS]
    nvk = L[_NVK]
    m = 2 * p + ms
    if x.size != n or r.size != p + 1 or (v.size != nvk and v.size != 0):
        return UNUSUAL, 0.0, 0
    if (rhi.size != p and rhi.size != 0) or (rlo.size != p and rlo.size != 0):
        return UNUSUAL, 0.0, 0
    if not (rho >= 0.0 and rho < 1e100):
        return UNUSUAL, 0.0, 0
    lim = C[L[_LIM] : L[_LIM] + 7]
    u_min, u_max, du_min, du_max = lim[0], lim[1], lim[2], lim[3]
    dmin, dmax, gtol = lim[4], lim[5], lim[6]
    th = W[L[_W_THETA] : L[_W_THETA] + nth]
    for i in range(n):
        th[i] = x[i]
    for j in range(p + 1):
        th[n + j] = r[j]
    for j in range(nvk):
        th[n + p + 1 + j] = v[j] if v.size else 0.0
    th[nth - 1] = du_prev
    for i in range(nth):
        if not abs(th[i]) < 1e100:  # NaN fails this too (max() would skip it)
            return UNUSUAL, 0.0, 0
    # the reference's extremes each decision is added to (see SetpointMPC._reference_extremes)
    he = W[L[_W_HE] : L[_W_HE] + p]
    le = W[L[_W_LE] : L[_W_LE] + p]
    for j in range(p):
        if rhi.size and not abs(rhi[j]) < 1e150:
            return UNUSUAL, 0.0, 0
        if rlo.size and not abs(rlo[j]) < 1e150:
            return UNUSUAL, 0.0, 0
    foh = L[_HOLD] == 1
    for j in range(p):
        if not foh:
            he[j] = rhi[j] if rhi.size else r[j]
            le[j] = rlo[j] if rlo.size else r[j]
        else:  # decision j ramps over intervals j and j+1
            a = rhi[j] if rhi.size else max(r[j], r[j + 1])
            b = rlo[j] if rlo.size else min(r[j], r[j + 1])
            if j + 1 < p:
                a2 = rhi[j + 1] if rhi.size else max(r[j + 1], r[j + 2])
                b2 = rlo[j + 1] if rlo.size else min(r[j + 1], r[j + 2])
            else:
                a2 = r[p]
                b2 = r[p]
            he[j] = max(a, a2)
            le[j] = min(b, b2)
    lo = W[L[_W_LO] : L[_W_LO] + m]
    hi = W[L[_W_HI] : L[_W_HI] + m]
    for j in range(p):
        lo[j] = max(u_min - le[j], du_min)
        hi[j] = min(u_max - he[j], du_max)
        if not lo[j] <= hi[j]:
            return UNUSUAL, 0.0, 0
    lo[p] = du_prev + dmin
    hi[p] = du_prev + dmax
    for j in range(1, p):
        lo[p + j] = dmin
        hi[p + j] = dmax
    if ms:
        Ex = C[L[_EX] : L[_EX] + ms * nth].reshape(ms, nth)
        xlo = C[L[_XLO] : L[_XLO] + ms]
        xhi = C[L[_XHI] : L[_XHI] + ms]
        for i in range(ms):
            s = 0.0
            for k in range(nth):
                s += Ex[i, k] * th[k]
            lo[2 * p + i] = xlo[i] - s
            hi[2 * p + i] = xhi[i] - s
    f = W[L[_W_F] : L[_W_F] + p]
    F2 = C[L[_F2] : L[_F2] + p * nth].reshape(p, nth)
    for i in range(p):
        s = 0.0
        for k in range(nth):
            s += F2[i, k] * th[k]
        f[i] = rho * s
    if not solve:
        return PREPARED, 0.0, 0
    scale = C[L[_SCALE] : L[_SCALE] + m]
    for i in range(m):
        lo[i] *= scale[i]
        hi[i] *= scale[i]
    # the Hessian's factor, renewed when ρ changes
    J0 = W[L[_W_J0] : L[_W_J0] + p * p].reshape(p, p)
    if not W[L[_W_RHO]] == rho:
        Hq = C[L[_HQ] : L[_HQ] + p * p].reshape(p, p)
        H = W[L[_W_H] : L[_W_H] + p * p].reshape(p, p)
        Rw = C[L[_RW]]
        for i in range(p):
            for k in range(p):
                H[i, k] = 2.0 * rho * Hq[i, k]
            H[i, i] += 2.0 * Rw
        if not factor_inverse(H, J0):
            W[L[_W_RHO]] = np.nan
            return NOT_PD, 0.0, 0
        W[L[_W_RHO]] = rho
    z = W[L[_W_Z] : L[_W_Z] + p]
    M = C[L[_M] : L[_M] + m * p].reshape(m, p)
    work = W[L[_W_GI] : L[_W_GI] + 2 * p * p + 4 * p + 1 + m]
    code, it, q = gi_solve(J0, f, M, lo, hi, z, work, IW, L[_MAXIT], IW[p + m])
    IW[p + m] = q  # the next step starts from this active set
    if code != GI_OPTIMAL:
        return code, 0.0, it
    z0 = z[0]
    for j in range(p):
        if not math.isfinite(z[j]):
            return GI_LIMIT, 0.0, it
    lb0 = max(u_min - le[0], du_min)
    ub0 = min(u_max - he[0], du_max)
    step = z0 - du_prev
    if z0 < lb0 - gtol or z0 > ub0 + gtol or step < dmin - gtol or step > dmax + gtol:
        return GI_LIMIT, 0.0, it
    # SetpointLimits.project: rate limit first, then the box (never empty here)
    val = min(max(z0, du_prev + dmin), du_prev + dmax)
    return 0, min(max(val, lb0), ub0), it


def guard_work(n_x: int, horizon: int, limits: tuple[FloatArray, FloatArray] | None) -> FloatArray:
    """Work array of :func:`guard_step`: measurement limits, saturated previews, Δu of the MPC."""
    G = np.zeros(1 + 2 * n_x + 3 * horizon + 1 + 1)
    if limits is not None:
        G[0] = 1.0
        G[1 : 1 + n_x] = np.broadcast_to(np.asarray(limits[0], dtype=float), (n_x,))
        G[1 + n_x : 1 + 2 * n_x] = np.broadcast_to(np.asarray(limits[1], dtype=float), (n_x,))
    return G


@numba.njit(cache=True)
def _saturate(a, out, lo, hi):  # type: ignore[no-untyped-def]
    """``out = clip(a, lo, hi)``; False if ``a`` has a non-finite entry."""
    for i in range(a.size):
        if not math.isfinite(a[i]):
            return False
        out[i] = min(max(a[i], lo), hi)
    return True


@numba.njit(cache=True)
def guard_step(y, y_last, has_last, r, v, rhi, rlo, du_prev, rho, C, L, W, IW, G):  # type: ignore[no-untyped-def]
    """The ordinary step of :class:`~prolong.control.guard.GuardedController` in one call.

    Handles only a plausible measurement that differs from the last one (``y_last``, if
    ``has_last``), a finite reference and an MPC step the kernel solves; returns
    ``(code, Δu, u, clipped, iterations)`` with the envelope applied. Any other code:
    the guard's own path decides (nothing here changes the guard's state).
    """
    p = L[_P]
    n = L[_NX]
    if y.size != n or r.size != p + 1:
        return UNUSUAL, 0.0, 0.0, False, 0
    has_lim = G[0] == 1.0
    same = has_last and y_last.size == n
    for i in range(n):
        if not math.isfinite(y[i]):
            return UNUSUAL, 0.0, 0.0, False, 0
        if has_lim and (y[i] < G[1 + i] or y[i] > G[1 + n + i]):
            return UNUSUAL, 0.0, 0.0, False, 0
        if same and y[i] != y_last[i]:
            same = False
    if same:  # counting toward a frozen sensor is the guard's business
        return UNUSUAL, 0.0, 0.0, False, 0
    lim = C[L[_LIM] : L[_LIM] + 7]
    u_min, u_max, du_min, du_max, dmin, dmax = lim[0], lim[1], lim[2], lim[3], lim[4], lim[5]
    o = 1 + 2 * n
    rs = G[o : o + p + 1]
    rhs = G[o + p + 1 : o + p + 1 + (p if rhi.size else 0)]
    rls = G[o + 2 * p + 1 : o + 2 * p + 1 + (p if rlo.size else 0)]
    if rhi.size not in (0, p) or rlo.size not in (0, p):
        return UNUSUAL, 0.0, 0.0, False, 0
    if not (_saturate(r, rs, u_min, u_max) and _saturate(rhi, rhs, u_min, u_max)):
        return UNUSUAL, 0.0, 0.0, False, 0
    if not _saturate(rlo, rls, u_min, u_max):
        return UNUSUAL, 0.0, 0.0, False, 0
    code, target, it = mpc_step(y, rs, v, rhs, rls, du_prev, rho, C, L, W, IW, True)
    if code != 0:
        return code, 0.0, 0.0, False, it
    G[o + 3 * p + 1] = target
    # GuardedController._envelope
    val = min(max(target, du_prev + dmin), du_prev + dmax)
    val = min(max(val, du_min), du_max)
    du = min(max(val, du_prev + dmin), du_prev + dmax)
    u = min(max(rs[0] + du, u_min), u_max)
    clipped = not (u_min <= r[0] <= u_max) or rs[0] + du != u
    return 0, du, u, clipped, it


@numba.njit(cache=True)
def guard_step_batch(Y, Y_last, has_last, r, v, rhi, rlo, du_prev, rho, C, L, W, IW, G, out):  # type: ignore[no-untyped-def]
    """:func:`guard_step` for S controllers of one set-up (same previews), one row each of
    ``Y``, ``Y_last``, ``W``, ``IW``, ``G``; ``out[s]`` = (code, Δu, u, clipped, target)."""
    for s in range(Y.shape[0]):
        code, du, u, clipped, _ = guard_step(
            Y[s], Y_last[s], has_last[s], r, v, rhi, rlo, du_prev[s], rho, C, L, W[s], IW[s], G[s]
        )
        out[s, 0] = code
        out[s, 1] = du
        out[s, 2] = u
        out[s, 3] = 1.0 if clipped else 0.0
        out[s, 4] = G[s, G.shape[1] - 1]
