"""§7.2.3.1 and (7.19): steady state of the EMA per unit reference and per unit load."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments._common import PLANT
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = (
    "Section 7.2.3.1",
    "Steady state per rad and per in*lbf (7.5, 7.19)",
    "7.2.3.1, 7.8",
)


@dataclass(frozen=True)
class Config:
    """Nothing to configure."""


FULL = QUICK = Config()


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    per_rad, per_load = PLANT.steady_state_gains()
    g, h = per_rad[:, 0], per_load[:, 0]
    names = PLANT.state_names
    printed_rad = [0, 8, 0, 1, 0]
    printed_load = [1.51e-1, -1.10e-3, 0, -1.00e-4, 0]
    comps = [
        Comparison(f"x̄/θ_ref: {n}", p, float(v), "per rad", "(7.5)")
        for n, p, v in zip(names, printed_rad, g, strict=True)
    ]
    comps += [
        Comparison(
            f"x̄/T_load: {n}",
            p,
            float(v),
            "per in*lbf",
            "(7.19)",
            "Table D.1 gives θ_m/8 - 1/k_cs" if n == "theta_l" else "",
        )
        for n, p, v in zip(names, printed_load, h, strict=True)
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"steady_state": {"state": np.array(names), "per_rad": g, "per_inlbf": h}},
        notes="Every entry holds except θ_ℓ per in*lbf: (7.19) prints -1.00e-4 rad, Table D.1 "
        "gives -1.39e-4 (the motor position's -1.09e-3 divided by the gear ratio 8, minus "
        "the coupling compliance 1/k_cs).",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    return []
