"""Figures (the only package that imports matplotlib)."""

from prolong.plotting.closed_loop import plot_reconfiguration, save_figure

__all__ = ["plot_reconfiguration", "save_figure"]
