"""Table 7.3: t_RUL, t*_RUL, Δt_RUL and RLI for seven load torques (§7.8)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments import _rul
from prolong.experiments._loads import sweep
from prolong.experiments.base import Comparison, ExperimentResult

ID, TITLE, SECTION = "Table 7.3", "RUL vs load torque", "7.8"

LOADS = (0.1, 0.444, 1.18, 5.18, 22.3, 61.1, 100.0)
PRINTED = {  # T_load: (t_RUL, t*_RUL, Δt_RUL, RLI)
    0.1: (5.46e3, 6.07e3, 6.13e2, 0.112),
    0.444: (5.46e3, 6.07e3, 6.13e2, 0.112),
    1.18: (5.44e3, 6.05e3, 6.11e2, 0.112),
    5.18: (5.41e3, 6.02e3, 6.08e2, 0.112),
    22.3: (4.75e3, 5.27e3, 5.22e2, 0.110),
    61.1: (2.05e3, 2.27e3, 2.16e2, 0.105),
    100.0: (4.53e2, 4.96e2, 4.33e1, 0.096),
}


@dataclass(frozen=True)
class Config:
    duration_s: float


FULL, QUICK = Config(4.0), Config(2.0)


def printed_inputs(load: float, eta: float = 0.19) -> tuple[float, float, float]:
    """(t_RUL, t*_RUL, RLI) from the dissertation's own current model at ``load``."""
    rp = _rul.printed_inputs(load, eta)
    return rp.before.t_lb_h, rp.after.t_lb_h, rp.rli


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    comps = []
    rows = []
    for load in LOADS:
        t0, t1, r = printed_inputs(load)
        p = PRINTED[load]
        note = "fits c0" if load == 0.1 else ""
        comps += [
            Comparison(f"t_RUL at {load:g} in*lbf", p[0], t0, "h", "Table 7.3", note),
            Comparison(f"t*_RUL at {load:g} in*lbf", p[1], t1, "h", "Table 7.3"),
            Comparison(f"Δt_RUL at {load:g} in*lbf", p[2], t1 - t0, "h", "Table 7.3"),
            Comparison(f"RLI at {load:g} in*lbf", p[3], r, "", "Table 7.3"),
        ]
        rows.append((load, t0, t1, t1 - t0, r))
    a = np.array(rows)
    s = sweep(LOADS, config.duration_s)
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={
            "printed_inputs": {
                "load_inlbf": a[:, 0],
                "t_rul_h": a[:, 1],
                "t_rul_star_h": a[:, 2],
                "delta_t_rul_h": a[:, 3],
                "rli": a[:, 4],
            },
            "end_to_end": {
                "load_inlbf": s.loads_inlbf,
                "t_rul_h": s.t_rul_lb_nominal_h,
                "t_rul_star_h": s.t_rul_lb_reconfigured_h,
                "delta_t_rul_h": s.delta_t_rul_h,
                "rli": s.rli,
                "eta": s.eta,
            },
            "printed": {
                "load_inlbf": np.array(LOADS),
                **{
                    k: np.array([PRINTED[x][j] for x in LOADS])
                    for j, k in enumerate(("t_rul_h", "t_rul_star_h", "delta_t_rul_h", "rli"))
                },
            },
        },
        notes="Rows use the dissertation's own inputs (î = 7.07 sin, 95% band 1.395, η = 0.19, "
        "load current 0.151 A/in*lbf known) and the dissertation_table_7_3 preset, whose "
        "c0 is fitted on the 0.1 in*lbf t_RUL alone: the other t_RUL and t*_RUL follow "
        "within 1%. The printed RLI column sits ~0.005 lower throughout, as if η had been "
        "~0.185. The end-to-end table (CSV) uses prolong's simulated currents.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    return []
