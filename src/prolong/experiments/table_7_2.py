"""Table 7.2: parameters of the adaptation function (7.10)-(7.11)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments.base import Comparison, ExperimentResult
from prolong.supervision.adaptation import InflectionSearch

ID, TITLE, SECTION = "Table 7.2", "Adaptation function parameters", "7.4"


@dataclass(frozen=True)
class Config:
    """Nothing to configure."""


FULL = QUICK = Config()


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    law = InflectionSearch()
    rows = [
        ("ρ_min", 1.0, law.rho_min),
        ("ρ_max", 1e5, law.rho_max),
        ("γ_ρ", 1.0, law.gain),
        ("σ_ϖ²", 1e-2, law.variance),
        ("ε_η", 1e-3, law.threshold),
    ]
    comps = [Comparison(n, p, o, "", "Table 7.2", "prolong's default") for n, p, o in rows]
    comps.append(
        Comparison(
            "N (evaluation period)",
            None,
            25.0,
            "samples",
            "(7.10)",
            "not given; prolong uses one 2 Hz period at Ts = 0.02 s",
        )
    )
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={
            "parameters": {
                "name": np.array([r[0] for r in rows]),
                "value": np.array([r[2] for r in rows]),
            }
        },
        notes="The defaults of prolong.supervision.InflectionSearch are Table 7.2. The table "
        "does not give the evaluation period N of (7.10).",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    return []
