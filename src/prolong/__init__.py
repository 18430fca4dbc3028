"""prolong: prognostics-based fault-tolerant control.

A set-point reconfiguration MPC placed in front of an existing, closed control
loop trades a bounded amount of tracking performance for remaining useful life.
The running example is the rudder EMA of the NASA X-38 (``prolong.plants``) with
its winding-insulation fault (``prolong.prognostics``).
"""

from __future__ import annotations

import importlib

from prolong._version import __version__

TYPE_CHECKING = False  # (typing itself is not imported: Ctrl-C at start-up, see __main__)
if TYPE_CHECKING:
    from prolong.errors import ConfigError, NumericalError, ProlongError, ShapeError
    from prolong.plants import EMAParameters, ema_plant
    from prolong.prognostics import HazardZone, WindingInsulationModel, WindingParameters, preset
    from prolong.systems import LinearPlant, discretize

# loaded on first use (PEP 562): ``import prolong`` itself imports no numerical library
_LAZY = {
    "ConfigError": "prolong.errors",
    "NumericalError": "prolong.errors",
    "ProlongError": "prolong.errors",
    "ShapeError": "prolong.errors",
    "EMAParameters": "prolong.plants",
    "ema_plant": "prolong.plants",
    "HazardZone": "prolong.prognostics",
    "WindingInsulationModel": "prolong.prognostics",
    "WindingParameters": "prolong.prognostics",
    "preset": "prolong.prognostics",
    "LinearPlant": "prolong.systems",
    "discretize": "prolong.systems",
}


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'prolong' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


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
