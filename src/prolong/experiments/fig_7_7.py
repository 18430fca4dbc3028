"""Fig. 7.7: the adaptation parameter and the applied adjustment under (7.10)-(7.11)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._adaptation import supervised
from prolong.experiments._common import DEG
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = "Figure 7.7", "Adaptation parameter and set-point adjustment", "7.4"


@dataclass(frozen=True)
class Config:
    duration_s: float
    seed: int = 0


FULL, QUICK = Config(60.0), Config(12.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    _, rec, hist = supervised(config.duration_s, config.seed)
    rho = np.array([h.rho for h in hist])
    t = np.array([h.t for h in hist])
    settled = rho[t >= 0.8 * t[-1]]
    comps = [
        Comparison(
            "ρ where the adaptation settles",
            75.0,
            float(np.mean(settled)),
            "",
            "§7.4, Fig. 7.7a",
            "quick mode stops before it settles" if config.duration_s < 45 else "",
        ),
        Comparison(
            "largest |Δu| at the end",
            None,
            float(np.abs(rec.delta_u[rec.t >= rec.t[-1] - 1.0]).max()) / DEG,
            "deg",
            "Fig. 7.7b",
        ),
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        quick=config.duration_s < 45,
        tables={
            "rho": {"t_s": rec.t_k, "rho": rec.rho_k},
            "delta_u": {"t_s": rec.t[::5], "delta_u_deg": rec.delta_u[::5] / DEG},
            "supervisor": {
                "t_s": t,
                "rho": rho,
                "eta": np.array([h.eta for h in hist]),
                "t_rul_lb_h": np.array([h.t_rul_lb_h for h in hist]),
            },
        },
        notes="ρ climbs by γ_ρ = 1 per evaluation (N = 25 samples) while η still gains at "
        "least ε_η = 1e-3, then wanders: ≈ 86 against the printed ≈ 75. The scales differ "
        "(Q normalized by 20 A here, 75 A in (7.8): the same ρ weighs the current 14 times "
        "more here), so the agreement is a coincidence of where η(ρ) flattens.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    c, d = result.tables["rho"], result.tables["delta_u"]
    fig = line_figure(
        [
            Panel(
                [Series(c["t_s"], c["rho"], "ρ", color="C2")],
                "time [s]",
                "ρ [-]",
                "(a) adaptation parameter",
            ),
            Panel(
                [Series(d["t_s"], d["delta_u_deg"], "Δu", color="C3", width=0.7)],
                "time [s]",
                "Δu [deg]",
                "(b) applied set-point adjustment",
                hlines=[(5.0, "±5 deg"), (-5.0, "")],
            ),
        ],
        title=f"{ID}: 2 Hz, 60 deg, Table 7.2",
        sharex=True,
    )
    return save_png_svg(fig, outdir / "figure_7_7")
