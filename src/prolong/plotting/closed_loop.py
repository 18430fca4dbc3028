"""Fig. 7.5-style plots: the tracked state and the fault driver before and after reconfiguration."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from prolong._io import atomic_write
from prolong.errors import ConfigError
from prolong.simulation.labels import SignalLabels
from prolong.systems.roles import System

if TYPE_CHECKING:  # the result imports this module inside its methods
    from prolong.simulation.closed_loop import ClosedLoopResult

__all__ = ["plot_reconfiguration", "save_figure"]


def _limit_lines(ax: Axes, limit: float | None, factor: float) -> None:
    if limit is not None:
        for sgn in (-1, 1):
            ax.axhline(sgn * limit * factor, color="k", lw=0.8, ls="-.")


def _fit_limits(ax: Axes, limit: float | None, factor: float, series: list[np.ndarray]) -> None:
    """Limit lines where they are near the data; the axis fitted to the data otherwise."""
    lo = min(float(np.min(v)) for v in series)
    hi = max(float(np.max(v)) for v in series)
    span = hi - lo or 1.0
    if limit is not None and limit * factor <= max(abs(lo), abs(hi)) + 0.5 * span:
        _limit_lines(ax, limit, factor)
    else:
        ax.set_ylim(lo - 0.08 * span, hi + 0.08 * span)


def plot_reconfiguration(
    nominal: ClosedLoopResult,
    reconfigured: ClosedLoopResult,
    *,
    driver: str,
    system: System | None = None,
    title: str = "",
    setpoint_limit: float | None = None,
    du_limit: float | None = None,
    driver_limit: float | None = None,
    t_window: tuple[float, float] | None = None,
) -> Figure:
    """Three panels (Fig. 7.5): (a) the tracked state and the set-point, (b) the set-point
    adjustment, (c) the fault's driver, nominal and reconfigured.

    Limits are in the plant's units; labels and display units come from ``system``'s roles
    (the EMA's radians are shown in degrees) or the runs' own names and units. ``t_window``
    limits the time axis (default: the last second of the run, after the start-up transient).
    """
    tracked = reconfigured.tracked or (system.roles.tracked if system is not None else None)
    if tracked is None:
        raise ConfigError("plot_reconfiguration needs the tracked state: pass system=")
    lab = SignalLabels.of(reconfigured, system)
    k, j = reconfigured.index(tracked), reconfigured.index(driver)
    sp, sp_unit = lab.setpoint()
    dv, _ = lab.scale(lab.units.get(driver, ""))
    t_end = float(reconfigured.t[-1])
    lo, hi = t_window or (max(0.0, t_end - 1.0), t_end)
    fig, axes = plt.subplots(
        3, 1, figsize=(11.5, 8.5), sharex=True, gridspec_kw={"height_ratios": [3, 1.4, 3]}
    )
    a, b, c = axes
    a.plot(nominal.t, nominal.r * sp, color="0.55", lw=1.2, ls="--", label="reference r")
    a.plot(nominal.t, nominal.x[:, k] * sp, color="C0", lw=1.5, label=f"{tracked}, nominal")
    a.plot(
        reconfigured.t,
        reconfigured.u * sp,
        color="C3",
        lw=1.0,
        ls=":",
        label="set-point u = r + Δu",
    )
    a.plot(
        reconfigured.t,
        reconfigured.x[:, k] * sp,
        color="C1",
        lw=1.5,
        label=f"{tracked}, reconfigured",
    )
    _fit_limits(a, setpoint_limit, sp, [nominal.r * sp, reconfigured.u * sp, nominal.x[:, k] * sp])
    a.set_ylabel(lab.label(tracked))
    a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    shown = "" if setpoint_limit is None else f" (|u| <= {setpoint_limit * sp:.3g} {sp_unit})"
    a.set_title(f"(a) {lab.long_names.get(tracked, tracked)}{shown}", loc="left", fontsize=10)
    b.plot(reconfigured.t, reconfigured.delta_u * sp, color="C3", lw=1.3)
    _limit_lines(b, du_limit, sp)
    b.set_ylabel(f"Δu [{sp_unit}]" if sp_unit else "Δu")
    b.set_title(
        f"(b) set-point adjustment ({reconfigured.hold.value.upper()} between samples)",
        loc="left",
        fontsize=10,
    )
    c.plot(nominal.t, nominal.x[:, j] * dv, color="C0", lw=1.3, label="nominal (Δu = 0)")
    c.plot(reconfigured.t, reconfigured.x[:, j] * dv, color="C1", lw=1.3, label="reconfigured")
    _limit_lines(c, driver_limit, dv)
    c.set_ylabel(lab.label(driver))
    c.set_xlabel("time [s]")
    c.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    c.set_title(f"(c) fault driver: {lab.long_names.get(driver, driver)}", loc="left", fontsize=10)
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.set_xlim(lo, hi)
    window = (reconfigured.t >= lo) & (reconfigured.t <= hi)
    wn = (nominal.t >= lo) & (nominal.t <= hi)
    d_all = [nominal.x[wn, j] * dv, reconfigured.x[window, j] * dv]
    d_lo, d_hi = min(v.min() for v in d_all), max(v.max() for v in d_all)
    pad = 0.08 * (d_hi - d_lo or 1.0)
    c.set_ylim(d_lo - pad, d_hi + pad)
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


def plot_result(result: ClosedLoopResult, signals: Sequence[str] | None = None) -> Figure:
    """One closed-loop run, one panel per signal against time: the set-point (reference
    ``r`` and commanded ``u``), the adjustment ``Δu``, then the states (all, or those named
    in ``signals``), each with its unit and long name when the run was given a system."""
    names = list(result.state_names) if signals is None else list(signals)
    for name in names:
        result.index(name)  # a ConfigError naming the states for an unknown one
    units = dict(result.units)
    long = dict(result.long_names)
    rows = 2 + len(names)
    fig, axes = plt.subplots(rows, 1, figsize=(9, 1.9 * rows + 0.6), sharex=True, squeeze=False)
    ax = axes[:, 0]
    sp = units.get(result.tracked or "", "")
    ax[0].plot(result.t, result.r, label="reference r", color="0.5")
    ax[0].plot(result.t, result.u, label="set-point u = r + Δu", color="tab:blue")
    ax[0].set_ylabel(f"set-point [{sp}]" if sp else "set-point")
    ax[0].legend(fontsize=8, loc="upper right")
    ax[1].plot(result.t, result.delta_u, color="tab:red")
    ax[1].set_ylabel(f"Δu [{sp}]" if sp else "Δu")
    for a, name in zip(ax[2:], names, strict=True):
        a.plot(result.t, result.state(name), color="tab:green")
        unit = units.get(name, "")
        a.set_ylabel(f"{name} [{unit}]" if unit else name)
        a.set_title(long.get(name, ""), fontsize=8, loc="left")
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[-1].set_xlabel("time [s]")
    if all(st.value == "nominal" for st in result.status):  # no controller: no hold to name
        title = f"production loop alone ({result.mode.value} plant)"
    else:
        title = f"reconfigured loop ({result.mode.value} plant, {result.hold.value} hold)"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
