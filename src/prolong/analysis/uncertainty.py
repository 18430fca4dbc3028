"""The steady sinusoid of a linear plant's state: the frequency response, batched.

For a sinusoidal reference the steady-state ``x[state]`` of a linear plant is
``|G(j ω)|`` times the amplitude, with ``G = e_state' (jωI - A)^-1 B_r``. Comparing the
perturbed plants of a Monte Carlo draw with the nominal one therefore needs no time
simulation: one batched complex solve per frequency over all samples (shape (S, n, n)).
The EMA's study of §7.5 (Fig. 7.9) is :func:`prolong.plants.ema_studies.current_uncertainty`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray

__all__ = ["current_frequency_response"]


def current_frequency_response(
    A: FloatArray, B_r: FloatArray, frequency_hz: ArrayLike, state: int = 0
) -> np.ndarray:
    """Complex gain from the reference to ``x[state]`` at each frequency.

    ``A`` may carry a batch axis: ``(S, n, n)`` and ``(S, n, 1)`` give shape ``(F, S)``.
    """
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    A = np.asarray(A, dtype=float)
    B = np.asarray(B_r, dtype=float)
    n = A.shape[-1]
    out = []
    for fk in f:
        M = (2j * np.pi * fk) * np.eye(n) - A
        out.append(np.linalg.solve(M, B.astype(complex))[..., state, 0])
    return np.array(out)
