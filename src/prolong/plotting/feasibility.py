"""The feasibility map of Fig. 7.1 (c): η at ρ high and RLI over frequency x amplitude."""

from __future__ import annotations

from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:  # the result imports this module inside its plot()
    from prolong.analysis.feasibility import FeasibilityMap

__all__ = ["plot_feasibility_map"]


def plot_feasibility_map(m: FeasibilityMap, *, scale: float = 1.0, unit: str = "") -> Figure:
    """Two panels, η_high and RLI, over reference frequency (x) and amplitude (y); the cells
    where ρ high meets the mission are hatched. ``scale`` converts the amplitude for display."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    amp = m.amplitude * scale
    for ax, data, title in (
        (axes[0], m.eta_high, "η at ρ high (7.4)"),
        (axes[1], m.rli, "RLI at ρ high (5.39)"),
    ):
        im = ax.pcolormesh(
            np.arange(m.frequency_hz.size + 1),
            np.arange(amp.size + 1),
            data.T,
            cmap="viridis",
            shading="flat",
        )
        fig.colorbar(im, ax=ax)
        for i in range(m.frequency_hz.size):
            for k in range(amp.size):
                ax.text(
                    i + 0.5,
                    k + 0.5,
                    f"{data[i, k]:.3g}",
                    ha="center",
                    va="center",
                    fontsize=8,
                    color="w" if not m.mission_met[i, k] else "k",
                    bbox=None
                    if not m.mission_met[i, k]
                    else {"facecolor": "w", "alpha": 0.7, "lw": 0},
                )
        ax.set_xticks(np.arange(m.frequency_hz.size) + 0.5, [f"{f:g}" for f in m.frequency_hz])
        ax.set_yticks(np.arange(amp.size) + 0.5, [f"{a:.3g}" for a in amp])
        ax.set_xlabel("reference frequency [Hz]")
        ax.set_ylabel(f"reference amplitude [{unit}]" if unit else "reference amplitude")
        ax.set_title(title, fontsize=10)
    fig.suptitle("Feasibility map (Fig. 7.1): boxed values meet the mission at ρ high", fontsize=11)
    fig.tight_layout()
    return fig
