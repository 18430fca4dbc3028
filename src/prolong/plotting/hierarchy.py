"""Figures of a run over channels and mission phases (:mod:`prolong.app.hierarchy`)."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from prolong.simulation.labels import SignalLabels

__all__ = ["plot_allocation", "plot_channels"]


def plot_channels(outcome: Any) -> Figure:
    """Per channel: the fault driver over the final stage's steady window (first phase),
    and the life consumed over the mission (worst case, from each phase's damage rate,
    weighted by its fraction) against the hazard zone's lower edge and the mission."""
    s = outcome.scenario
    driver = s.driver
    n = len(outcome.channels)
    fig, axes = plt.subplots(n, 2, figsize=(11, 2.6 * n + 0.6), squeeze=False)
    T = outcome.t_mission_h
    for i, ch in enumerate(outcome.channels):
        first = outcome.runs[i][0]
        res = first.reconfigured
        lab = SignalLabels.of(res, s.system)
        j = s.system.index(driver)
        k = res.t >= first.steady_from_s
        scale, unit = lab.scale(s.system.unit(driver))
        ax = axes[i][0]
        ax.plot(res.t[k], res.x[k, j] * scale, lw=0.9, color="C1", label="reconfigured")
        nom = first.nominal
        kn = nom.t >= first.steady_from_s
        ax.plot(nom.t[kn], nom.x[kn, j] * scale, lw=0.7, color="0.6", label="nominal")
        ax.set_ylabel(f"{driver} [{unit}]" if unit else driver)
        phase = outcome.phases[0].phase.name
        where = f" ({phase})" if len(outcome.phases) > 1 else ""
        ax.set_title(
            f"{ch.name}{where}: share {ch.share:.3f}, damage {ch.initial_damage:g}", fontsize=9
        )
        ax.legend(fontsize=7, loc="upper right")
        ax = axes[i][1]
        hours = np.linspace(0.0, 1.25 * max(T, min(ch.t_rul_lb_h, 4 * T)), 200)
        L0 = ch.initial_damage
        zone = first.rul_reconfigured.zone
        rate_lb = (zone.lower - L0) / ch.t_rul_lb_h if ch.t_rul_lb_h > 0 else np.inf
        ax.plot(hours, L0 + rate_lb * hours, color="C3", label="worst case (t_RUL(lb))")
        ax.axhline(zone.lower, color="k", lw=0.8, ls="--", label="H_lb")
        ax.axvline(T, color="C0", lw=0.8, ls=":", label="mission")
        ax.set_ylim(0.0, 1.1 * zone.upper)
        ax.set_ylabel("life consumed L")
        met = "met" if ch.mission_met else "missed"
        ax.set_title(f"t_RUL(lb) = {ch.t_rul_lb_h:,.0f} h: mission {met}", fontsize=9)
        ax.legend(fontsize=7, loc="lower right")
    axes[-1][0].set_xlabel("time [s]")
    axes[-1][1].set_xlabel("mission time [h]")
    fig.suptitle(f"level: {outcome.level}", fontsize=10)
    fig.tight_layout()
    return fig


def plot_allocation(outcome: Any) -> Figure:
    """The shares over the run's stages, and each phase's demand scale."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.4))
    stages = outcome.stages
    D = float(outcome.scenario.config.simulation.duration_s)
    t = [st.t_start for st in stages] + [stages[-1].t_start + D]
    for i, ch in enumerate(outcome.channels):
        shares = [st.shares[i] for st in stages]
        a.step(t, shares + shares[-1:], where="post", label=ch.name)
    for st in stages[1:]:
        a.axvline(st.t_start, color="0.7", lw=0.7)
        a.text(st.t_start, 1.0, f" {st.tier}", fontsize=7, va="top", rotation=90)
    a.set_ylim(0.0, 1.05)
    a.set_xlabel("time [s] (stages of the escalation)")
    a.set_ylabel("share of the command")
    a.legend(fontsize=8)
    names = [p.phase.name for p in outcome.phases]
    x = np.arange(len(names))
    b.bar(x, outcome.scales, width=0.5, color="C2", label="scale")
    b.set_xlim(-0.75, len(names) - 0.25)
    b.scatter(
        x,
        [p.phase.min_scale for p in outcome.phases],
        color="k",
        marker="_",
        s=400,
        label="min_scale",
        zorder=3,
    )
    b.set_xticks(
        x,
        [f"{n}\n(priority {p.phase.priority})" for n, p in zip(names, outcome.phases, strict=True)],
        fontsize=8,
    )
    b.set_ylim(0.0, 1.1)
    b.set_ylabel("demand scale")
    b.legend(fontsize=8, loc="lower right")
    fig.suptitle(f"level: {outcome.level}", fontsize=10)
    fig.tight_layout()
    return fig
