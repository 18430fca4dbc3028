"""Fig. 7.5-style plots: actuator position and motor current before and after reconfiguration."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from prolong._io import atomic_write
from prolong.simulation.closed_loop import ClosedLoopResult

__all__ = ["plot_reconfiguration", "save_figure"]

DEG = 180.0 / math.pi


def plot_reconfiguration(
    nominal: ClosedLoopResult,
    reconfigured: ClosedLoopResult,
    *,
    title: str = "",
    u_limit_deg: float | None = None,
    du_limit_deg: float | None = None,
    t_window: tuple[float, float] | None = None,
) -> Figure:
    """Three panels: (a) position, (b) set-point adjustment, (c) motor current.

    Angles in degrees, current in amperes, time in seconds. ``t_window`` limits the
    time axis (default: the last second of the run, after the start-up transient).
    """
    t_end = float(reconfigured.t[-1])
    lo, hi = t_window or (max(0.0, t_end - 1.0), t_end)
    fig, axes = plt.subplots(
        3, 1, figsize=(11.5, 8.5), sharex=True, gridspec_kw={"height_ratios": [3, 1.4, 3]}
    )
    a, b, c = axes
    a.plot(nominal.t, nominal.r * DEG, color="0.55", lw=1.2, ls="--", label="reference r")
    a.plot(nominal.t, nominal.x[:, 3] * DEG, color="C0", lw=1.5, label="position θ_ℓ, nominal")
    a.plot(
        reconfigured.t,
        reconfigured.u * DEG,
        color="C3",
        lw=1.0,
        ls=":",
        label="set-point u = r + Δu",
    )
    a.plot(
        reconfigured.t,
        reconfigured.x[:, 3] * DEG,
        color="C1",
        lw=1.5,
        label="position θ_ℓ, reconfigured",
    )
    if u_limit_deg is not None:
        for sgn in (-1, 1):
            a.axhline(sgn * u_limit_deg, color="k", lw=0.8, ls="-.")
    a.set_ylabel("actuator position [deg]")
    a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    a.set_title("(a) actuator position", loc="left", fontsize=10)
    b.plot(reconfigured.t, reconfigured.delta_u * DEG, color="C3", lw=1.3)
    if du_limit_deg is not None:
        for sgn in (-1, 1):
            b.axhline(sgn * du_limit_deg, color="k", lw=0.8, ls="-.")
    b.set_ylabel("Δu [deg]")
    b.set_title(
        f"(b) set-point adjustment ({reconfigured.hold.value.upper()} between samples)",
        loc="left",
        fontsize=10,
    )
    c.plot(nominal.t, nominal.x[:, 0], color="C0", lw=1.3, label="nominal (Δu = 0)")
    c.plot(reconfigured.t, reconfigured.x[:, 0], color="C1", lw=1.3, label="reconfigured")
    c.set_ylabel("motor current i_m [A]")
    c.set_xlabel("time [s]")
    c.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    c.set_title("(c) motor current", loc="left", fontsize=10)
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.set_xlim(lo, hi)
    window = (reconfigured.t >= lo) & (reconfigured.t <= hi)
    wn = (nominal.t >= lo) & (nominal.t <= hi)
    i_all = [nominal.x[wn, 0], reconfigured.x[window, 0]]
    i_lo, i_hi = min(v.min() for v in i_all), max(v.max() for v in i_all)
    pad = 0.08 * (i_hi - i_lo or 1.0)
    c.set_ylim(i_lo - pad, i_hi + pad)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig


def save_figure(fig: Figure, path: str | Path, *, dpi: int = 130) -> Path:
    """Save ``fig`` atomically (format from the suffix) and close it."""
    target = Path(path)
    try:
        return atomic_write(
            target, lambda p: fig.savefig(p, dpi=dpi, format=target.suffix.lstrip("."))
        )
    finally:
        plt.close(fig)
