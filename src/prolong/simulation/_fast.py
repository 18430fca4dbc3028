"""Compiled stretches of the sampled-data closed loop (:mod:`prolong.simulation.closed_loop`).

While nothing unusual happens (no sensor model, no supervisor, no deadline, and every
step an ordinary one for :func:`prolong.control._kernel.guard_step`), the guarded MPC and
the plant's advance to the next sample run in one compiled call, :func:`run_guarded`.
It stops at the first step the guard must take itself; the caller takes that step on
the plain path (:meth:`_Loop.step <prolong.simulation.closed_loop._Loop>` and
:meth:`GuardedController.step <prolong.control.guard.GuardedController.step>`), which
is also the oracle the tests compare this with, and comes back.

The rules both paths share have one definition here: the commanded set-point
:func:`command` (the plain path calls its vectorized form, :data:`setpoint_ufunc`).
"""

from __future__ import annotations

import numba
import numpy as np

from prolong.control._kernel import guard_step

__all__ = ["command", "run_guarded", "setpoint_ufunc"]


def _command(r: float, du: float, lo: float, hi: float) -> float:
    # the reference saturated to the box, plus Δu, saturated again (5.4); NaN stays NaN
    a = r if r != r else min(max(r, lo), hi)
    b = a + du
    return b if b != b else min(max(b, lo), hi)


command = numba.njit(cache=True)(_command)
setpoint_ufunc = numba.vectorize(["float64(float64, float64, float64, float64)"], cache=True)(
    _command
)


@numba.njit(cache=True)
def run_guarded(  # type: ignore[no-untyped-def]
    k0, K, zoh, x, xk, du_prev, rho, y_last, has_last,
    R, V, HI, LO, RS, Ad, Gu, XV, frac, u_lo, u_hi,
    C, L, W, IW, G, du_k, d0_k, iters, clipped, U,
):  # fmt: skip
    """Steps ``k0 .. K-1`` of the guarded loop; returns ``(k, Δu_prev)`` where ``k`` is
    the first step the guard must take itself (``K``: none).

    Per step ``k``: the previews ``R[k], V[k], HI[k], LO[k]`` (as the plain path reads
    them off its schedule), the guard's ordinary step on the true state ``x``, then the
    interval: ``U[k, i] = command(RS[k, i], d0 + (Δu - d0) frac[i])`` and
    ``x <- Ad x + Gu U[k] + XV[k]``. ``x``, ``y_last`` and the outputs are written in place.
    """
    n = x.size
    m = frac.size
    xn = np.empty(n)
    for k in range(k0, K):
        code, du, _, cl, it = guard_step(
            x, y_last, has_last, R[k], V[k], HI[k], LO[k], du_prev, rho, C, L, W, IW, G
        )
        if code != 0:
            return k, du_prev
        for i in range(n):
            y_last[i] = x[i]
        has_last = True
        d0 = du if zoh else du_prev
        for i in range(m):
            U[k, i] = command(RS[k, i], d0 + (du - d0) * frac[i], u_lo, u_hi)
        for i in range(n):
            s = XV[k, i]
            for j in range(n):
                s += Ad[i, j] * x[j]
            for j in range(m):
                s += Gu[i, j] * U[k, j]
            xn[i] = s
        for i in range(n):
            x[i] = xn[i]
            xk[k + 1, i] = xn[i]
        du_k[k] = du
        d0_k[k] = d0
        iters[k] = it
        clipped[k] = cl
        du_prev = du
    return K, du_prev


_CHUNK = 64  # intervals per block: side by side they fill the pipeline


@numba.njit(cache=True)
def _fine_block(X, U, VS, Ad, B0, B1, out):  # type: ignore[no-untyped-def]
    # blocks of intervals that stay in cache; inside a block the intervals side by side
    # (innermost), since the recursion of each is a chain of dependent steps
    n, K = X.shape
    ns = U.shape[1] - 1
    nv = VS.shape[2]
    for c in range((K + _CHUNK - 1) // _CHUNK):
        k0 = c * _CHUNK
        k1 = min(K, k0 + _CHUNK)
        xn = np.empty(k1 - k0)
        for i in range(ns - 1):
            for j in range(n):
                b0, b1 = B0[j, 0], B1[j, 0]
                for k in range(k0, k1):
                    xn[k - k0] = b0 * U[k, i] + b1 * U[k, i + 1]
                for e in range(nv):
                    a0, a1 = B0[j, 1 + e], B1[j, 1 + e]
                    for k in range(k0, k1):
                        xn[k - k0] += a0 * VS[k, i, e] + a1 * VS[k, i + 1, e]
                for q in range(n):
                    a = Ad[j, q]
                    for k in range(k0, k1):
                        xn[k - k0] += a * X[q, k]
                for k in range(k0, k1):
                    out[k, i + 1, j] = xn[k - k0]
            for j in range(n):
                for k in range(k0, k1):
                    X[j, k] = out[k, i + 1, j]


def fine_states(xk, U, VS, Ad, B0, B1):  # type: ignore[no-untyped-def]
    """The states on the fine grid of every interval, (K ns + 1, n): from ``xk[k]``,
    ``x <- Ad x + B0 w_i + B1 w_{i+1}`` with ``w_i = [U[k, i], VS[k, i]]`` (inputs linear
    between grid points, :func:`~prolong.systems.discretize.hold_matrices` with FOH); at
    the samples ``xk`` itself, as the loop had it."""
    K, m = U.shape
    ns, n = m - 1, xk.shape[1]
    out = np.empty((K * ns + 1, n))
    grid = out[:-1].reshape(K, ns, n)
    grid[:, 0] = xk[:-1]
    out[-1] = xk[-1]
    _fine_block(np.ascontiguousarray(xk[:-1].T), U, VS, Ad, B0, B1, grid)
    return out
