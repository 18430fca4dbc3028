"""Summary plots of a sweep (:mod:`prolong.app.sweep`): η, RLI, t_RUL(lb), mission met."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_sweep"]

PANELS = (
    ("eta", "η (7.4)"),
    ("rli", "RLI"),
    ("t_rul_lb_reconfigured_h", "t_RUL(lb) reconfigured [h]"),
    ("mission_met", "mission met (fraction)"),
)


def _reduce(da: Any, keep: list[str]) -> Any:
    """Average over the draws and every grid dimension beyond the first two."""
    drop = [d for d in da.dims if d not in keep]
    return da.mean(dim=drop, skipna=True) if drop else da


def plot_sweep(ds: Any) -> Figure:
    """Four panels over the sweep's first grid dimension (lines, one per value of the second
    when there is one) or, with Monte Carlo draws only, histograms over the draws. Points
    without a result are left out; further dimensions and the draws are averaged."""
    grid = [str(d) for d in ds.dims if d != "draw"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    for a, (name, title) in zip(axes.ravel(), PANELS, strict=True):
        da = ds[name]
        if not grid:  # draws only
            vals = np.asarray(da.values, dtype=float)
            vals = vals[np.isfinite(vals)]
            if vals.size:
                a.hist(vals, bins=min(30, max(5, vals.size // 3)), color="tab:blue")
            a.set_xlabel(title)
            a.set_ylabel("draws")
            continue
        red = _reduce(da, grid[:2])
        if name.startswith("t_rul"):
            vals = np.asarray(red.values, dtype=float)
            pos = vals[np.isfinite(vals) & (vals > 0)]
            if pos.size and pos.max() > 100 * pos.min():
                a.set_yscale("log")  # lives over decades: a linear axis flattens the short ones
            if "t_mission_h" in ds and np.isfinite(ds["t_mission_h"]).any():
                tm = float(np.nanmax(ds["t_mission_h"].values))
                a.axhline(tm, color="k", ls="--", lw=0.8, label="mission")
        x = np.asarray(ds[grid[0]].values)
        xs = np.arange(x.size) if x.dtype.kind not in "fi" else x.astype(float)
        if len(grid) == 1:
            a.plot(xs, np.asarray(red.values, dtype=float), "o-")
        else:
            for j, c in enumerate(ds[grid[1]].values):
                y = np.asarray(red.isel({grid[1]: j}).values, dtype=float)
                a.plot(xs, y, "o-", label=f"{grid[1]} = {c}")
            a.legend(fontsize=7)
        if x.dtype.kind not in "fi":
            a.set_xticks(xs, [str(v) for v in x])
        a.set_xlabel(grid[0])
        a.set_title(title, fontsize=10)
        a.grid(True, alpha=0.3)
    missing = int(ds.attrs.get("points_missing", 0))
    note = f" (PARTIAL: {missing} points missing)" if missing else ""
    extra = " (mean over the draws)" if "draw" in ds.dims and grid else ""
    fig.suptitle(f"sweep of {ds.attrs.get('source', '')}{extra}{note}", fontsize=11)
    fig.tight_layout()
    return fig
