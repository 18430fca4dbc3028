"""Studies of the X-38 EMA's uncertainty: §7.5 (Fig. 7.9) and the RUL of uncertain actuators.

:func:`current_uncertainty` is the Monte Carlo over Table D.1's uncertainties of the motor
current's change against frequency, whose bound is (7.12)-(7.13): ``|G_s - G_0| / |G_0|``,
the amplitude of the difference between the perturbed and the nominal current relative to
the nominal amplitude (phase errors count, as they do in the prediction error (5.20)).
:func:`rul_monte_carlo` draws EMAs (Table D.1's bands) and winding parameters
(:class:`~prolong.prognostics.batch.WindingUncertainty`); each one's current under the sine
reference is the steady sinusoid of its frequency response, its life follows from the
periodic orbit of the thermal model. All samples at once: no loop, no time stepping.
Both need the EMA's parameters, so they live with the plant; the plant-free pieces are
:func:`prolong.analysis.uncertainty.current_frequency_response` and
:func:`prolong.analysis.rul_mc.fleet_rul`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from prolong._validation import FloatArray
from prolong.analysis.uncertainty import current_frequency_response
from prolong.errors import ConfigError
from prolong.plants.ema import EMAParameters, ema_matrices, sample_parameters
from prolong.prognostics.batch import WindingUncertainty, life_batch_h, sample_winding_parameters
from prolong.prognostics.hazard import RULEstimate, RULStatus
from prolong.prognostics.winding import WindingParameters

__all__ = ["CurrentUncertainty", "RULMonteCarlo", "current_uncertainty", "rul_monte_carlo"]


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


@dataclass(frozen=True, eq=False)
class RULMonteCarlo:
    """Lives of the S samples [h] and the RUL bounds at type-II error β."""

    lives_h: np.ndarray
    amplitude_A: np.ndarray
    estimate: RULEstimate


def rul_monte_carlo(
    rng: np.random.Generator,
    *,
    samples: int,
    params: WindingParameters,
    frequency_hz: float = 2.0,
    amplitude_rad: float = math.pi / 3,
    T_a: float = 300.0,
    beta: float = 0.025,
    points: int = 128,
    bands: WindingUncertainty | None = None,
) -> RULMonteCarlo:
    """Lives of ``samples`` uncertain actuators under ``amplitude sin(2π f t)``.

    ``t_RUL(lb)``, ``t_RUL(ub)`` are the β and 1-β quantiles of the lives (failure at
    ``L = 1``, Definitions 2.9-2.10 with a sharp threshold).
    """
    batch = sample_parameters(rng, samples)
    A, B, _ = ema_matrices(batch)
    g = current_frequency_response(A, B, [frequency_hz])[0]  # (S,)
    amp = np.abs(g) * amplitude_rad
    period = 1.0 / frequency_hz
    t = np.arange(points) * (period / points)
    i2 = (amp[:, None] * np.sin(2 * np.pi * frequency_hz * t)[None, :]) ** 2
    prm = sample_winding_parameters(rng, samples, params, bands)
    lives = life_batch_h(i2, period, T_a, prm)
    lb, ub = np.quantile(lives, [beta, 1 - beta], method="inverted_cdf")
    est = RULEstimate(t_lb=float(lb), t_ub=float(ub), beta=beta, status=RULStatus.OK)
    return RULMonteCarlo(lives_h=lives, amplitude_A=amp, estimate=est)
