"""prolong: prognostics-based fault-tolerant control.

A set-point reconfiguration MPC placed in front of an existing, closed control
loop trades a bounded amount of tracking performance for remaining useful life.
The running example is the rudder EMA of the NASA X-38 (``prolong.plants``) with
its winding-insulation fault (``prolong.prognostics``).
"""

from prolong._version import __version__
from prolong.errors import ConfigError, NumericalError, ProlongError, ShapeError
from prolong.plants import EMAParameters, ema_plant
from prolong.prognostics import HazardZone, WindingInsulationModel, WindingParameters, preset
from prolong.systems import LinearPlant, discretize

__all__ = [
    "ConfigError",
    "EMAParameters",
    "HazardZone",
    "LinearPlant",
    "NumericalError",
    "ProlongError",
    "ShapeError",
    "WindingInsulationModel",
    "WindingParameters",
    "__version__",
    "discretize",
    "ema_plant",
    "preset",
]
