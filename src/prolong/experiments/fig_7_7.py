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
    # the same run with (7.8)'s printed Q = 1.778e-4 = 1/75²: ρ hardly climbs
    _, _, hist75 = supervised(config.duration_s, config.seed, 75.0)
    rho75 = np.array([h.rho for h in hist75])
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
            "ρ at the end with (7.8)'s printed Q = 1.778e-4 (75 A)",
            75.0,
            float(rho75[-1]),
            "",
            "§7.4, (7.8), Fig. 7.7a",
            "not reproducible: with this Q, η gains less than ε_η per unit step of ρ",
        ),
        Comparison(
            "η at the end with (7.8)'s printed Q",
            None,
            float(hist75[-1].eta),
            "",
            "(7.8), (7.10)",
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
            "supervisor_q_7_8": {
                "t_s": np.array([h.t for h in hist75]),
                "rho": rho75,
                "eta": np.array([h.eta for h in hist75]),
            },
        },
        notes="Fig. 7.7 is NOT reproducible with the Q the dissertation prints. With (7.8)'s "
        "Q = 1.778e-4 (the current normalized by 75 A) and Table 7.2's law, η gains less than "
        "ε_η = 1e-3 per unit step of ρ, so (7.10) never climbs: ρ ends near "
        f"{rho75[-1]:.3g} with η = {hist75[-1].eta:.2g} (second row). Only with the current "
        "normalized by Table 7.1's 20 A (prolong's default, 14 times the weight) does ρ climb "
        "by γ_ρ = 1 per evaluation (N = 25 samples) while η gains at least ε_η, then wander "
        "near 86 against the printed ≈ 75: a match of where η(ρ) flattens under another Q, "
        "not a reproduction. Both runs are in the CSVs (supervisor, supervisor_q_7_8). "
        "A second inconsistency: (7.10) does not read the RUL, so with a mission the loop can "
        "reach it climbs past the ρ that meets it, where Definition 4.4's (4.18) requires "
        "Γ < 0; this run's mission (1e5 h) is out of reach, so it does not show here "
        "(law = 'rul_tracking' is (4.18) whole; see docs/supervisor.md).",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    c, d = result.tables["rho"], result.tables["delta_u"]
    q = result.tables["supervisor_q_7_8"]
    fig = line_figure(
        [
            Panel(
                [
                    Series(c["t_s"], c["rho"], "ρ, Q by 20 A (prolong)", color="C2"),
                    Series(q["t_s"], q["rho"], "ρ, (7.8)'s Q (75 A)", color="C7", width=0.9),
                ],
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
