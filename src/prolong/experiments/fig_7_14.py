"""Fig. 7.14: reconfiguration without load and under 50 in*lbf (§7.8)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._common import DEG, mpc, pair, sine, window
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = "Figure 7.14", "Reconfiguration at 0 and 50 in*lbf", "7.8"


@dataclass(frozen=True)
class Config:
    duration_s: float


FULL, QUICK = Config(4.0), Config(2.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    cosine = sine(phase=np.pi / 2)  # from the crest: no switch-on transient under load
    ctl = mpc("foh", current_limit=True)
    tables, comps = {}, []
    for torque, printed in ((0.0, 0.190), (50.0, 0.056)):
        p = pair(
            cosine,
            rho=1e5,
            duration=config.duration_s,
            t_from=config.duration_s / 2,
            torque=torque,
            controller=ctl,
        )
        w = window(p.reconfigured, config.duration_s - 1.0)
        r, n = p.reconfigured, p.nominal
        tables[f"load_{torque:g}"] = {
            "t_s": r.t[w],
            "reference_deg": r.r[w] / DEG,
            "theta_l_nominal_deg": n.x[w, 3] / DEG,
            "theta_l_reconfigured_deg": r.x[w, 3] / DEG,
            "i_m_nominal_A": n.x[w, 0],
            "i_m_reconfigured_A": r.x[w, 0],
        }
        comps.append(Comparison(f"η at {torque:g} in*lbf", printed, p.eta, "", "§7.8"))
        if torque:
            comps.append(
                Comparison(
                    "mean current offset at 50 in*lbf", 7.56, float(np.mean(n.x[w, 0])), "A", "§7.8"
                )
            )
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables=tables,
        notes="The load offsets the current by 0.151 A per in*lbf, which no "
        "set-point adjustment removes, so η falls.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    panels = []
    for key, name in (("load_0", "0 in*lbf"), ("load_50", "50 in*lbf")):
        c = result.tables[key]
        t = c["t_s"]
        panels.append(
            Panel(
                [
                    Series(t, c["reference_deg"], "reference", "--", "0.5"),
                    Series(t, c["theta_l_nominal_deg"], "nominal", color="C0"),
                    Series(t, c["theta_l_reconfigured_deg"], "reconfigured", color="C1"),
                ],
                "time [s]",
                "position [deg]",
                f"position, {name}",
                legend="upper right",
            )
        )
        panels.append(
            Panel(
                [
                    Series(t, c["i_m_nominal_A"], "nominal", color="C0"),
                    Series(t, c["i_m_reconfigured_A"], "reconfigured", color="C1"),
                ],
                "time [s]",
                "motor current [A]",
                f"motor current, {name}",
                legend="upper right",
            )
        )
    fig = line_figure(panels, title=f"{ID}: {TITLE}", panel_height=2.6)
    return save_png_svg(fig, outdir / "figure_7_14")
