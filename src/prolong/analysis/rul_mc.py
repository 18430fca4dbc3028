"""Monte Carlo RUL to failure under a sinusoidal duty (Table D.1 and prognostic uncertainty).

Every sample draws an EMA (Table D.1's bands) and winding parameters
(:class:`~prolong.prognostics.batch.WindingUncertainty`); its motor current under the
sine reference is the steady sinusoid of its frequency response; its life follows from
the periodic orbit of the thermal model (:mod:`prolong.prognostics.batch`). All S samples
are computed at once: no loop over samples, no time stepping over the horizon.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from prolong.analysis.uncertainty import current_frequency_response
from prolong.plants.ema import ema_matrices, sample_parameters
from prolong.prognostics.batch import WindingUncertainty, life_batch_h, sample_winding_parameters
from prolong.prognostics.hazard import RULEstimate, RULStatus
from prolong.prognostics.winding import WindingParameters

__all__ = ["RULMonteCarlo", "rul_monte_carlo"]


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
