"""References, the sampled-data closed loop and its results, whole missions."""

from prolong.simulation.closed_loop import (
    ClosedLoopResult,
    ConstantLoad,
    PlantMode,
    run_closed_loop,
)
from prolong.simulation.continuous import continuous_mission, scheme_against_continuous
from prolong.simulation.missions import MissionPair, MissionSetup, run_missions
from prolong.simulation.population import ActuatorPopulation, ParameterDrift, TrueActuator
from prolong.simulation.references import (
    Aperiodic,
    Ramp,
    Reference,
    Sine,
    Tabulated,
    nyquist_bound_hz,
)
from prolong.simulation.sensors import Sensors

__all__ = [
    "ActuatorPopulation",
    "Aperiodic",
    "ClosedLoopResult",
    "ConstantLoad",
    "MissionPair",
    "MissionSetup",
    "ParameterDrift",
    "PlantMode",
    "Ramp",
    "Reference",
    "Sensors",
    "Sine",
    "Tabulated",
    "TrueActuator",
    "continuous_mission",
    "nyquist_bound_hz",
    "run_closed_loop",
    "run_missions",
    "scheme_against_continuous",
]
