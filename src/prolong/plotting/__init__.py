"""Figures (the only package that imports matplotlib)."""

from prolong.plotting.closed_loop import plot_reconfiguration, plot_result, save_figure
from prolong.plotting.prognostics import plot_adaptation, plot_life_consumed

__all__ = [
    "plot_adaptation",
    "plot_life_consumed",
    "plot_reconfiguration",
    "plot_result",
    "save_figure",
]
