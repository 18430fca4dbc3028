"""Load disturbances, §7.8: η vs T_load (Fig. 7.15) and RUL vs T_load (Fig. 7.16, Table 7.3).

The MPC feeds the measured load forward (``v_p`` of (6.3)); the load adds a steady
motor current of 0.151 A per in*lbf (7.19) that no set-point adjustment can remove,
so η falls with the load while the relative life gain (RLI) stays nearly constant.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prolong.app.runner import run_scenario
from prolong.app.scenario import parse_scenario

__all__ = ["LoadSweepConfig", "LoadSweepResult", "run"]

TABLE_7_3_LOADS = (0.1, 0.444, 1.18, 5.18, 22.3, 61.1, 100.0)


@dataclass(frozen=True)
class LoadSweepConfig:
    """Loads [in*lbf] and the scenario every run starts from (fixed high ρ, as §7.8)."""

    loads_inlbf: tuple[float, ...] = TABLE_7_3_LOADS
    scenario: Mapping[str, Mapping[str, Any]] = field(
        default_factory=lambda: {
            "reference": {"phase_deg": 90.0},  # start at the crest: no switch-on transient
            "mpc": {"rho": 1.0e5},
            "supervisor": {"law": "off"},
            "simulation": {"duration_s": 4.0, "steady_from_s": 2.0},
        }
    )


@dataclass(frozen=True, eq=False)
class LoadSweepResult:
    """Per load: η, RUL lower bounds before/after [h], Δt_RUL [h], RLI."""

    loads_inlbf: np.ndarray
    eta: np.ndarray
    t_rul_lb_nominal_h: np.ndarray
    t_rul_lb_reconfigured_h: np.ndarray
    delta_t_rul_h: np.ndarray
    rli: np.ndarray


def run(config: LoadSweepConfig, rng: np.random.Generator | None = None) -> LoadSweepResult:
    """Run the scenario at each load (deterministic: ``rng`` is not used)."""
    rows = []
    for load in config.loads_inlbf:
        data = {k: dict(v) for k, v in config.scenario.items()}
        data.setdefault("load", {})["torque_inlbf"] = float(load)
        out = run_scenario(parse_scenario(data, source=f"load {load:g} in*lbf"))
        g = out.prognostics
        rows.append(
            (
                np.nan if out.metrics.eta is None else out.metrics.eta,
                g.t_rul_lb_nominal_h,
                g.t_rul_lb_reconfigured_h,
                g.delta_t_rul_h,
                g.rli,
            )
        )
    a = np.array(rows).reshape(-1, 5)
    return LoadSweepResult(
        loads_inlbf=np.array(config.loads_inlbf, dtype=float),
        eta=a[:, 0],
        t_rul_lb_nominal_h=a[:, 1],
        t_rul_lb_reconfigured_h=a[:, 2],
        delta_t_rul_h=a[:, 3],
        rli=a[:, 4],
    )
