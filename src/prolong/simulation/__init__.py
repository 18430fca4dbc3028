"""References, the sampled-data closed loop and its results."""

from prolong.simulation.closed_loop import (
    ClosedLoopResult,
    ConstantLoad,
    PlantMode,
    run_closed_loop,
)
from prolong.simulation.references import (
    Aperiodic,
    Ramp,
    Reference,
    Sine,
    Tabulated,
    nyquist_bound_hz,
)

__all__ = [
    "Aperiodic",
    "ClosedLoopResult",
    "ConstantLoad",
    "PlantMode",
    "Ramp",
    "Reference",
    "Sine",
    "Tabulated",
    "nyquist_bound_hz",
    "run_closed_loop",
]
