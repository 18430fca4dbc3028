"""Fig. 7.6: η vs ρ for 60 deg sines of 0.5 to 8 Hz."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._common import mpc, pair, sine
from prolong.experiments.base import Comparison, ExperimentResult
from prolong.supervision.adaptation import inflection_rho

ID, TITLE, SECTION = "Figure 7.6", "η vs ρ for five sinusoidal references", "7.3"


@dataclass(frozen=True)
class Config:
    frequencies_hz: tuple[float, ...]
    rhos: tuple[float, ...]
    duration_s: float


FULL = Config((0.5, 1.0, 2.0, 4.0, 8.0), tuple(np.logspace(-1, 5, 25)), 3.0)
QUICK = Config((0.5, 2.0, 8.0), tuple(np.logspace(-1, 5, 9)), 1.5)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    rhos = np.array(config.rhos)
    cols: dict[str, np.ndarray] = {"rho": rhos}
    comps = []
    dips: dict[str, float] = {}
    controller = mpc("foh")
    for f in config.frequencies_hz:
        t_from = max(0.5, config.duration_s - 2.0 / f) if f < 1 else config.duration_s / 3
        duration = max(config.duration_s, t_from + 2.0 / f)
        eta = np.array(
            [
                pair(
                    sine(f), rho=float(r), duration=duration, t_from=t_from, controller=controller
                ).eta
                for r in rhos
            ]
        )
        cols[f"eta_{f:g}Hz"] = eta
        monotone = float(np.min(np.diff(eta)))
        if monotone < 0:
            dips[f"{f:g} Hz"] = monotone
        comps.append(
            Comparison(
                f"smallest step of η between neighbouring ρ, {f:g} Hz",
                None,
                monotone,
                "",
                "Fig. 7.6: dη/dρ >= 0",
            )
        )
        if f == 2.0:
            comps.append(Comparison("η at high ρ, 2 Hz", 0.19, float(eta[-1]), "", "§7.2.3.2"))
            comps.append(
                Comparison(
                    "ρ* by (7.9), 2 Hz",
                    None,
                    inflection_rho(rhos, eta),
                    "",
                    "(7.9)",
                    "the inflection of η(log ρ)",
                )
            )
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"eta_vs_rho": cols},
        notes=(
            "η rises with ρ and saturates at every frequency (continuous plant, FOH)"
            + (
                "; it is monotone at every frequency."
                if not dips
                else ", but not strictly: once saturated, the curve at "
                + ", ".join(f"{k} falls by {-v:.1g}" for k, v in dips.items())
                + " between neighbouring ρ (the smallest-step rows), a flat top with ripple "
                "where the dissertation draws it monotone."
            )
            + " Where the curves bend depends on the scale of Q: prolong normalizes by 20 A, "
            "(7.8) by 75 A."
        ),
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    c = result.tables["eta_vs_rho"]
    series = [
        Series(c["rho"], c[k], k.replace("eta_", "").replace("Hz", " Hz"), "o-")
        for k in c
        if k != "rho"
    ]
    fig = line_figure(
        [Panel(series, "adaptation parameter ρ [-]", "η [-]", xscale="log", legend="upper left")],
        title=f"{ID}: {TITLE}",
    )
    return save_png_svg(fig, outdir / "figure_7_6")
