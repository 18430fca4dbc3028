"""State observers for the MPC, Eq. (5.12).

* :class:`MeasuredState`: every state is measured (``C_m = I``, as §7.5 assumes);
  the estimate is the measurement.
* :class:`LuenbergerObserver`: the sampled form of (5.12),
  ``x̂[k+1] = A_d x̂[k] + B_0 w[k] + B_1 w[k+1] + L (y[k] - C x̂[k] - D_v v[k])``,
  with ``L`` placed by python-control so that ``A_d - L C`` has the eigenvalues
  ``exp(s_i Ts)`` of chosen continuous poles ``s_i`` (Hurwitz ``s_i``: the sampled
  counterpart of ``A_m - L C_m`` Hurwitz).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.errors import ConfigError, ShapeError
from prolong.systems.discretize import DiscreteLinearPlant

__all__ = ["LuenbergerObserver", "MeasuredState", "default_observer_poles", "observer_gain"]


def observer_gain(model: DiscreteLinearPlant, poles_s: ArrayLike) -> FloatArray:
    """Gain ``L`` placing ``eig(A_d - L C)`` at ``exp(poles_s * Ts)``.

    Modes that die out within one sample (for the EMA the current loop at -2.3e5 rad/s
    and the motor mode at -843 rad/s, with ``Ts`` = 20 ms) are nearly invisible from a
    position sensor; asking to slow them down needs enormous gains and fails
    numerically. Keep such poles fast and move the slow ones.

    Parameters
    ----------
    model : DiscreteLinearPlant
        The MPC's sampled model.
    poles_s : array_like, shape (n_x,)
        Continuous-time observer poles [rad/s], in the open left half plane.

    Returns
    -------
    ndarray, shape (n_x, n_y)
        The observer gain ``L``.

    Raises
    ------
    ConfigError
        If a pole is not in the open left half plane or their number is not ``n_x``, or
        the poles cannot be placed from the outputs.

    Examples
    --------
    >>> from prolong.systems import LinearPlant, discretize
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> model = discretize(plant, 0.1)
    >>> L = observer_gain(model, [-5.0])
    >>> round(float((model.Ad - L @ model.C)[0, 0]), 6), round(float(np.exp(-0.5)), 6)
    (0.606531, 0.606531)
    """
    s = np.atleast_1d(np.asarray(poles_s, dtype=complex))
    n = model.plant.n_x
    if s.shape != (n,):
        raise ConfigError(f"need {n} observer poles; got {s.size}")
    if np.any(s.real >= 0):
        raise ConfigError(f"observer poles must be in the open left half plane; got {s}")
    z = np.exp(s * model.Ts)
    # place in diagonally balanced coordinates x = T ξ (the EMA's states span 7 decades)
    _, (scale, _) = scipy.linalg.matrix_balance(model.Ad, permute=False, separate=True)
    Ad_s = model.Ad * scale[None, :] / scale[:, None]
    C_s = model.C * scale[None, :]
    import warnings

    with warnings.catch_warnings():  # python-control warns when its robust placement does
        warnings.simplefilter("ignore")  # not converge; whether the poles are placed is
        try:  # checked below
            L_s = control.place(Ad_s.T, C_s.T, z).T
        except ValueError as exc:
            raise ConfigError(f"the observer's poles cannot be placed: {exc}") from None
    L = np.ascontiguousarray(np.real_if_close(scale[:, None] * L_s), dtype=float)
    got = np.sort_complex(np.linalg.eigvals(model.Ad - L @ model.C))
    if not np.allclose(got, np.sort_complex(z), rtol=1e-6, atol=1e-6):
        raise ConfigError(
            "the observer's poles cannot be placed from these outputs (asked "
            f"{np.round(np.sort_complex(z), 6)}, got {np.round(got, 6)}); move fewer poles "
            "or less far"
        )
    return L


def default_observer_poles(model: DiscreteLinearPlant, speedup: float = 3.0) -> np.ndarray:
    """Observer poles from the model's own: each mode that lives longer than three samples
    (``|Re s| Ts < 3``) made ``speedup`` times faster in its real part, the faster ones
    kept (they die within a sample; see :func:`observer_gain`).

    Parameters
    ----------
    model : DiscreteLinearPlant
        The MPC's sampled model.
    speedup : float
        Factor by which the slow modes' real parts are made faster.

    Returns
    -------
    ndarray of complex, shape (n_x,)
        Continuous-time observer poles [rad/s].

    Examples
    --------
    >>> from prolong.systems import LinearPlant, discretize
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> default_observer_poles(discretize(plant, 0.1))
    array([-3.+0.j])
    """
    s = np.linalg.eigvals(model.plant.A)
    slow = np.abs(s.real) * model.Ts < 3.0
    return np.where(slow, speedup * s.real + 1j * s.imag, s)


@dataclass
class MeasuredState:
    """Every state is measured: ``x̂ = y`` (requires ``C = I``).

    It has no attributes: the estimate is the measurement, nothing is propagated.

    Examples
    --------
    >>> MeasuredState().estimate([1.0, 2.0])
    array([1., 2.])
    """

    def estimate(self, y: ArrayLike) -> FloatArray:
        """The current state estimate given the measurement."""
        return np.asarray(y, dtype=float)

    def advance(self, y: ArrayLike | None, w_now: ArrayLike, w_next: ArrayLike) -> None:
        """Nothing to propagate."""


@dataclass
class LuenbergerObserver:
    """Sampled Luenberger observer (5.12) on the MPC's own model.

    ``w`` is the model's input vector ``[u, v]`` (set-point and disturbance).

    Attributes
    ----------
    model : DiscreteLinearPlant
        The MPC's sampled model.
    L : ndarray, shape (n_x, n_y)
        Observer gain (:func:`observer_gain`).
    x_hat : ndarray, shape (n_x,)
        The current estimate, in the plant's state units (zero when not given).

    Raises
    ------
    ShapeError
        If ``L`` does not have shape ``(n_x, n_y)``.

    Examples
    --------
    >>> from prolong.systems import LinearPlant, discretize
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> model = discretize(plant, 0.1)
    >>> obs = LuenbergerObserver(model, observer_gain(model, [-5.0]))
    >>> obs.advance([1.0], [0.0], [0.0])
    >>> obs.estimate(None).round(6)
    array([0.298307])
    """

    model: DiscreteLinearPlant
    L: FloatArray
    x_hat: FloatArray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        n, ny = self.model.plant.n_x, self.model.plant.n_y
        if self.L.shape != (n, ny):
            raise ShapeError(f"L has shape {self.L.shape}; expected ({n}, {ny})")
        if self.x_hat.size == 0:
            self.x_hat = np.zeros(n)
        self._B0 = np.hstack([self.model.Br0, self.model.Bv0])
        self._B1 = np.hstack([self.model.Br1, self.model.Bv1])

    def estimate(self, y: ArrayLike | None) -> FloatArray:
        """The current estimate (the prediction made at the last sample)."""
        return self.x_hat.copy()

    def advance(self, y: ArrayLike | None, w_now: ArrayLike, w_next: ArrayLike) -> None:
        """Correct with ``y[k]`` and predict ``x̂[k+1]`` given the inputs at both knots; a
        lost measurement (``None`` or any NaN) only predicts."""
        w0 = np.asarray(w_now, dtype=float)
        w1 = np.asarray(w_next, dtype=float)
        m = self.model
        x_next = m.Ad @ self.x_hat + self._B0 @ w0 + self._B1 @ w1
        if y is not None:
            y_arr = np.asarray(y, dtype=float)
            if y_arr.shape != (m.plant.n_y,):
                raise ShapeError(
                    f"the measurement has shape {y_arr.shape}; the observer's model has "
                    f"{m.plant.n_y} outputs"
                )
            if np.isfinite(y_arr).all():
                x_next = x_next + self.L @ (y_arr - m.C @ self.x_hat - m.D_v @ w0[1:])
        self.x_hat = x_next
