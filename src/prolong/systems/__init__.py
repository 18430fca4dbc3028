"""Linear plants and their roles, exact discretization, steady state, controllability."""

from prolong.systems.discretize import (
    DiscreteLinearPlant,
    Hold,
    discretize,
    hold_matrices,
    simulate,
)
from prolong.systems.linear import LinearPlant
from prolong.systems.roles import DisplayUnit, PlantRoles, System, as_plant

__all__ = [
    "DiscreteLinearPlant",
    "DisplayUnit",
    "Hold",
    "LinearPlant",
    "PlantRoles",
    "System",
    "as_plant",
    "discretize",
    "hold_matrices",
    "simulate",
]
