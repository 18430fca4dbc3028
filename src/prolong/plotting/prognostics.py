"""Fig. 7.11-style life consumed vs prognostic horizon, and Fig. 7.7-style adaptation of ρ."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from prolong.prognostics.phm import RULPrediction
from prolong.simulation.closed_loop import ClosedLoopResult
from prolong.simulation.labels import SignalLabels
from prolong.supervision.supervisor import SupervisorRecord
from prolong.systems.roles import System

__all__ = ["plot_adaptation", "plot_life_consumed"]


def plot_life_consumed(
    nominal: RULPrediction,
    reconfigured: RULPrediction,
    *,
    t_mission_h: float | None = None,
    error: float | None = None,
    title: str = "",
) -> Figure:
    """Fault dimension (life consumed) vs prognostic horizon, before and after (Fig. 7.11):
    one panel per fault mode, each with its own hazard zone and RUL bounds.

    Solid: the worst case (the driver at the bound of the modeling error ``error``), dashed:
    the best case, dotted: the estimate without error; the hazard zone is shaded and each
    mode's bounds are marked where its curves enter and leave it. With several modes the
    plant's RUL (the first mode to fail) is in the title.
    """
    modes = len(nominal.modes)
    fig, axes = plt.subplots(modes, 1, figsize=(10.5, 5.0 + 3.2 * (modes - 1)), squeeze=False)
    bound = f"driver x (1 ± {error:.3g})" if error is not None else "driver bounds"
    for ax, before, after in zip(axes[:, 0], nominal.modes, reconfigured.modes, strict=True):
        zone = before.zone
        ends = [
            t
            for t in (before.estimate.t_ub, after.estimate.t_ub, t_mission_h or 0.0)
            if np.isfinite(t)
        ]
        t_max = 1.15 * max(ends) or 1.0
        h = np.linspace(0.0, t_max, 400)
        ax.axhspan(
            zone.lower,
            max(zone.upper, zone.lower * 1.002),
            color="C3",
            alpha=0.15,
            label=f"hazard zone [{zone.lower:g}, {zone.upper:.3g}]",
        )
        for pred, color, name, offset in (
            (before, "C0", "nominal", (-58, 6)),
            (after, "C1", "reconfigured", (6, -14)),
        ):
            ax.plot(h, pred.worst.at(h), color=color, lw=1.8, label=f"{name}: worst case ({bound})")
            ax.plot(h, pred.best.at(h), color=color, lw=1.4, ls="--", label=f"{name}: best case")
            ax.plot(
                h,
                pred.expected.at(h),
                color=color,
                lw=0.8,
                ls=":",
                label=f"{name}: estimated {pred.driver} (no modeling error)",
            )
            for t, y in ((pred.estimate.t_lb, zone.lower), (pred.estimate.t_ub, zone.upper)):
                if np.isfinite(t) and t <= t_max:
                    ax.plot([t], [y], "o", color=color, ms=5)
                    ax.annotate(
                        f"{t:,.0f} h",
                        (t, y),
                        textcoords="offset points",
                        xytext=offset,
                        fontsize=8,
                        color=color,
                    )
        if t_mission_h is not None:
            ax.axvline(
                t_mission_h, color="k", lw=1.0, ls="-.", label=f"mission {t_mission_h:,.0f} h"
            )
        ax.set_xlim(0, t_max)
        ax.set_ylim(0, 1.25 * zone.upper)
        ax.set_ylabel("life consumed L [-]")
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
        ax.set_title(f"{before.name} (driver {before.driver})", loc="left", fontsize=10)
    axes[-1, 0].set_xlabel("prognostic horizon [h]")
    head = title or "Life consumed vs prognostic horizon (Fig. 7.11)"
    if modes > 1:
        head += (
            f"; plant (first to fail): t_RUL(lb) {nominal.t_lb_h:,.0f} h nominal, "
            f"{reconfigured.t_lb_h:,.0f} h reconfigured"
        )
    fig.suptitle(head, fontsize=11)
    fig.tight_layout()
    return fig


def plot_adaptation(
    result: ClosedLoopResult,
    history: Sequence[SupervisorRecord],
    *,
    system: System | None = None,
    title: str = "",
) -> Figure:
    """(a) ρ over time, (b) the applied adjustment Δu, (c) predicted RUL bound and η (Fig. 7.7).

    Δu is shown in the set-point's display unit (``system``'s roles, else the run's units).
    """
    sp, sp_unit = SignalLabels.of(result, system).setpoint()
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    a, b, c = axes
    a.plot(result.t_k, result.rho_k, color="C2", lw=1.5)
    a.set_ylabel("adaptation parameter ρ [-]")
    a.set_title("(a) adaptation parameter", loc="left", fontsize=10)
    b.plot(result.t, result.delta_u * sp, color="C3", lw=0.8)
    b.set_ylabel(f"Δu [{sp_unit}]" if sp_unit else "Δu")
    b.set_title("(b) applied set-point adjustment", loc="left", fontsize=10)
    if history:
        t = [h.t for h in history]
        c.plot(t, [h.t_rul_lb_h for h in history], color="C0", lw=1.5, label="t_RUL(lb) [h]")
        c.set_ylabel("predicted t_RUL(lb) [h]")
        c2 = c.twinx()
        c2.plot(t, [h.eta for h in history], color="C1", lw=1.2, label="η (window)")
        c2.set_ylabel("η [-]", color="C1")
        c.legend(loc="upper left", fontsize=8)
        c2.legend(loc="lower right", fontsize=8)
    c.set_title("(c) supervisor's evidence", loc="left", fontsize=10)
    c.set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.6)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig
