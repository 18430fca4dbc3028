"""Concrete plants: the X-38 rudder EMA of Appendix D."""

from prolong.plants.ema import (
    EMA_STATE_NAMES,
    EMAParameterBatch,
    EMAParameters,
    ema_matrices,
    ema_plant,
    sample_parameters,
)

__all__ = [
    "EMA_STATE_NAMES",
    "EMAParameterBatch",
    "EMAParameters",
    "ema_matrices",
    "ema_plant",
    "sample_parameters",
]
