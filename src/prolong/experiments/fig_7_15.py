"""Fig. 7.15: η_high vs load torque from 0.1 to 100 in*lbf (§7.8)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._loads import sweep
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = "Figure 7.15", "η_high vs actuator load", "7.8"


@dataclass(frozen=True)
class Config:
    loads_inlbf: tuple[float, ...]
    duration_s: float


FULL = Config((*np.round(np.logspace(-1, 2, 13), 4), 50.0), 4.0)
QUICK = Config((0.1, 10.0, 50.0, 100.0), 2.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    loads = tuple(sorted(set(config.loads_inlbf)))
    s = sweep(loads, config.duration_s)
    eta = dict(zip(s.loads_inlbf, s.eta, strict=True))
    comps = [
        Comparison("η at 0.1 in*lbf", 0.190, float(eta[min(loads)]), "", "§7.8"),
        Comparison("η at 50 in*lbf", 0.056, float(eta[50.0]), "", "§7.8"),
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"eta_vs_load": {"load_inlbf": s.loads_inlbf, "eta": s.eta}},
        notes="The load becomes significant above ~10 in*lbf, as printed (continuous plant, "
        "FOH, ρ = 1e5).",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    c = result.tables["eta_vs_load"]
    fig = line_figure(
        [
            Panel(
                [Series(c["load_inlbf"], c["eta"], "η_high", "o-")],
                "load torque T_load [in*lbf]",
                "η [-]",
                xscale="log",
            )
        ],
        title=f"{ID}: {TITLE}",
    )
    return save_png_svg(fig, outdir / "figure_7_15")
