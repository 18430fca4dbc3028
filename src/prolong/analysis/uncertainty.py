"""Model uncertainty of the EMA (§7.5, Fig. 7.9) and the modeling-error bound (7.12)-(7.13).

For a sinusoidal reference the steady-state motor current of a linear plant is
``|G_i(j ω)|`` times the amplitude, with ``G_i = e_1' (jωI - A)^-1 B_r``. Comparing the
perturbed plants of a Monte Carlo draw with the nominal one therefore needs no time
simulation: one batched complex solve per frequency over all samples (shape (S, 5, 5)).

The percent change of the current is ``|G_s - G_0| / |G_0|``: the amplitude of the
difference between the perturbed and the nominal current relative to the nominal
amplitude (phase errors count, as they do in the prediction error (5.20)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.errors import ConfigError
from prolong.plants.ema import EMAParameters, ema_matrices, sample_parameters

__all__ = ["CurrentUncertainty", "current_frequency_response", "current_uncertainty"]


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


@dataclass(frozen=True, eq=False)
class CurrentUncertainty:
    """Result of the §7.5 Monte Carlo study.

    Attributes
    ----------
    frequency_hz : ndarray, shape (F,)
    relative_change : ndarray, shape (F, S)
        ``|G_s - G_0| / |G_0|`` per frequency and sample.
    sigma : ndarray, shape (F,)
        Standard deviation of the signed relative amplitude change per frequency.
    """

    frequency_hz: FloatArray
    relative_change: FloatArray
    sigma: FloatArray

    @property
    def max_relative_change(self) -> FloatArray:
        """Largest relative change over the samples, per frequency (Fig. 7.9a)."""
        return np.asarray(self.relative_change.max(axis=1))

    def bound(self, confidence: float = 0.95) -> float:
        """Relative error bound holding for ``confidence`` of the draws at every frequency.

        The quantity of (7.12): the dissertation finds 0.395.
        """
        if not 0.0 < confidence < 1.0:
            raise ConfigError(f"confidence must lie in (0, 1); got {confidence!r}")
        return float(np.quantile(self.relative_change, confidence, axis=1).max())


def current_uncertainty(
    rng: np.random.Generator,
    *,
    samples: int = 2000,
    frequency_hz: ArrayLike | None = None,
    distribution: str = "gaussian",
    nominal: EMAParameters | None = None,
) -> CurrentUncertainty:
    """Monte Carlo over Table D.1's uncertainties: motor-current change vs frequency (Fig. 7.9).

    Vectorized over the samples; ``rng`` is the only source of randomness.
    """
    f = np.logspace(-1, 1, 41) if frequency_hz is None else np.asarray(frequency_hz, float)
    base = nominal or EMAParameters()
    batch = sample_parameters(
        rng,
        samples,
        distribution=distribution,  # type: ignore[arg-type]
        nominal=base,
    )
    A, B_r, _ = ema_matrices(batch)
    A0, B0, _ = ema_matrices(base)
    g = current_frequency_response(A, B_r, f)
    g0 = current_frequency_response(A0, B0, f)[:, None]
    rel = np.abs(g - g0) / np.abs(g0)
    signed = np.abs(g) / np.abs(g0) - 1.0
    return CurrentUncertainty(frequency_hz=f, relative_change=rel, sigma=signed.std(axis=1))
