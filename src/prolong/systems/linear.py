"""The linear reference model of the plant, Eq. (5.2).

.. math::

    \\dot x_m = A_m x_m + B_{m,r} r + B_{m,v} v, \\qquad
    y_m = C_m x_m + D_{m,v} v

The *plant* here is the physical process together with its production
controller (already a closed loop); ``r`` is the set-point the MPC may adjust and
``v`` a measured disturbance.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray, as_matrix, check_names
from prolong.errors import ConfigError, NumericalError, ShapeError

__all__ = ["LinearPlant", "PlantStack", "Stackable"]


def _columns(name: str, value: ArrayLike, n_rows: int) -> FloatArray:
    """An input matrix with ``n_rows`` rows; a 1-D array of that length is one column."""
    arr = np.asarray(value, dtype=float)
    if arr.size == 0:
        arr = np.zeros((n_rows, 0))
    elif arr.ndim == 1 and arr.shape[0] == n_rows:
        arr = arr[:, None]
    out = as_matrix(name, arr)
    if out.shape[0] != n_rows:
        raise ShapeError(f"{name} has shape {out.shape}; expected ({n_rows}, k)")
    return out


def _default_names(prefix: str, n: int) -> tuple[str, ...]:
    return tuple(f"{prefix}{i}" for i in range(n))


@dataclass(frozen=True, kw_only=True, eq=False)
class LinearPlant:
    """Continuous-time linear plant of Eq. (5.2) with named signals.

    Parameters
    ----------
    A : array_like, shape (n_x, n_x)
        State matrix :math:`A_m`.
    B_r : array_like, shape (n_x, n_r)
        Reference (set-point) input matrix :math:`B_{m,r}`.
    B_v : array_like, shape (n_x, n_v)
        Measured-disturbance input matrix :math:`B_{m,v}`; ``n_v`` may be 0.
    C : array_like, shape (n_y, n_x)
        Output matrix :math:`C_m`.
    D_v : array_like, shape (n_y, n_v)
        Disturbance feed-through :math:`D_{m,v}`.
    state_names, reference_names, disturbance_names, output_names : sequence of str
        Names of the signals; defaults ``x0, x1, ...``, ``r0, ...``, ``v0, ...``, ``y0, ...``.

    Raises
    ------
    ShapeError
        If a matrix has the wrong shape; the message names the matrix and both shapes.

    Examples
    --------
    The first-order lag ``x' = -x + r``, ``y = x``:

    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> plant.n_x, plant.n_r, plant.n_v, plant.state_names
    (1, 1, 0, ('x0',))
    >>> plant.steady_state([2.0])
    array([2.])
    """

    A: FloatArray
    B_r: FloatArray
    B_v: FloatArray
    C: FloatArray
    D_v: FloatArray
    state_names: tuple[str, ...] = field(default=())
    reference_names: tuple[str, ...] = field(default=())
    disturbance_names: tuple[str, ...] = field(default=())
    output_names: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        A = as_matrix("A", self.A)
        n_x = A.shape[0]
        if A.shape != (n_x, n_x):
            raise ShapeError(f"A has shape {A.shape}; expected a square matrix ({n_x}, {n_x})")
        B_r = _columns("B_r", self.B_r, n_x)
        B_v = _columns("B_v", self.B_v, n_x)
        C = as_matrix("C", np.atleast_2d(np.asarray(self.C, dtype=float)))
        if C.shape[1] != n_x:
            raise ShapeError(f"C has shape {C.shape}; expected (n_y, {n_x})")
        n_y, n_v = C.shape[0], B_v.shape[1]
        D_in = np.asarray(self.D_v, dtype=float)
        if D_in.size == 0 or (D_in.ndim == 0 and float(D_in) == 0.0):
            D_in = np.zeros((n_y, n_v))
        D_v = as_matrix("D_v", np.atleast_2d(D_in))
        if D_v.shape != (n_y, n_v):
            raise ShapeError(f"D_v has shape {D_v.shape}; expected ({n_y}, {n_v})")
        if B_r.shape[1] == 0:
            raise ShapeError("B_r has no columns; the plant needs at least one reference input")
        names = {
            "state_names": (self.state_names or _default_names("x", n_x), n_x),
            "reference_names": (
                self.reference_names or _default_names("r", B_r.shape[1]),
                B_r.shape[1],
            ),
            "disturbance_names": (self.disturbance_names or _default_names("v", n_v), n_v),
            "output_names": (self.output_names or _default_names("y", n_y), n_y),
        }
        for attr, value in (("A", A), ("B_r", B_r), ("B_v", B_v), ("C", C), ("D_v", D_v)):
            object.__setattr__(self, attr, value)
        for attr, (given, count) in names.items():
            object.__setattr__(self, attr, check_names(attr, given, count))

    # ------------------------------------------------------------------ sizes
    @property
    def n_x(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def n_r(self) -> int:
        """Number of reference (set-point) inputs."""
        return int(self.B_r.shape[1])

    @property
    def n_v(self) -> int:
        """Number of measured disturbances."""
        return int(self.B_v.shape[1])

    @property
    def n_y(self) -> int:
        """Number of outputs."""
        return int(self.C.shape[0])

    # ------------------------------------------------------------ conversion
    @classmethod
    def from_statespace(
        cls,
        sys: Any,
        *,
        reference_inputs: Sequence[int],
        disturbance_inputs: Sequence[int] = (),
        state_names: Sequence[str] = (),
        output_names: Sequence[str] = (),
    ) -> LinearPlant:
        """Build a plant from a continuous-time ``control.StateSpace``.

        Parameters
        ----------
        sys : control.StateSpace
            Continuous-time system whose inputs are split into references and disturbances.
        reference_inputs, disturbance_inputs : sequence of int
            Indices of the inputs of ``sys`` that are set-points and measured disturbances.
            Together they must name every input exactly once.

        Raises
        ------
        ConfigError
            If the system is discrete-time, has a non-zero feed-through from a reference,
            or the partition of its inputs is not a partition.
        """
        import control  # python-control loads scipy.signal and matplotlib: only when used

        if not isinstance(sys, control.StateSpace):
            raise ConfigError(f"expected a control.StateSpace; got {type(sys).__name__}")
        if sys.dt not in (0, None):
            raise ConfigError(f"expected a continuous-time system; got dt={sys.dt}")
        ref, dist = [int(i) for i in reference_inputs], [int(i) for i in disturbance_inputs]
        if sorted(ref + dist) != list(range(sys.ninputs)):
            raise ConfigError(
                f"reference_inputs {ref} and disturbance_inputs {dist} must partition the "
                f"{sys.ninputs} inputs of the system"
            )
        B, D = np.asarray(sys.B), np.asarray(sys.D)
        if np.any(D[:, ref] != 0):
            raise ConfigError("Eq. (5.2) has no feed-through from the reference: D[:, ref] != 0")
        in_names = list(sys.input_labels)
        return cls(
            A=np.asarray(sys.A),
            B_r=B[:, ref],
            B_v=B[:, dist] if dist else np.zeros((sys.nstates, 0)),
            C=np.asarray(sys.C),
            D_v=D[:, dist] if dist else np.zeros((sys.noutputs, 0)),
            state_names=tuple(state_names) or tuple(sys.state_labels),
            reference_names=tuple(in_names[i] for i in ref),
            disturbance_names=tuple(in_names[i] for i in dist),
            output_names=tuple(output_names) or tuple(sys.output_labels),
        )

    def to_statespace(self) -> Any:
        """Return the plant as a ``control.StateSpace`` with inputs ``[r, v]``."""
        import control

        return control.ss(
            self.A,
            np.hstack([self.B_r, self.B_v]),
            self.C,
            np.hstack([np.zeros((self.n_y, self.n_r)), self.D_v]),
            states=list(self.state_names),
            inputs=list(self.reference_names + self.disturbance_names),
            outputs=list(self.output_names),
        )

    # ------------------------------------------------------------- analysis
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of :math:`A_m`, sorted by real part (most negative first)."""
        lam = np.linalg.eigvals(self.A)
        return lam[np.lexsort((lam.imag, lam.real))]

    def is_stable(self) -> bool:
        """True when every eigenvalue of :math:`A_m` lies in the open left half plane."""
        return bool(np.all(self.eigenvalues().real < 0))

    def steady_state(self, r: ArrayLike, v: ArrayLike | None = None) -> FloatArray:
        """Equilibrium state for constant inputs, Eq. (7.5) and (7.18).

        :math:`\\bar x_m = -A_m^{-1} [B_{m,r} \\; B_{m,v}] [r; v]`.

        Raises
        ------
        NumericalError
            If :math:`A_m` is singular (no unique equilibrium).
        """
        r_arr = np.atleast_1d(np.asarray(r, dtype=float))
        v_arr = np.zeros(self.n_v) if v is None else np.atleast_1d(np.asarray(v, dtype=float))
        if r_arr.shape != (self.n_r,):
            raise ShapeError(f"r has shape {r_arr.shape}; expected ({self.n_r},)")
        if v_arr.shape != (self.n_v,):
            raise ShapeError(f"v has shape {v_arr.shape}; expected ({self.n_v},)")
        rhs = self.B_r @ r_arr + self.B_v @ v_arr
        try:
            return np.asarray(-np.linalg.solve(self.A, rhs), dtype=float)
        except np.linalg.LinAlgError as exc:
            raise NumericalError("A is singular: the plant has no unique steady state") from exc

    def steady_state_gains(self) -> tuple[FloatArray, FloatArray]:
        """Steady state per unit reference and per unit disturbance (7.18).

        Returns arrays of shape (n_x, n_r) and (n_x, n_v).
        """
        try:
            G = np.asarray(-np.linalg.solve(self.A, np.hstack([self.B_r, self.B_v])), dtype=float)
        except np.linalg.LinAlgError as exc:
            raise NumericalError("A is singular: the plant has no unique steady state") from exc
        return G[:, : self.n_r], G[:, self.n_r :]

    def reaches(self, state: int) -> bool:
        """Whether the set-point moves state ``state`` at all (Definition 4.1 for a fault's
        driver): some Markov parameter ``e_j' A^k B_r`` (k < n) is non-zero. Exact zeros
        are structural; a merely weak reach is a matter of gain, not of this test."""
        row = np.eye(self.n_x)[state]
        for _ in range(self.n_x):
            if float(row @ self.B_r[:, 0]) != 0.0:
                return True
            row = row @ self.A
        return False

    def observes(self, state: int, measured: Sequence[int]) -> bool:
        """Whether state ``state`` can be reconstructed from the states ``measured`` (with
        the inputs known): its row ``e_j'`` lies in the row space of the observability
        matrix of ``(A, C_m)``, ``C_m`` the rows of the identity at ``measured``
        (Definition B.2 for one state; Definition 4.2 for a fault's driver).

        Exact: a state no measured state's derivative depends on, directly or through
        others (no path in the graph of ``A``), is not observable whatever the numbers;
        otherwise the rank test runs on the balanced, time-scaled realization that
        :meth:`is_observable` uses, with the residual of ``e_j'``'s projection onto the
        row space judged at ``1e-8``.
        """
        return bool(self._observed(measured)[self._index(state, "state")])

    def hidden_states(self, measured: Sequence[int]) -> tuple[str, ...]:
        """The names of the states that cannot be reconstructed from ``measured`` (see
        :meth:`observes`; one rank test for all of them)."""
        seen = self._observed(measured)
        return tuple(n for n, ok in zip(self.state_names, seen, strict=True) if not ok)

    def _index(self, v: Any, what: str) -> int:
        if isinstance(v, bool) or not isinstance(v, int | np.integer):
            raise ConfigError(f"{what} must be a state index (an integer); got {v!r:.40}")
        if not 0 <= int(v) < self.n_x:
            raise ConfigError(f"{what} = {int(v)}: the plant's states are 0..{self.n_x - 1}")
        return int(v)

    def _observed(self, measured: Sequence[int]) -> np.ndarray:
        """Per state, whether it is observable from ``measured`` (:meth:`observes`)."""
        if isinstance(measured, str | bytes):
            raise ConfigError(f"measured must be a sequence of state indices; got {measured!r}")
        rows = sorted({self._index(i, "a measured state") for i in measured})
        out = np.zeros(self.n_x, dtype=bool)
        if not rows:
            return out
        # structural: the states whose value reaches a measured state's derivative
        seen, frontier = set(rows), list(rows)
        while frontier:
            i = frontier.pop()
            for j in np.flatnonzero(self.A[i] != 0.0):
                if int(j) not in seen:
                    seen.add(int(j))
                    frontier.append(int(j))
        C = np.eye(self.n_x)[rows]
        A, _, Cb = _balanced(self.A, self.B_r, C)
        import control

        obs = np.asarray(control.obsv(A, Cb), dtype=float)
        _, sv, Vt = np.linalg.svd(obs)
        basis = Vt[sv > max(obs.shape) * np.finfo(float).eps * sv[0]]
        # balancing scales coordinates: e_j keeps its direction
        residual = np.linalg.norm(np.eye(self.n_x) - basis.T @ basis, axis=0)
        out[:] = residual < 1e-8
        out[sorted(set(range(self.n_x)) - seen)] = False
        out[rows] = True
        return out

    def is_controllable(self) -> bool:
        """Kalman rank test of Definition B.1 for the pair :math:`(A_m, B_{m,r})`.

        The Kalman matrix of a stiff plant (the EMA spans eigenvalues from -72 to
        -2.3e5 rad/s) is too badly scaled for a plain rank test, which reports rank 2 of
        5. Controllability is invariant under a change of state coordinates and of time
        scale, so the test runs on the diagonally balanced realization with time scaled
        by the spectral radius; python-control builds the Kalman matrix.
        """
        A, B = _balanced(self.A, self.B_r, self.C)[:2]
        import control

        return _full_rank(control.ctrb(A, B), self.n_x)

    def is_observable(self) -> bool:
        """Kalman rank test of Definition B.2 for the pair :math:`(A_m, C_m)`.

        See :meth:`is_controllable` for the balancing that makes the test reliable.
        """
        A, _, C = _balanced(self.A, self.B_r, self.C)
        import control

        return _full_rank(control.obsv(A, C), self.n_x)


def _balanced(A: FloatArray, B: FloatArray, C: FloatArray) -> tuple[FloatArray, ...]:
    """Similarity-balanced, time-scaled realization (same rank properties as (A, B, C))."""
    import scipy.linalg

    _, (scale, _perm) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    Ab = (A * scale[None, :]) / scale[:, None]
    Bb = B / scale[:, None]
    Cb = C * scale[None, :]
    rho = float(np.max(np.abs(np.linalg.eigvals(Ab)))) or 1.0
    return Ab / rho, Bb / rho, Cb


def _full_rank(M: np.ndarray, n: int) -> bool:
    s = np.linalg.svd(np.asarray(M, dtype=float), compute_uv=False)
    if s.size == 0 or s[0] == 0:
        return False
    tol = max(M.shape) * np.finfo(float).eps * s[0]
    return int(np.sum(s > tol)) >= n


@dataclass(frozen=True, eq=False)
class PlantStack:
    """S plants with the same signals as stacked matrices, for the batched closed loop.

    Attributes
    ----------
    A : ndarray, shape (S, n, n)
    B_r : ndarray, shape (S, n, 1)
    B_v : ndarray, shape (S, n, n_v)
    names : tuple of str
        The states' names, shared by every plant.
    """

    A: FloatArray
    B_r: FloatArray
    B_v: FloatArray
    names: tuple[str, ...]

    @classmethod
    def of(cls, batch: PlantStack | Stackable | Sequence[LinearPlant]) -> PlantStack:
        """The stack of ``batch``: itself, ``batch.stack()``, or the plants stacked.

        Raises
        ------
        ConfigError
            No plant, plants whose states or disturbances differ, or more than one
            set-point.
        """
        if isinstance(batch, PlantStack):
            return batch
        if isinstance(batch, Stackable):
            return batch.stack()
        plants = list(batch)
        if not plants:
            raise ConfigError("run_batch needs at least one plant")
        names = plants[0].state_names
        if any(p.state_names != names or p.n_v != plants[0].n_v for p in plants):
            raise ConfigError("every plant of a batch must have the same states and disturbances")
        if any(p.n_r != 1 for p in plants):
            raise ConfigError("a batch's plants take one set-point each")
        return cls(
            np.stack([p.A for p in plants]),
            np.stack([p.B_r for p in plants]),
            np.stack([p.B_v for p in plants]),
            names,
        )

    def steady_states(self, r: float, v: FloatArray) -> FloatArray:
        """The equilibrium (7.18) of every plant for constant ``r`` and ``v``: (S, n)."""
        rhs = self.B_r[..., 0] * r + self.B_v @ v
        try:
            return np.asarray(-np.linalg.solve(self.A, rhs[..., None])[..., 0])
        except np.linalg.LinAlgError:
            raise ConfigError(
                "a plant of the batch has no unique steady state (A singular)"
            ) from None


@runtime_checkable
class Stackable(Protocol):
    """A batch of plants that gives its own stacked matrices (parameter sets of a plant)."""

    def stack(self) -> PlantStack:
        """The batch as a :class:`PlantStack`."""
        ...
