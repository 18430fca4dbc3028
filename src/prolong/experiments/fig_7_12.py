"""Fig. 7.12: an aperiodic reference, its adjustment and the motor current (§7.7.2)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._common import DEG, pair, window
from prolong.experiments.base import Comparison, ExperimentResult
from prolong.simulation.references import Aperiodic

ID, TITLE, SECTION = "Figure 7.12", "Aperiodic reference: adjustment and current", "7.7.2"


@dataclass(frozen=True)
class Config:
    duration_s: float
    seed: int = 0
    bandwidth_hz: float = 3.0


FULL, QUICK = Config(22.0), Config(6.0)


def reference(config: Config) -> Aperiodic:
    return Aperiodic(amplitude=60 * DEG, bandwidth_hz=config.bandwidth_hz, seed=config.seed)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    p = pair(reference(config), rho=1e5, duration=config.duration_s, t_from=2.0)
    r, n = p.reconfigured, p.nominal
    w = window(r, max(2.0, config.duration_s - 6.0))
    cols = {
        "t_s": r.t[w][::4],
        "reference_deg": r.r[w][::4] / DEG,
        "u_deg": r.u[w][::4] / DEG,
        "delta_u_deg": r.delta_u[w][::4] / DEG,
        "i_m_nominal_A": n.x[w, 0][::4],
        "i_m_reconfigured_A": r.x[w, 0][::4],
    }
    comps = [
        Comparison(
            "η for large ρ",
            0.185,
            p.eta,
            "",
            "§7.7.2",
            "a different signal: Fig. 7.12a's profile is not given",
        )
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"aperiodic": cols},
        notes="prolong's profile is six seeded sinusoids up to 3 Hz with "
        "|r| <= 60 deg; η differs from the printed one because the "
        "signal does.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.experiments._panels import setpoint_panels
    from prolong.plotting.figures import Series, line_figure, save_png_svg

    c = result.tables["aperiodic"]
    t = c["t_s"]
    currents = [
        Series(t, c["i_m_nominal_A"], "nominal", color="C0"),
        Series(t, c["i_m_reconfigured_A"], "reconfigured", color="C1"),
    ]
    fig = line_figure(
        setpoint_panels(c, currents, "(c) motor current"), title=f"{ID}: {TITLE}", sharex=True
    )
    return save_png_svg(fig, outdir / "figure_7_12")
