"""Fig. 7.5: position and motor current before and after the MPC, 2 Hz, 60 deg, high ρ."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._common import DEG, Pair, pair, sine, window
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = "Figure 7.5", "Position and current before/after reconfiguration", "7.2.3.2"


@dataclass(frozen=True)
class Config:
    duration_s: float


FULL, QUICK = Config(4.0), Config(2.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    disc = pair(sine(), mode="discrete", hold="zoh", rho=1e5, duration=config.duration_s)
    cont = pair(sine(), mode="continuous", hold="foh", rho=1e5, duration=config.duration_s)
    zoh = pair(sine(), mode="continuous", hold="zoh", rho=1e5, duration=config.duration_s)
    comps = [
        Comparison("η_high, matched discrete plant (ZOH)", 0.19, disc.eta, "", "§7.2.3.2"),
        Comparison(
            "η_high, continuous plant, FOH (prolong's design)", 0.19, cont.eta, "", "§7.2.3.2"
        ),
        Comparison(
            "η_high, continuous plant, ZOH as printed",
            0.19,
            zoh.eta,
            "",
            "§7.2.3.2",
            "every ZOH step of Δu kicks the current loop",
        ),
        Comparison(
            "mean-square current reduction on the fine grid, continuous, ZOH",
            None,
            _fine(zoh),
            "",
            "(7.4) between samples",
            "the kicks fall between the samples η is defined on",
        ),
        Comparison(
            "mean-square current reduction on the fine grid, continuous, FOH",
            None,
            _fine(cont),
            "",
            "(7.4) between samples",
        ),
    ]
    w = window(cont.reconfigured, config.duration_s - 1.0)
    n, r = cont.nominal, cont.reconfigured
    cols = {
        "t_s": r.t[w],
        "reference_deg": r.r[w] / DEG,
        "u_deg": r.u[w] / DEG,
        "theta_l_nominal_deg": n.x[w, 3] / DEG,
        "theta_l_reconfigured_deg": r.x[w, 3] / DEG,
        "i_m_nominal_A": n.x[w, 0],
        "i_m_reconfigured_A": r.x[w, 0],
    }
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"reconfiguration": cols},
        notes="The matched discrete case reproduces η ≈ 0.19. On the continuous plant the "
        "printed ZOH form heats the motor more: η, on the MPC's samples as (7.2)-(7.4) "
        "define it, is slightly negative, and the mean-square current on the fine grid rises "
        "by 18 % (the kicks of each ZOH step fall between the samples). prolong's FOH hold and "
        "prediction recover η ≈ 0.17 (0.18 on the fine grid).",
    )


def _fine(p: Pair) -> float:
    """1 - mean(i²)_reconf / mean(i²)_nominal over the whole fine grid (what the winding
    heats with), beside η, which (7.2)-(7.4) define on the MPC's samples."""
    return 1.0 - p.reconfigured.mean_square(0, p.t_from) / p.nominal.mean_square(0, p.t_from)


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    c = result.tables["reconfiguration"]
    t = c["t_s"]
    fig = line_figure(
        [
            Panel(
                [
                    Series(t, c["reference_deg"], "reference r", "--", "0.5"),
                    Series(t, c["theta_l_nominal_deg"], "θ_ℓ nominal", color="C0"),
                    Series(t, c["u_deg"], "u = r + Δu", ":", "C3"),
                    Series(t, c["theta_l_reconfigured_deg"], "θ_ℓ reconfigured", color="C1"),
                ],
                "time [s]",
                "actuator position [deg]",
                "(a) actuator position",
                hlines=[(60.0, "±60 deg limit"), (-60.0, "")],
                legend="upper right",
            ),
            Panel(
                [
                    Series(t, c["i_m_nominal_A"], "nominal", color="C0"),
                    Series(t, c["i_m_reconfigured_A"], "reconfigured (FOH)", color="C1"),
                ],
                "time [s]",
                "motor current i_m [A]",
                "(b) motor current",
                legend="upper right",
            ),
        ],
        title=f"{ID}: 2 Hz, 60 deg, continuous plant, high ρ",
        sharex=True,
    )
    return save_png_svg(fig, outdir / "figure_7_5")
