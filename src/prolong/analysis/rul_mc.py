"""RUL to failure of a fleet of uncertain plants and faults under a sinusoidal duty.

Each plant's driver is the steady sinusoid of its frequency response; its life the fault's
life of that repeated period. The X-38's vectorized study over Table D.1's bands is
:func:`prolong.plants.ema_studies.rul_monte_carlo`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from prolong.analysis.uncertainty import current_frequency_response
from prolong.errors import ConfigError
from prolong.prognostics.faults import FaultModel
from prolong.prognostics.hazard import RULEstimate, RULStatus
from prolong.systems.linear import LinearPlant

__all__ = ["FleetRUL", "fleet_rul"]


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
