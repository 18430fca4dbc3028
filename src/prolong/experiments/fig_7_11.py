"""Fig. 7.11: life consumed vs prognostic horizon, 2 Hz, 60 deg (§7.7.1)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._common import pair, sine
from prolong.experiments._rul import life_table, printed_inputs, render_life, rul_pair
from prolong.experiments.base import Comparison, ExperimentResult
from prolong.prognostics.hazard import pui, rli

ID, TITLE, SECTION = "Figure 7.11", "Life consumed vs prognostic horizon, sine", "7.7.1"


@dataclass(frozen=True)
class Config:
    duration_s: float


FULL, QUICK = Config(4.0), Config(2.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    printed = printed_inputs()
    b, a = printed.before, printed.after
    own = rul_pair(pair(sine(), rho=1e5, duration=config.duration_s, t_from=config.duration_s / 2))
    comps = [
        Comparison("Δt_RUL (printed inputs)", 617.8, a.t_lb_h - b.t_lb_h, "h", "§7.7.1"),
        Comparison(
            "ε_RUL (printed inputs)", 5393.0, b.estimate.width, "h", "§7.7.1", "fitted: sets H_ub"
        ),
        Comparison("ε*_RUL (printed inputs)", 5003.0, a.estimate.width, "h", "§7.7.1"),
        Comparison("RLI (printed inputs)", 0.116, rli(b.estimate, a.estimate), "", "§7.7.1"),
        Comparison(
            "PUI (printed inputs)",
            -0.080,
            pui(b.estimate, a.estimate),
            "",
            "§7.7.1",
            "the printed widths give -0.072",
        ),
        Comparison(
            "t_RUL(lb) nominal, end to end",
            None,
            own.before.t_lb_h,
            "h",
            "",
            "simulated 5.86 A RMS current",
        ),
        Comparison("Δt_RUL, end to end", 617.8, own.delta_h, "h", "§7.7.1"),
        Comparison("RLI, end to end", 0.116, own.rli, "", "§7.7.1"),
        Comparison("PUI, end to end", -0.080, own.pui, "", "§7.7.1"),
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"life_consumed": life_table(own)},
        notes="With §7.7.1's own inputs the printed numbers reproduce within "
        "a few percent (c0 from Table 7.3, H_ub from ε_RUL). End to end, "
        "prolong's simulated current is larger (5.86 A RMS) and its η "
        "0.174, so the RUL is shorter and the RLI larger.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    return render_life(
        result.tables["life_consumed"],
        outdir / "figure_7_11",
        f"{ID}: 2 Hz, 60 deg",
        "end to end: simulated currents with the 95% band",
    )
