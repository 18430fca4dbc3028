"""Fig. 7.10: position, adjustment and motor current with 95% uncertainty bounds (7.13)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._common import DEG, pair, sine, window
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = "Figure 7.10", "Current with 95% uncertainty bounds", "7.6"


@dataclass(frozen=True)
class Config:
    duration_s: float
    error: float = 0.395


FULL, QUICK = Config(3.0), Config(2.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    p = pair(sine(), rho=1e5, duration=config.duration_s)
    r = p.reconfigured
    w = window(r, config.duration_s - 0.5)
    i = r.x[w, 0]
    e = config.error
    cols = {
        "t_s": r.t[w],
        "reference_deg": r.r[w] / DEG,
        "u_deg": r.u[w] / DEG,
        "delta_u_deg": r.delta_u[w] / DEG,
        "i_m_A": i,
        "i_m_upper_A": (1 + e) * i,
        "i_m_lower_A": (1 - e) * i,
    }
    comps = [
        Comparison("lower bound factor", 0.605, 1 - e, "", "(7.13)"),
        Comparison("upper bound factor", 1.395, 1 + e, "", "(7.13)"),
        Comparison(
            "peak reconfigured current, upper bound",
            None,
            float(np.abs((1 + e) * i).max()),
            "A",
            "Fig. 7.10c",
        ),
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"bounds": cols},
        notes="The band is (7.13) as printed, from e = 1.96 × 0.2014; see "
        "Figure 7.9 for what Table D.1 supports.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.experiments._panels import setpoint_panels
    from prolong.plotting.figures import Band, Series, line_figure, save_png_svg

    c = result.tables["bounds"]
    t = c["t_s"]
    lo = np.minimum(c["i_m_lower_A"], c["i_m_upper_A"])
    hi = np.maximum(c["i_m_lower_A"], c["i_m_upper_A"])
    panels = setpoint_panels(
        c,
        [Series(t, c["i_m_A"], "estimated current", color="C1")],
        "(c) motor current with 95% bounds",
        [Band(t, lo, hi, "95% bounds (7.13)", "C1", 0.25)],
    )
    fig = line_figure(panels, title=f"{ID}: 2 Hz, 60 deg, high ρ", sharex=True)
    return save_png_svg(fig, outdir / "figure_7_10")
