"""Fig. 7.3: motor current under ramp references of 10 to 50 rad/s."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._common import PLANT
from prolong.experiments.base import Comparison, ExperimentResult
from prolong.systems.discretize import simulate

ID, TITLE, SECTION = "Figure 7.3", "Motor current vs time for ramp references", "7.2.3.2"


@dataclass(frozen=True)
class Config:
    slopes_rad_s: tuple[float, ...]
    duration_s: float
    dt: float


FULL = Config((10.0, 20.0, 30.0, 40.0, 50.0), 0.5, 2e-5)
QUICK = Config((10.0, 30.0, 50.0), 0.3, 1e-4)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    t = np.arange(0.0, config.duration_s, config.dt)
    cols: dict[str, np.ndarray] = {"t_s": t}
    final = []
    for s in config.slopes_rad_s:
        x = simulate(PLANT, t, s * t)
        cols[f"i_m_A_slope_{s:g}"] = x[:, 0]
        final.append(x[-1, 0])
    per_slope = float(np.polyfit(config.slopes_rad_s, final, 1)[0])
    comps = [
        Comparison(
            "current per rad/s of ramp slope",
            1.8,
            per_slope,
            "A/(rad/s)",
            "§7.2.3.2",
            "steady ramp: i_m = (8 b_m + b_l/8) s / k_t",
        )
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"ramp_current": cols},
        notes="Linear in the slope, as printed, but 0.60 A per rad/s with "
        "Table D.1 rather than 1.8 A: the steady ramp current balances "
        "only the motor and load damping, (8 b_m + b_l/8)/k_t.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    c = result.tables["ramp_current"]
    series = [
        Series(c["t_s"], c[k], k.replace("i_m_A_slope_", "slope ") + " rad/s")
        for k in c
        if k != "t_s"
    ]
    fig = line_figure([Panel(series, "time [s]", "motor current i_m [A]")], title=f"{ID}: {TITLE}")
    return save_png_svg(fig, outdir / "figure_7_3")
