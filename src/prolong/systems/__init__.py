"""Linear plant objects, exact discretization, steady state, controllability/observability."""

from prolong.systems.discretize import (
    DiscreteLinearPlant,
    Hold,
    discretize,
    hold_matrices,
    simulate,
)
from prolong.systems.linear import LinearPlant

__all__ = ["DiscreteLinearPlant", "Hold", "LinearPlant", "discretize", "hold_matrices", "simulate"]
