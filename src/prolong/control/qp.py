"""Dense QP for the MPC: daqp, set up once, updated and solved every step.

Problem: ``min 0.5 z' H z + f' z`` s.t. ``lb <= z <= ub`` and ``A_lb <= A z <= A_ub``.
daqp is a dual active-set solver, the modern form of the Dantzig-Wolfe active-set
method of §6.3.2.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import daqp
import numpy as np

from prolong._validation import FloatArray

__all__ = ["DaqpSolver", "QPSolution", "QPStatus"]


class QPStatus(StrEnum):
    """Outcome of one QP solve.

    Attributes
    ----------
    OPTIMAL : str
        ``"optimal"``: solved, every constraint holds.
    SOFT_OPTIMAL : str
        ``"soft_optimal"``: optimal, with some soft rows violated.
    INFEASIBLE : str
        ``"infeasible"``: the hard constraints cannot all hold.
    FAILED : str
        ``"failed"``: iteration limit, cycling, non-finite data, ...

    Examples
    --------
    >>> QPStatus("soft_optimal") is QPStatus.SOFT_OPTIMAL
    True
    """

    OPTIMAL = "optimal"
    SOFT_OPTIMAL = "soft_optimal"  # optimal, with some soft rows violated
    INFEASIBLE = "infeasible"
    FAILED = "failed"  # iteration limit, cycling, non-finite data, ...


@dataclass(frozen=True)
class QPSolution:
    """Result of one solve; ``z`` is meaningful only when ``status`` is (SOFT_)OPTIMAL.

    Attributes
    ----------
    z : ndarray, shape (n,)
        The minimizer (zeros when the solve did not succeed).
    status : QPStatus
        Outcome of the solve.
    iterations : int
        Active-set iterations.
    exitflag : int
        daqp's exit flag (1 optimal, 2 soft optimal, negative on failure; -100 for
        non-finite data, -101 for a plan that breaks a hard row).

    Examples
    --------
    >>> solver = DaqpSolver(np.eye(2), np.zeros((0, 2)))
    >>> sol = solver.solve(np.array([-1.0, 2.0]), -0.5 * np.ones(2), 0.5 * np.ones(2),
    ...                    np.zeros(0), np.zeros(0))
    >>> sol.z, sol.status, sol.exitflag
    (array([ 0.5, -0.5]), <QPStatus.OPTIMAL: 'optimal'>, 1)
    """

    z: FloatArray
    status: QPStatus
    iterations: int
    exitflag: int


_INFEASIBLE_FLAGS = (-1,)


def _c(a: FloatArray) -> FloatArray:
    return np.ascontiguousarray(a, dtype=np.float64)


class DaqpSolver:
    """A daqp workspace for a QP whose constraint matrix never changes.

    Parameters
    ----------
    H : ndarray, shape (n, n)
        Positive-definite Hessian (may be replaced with :meth:`set_hessian`).
    A : ndarray, shape (m, n)
        General constraint rows (the rate and state constraints); ``m`` may be 0.
    soft : ndarray of bool, shape (m,), optional
        Rows that may be violated, at a high cost, when they cannot all hold (daqp's
        soft constraints); the bounds on ``z`` and the other rows are always hard.
    primal_tol : float, optional
        daqp's ``primal_tol`` (how far a row may be broken and still count as held);
        default daqp's (1e-6).

    Examples
    --------
    ``min 0.5 |z|^2 + z_0 - z_1`` on the box ``[-1, 1]^2``, with the row ``z_0 + z_1 <= 0``:

    >>> solver = DaqpSolver(np.eye(2), np.array([[1.0, 1.0]]))
    >>> sol = solver.solve(np.array([1.0, -1.0]), -np.ones(2), np.ones(2),
    ...                    np.array([-np.inf]), np.array([0.0]))
    >>> sol.z.round(6), sol.status
    (array([-1.,  1.]), <QPStatus.OPTIMAL: 'optimal'>)
    """

    def __init__(
        self,
        H: FloatArray,
        A: FloatArray,
        soft: np.ndarray | None = None,
        *,
        primal_tol: float | None = None,
    ) -> None:
        self._primal_tol = primal_tol
        self._n = H.shape[0]
        self._m = A.shape[0]
        self._H = _c(H)
        self._A = _c(A) if self._m else np.zeros((0, self._n))
        sense = np.zeros(self._n + self._m, dtype=np.int32)
        if soft is not None:
            sense[self._n :][np.asarray(soft, dtype=bool)] = 8
        self._sense = sense
        self._model = daqp.Model()
        self._ready = False
        self._bupper = np.zeros(self._n + self._m)
        self._blower = np.zeros(self._n + self._m)

    def __getstate__(self) -> dict[str, object]:
        """The workspace pickles without daqp's model (a C object): the copy starts cold."""
        state = dict(self.__dict__)
        state["_model"], state["_ready"] = None, False
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._model = daqp.Model()

    def set_hessian(self, H: FloatArray) -> None:
        """Replace the Hessian (e.g. when the supervisor changes ρ)."""
        self._H = _c(H)
        if self._ready:
            self._model.update(H=self._H)

    def solve(
        self, f: FloatArray, lb: FloatArray, ub: FloatArray, A_lb: FloatArray, A_ub: FloatArray
    ) -> QPSolution:
        """Solve with new linear term and bounds."""
        n = self._n
        bu, bl = self._bupper, self._blower
        bu[:n] = ub
        bu[n:] = A_ub
        bl[:n] = lb
        bl[n:] = A_lb
        return self.solve_packed(f, bl, bu)

    def solve_packed(self, f: FloatArray, bl: FloatArray, bu: FloatArray) -> QPSolution:
        """Solve with the bounds already stacked as ``[z bounds; row bounds]`` (the hot path)."""
        n = self._n
        fc = np.ascontiguousarray(f, dtype=np.float64)
        if not np.isfinite(fc).all():
            return QPSolution(np.zeros(n), QPStatus.FAILED, 0, -100)
        if not (bl <= bu).all():  # NaN bounds fail this comparison too
            if np.isnan(bl).any() or np.isnan(bu).any():
                return QPSolution(np.zeros(n), QPStatus.FAILED, 0, -100)
            return QPSolution(np.zeros(n), QPStatus.INFEASIBLE, 0, -1)
        sol = self._solve_once(fc, bl, bu)
        if sol.status is QPStatus.OPTIMAL and not self._holds(sol.z, bl, bu):
            # daqp's kept working set can go bad after an ill-conditioned problem (a huge ρ)
            # and then answer "optimal" with a plan that breaks a row: start it afresh
            self._reset()
            sol = self._solve_once(fc, bl, bu)
            if sol.status is QPStatus.OPTIMAL and not self._holds(sol.z, bl, bu):
                self._reset()
                return QPSolution(np.zeros(n), QPStatus.FAILED, sol.iterations, -101)
        if sol.status in (QPStatus.FAILED, QPStatus.INFEASIBLE):
            self._reset()  # whatever it kept, the next solve starts cold
        return sol

    def _reset(self) -> None:
        self._model = daqp.Model()
        self._ready = False

    def _holds(self, z: FloatArray, bl: FloatArray, bu: FloatArray) -> bool:
        """Whether ``z`` keeps its bounds and the hard rows within the solver's tolerance."""
        n = self._n
        tol = 1e-6 * (
            1.0
            + np.abs(np.concatenate([bl, bu])[np.isfinite(np.concatenate([bl, bu]))]).max(
                initial=0.0
            )
        )
        if not (np.all(z >= bl[:n] - tol) and np.all(z <= bu[:n] + tol)):
            return False
        if self._m:
            hard = self._sense[n:] != 8
            rows = self._A @ z
            ok = (rows >= bl[n:] - tol) & (rows <= bu[n:] + tol)
            return bool(np.all(ok[hard]))
        return True

    def _solve_once(self, fc: FloatArray, bl: FloatArray, bu: FloatArray) -> QPSolution:
        n = self._n
        if not self._ready:
            flag, _ = self._model.setup(self._H, fc, self._A, bu, bl, self._sense)
            if flag < 0:
                return QPSolution(np.zeros(n), QPStatus.FAILED, 0, int(flag))
            if self._primal_tol is not None:
                self._model.settings = dict(self._model.settings, primal_tol=self._primal_tol)
            self._ready = True
        else:
            flag = self._model.update(f=fc, bupper=bu, blower=bl)
            if flag < 0:
                return QPSolution(np.zeros(n), QPStatus.FAILED, 0, int(flag))
        z, _, exitflag, info = self._model.solve()
        iters = int(info.get("iterations", 0))
        if exitflag > 0:
            status = QPStatus.OPTIMAL if exitflag == 1 else QPStatus.SOFT_OPTIMAL
            return QPSolution(np.asarray(z, dtype=float), status, iters, int(exitflag))
        status = QPStatus.INFEASIBLE if exitflag in _INFEASIBLE_FLAGS else QPStatus.FAILED
        return QPSolution(np.zeros(n), status, iters, int(exitflag))
