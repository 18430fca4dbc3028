"""The supervised run shared by Fig. 7.7 and Fig. 7.8 (computed once per process)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from prolong.experiments._common import PLANT, TS, mpc, phm, sine
from prolong.simulation.closed_loop import ClosedLoopResult, run_closed_loop
from prolong.supervision.adaptation import InflectionSearch
from prolong.supervision.supervisor import LowLevelSupervisor, SupervisorRecord


@lru_cache(maxsize=4)
def supervised(
    duration_s: float, seed: int, q_norm_A: float | None = None
) -> tuple[ClosedLoopResult, ClosedLoopResult, tuple[SupervisorRecord, ...]]:
    """Nominal and supervised runs at 2 Hz, 60 deg, Table 7.2, a mission the nominal misses
    (the MPC's Q normalized by 20 A, or by ``q_norm_A``)."""
    sup = LowLevelSupervisor(
        law=InflectionSearch(),
        phm=phm(),
        t_mission_h=1e5,
        period=25,
        rng=np.random.default_rng(seed),
    )
    nominal = run_closed_loop(PLANT, sine(), duration=duration_s, Ts=TS, hold="foh")
    rec = run_closed_loop(
        PLANT,
        sine(),
        duration=duration_s,
        Ts=TS,
        controller=mpc("foh", current_limit=True, q_norm_A=q_norm_A),
        supervisor=sup,
    )
    return nominal, rec, tuple(sup.history)
