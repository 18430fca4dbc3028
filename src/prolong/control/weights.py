"""MPC weights and their normalization, §7.3, Eq. (7.6)-(7.8)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.errors import ConfigError

__all__ = ["normalized_weights"]


def normalized_weights(
    Q_prime: ArrayLike, R_prime: ArrayLike, x_max: ArrayLike, du_max: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Normalize the weights by the largest allowed state and adjustment, Eq. (7.7).

    ``Q = Q' / (x_max' Q' x_max)`` and ``R = R' / (du_max' R' du_max)``, so that the state
    at its limit and the adjustment at its limit each cost 1.

    Parameters
    ----------
    Q_prime : array_like, shape (n_x, n_x)
        Selects the states that drive the fault (for the EMA, ``diag(1, 0, 0, 0, 0)``, (7.6)).
    R_prime : array_like, shape (n_r, n_r)
        Weight of the set-point adjustments before normalization.
    x_max : array_like, shape (n_x,)
        Largest state; entries where ``Q'`` is zero do not matter (the "don't care" ⋆ of (7.8)).
    du_max : array_like, shape (n_r,)
        Largest set-point adjustment.

    Returns
    -------
    Q : ndarray, shape (n_x, n_x)
        Normalized state weight.
    R : ndarray, shape (n_r, n_r)
        Normalized adjustment weight.

    Raises
    ------
    ConfigError
        If ``x_max' Q' x_max`` or ``du_max' R' du_max`` is not positive.

    Examples
    --------
    >>> Q, R = normalized_weights(np.diag([1.0, 0.0]), [[1.0]], [2.0, np.nan], [0.1])
    >>> float(Q[0, 0]), round(float(R[0, 0]), 6)
    (0.25, 100.0)
    """
    Qp = np.atleast_2d(np.asarray(Q_prime, dtype=float))
    Rp = np.atleast_2d(np.asarray(R_prime, dtype=float))
    xm = np.nan_to_num(np.atleast_1d(np.asarray(x_max, dtype=float)), nan=0.0)
    um = np.atleast_1d(np.asarray(du_max, dtype=float))
    qn = float(xm @ Qp @ xm)
    rn = float(um @ Rp @ um)
    if not qn > 0:
        raise ConfigError(f"x_max' Q' x_max must be > 0; got {qn} (is x_max zero where Q' weighs?)")
    if not rn > 0:
        raise ConfigError(f"du_max' R' du_max must be > 0; got {rn}")
    return Qp / qn, Rp / rn
