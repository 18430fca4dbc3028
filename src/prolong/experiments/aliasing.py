"""(6.8): the highest reference frequency that can be reconfigured, f_ub = 1/(2 Ts)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._common import pair, sine
from prolong.experiments.base import Comparison, ExperimentResult
from prolong.simulation.references import nyquist_bound_hz

ID, TITLE, SECTION = "Equation 6.8", "Aliasing bound of the reconfiguration", "6.3.3"


@dataclass(frozen=True)
class Config:
    frequencies_hz: tuple[float, ...]
    duration_s: float


FULL = Config((1.0, 5.0, 12.5, 20.0, 24.0), 1.5)
QUICK = Config((5.0, 20.0), 1.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    comps = [
        Comparison(
            "f_ub at Ts = 0.02 s",
            25.0,
            nyquist_bound_hz(0.02),
            "Hz",
            "(6.8), §7.2.2.2",
            "0.02 s is the production controller's update period",
        ),
        Comparison("f_ub at Ts = 0.05 s (§7.5)", 10.0, nyquist_bound_hz(0.05), "Hz", "(6.8)"),
    ]
    eta = []
    for f in config.frequencies_hz:  # small amplitude: the current limit is not the story here
        eta.append(pair(sine(f, 5.0), rho=1e5, duration=config.duration_s, t_from=0.5).eta)
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={
            "eta_vs_frequency": {
                "frequency_hz": np.array(config.frequencies_hz),
                "eta": np.array(eta),
            }
        },
        notes="Below f_ub the adjustment can follow the reference; η at 5 deg amplitude shows "
        "how the benefit fades as the reference approaches f_ub (two samples per period).",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    return []
