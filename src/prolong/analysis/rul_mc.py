"""Monte Carlo RUL to failure under a sinusoidal duty (Table D.1 and prognostic uncertainty).

Every sample draws an EMA (Table D.1's bands) and winding parameters
(:class:`~prolong.prognostics.batch.WindingUncertainty`); its motor current under the
sine reference is the steady sinusoid of its frequency response; its life follows from
the periodic orbit of the thermal model (:mod:`prolong.prognostics.batch`). All S samples
are computed at once: no loop over samples, no time stepping over the horizon.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from prolong.analysis.uncertainty import current_frequency_response
from prolong.errors import ConfigError
from prolong.plants.ema import ema_matrices, sample_parameters
from prolong.prognostics.batch import WindingUncertainty, life_batch_h, sample_winding_parameters
from prolong.prognostics.faults import FaultModel
from prolong.prognostics.hazard import RULEstimate, RULStatus
from prolong.prognostics.winding import WindingParameters
from prolong.systems.linear import LinearPlant

__all__ = ["FleetRUL", "RULMonteCarlo", "fleet_rul", "rul_monte_carlo"]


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


@dataclass(frozen=True, eq=False)
class FleetRUL:
    """Lives [h] of a fleet of uncertain plants and faults, and the RUL bounds at β."""

    lives_h: np.ndarray
    driver_amplitude: np.ndarray
    estimate: RULEstimate


def fleet_rul(
    plants: Sequence[LinearPlant],
    faults: FaultModel | Sequence[FaultModel],
    *,
    frequency_hz: float,
    amplitude: float,
    offset: float = 0.0,
    load: Sequence[float] = (),
    beta: float = 0.025,
    points: int = 256,
) -> FleetRUL:
    """Life to failure of every plant of a fleet under ``offset + amplitude sin(2π f t)``.

    Any plants (same states) and any fault models, one for all or one per plant: each
    plant's driver is its steady sinusoid (frequency response and steady state, exact for a
    linear plant), its life the fault's ``life`` of that repeated period up to the lower end
    of the hazard zone. ``t_RUL(lb)``, ``t_RUL(ub)`` are the β and 1-β quantiles of the lives.
    """
    modes = list(faults) if isinstance(faults, Sequence) else [faults] * len(plants)
    if len(modes) != len(plants) or not plants:
        raise ConfigError(
            f"need one fault per plant or one for all; got {len(modes)} for {len(plants)}"
        )
    t = np.arange(points) * (1.0 / frequency_hz / points)
    lives, amps = np.empty(len(plants)), np.empty(len(plants))
    for s, (plant, mode) in enumerate(zip(plants, modes, strict=True)):
        j = plant.state_names.index(mode.driver)
        g = current_frequency_response(plant.A, plant.B_r, [frequency_hz], state=j)[0]
        v = np.asarray(load, dtype=float) if len(load) else np.zeros(plant.n_v)
        dc = float(plant.steady_state([offset], v)[j])
        d = dc + amplitude * np.imag(g * np.exp(2j * np.pi * frequency_hz * t))
        amps[s] = abs(g) * amplitude
        lives[s] = mode.life(d, t[1] - t[0], 0.0).time_to(mode.zone.lower)
    lb, ub = np.quantile(lives, [beta, 1 - beta], method="inverted_cdf")
    ok = bool(np.isfinite(ub))
    est = RULEstimate(
        t_lb=float(lb),
        t_ub=float(ub),
        beta=beta,
        status=RULStatus.OK if ok else RULStatus.BEYOND_HORIZON,
    )
    return FleetRUL(lives_h=lives, driver_amplitude=amps, estimate=est)
