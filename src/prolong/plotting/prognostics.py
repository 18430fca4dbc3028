"""Fig. 7.11-style life consumed vs prognostic horizon, and Fig. 7.7-style adaptation of ρ."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from prolong.plotting.closed_loop import SignalLabels
from prolong.prognostics.phm import RULPrediction
from prolong.simulation.closed_loop import ClosedLoopResult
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
    """Fault dimension (life consumed) vs prognostic horizon, before and after (Fig. 7.11),
    for the fault mode that limits the life.

    Solid: the worst case (the driver at the upper bound of the modeling error ``error``),
    dashed: the best case; the hazard zone is shaded and the RUL bounds are marked where
    the curves enter and leave it.
    """
    zone = nominal.zone
    t_max = 1.15 * max(nominal.t_ub_h, reconfigured.t_ub_h, t_mission_h or 0.0)
    h = np.linspace(0.0, t_max, 400)
    fig, ax = plt.subplots(figsize=(9, 5.5))
    ax.axhspan(
        zone.lower,
        max(zone.upper, zone.lower * 1.002),
        color="C3",
        alpha=0.15,
        label=f"hazard zone [{zone.lower:g}, {zone.upper:.3g}]",
    )
    cases = ((nominal, "C0", "nominal", (-58, 6)), (reconfigured, "C1", "reconfigured", (6, -14)))
    bound = f"driver x (1 + {error:.3g})" if error is not None else "upper driver bound"
    for pred, color, name, offset in cases:
        worst, expected, best = pred.life_consumed(h)
        ax.plot(h, worst, color=color, lw=1.8, label=f"{name}: worst case ({bound})")
        ax.plot(h, best, color=color, lw=1.4, ls="--", label=f"{name}: best case")
        ax.plot(
            h,
            expected,
            color=color,
            lw=0.8,
            ls=":",
            label=f"{name}: estimated {pred.first.driver} (no modeling error)",
        )
        for t, y in ((pred.t_lb_h, zone.lower), (pred.t_ub_h, zone.upper)):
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
        ax.axvline(t_mission_h, color="k", lw=1.0, ls="-.", label=f"mission {t_mission_h:,.0f} h")
    ax.set_xlim(0, t_max)
    ax.set_ylim(0, 1.25 * zone.upper)
    ax.set_xlabel("prognostic horizon [h]")
    ax.set_ylabel("life consumed L [-]")
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.legend(loc="upper left", fontsize=8)
    mode = nominal.first.name
    ax.set_title(title or f"Life consumed vs prognostic horizon (Fig. 7.11): {mode}", fontsize=11)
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
