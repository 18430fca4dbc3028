"""The load sweep shared by Fig. 7.15, Fig. 7.16 and Table 7.3 (computed once per process)."""

from __future__ import annotations

from functools import lru_cache

from prolong.experiments import loads


@lru_cache(maxsize=4)
def sweep(loads_inlbf: tuple[float, ...], duration_s: float) -> loads.LoadSweepResult:
    cfg = loads.LoadSweepConfig(loads_inlbf=loads_inlbf)
    scenario = {k: dict(v) for k, v in cfg.scenario.items()}
    scenario["simulation"] = {"duration_s": duration_s, "steady_from_s": duration_s / 2}
    return loads.run(loads.LoadSweepConfig(loads_inlbf=loads_inlbf, scenario=scenario))
