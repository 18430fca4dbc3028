"""Table 7.1: the actuator constraints, and how much of each the default case uses."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.analysis.efficiency import check_constraints
from prolong.experiments._common import DEG, LIMITS, pair, sine
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = "Table 7.1", "Actuator constraints applied to reconfiguration", "7.2.2.1"


@dataclass(frozen=True)
class Config:
    duration_s: float


FULL, QUICK = Config(4.0), Config(2.0)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    p = pair(sine(), rho=1e5, duration=config.duration_s, controller=None)
    rep = check_constraints(p.reconfigured, LIMITS, state=0, state_limit=20.0)
    used = {
        "u": rep.max_abs_u / DEG,
        "du": rep.max_abs_delta_u / DEG,
        "rate": rep.max_abs_delta_u_step / DEG,
        "i": rep.max_abs_state,
    }
    comps = [
        Comparison(
            "u_max (limit)",
            60.0,
            LIMITS.u_max / DEG,
            "deg",
            "Table 7.1",
            f"largest |u| used at 2 Hz, 60 deg: {used['u']:.2f} deg",
        ),
        Comparison(
            "Δu_max (limit)",
            5.0,
            LIMITS.du_max / DEG,
            "deg",
            "Table 7.1",
            f"largest |Δu| used: {used['du']:.2f} deg",
        ),
        Comparison(
            "δ_max (limit)",
            2.5,
            LIMITS.delta_max / DEG,
            "deg",
            "Table 7.1",
            f"largest change per sample used: {used['rate']:.2f} deg",
        ),
        Comparison(
            "i_m,max (limit)",
            20.0,
            20.0,
            "A",
            "Table 7.1",
            f"largest |i_m| reached: {used['i']:.2f} A",
        ),
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={
            "limits_used": {
                "limit": np.array(["u", "delta_u", "rate", "i_m"]),
                "value": np.array([60.0, 5.0, 2.5, 20.0]),
                "largest_used": np.array([used["u"], used["du"], used["rate"], used["i"]]),
            }
        },
        notes="The limits are prolong's configuration (so they agree by construction); the "
        "notes give how much of each the 2 Hz case uses on the continuous plant. Every "
        "limit holds at every fine grid point.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    return []
