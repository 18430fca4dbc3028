"""The rules the compiled kernels and the plain (reference) path share, each defined once.

Both paths call these functions: the kernels (:mod:`prolong.control._kernel`,
:mod:`prolong.simulation._fast`) from machine code, the plain path
(:class:`~prolong.control.constraints.SetpointLimits`,
:class:`~prolong.control.mpc.SetpointMPC`, :class:`~prolong.control.guard.GuardedController`)
from Python, where a compiled call costs about a microsecond. What stays apart is the QP
solver (daqp on the plain path, the dual method of :mod:`prolong.control._gi` in the
kernel), which the tests compare.

The limits travel as one float vector whose layout is :data:`LIMIT_FIELDS`
(:meth:`SetpointLimits.vector <prolong.control.constraints.SetpointLimits.vector>` makes
it); the parameter vector θ of (C.6) is ``[x (n_x), r knots (p+1), v knots, Δu_prev]``
(:func:`stack_theta`).
"""

from __future__ import annotations

import math

from prolong._jit import njit

__all__ = [
    "DELTA_MAX",
    "DELTA_MIN",
    "DU_MAX",
    "DU_MIN",
    "GARBAGE_TOL",
    "LIMIT_FIELDS",
    "U_MAX",
    "U_MIN",
    "advance_state",
    "box_bounds",
    "boxes",
    "envelope",
    "first_move_garbage",
    "project",
    "reference_extremes",
    "stack_theta",
]

# the limits vector: Table 7.1's box and rate limits, then the tolerance beyond which a
# solver's first move counts as garbage (SetpointMPC: max(1e-5, 1e-4 du_max))
LIMIT_FIELDS = ("u_min", "u_max", "du_min", "du_max", "delta_min", "delta_max", "garbage_tol")
U_MIN, U_MAX, DU_MIN, DU_MAX, DELTA_MIN, DELTA_MAX, GARBAGE_TOL = range(len(LIMIT_FIELDS))


@njit()
def box_bounds(lim, r_hi, r_lo):  # type: ignore[no-untyped-def]
    """Bounds (C.11)-(C.12) of one adjustment added to a reference between ``r_lo`` and
    ``r_hi``: ``(max(u_min - r_lo, du_min), min(u_max - r_hi, du_max))``."""
    return max(lim[U_MIN] - r_lo, lim[DU_MIN]), min(lim[U_MAX] - r_hi, lim[DU_MAX])


@njit()
def boxes(lim, he, le, lo, hi):  # type: ignore[no-untyped-def]
    """:func:`box_bounds` of every decision into ``lo`` and ``hi``; False if one is empty."""
    ok = True
    for j in range(he.size):
        lo[j], hi[j] = box_bounds(lim, he[j], le[j])
        ok = ok and lo[j] <= hi[j]
    return ok


@njit()
def project(value, du_prev, lim, r_hi, r_lo):  # type: ignore[no-untyped-def]
    """Closest admissible adjustment to ``value``: rate limit first, then the box.

    If the two conflict (the box moved faster than the rate limit allows), the box wins:
    the set-point limit protects the actuator, the rate limit only smooths. An empty box
    (a reference outside the set-point limits) gives the adjustment closest to 0.
    """
    lo, hi = box_bounds(lim, r_hi, r_lo)
    v = min(max(value, du_prev + lim[DELTA_MIN]), du_prev + lim[DELTA_MAX])
    if lo > hi:
        return min(max(0.0, lim[DU_MIN]), lim[DU_MAX])
    return min(max(v, lo), hi)


@njit()
def envelope(target, du_prev, lim):  # type: ignore[no-untyped-def]
    """The guard's envelope: ``target`` (0 if not finite) inside the rate and magnitude
    limits, toward it as far as allowed; the rate limit stays exact after the magnitude
    clip (``du_prev`` is always inside the magnitude limits)."""
    t = target if math.isfinite(target) else 0.0
    v = min(max(t, du_prev + lim[DELTA_MIN]), du_prev + lim[DELTA_MAX])
    v = min(max(v, lim[DU_MIN]), lim[DU_MAX])
    return min(max(v, du_prev + lim[DELTA_MIN]), du_prev + lim[DELTA_MAX])


@njit()
def first_move_garbage(z0, du_prev, lb0, ub0, lim):  # type: ignore[no-untyped-def]
    """A solver's first move (the one applied) that is not finite or breaks the box
    ``[lb0, ub0]`` or the rate limit by more than the tolerance is garbage."""
    if not math.isfinite(z0):
        return True
    tol = lim[GARBAGE_TOL]
    step = z0 - du_prev
    return (
        z0 < lb0 - tol
        or z0 > ub0 + tol
        or step < lim[DELTA_MIN] - tol
        or step > lim[DELTA_MAX] + tol
    )


@njit()
def reference_extremes(r, rhi, rlo, foh, he, le):  # type: ignore[no-untyped-def]
    """Highest and lowest reference each decision is added to, into ``he`` and ``le``.

    ``r`` holds the ``p + 1`` knots; ``rhi``/``rlo`` the reference's extremes over each
    interval (``p`` each) or are empty (then the knots' extremes). With a zero-order hold
    decision ``j`` acts on interval ``j``; with a first-order hold it ramps over
    intervals ``j`` and ``j + 1`` (the last one's second interval is the last knot).
    """
    p = he.size
    for j in range(p):
        if not foh:
            he[j] = rhi[j] if rhi.size else r[j]
            le[j] = rlo[j] if rlo.size else r[j]
            continue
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


@njit()
def stack_theta(x, r, v, du_prev, th):  # type: ignore[no-untyped-def]
    """θ of (C.6) into ``th``: ``[x, r knots, v knots (0 where ``v`` is empty), Δu_prev]``."""
    n, p1, nvk = x.size, r.size, th.size - x.size - r.size - 1
    for i in range(n):
        th[i] = x[i]
    for j in range(p1):
        th[n + j] = r[j]
    for j in range(nvk):
        th[n + p1 + j] = v[j] if v.size else 0.0
    th[th.size - 1] = du_prev


@njit()
def advance_state(Ad, B, x, w, out):  # type: ignore[no-untyped-def]
    """``out = Ad x + B w``, row by row, each row summed over ``x`` then ``w`` in column
    order: the guard's prediction of the next sample, in the order the exported C code
    sums it (a BLAS product sums in its own order, and on absurd but finite inputs, 1e17,
    the two predictions parted by more than the QP could absorb)."""
    for i in range(out.size):
        s = 0.0
        for k in range(x.size):
            s += Ad[i, k] * x[k]
        for k in range(w.size):
            s += B[i, k] * w[k]
        out[i] = s
