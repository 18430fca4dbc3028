"""Fig. 7.16: RUL lower bound, its change and RLI vs load torque (§7.8)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments import table_7_3
from prolong.experiments._loads import sweep
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = "Figure 7.16", "RUL, ΔRUL and RLI vs actuator load", "7.8"


@dataclass(frozen=True)
class Config:
    loads_inlbf: tuple[float, ...]
    duration_s: float


FULL = Config(tuple(np.round(np.logspace(-1, 2, 13), 4)), 4.0)
QUICK = Config((0.1, 5.18, 22.3, 61.1, 100.0), 2.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    loads = tuple(sorted(set(config.loads_inlbf)))
    s = sweep(loads, config.duration_s)
    pi = np.array([table_7_3.printed_inputs(x) for x in loads])
    comps = [
        Comparison(
            "RLI spread 0.1-61 in*lbf (end to end)",
            0.112 - 0.105,
            float(s.rli[0] - np.interp(61.1, s.loads_inlbf, s.rli)),
            "",
            "Table 7.3",
            "RLI nearly constant with the load, as printed",
        )
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={
            "rul_vs_load": {
                "load_inlbf": s.loads_inlbf,
                "t_rul_h": s.t_rul_lb_nominal_h,
                "t_rul_star_h": s.t_rul_lb_reconfigured_h,
                "delta_t_rul_h": s.delta_t_rul_h,
                "rli": s.rli,
                "printed_inputs_t_rul_h": pi[:, 0],
                "printed_inputs_t_rul_star_h": pi[:, 1],
                "printed_inputs_rli": pi[:, 2],
            }
        },
        notes="Solid: prolong end to end (simulated currents, continuous plant, FOH, ρ = 1e5); "
        "dotted: the dissertation's inputs; markers: Table 7.3.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    c = result.tables["rul_vs_load"]
    T = c["load_inlbf"]
    pl = np.array(table_7_3.LOADS)
    pr = np.array([table_7_3.PRINTED[x] for x in table_7_3.LOADS])
    fig = line_figure(
        [
            Panel(
                [
                    Series(T, c["t_rul_h"], "t_RUL (prolong)", "-", "C0"),
                    Series(T, c["t_rul_star_h"], "t*_RUL (prolong)", "-", "C1"),
                    Series(T, c["printed_inputs_t_rul_h"], "t_RUL (printed inputs)", ":", "C0"),
                    Series(
                        T, c["printed_inputs_t_rul_star_h"], "t*_RUL (printed inputs)", ":", "C1"
                    ),
                    Series(pl, pr[:, 0], "t_RUL (Table 7.3)", "o", "C0"),
                    Series(pl, pr[:, 1], "t*_RUL (Table 7.3)", "s", "C1"),
                ],
                "load torque [in*lbf]",
                "RUL lower bound [h]",
                "(a) lower RUL bound",
                xscale="log",
                legend="lower left",
            ),
            Panel(
                [
                    Series(T, c["delta_t_rul_h"], "prolong", "-", "C2"),
                    Series(pl, pr[:, 2], "Table 7.3", "o", "C2"),
                ],
                "load torque [in*lbf]",
                "Δt_RUL [h]",
                "(b) change in RUL",
                xscale="log",
                legend="lower left",
            ),
            Panel(
                [
                    Series(T, c["rli"], "prolong", "-", "C3"),
                    Series(T, c["printed_inputs_rli"], "printed inputs", ":", "C3"),
                    Series(pl, pr[:, 3], "Table 7.3", "o", "C3"),
                ],
                "load torque [in*lbf]",
                "RLI [-]",
                "(c) RLI",
                xscale="log",
                legend="lower left",
            ),
        ],
        title=f"{ID}: {TITLE}",
        sharex=True,
    )
    return save_png_svg(fig, outdir / "figure_7_16")
