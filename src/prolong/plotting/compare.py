"""The front of ``prolong compare`` (:class:`~prolong.analysis.comparison.Comparison`):
life against tracking loss, a curve per method, the mission as a line, the region beyond
the limit shaded."""

from __future__ import annotations

import math
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_front"]

STYLE = {
    "production": dict(color="k", marker="s", ms=7, ls="none"),
    "derate": dict(color="C0", marker="o", ms=4, ls="-"),
    "prefilter": dict(color="C2", marker="^", ms=4, ls="-"),
    "fixed_rho": dict(color="C4", marker="d", ms=4, ls="-"),
    "supervised": dict(color="C1", marker="*", ms=7, ls="-"),
    "limit": dict(color="C3", marker="", ms=0, ls="-", lw=2.0),
}


def plot_front(comparison: Any, ax: Any = None) -> Figure:
    """t_RUL(lb) against the tracking loss for every method, in two panels: (a) every
    method, (b) around prolong's point. The marked points (the mildest derating that meets,
    prolong's own mission) are ringed, the points that break a limit hollow, the mission is
    a dashed line, and what no policy within the limits can reach is shaded.

    Parameters
    ----------
    comparison : Comparison
        What :func:`~prolong.analysis.comparison.compare_methods` returned.
    ax : sequence of two matplotlib Axes, optional
        Draw into them (a new figure without).

    Returns
    -------
    Figure
    """
    if ax is None:
        fig, axes = plt.subplots(1, 2, figsize=(12.0, 4.8))
    else:
        axes = list(ax)
        fig = axes[0].figure
    for a in axes:
        _draw(a, comparison)
    P = comparison.prolong
    near = [P] + [p for m in comparison.methods if m.name in ("production", "limit")
                  for p in m.points if math.isfinite(p.t_rul_lb_h)]  # fmt: skip
    xs = [p.tracking_rms for p in near]
    ys = [p.t_rul_lb_h for p in near] + [comparison.t_mission_h]
    x_hi = max(xs) * 1.25
    y_lo, y_hi = min(ys), max(ys)
    pad = 0.15 * (y_hi - y_lo or y_hi or 1.0)
    axes[1].set(xlim=(0.0, x_hi), ylim=(y_lo - pad, y_hi + pad))
    axes[0].set_title("(a) every method (hollow: breaks a limit)", fontsize=10)
    axes[1].set_title("(b) around prolong's point", fontsize=10)
    axes[0].legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


def _draw(ax: Any, comparison: Any) -> None:
    unit = comparison.units.get("tracked", "")
    top = bottom = comparison.t_mission_h
    right = 0.0
    for m in comparison.methods:
        pts = [p for p in m.points if math.isfinite(p.t_rul_lb_h)]
        if not pts:
            continue
        x = np.array([p.tracking_rms for p in pts])
        y = np.array([p.t_rul_lb_h for p in pts])
        top, right = max(top, float(y.max())), max(right, float(x.max()))
        bottom = min(bottom, float(y.min()))
        style = dict(STYLE.get(m.name, dict(color="C5", marker="v", ms=4, ls="--")))
        if m.name == "limit":
            order = np.argsort(x)
            ax.plot(x[order], y[order], label="limit (knows the command)", **style)
            continue
        ls = style.pop("ls")
        ax.plot(x, y, ls=ls, label=m.name.replace("_", " "), **style)
        broke = [i for i, p in enumerate(pts) if not p.limits_held]
        if broke:
            ax.plot(x[broke], y[broke], ls="none", marker="o", ms=7, mfc="white",
                    mec=style["color"])  # fmt: skip
        if m.marked is not None and m.marked < len(m.points):
            p = m.points[m.marked]
            ax.plot([p.tracking_rms], [p.t_rul_lb_h], ls="none", marker="o", ms=12, mfc="none",
                    mec=style["color"], mew=1.5)  # fmt: skip
    span = top - bottom or top or 1.0
    bottom, top = bottom - 0.06 * span, top + 0.06 * span
    _shade_beyond(ax, comparison, bottom, top, right * 1.05)
    ax.set(xlim=(0.0, right * 1.05), ylim=(bottom, top))
    P = comparison.prolong
    ax.annotate("prolong", (P.tracking_rms, P.t_rul_lb_h), xytext=(8, -14),
                textcoords="offset points", fontsize=9, color="C1")  # fmt: skip
    ax.axhline(comparison.t_mission_h, color="0.3", ls="--", lw=0.8,
               label=f"mission ({comparison.t_mission_h:,.0f} h)")  # fmt: skip
    ax.set(xlabel=f"tracking loss: RMS error of {comparison.tracked} [{unit}]",
           ylabel="t_RUL(lb) [h]")  # fmt: skip


def _shade_beyond(ax: Any, comparison: Any, bottom: float, top: float, right: float) -> None:
    """Shade what no adjustment within the limits reaches: above the front's life at each
    tracking loss (its longest beyond its last point), everything left of its first."""
    lim = [m for m in comparison.methods if m.name == "limit"]
    if not lim:
        return
    pts = sorted((p.tracking_rms, p.t_rul_lb_h) for p in lim[0].points
                 if math.isfinite(p.t_rul_lb_h))  # fmt: skip
    if not pts:
        return
    x = np.array([p[0] for p in pts])
    y = np.maximum.accumulate(np.array([p[1] for p in pts]))
    xs = np.concatenate([[0.0, x[0]], x, [max(right, x[-1])]])
    ys = np.concatenate([[bottom, bottom], y, [y[-1]]])
    ax.fill_between(xs, ys, top, color="C3", alpha=0.08, lw=0, label="beyond the limit")
