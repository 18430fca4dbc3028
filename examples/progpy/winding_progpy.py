"""A winding-insulation model written as a NASA ProgPy PrognosticsModel.

The same physics as prolong's ``arrhenius_thermal`` fault (Appendix E): a thermal state
heated by the square of the motor current and an Arrhenius damage rate. prolong reads it
through ``[fault] model = "python"`` with ``factory = "winding_progpy.py:make"`` and
``input = "i"``: the plant state ``driver`` feeds the ProgPy input ``i``, and the damage is
``1 - event_state["insulation_failure"]``.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

from progpy import PrognosticsModel


class WindingInsulation(PrognosticsModel):  # type: ignore[misc]
    """tau dT/dt = -(T - T_a) + g i², dL/dt = exp(-T_act / T) / c0; failure at L = 1."""

    inputs: ClassVar[list[str]] = ["i"]
    states: ClassVar[list[str]] = ["T", "L"]
    outputs: ClassVar[list[str]] = ["T"]
    events: ClassVar[list[str]] = ["insulation_failure"]
    default_parameters: ClassVar[dict[str, Any]] = {
        "tau": 7.5,  # thermal time constant [s]
        "g": 0.12,  # K per A^2
        "T_a": 300.0,  # ambient [K]
        "T_act": 0.8 / 8.62e-5,  # activation temperature E_a / k_B [K]
        "c0": 1.302066085e-06,  # Arrhenius life constant [s]
        "x0": {"T": 300.0, "L": 0.0},
    }

    def dx(self, x: Any, u: Any) -> Any:
        p = self.parameters
        dT = (-(x["T"] - p["T_a"]) + p["g"] * u["i"] ** 2) / p["tau"]
        dL = math.exp(-p["T_act"] / x["T"]) / p["c0"]
        return self.StateContainer({"T": dT, "L": dL})

    def output(self, x: Any) -> Any:
        return self.OutputContainer({"T": x["T"]})

    def event_state(self, x: Any) -> dict[str, float]:
        return {"insulation_failure": max(0.0, 1.0 - x["L"])}

    def threshold_met(self, x: Any) -> dict[str, bool]:
        return {"insulation_failure": x["L"] >= 1.0}


def make(**parameters: float) -> WindingInsulation:
    """The model, with any of its default parameters overridden."""
    return WindingInsulation(process_noise=0.0, **parameters)
