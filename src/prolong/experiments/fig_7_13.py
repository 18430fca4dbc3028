"""Fig. 7.13: life consumed vs horizon for the aperiodic profile played as a repeated sequence."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments import fig_7_12
from prolong.experiments._common import pair
from prolong.experiments._rul import life_table, render_life, rul_pair
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = "Figure 7.13", "Life consumed vs horizon, repeated aperiodic profile", "7.7.2"


@dataclass(frozen=True)
class Config:
    duration_s: float


FULL, QUICK = Config(22.0), Config(6.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    ref = fig_7_12.reference(fig_7_12.Config(config.duration_s))
    rp = rul_pair(pair(ref, rho=1e5, duration=config.duration_s, t_from=2.0))
    comps = [
        Comparison("Δt_RUL", 270.9, rp.delta_h, "h", "§7.7.2"),
        Comparison("ε_RUL", 3305.0, rp.before.estimate.width, "h", "§7.7.2"),
        Comparison("ε*_RUL", 3107.0, rp.after.estimate.width, "h", "§7.7.2"),
        Comparison("RLI", 0.032, rp.rli, "", "§7.7.2"),
        Comparison("PUI", -0.060, rp.pui, "", "§7.7.2"),
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"life_consumed": life_table(rp)},
        notes="The window after the start is treated as the repeated "
        "sequence. prolong's profile draws less current than the "
        "sine (2.2 A RMS), so the Arrhenius law rewards the cut less: "
        "RLI well below the sine's, as the dissertation finds, though "
        "the numbers belong to a different signal.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    return render_life(
        result.tables["life_consumed"],
        outdir / "figure_7_13",
        f"{ID}: {TITLE}",
        "repeated aperiodic sequence",
    )
