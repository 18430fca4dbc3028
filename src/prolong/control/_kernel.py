"""Compiled hot path of the set-point MPC: one call per controller step.

``mpc_step`` does, in machine code, what :meth:`SetpointMPC.step_reference` does with
numpy and daqp: it stacks the parameter vector θ, forms the bounds of (C.9)-(C.13) and
the state rows and the linear term of (C.8), solves the QP with the Goldfarb-Idnani dual
method (:mod:`prolong.control._gi`), started from the last step's active set, and
projects the first move onto the limits. It handles the common case only: whenever
anything is unusual (a shape, a non-finite or huge value, an infeasible problem, which
is where the soft state rows have to give way, a Hessian that is not positive definite,
the iteration limit) it returns a non-zero code and the caller takes the reference
path, so every unusual step gets exactly the reference's treatment. ``guard_step`` and
``guard_step_batch`` wrap it in the guard's ordinary step.

The constant data travel in one float array ``C`` and the work arrays in ``W`` and
``IW``, with offsets in ``L`` (see :func:`pack`): a compiled call costs about 0.1 µs per
array argument, so fewer arrays are faster.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong._jit import njit
from prolong._validation import HUGE, FloatArray
from prolong.control._gi import GI_INFEASIBLE, GI_LIMIT, GI_OPTIMAL, factor_inverse, gi_solve
from prolong.control._rules import (
    DELTA_MAX,
    DELTA_MIN,
    LIMIT_FIELDS,
    U_MAX,
    U_MIN,
    box_bounds,
    boxes,
    envelope,
    first_move_garbage,
    project,
    reference_extremes,
    stack_theta,
)

__all__ = [
    "ABSURD",
    "FAULTS",
    "GI_INFEASIBLE",
    "GI_LIMIT",
    "GI_OPTIMAL",
    "GUARD_PATH",
    "PREPARED",
    "SQUARE_SAFE",
    "KernelData",
    "guard_layout",
    "guard_offsets",
    "guard_step",
    "guard_step_batch",
    "guard_target",
    "guard_work",
    "mpc_step",
    "pack",
    "saturated_preview",
]

_REFRESH = 64  # steps between rebuilds of the active-set basis from the factor
PREPARED = 3  # mpc_step(solve=False): the QP data are ready in the work array
UNUSUAL = 10  # mpc_step: inputs the kernel does not handle (the caller takes the reference)
NOT_PD = 11  # mpc_step: the Hessian is not positive definite
GUARD_PATH = 12  # guard_step: not an ordinary sample or reference (the MPC was not tried)
ABSURD = HUGE  # |θ| or ρ at or above this is an absurd input (fallback_input), not data
# |v| below this squares without overflow (1e150² = 1e300): the reference's extremes and a
# prediction's inputs beyond it go to the reference path, which says what they are
SQUARE_SAFE = 1e150

# indices into the layout array L: sizes, then offsets into C (constants shared by every
# controller of a set-up), then offsets into W (each controller's own: work arrays, its
# limits, which a supervisor may widen, and the injected faults)
(_P, _NX, _NTH, _MS, _NVK, _HOLD, _MAXIT) = range(7)
(_HQ, _F2, _EX, _XLO, _XHI, _M, _SCALE, _RW) = range(7, 15)
_W_FIELDS = ("theta", "lo", "hi", "f", "z", "J0", "gi", "he", "le", "H", "rho", "lim", "fault")
(_W_THETA, _W_LO, _W_HI, _W_F, _W_Z, _W_J0, _W_GI, _W_HE, _W_LE, _W_H, _W_RHO, _W_LIM,
 _W_FAULT) = range(15, 15 + len(_W_FIELDS))  # fmt: skip
_L_SIZE = 15 + len(_W_FIELDS)
_N_LIM = len(LIMIT_FIELDS)
# faults a test can inject into the compiled solve (KernelData.inject): the code it returns
FAULTS = {"infeasible": GI_INFEASIBLE, "iteration_limit": GI_LIMIT, "not_positive_definite": NOT_PD}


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
            # active set, row flags, its size, steps since the basis was rebuilt
            IW=np.zeros(p + m + 2, dtype=np.int64),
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

    @property
    def limits(self) -> FloatArray:
        """This controller's limits vector (layout :data:`~prolong.control._rules.LIMIT_FIELDS`),
        a view: writing it changes the limits of the next step."""
        return self.W[self.L[_W_LIM] : self.L[_W_LIM] + _N_LIM]

    def inject(self, fault: str, steps: int = 1) -> None:
        """Make the next ``steps`` compiled solves fail with ``fault`` (a key of
        :data:`FAULTS`), as if the dual method had: for tests of the paths that take over."""
        if fault not in FAULTS:
            raise ValueError(f"fault must be one of {sorted(FAULTS)}; got {fault!r}")
        o = self.L[_W_FAULT]
        self.W[o], self.W[o + 1] = FAULTS[fault], max(0, int(steps))

    def constants(self) -> dict[str, Any]:
        """The constant data by name, as the kernel reads them (copies): ``Hq``, ``F2``,
        ``E_x``, ``x_lo``, ``x_hi``, ``M`` (the rows ``[I; rate; state]`` at unit norm),
        ``scale`` (1 / each row's norm), ``R``, and the sizes ``horizon``, ``n_x``,
        ``n_theta``, ``n_state_rows``, ``n_v_knots``, ``foh``, ``max_iterations``
        (:mod:`prolong.codegen` exports them)."""
        C, L = self.C, self.L
        p, nth, ms = int(L[_P]), int(L[_NTH]), int(L[_MS])
        m = 2 * p + ms

        def part(k: int, *shape: int) -> FloatArray:
            size = int(np.prod(shape))
            return C[L[k] : L[k] + size].reshape(shape).copy()

        return {
            "Hq": part(_HQ, p, p),
            "F2": part(_F2, p, nth),
            "E_x": part(_EX, ms, nth),
            "x_lo": part(_XLO, ms),
            "x_hi": part(_XHI, ms),
            "M": part(_M, m, p),
            "scale": self.row_scale.copy(),
            "R": float(C[L[_RW]]),
            "horizon": p,
            "n_x": int(L[_NX]),
            "n_theta": nth,
            "n_state_rows": ms,
            "n_v_knots": int(L[_NVK]),
            "foh": int(L[_HOLD]),
            "max_iterations": int(L[_MAXIT]),
        }

    @property
    def row_scale(self) -> FloatArray:
        """1 / the norm of each QP row ``[box, rate, state]`` (a view of the constants)."""
        m = 2 * int(self.L[_P]) + int(self.L[_MS])
        return self.C[self.L[_SCALE] : self.L[_SCALE] + m]

    def scaled_qp(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The last solve's ``H`` (``2 ρ Hq + 2 R I``), linear term and bounds ``[box,
        rate, state]`` in row-normalized units (copies), as the solve left them: the data
        of the relaxed problem when the solve found the QP infeasible."""
        p = int(self.L[_P])
        H = self.W[self.L[_W_H] : self.L[_W_H] + p * p].reshape(p, p).copy()
        return H, self.f.copy(), self.lower.copy(), self.upper.copy()

    @property
    def faults_pending(self) -> int:
        """Injected faults not yet met by a compiled solve."""
        return int(self.W[self.L[_W_FAULT] + 1])


def pack(
    *,
    horizon: int,
    n_x: int,
    n_theta: int,
    n_v_knots: int,
    foh: bool,
    limits: FloatArray,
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

    ``limits`` is the limits vector (layout :data:`~prolong.control._rules.LIMIT_FIELDS`);
    ``A`` the general rows (rate rows, then state rows); the box rows are added here.
    """
    p, ms = horizon, E_x.shape[0]
    M = np.vstack([np.eye(p), A])
    norms = np.linalg.norm(M, axis=1)
    norms[norms == 0.0] = 1.0
    m = M.shape[0]
    if np.shape(limits) != (_N_LIM,):
        raise ValueError(f"limits must be the {_N_LIM} fields {LIMIT_FIELDS}")
    consts = [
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
    # in the order of _W_FIELDS
    work_sizes = [n_theta, m, m, p, p, p * p, 2 * p * p + 4 * p + 1 + m, p, p, p * p, 1, _N_LIM, 2]
    woff = np.concatenate([[0], np.cumsum(work_sizes)]).astype(np.int64)
    L = np.zeros(_L_SIZE, dtype=np.int64)
    L[_P], L[_NX], L[_NTH], L[_MS], L[_NVK] = p, n_x, n_theta, ms, n_v_knots
    L[_HOLD] = 1 if foh else 0
    L[_MAXIT] = 5 * (m + p) + 50
    L[_HQ : _RW + 1] = off[:-1]
    L[_W_THETA : _W_FAULT + 1] = woff[:-1]
    W = np.zeros(int(woff[-1]))
    W[L[_W_RHO]] = np.nan  # no factor yet
    W[L[_W_LIM] : L[_W_LIM] + _N_LIM] = limits
    return KernelData.over(np.concatenate(consts), L, W, solve)


@njit()
def _extremes(r, rhi, rlo, foh, he, le):  # type: ignore[no-untyped-def]
    """:func:`~prolong.control._rules.reference_extremes`; False (unusual) if the given
    extremes are not finite or too large to square."""
    for j in range(rhi.size):
        if not abs(rhi[j]) < SQUARE_SAFE:
            return False
    for j in range(rlo.size):
        if not abs(rlo[j]) < SQUARE_SAFE:
            return False
    reference_extremes(r, rhi, rlo, foh, he, le)
    return True


@njit()
def _form(x, r, v, rhi, rlo, du_prev, rho, C, L, W):  # type: ignore[no-untyped-def]
    """θ, the bounds ``[box, rate, state]`` and the linear term into ``W``; False when the
    inputs are unusual (shapes, non-finite or huge values, an empty box)."""
    p, n, nth, ms, nvk = L[_P], L[_NX], L[_NTH], L[_MS], L[_NVK]
    if x.size != n or r.size != p + 1 or (v.size != nvk and v.size != 0):
        return False
    if (rhi.size != p and rhi.size != 0) or (rlo.size != p and rlo.size != 0):
        return False
    if not (rho >= 0.0 and rho < ABSURD):
        return False
    lim = W[L[_W_LIM] : L[_W_LIM] + _N_LIM]
    th = W[L[_W_THETA] : L[_W_THETA] + nth]
    stack_theta(x, r, v, du_prev, th)  # (explicit loops throughout: array expressions
    for i in range(nth):  # compile slowly)
        if not abs(th[i]) < ABSURD:  # NaN fails this too (max() would skip it)
            return False
    he = W[L[_W_HE] : L[_W_HE] + p]
    le = W[L[_W_LE] : L[_W_LE] + p]
    if not _extremes(r, rhi, rlo, L[_HOLD] == 1, he, le):
        return False
    m = 2 * p + ms
    lo = W[L[_W_LO] : L[_W_LO] + m]
    hi = W[L[_W_HI] : L[_W_HI] + m]
    if not boxes(lim, he, le, lo[:p], hi[:p]):  # (C.11)-(C.12)
        return False
    for j in range(p):  # (C.3)-(C.4)
        lo[p + j] = lim[DELTA_MIN] + (du_prev if j == 0 else 0.0)
        hi[p + j] = lim[DELTA_MAX] + (du_prev if j == 0 else 0.0)
    Ex = C[L[_EX] : L[_EX] + ms * nth].reshape(ms, nth)
    x_lo, x_hi = C[L[_XLO] : L[_XLO] + ms], C[L[_XHI] : L[_XHI] + ms]
    for i in range(ms):  # (loops: no temporaries on the hot path)
        s = 0.0
        for k in range(nth):
            s += Ex[i, k] * th[k]
        lo[2 * p + i] = x_lo[i] - s
        hi[2 * p + i] = x_hi[i] - s
    F2 = C[L[_F2] : L[_F2] + p * nth].reshape(p, nth)
    f = W[L[_W_F] : L[_W_F] + p]
    for i in range(p):  # (C.8)
        s = 0.0
        for k in range(nth):
            s += F2[i, k] * th[k]
        f[i] = rho * s
    return True


@njit()
def _factor(rho, C, L, W):  # type: ignore[no-untyped-def]
    """``J0`` for ``H = 2 (ρ Hq + R I)``, renewed only when ρ changes: 0 kept, 1 renewed,
    -1 not positive definite."""
    p = L[_P]
    if W[L[_W_RHO]] == rho:
        return 0
    Hq = C[L[_HQ] : L[_HQ] + p * p].reshape(p, p)
    H = W[L[_W_H] : L[_W_H] + p * p].reshape(p, p)
    for i in range(p):
        for k in range(p):
            H[i, k] = 2.0 * rho * Hq[i, k]
        H[i, i] += 2.0 * C[L[_RW]]
    if not factor_inverse(H, W[L[_W_J0] : L[_W_J0] + p * p].reshape(p, p)):
        W[L[_W_RHO]] = np.nan
        return -1
    W[L[_W_RHO]] = rho
    return 1


@njit()
def mpc_step(x, r, v, rhi, rlo, du_prev, rho, C, L, W, IW, solve):  # type: ignore[no-untyped-def]
    """One MPC step; returns ``(code, Δu, iterations)``, the plan is left in ``W``.

    ``v``, ``rhi``, ``rlo`` may be empty (absent). Code 0: Δu is the projected first move
    of the optimal plan. With ``solve`` False the kernel stops after forming the QP and
    returns ``PREPARED``: the linear term and the bounds (``[box, rate, state]``, in the
    rows' own units) are left in ``W`` for another solver. Anything else: take the
    reference path.
    """
    if not _form(x, r, v, rhi, rlo, du_prev, rho, C, L, W):
        return UNUSUAL, 0.0, 0
    if not solve:
        return PREPARED, 0.0, 0
    return _solve(du_prev, rho, C, L, W, IW)


@njit()
def _solve(du_prev, rho, C, L, W, IW):  # type: ignore[no-untyped-def]
    """Solve the QP :func:`_form` left in ``W``; ``(code, Δu, iterations)`` as ``mpc_step``."""
    factored = _factor(rho, C, L, W)
    if factored < 0:
        return NOT_PD, 0.0, 0
    p, m = L[_P], 2 * L[_P] + L[_MS]
    lo = W[L[_W_LO] : L[_W_LO] + m]
    hi = W[L[_W_HI] : L[_W_HI] + m]
    scale = C[L[_SCALE] : L[_SCALE] + m]
    for i in range(m):
        lo[i] *= scale[i]
        hi[i] *= scale[i]
    fo = L[_W_FAULT]
    if W[fo + 1] > 0.0:  # an injected fault (KernelData.inject), the QP formed and scaled
        W[fo + 1] -= 1.0
        return int(W[fo]), 0.0, 0
    z = W[L[_W_Z] : L[_W_Z] + p]
    # keep the last solve's basis while H is unchanged, rebuilt every _REFRESH steps
    # (bounds the round-off that Givens updates accumulate over many steps)
    reuse = factored == 0 and IW[p + m + 1] < _REFRESH
    IW[p + m + 1] = IW[p + m + 1] + 1 if reuse else 0
    code, it, q = gi_solve(
        W[L[_W_J0] : L[_W_J0] + p * p].reshape(p, p),
        W[L[_W_F] : L[_W_F] + p],
        C[L[_M] : L[_M] + m * p].reshape(m, p),
        lo,
        hi,
        z,
        W[L[_W_GI] : L[_W_GI] + 2 * p * p + 4 * p + 1 + m],
        IW,
        L[_MAXIT],
        IW[p + m],
        reuse,
    )
    IW[p + m] = q  # the next step starts from this active set
    if code != GI_OPTIMAL:
        return code, 0.0, it
    for j in range(p):
        if not math.isfinite(z[j]):
            return GI_LIMIT, 0.0, it
    # the applied move, exactly inside the limits (the box is never empty here)
    lim = W[L[_W_LIM] : L[_W_LIM] + _N_LIM]
    he, le = W[L[_W_HE]], W[L[_W_LE]]
    lb0, ub0 = box_bounds(lim, he, le)
    if first_move_garbage(z[0], du_prev, lb0, ub0, lim):
        return GI_LIMIT, 0.0, it
    return 0, project(z[0], du_prev, lim, he, le), it


@njit()
def guard_offsets(n_x, horizon):  # type: ignore[no-untyped-def]
    """The layout of the guard's work array ``G``: ``[flag, y_lo (n_x), y_hi (n_x), r_sat
    (p+1), r_hi_sat (p), r_lo_sat (p), target]``; returns the offsets of ``r_sat``,
    ``r_hi_sat``, ``r_lo_sat``, the MPC's move ``target``, and the size of ``G``."""
    o = 1 + 2 * n_x
    return o, o + horizon + 1, o + 2 * horizon + 1, o + 3 * horizon + 1, o + 3 * horizon + 2


def guard_work(n_x: int, horizon: int, limits: tuple[FloatArray, FloatArray] | None) -> FloatArray:
    """Work array of :func:`guard_step` (layout :func:`guard_offsets`)."""
    G = np.zeros(guard_layout(n_x, horizon)[4])
    if limits is not None:
        G[0] = 1.0
        G[1 : 1 + n_x] = np.broadcast_to(np.asarray(limits[0], dtype=float), (n_x,))
        G[1 + n_x : 1 + 2 * n_x] = np.broadcast_to(np.asarray(limits[1], dtype=float), (n_x,))
    return G


def guard_layout(n_x: int, horizon: int) -> tuple[int, int, int, int, int]:
    """:func:`guard_offsets` run by Python (the same definition), for callers that keep it."""
    return tuple(int(o) for o in guard_offsets.py_func(n_x, horizon))  # type: ignore[return-value]


def saturated_preview(G: FloatArray, layout: tuple[int, ...]) -> FloatArray:
    """A copy of the saturated reference preview :func:`guard_step` left in ``G``
    (``layout``: :func:`guard_layout`)."""
    return G[layout[0] : layout[1]].copy()


def guard_target(G: FloatArray, layout: tuple[int, ...]) -> float:
    """The MPC's move (before the envelope) :func:`guard_step` left in ``G``."""
    return float(G[layout[3]])


@njit()
def _saturate(a, out, lo, hi):  # type: ignore[no-untyped-def]
    """``out = clip(a, lo, hi)``; False if ``a`` has a non-finite entry."""
    for i in range(a.size):
        if not math.isfinite(a[i]):
            return False
        out[i] = min(max(a[i], lo), hi)
    return True


@njit()
def guard_step(y, y_last, has_last, r, v, rhi, rlo, du_prev, rho, C, L, W, IW, G):  # type: ignore[no-untyped-def]
    """The ordinary step of :class:`~prolong.control.guard.GuardedController` in one call.

    Handles only a plausible measurement that differs from the last one (``y_last``, if
    ``has_last``), a finite reference and an MPC step the kernel solves; returns
    ``(code, Δu, u, clipped, iterations)`` with the envelope applied. ``GUARD_PATH``: the
    guard's own checks turned the step away; any other code: the MPC kernel was tried
    and could not answer (the guard's own path then goes straight to the reference
    MPC). Nothing here changes the guard's state.
    """
    p = L[_P]
    n = L[_NX]
    if y.size != n or r.size != p + 1:
        return GUARD_PATH, 0.0, 0.0, False, 0
    has_lim = G[0] == 1.0
    same = has_last and y_last.size == n
    for i in range(n):
        if not math.isfinite(y[i]):
            return GUARD_PATH, 0.0, 0.0, False, 0
        if has_lim and (y[i] < G[1 + i] or y[i] > G[1 + n + i]):
            return GUARD_PATH, 0.0, 0.0, False, 0
        if same and y[i] != y_last[i]:
            same = False
    if same:  # counting toward a frozen sensor is the guard's business
        return GUARD_PATH, 0.0, 0.0, False, 0
    lim = W[L[_W_LIM] : L[_W_LIM] + _N_LIM]
    u_min, u_max = lim[U_MIN], lim[U_MAX]
    o_r, o_hi, o_lo, o_t, _ = guard_offsets(n, p)
    rs = G[o_r : o_r + p + 1]
    rhs = G[o_hi : o_hi + (p if rhi.size else 0)]
    rls = G[o_lo : o_lo + (p if rlo.size else 0)]
    if rhi.size not in (0, p) or rlo.size not in (0, p):
        return GUARD_PATH, 0.0, 0.0, False, 0
    if not (_saturate(r, rs, u_min, u_max) and _saturate(rhi, rhs, u_min, u_max)):
        return GUARD_PATH, 0.0, 0.0, False, 0
    if not _saturate(rlo, rls, u_min, u_max):
        return GUARD_PATH, 0.0, 0.0, False, 0
    if not _form(y, rs, v, rhs, rls, du_prev, rho, C, L, W):
        return UNUSUAL, 0.0, 0.0, False, 0
    code, target, it = _solve(du_prev, rho, C, L, W, IW)
    if code != 0:
        return code, 0.0, 0.0, False, it
    G[o_t] = target
    du = envelope(target, du_prev, lim)
    u = min(max(rs[0] + du, u_min), u_max)
    clipped = not (u_min <= r[0] <= u_max) or rs[0] + du != u
    return 0, du, u, clipped, it


@njit()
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
        out[s, 4] = G[s, guard_offsets(L[_NX], L[_P])[3]]
