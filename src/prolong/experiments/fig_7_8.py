"""Fig. 7.8: position and motor current before and after, with parameter adaptation."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.analysis.efficiency import efficiency
from prolong.experiments._adaptation import supervised
from prolong.experiments._common import DEG, window
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = "Figure 7.8", "Position and current with parameter adaptation", "7.4"


@dataclass(frozen=True)
class Config:
    duration_s: float
    seed: int = 0


FULL, QUICK = Config(60.0), Config(12.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    nominal, rec, _ = supervised(config.duration_s, config.seed)
    t_from = config.duration_s - 1.0
    eta = efficiency(nominal, rec, state=0, t_from=t_from)
    w = window(rec, t_from)
    cols = {
        "t_s": rec.t[w],
        "reference_deg": rec.r[w] / DEG,
        "theta_l_nominal_deg": nominal.x[w, 3] / DEG,
        "theta_l_adapted_deg": rec.x[w, 3] / DEG,
        "i_m_nominal_A": nominal.x[w, 0],
        "i_m_adapted_A": rec.x[w, 0],
    }
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        [Comparison("η over the last second, adapted ρ", None, eta, "", "§7.4")],
        quick=config.duration_s < 45,
        tables={"adapted": cols},
        notes="With ρ near the knee of η(ρ) the adjustment gives up some of the high-ρ η (0.18) "
        "for a smaller set-point change.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    c = result.tables["adapted"]
    t = c["t_s"]
    fig = line_figure(
        [
            Panel(
                [
                    Series(t, c["reference_deg"], "reference", "--", "0.5"),
                    Series(t, c["theta_l_nominal_deg"], "θ_ℓ nominal", color="C0"),
                    Series(t, c["theta_l_adapted_deg"], "θ_ℓ adapted", color="C1"),
                ],
                "time [s]",
                "actuator position [deg]",
                "(a) actuator position",
                legend="upper right",
            ),
            Panel(
                [
                    Series(t, c["i_m_nominal_A"], "nominal", color="C0"),
                    Series(t, c["i_m_adapted_A"], "adapted", color="C1"),
                ],
                "time [s]",
                "motor current [A]",
                "(b) motor current",
                legend="upper right",
            ),
        ],
        title=f"{ID}: {TITLE}",
        sharex=True,
    )
    return save_png_svg(fig, outdir / "figure_7_8")
