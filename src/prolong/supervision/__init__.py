"""Adaptation laws (4.17-4.19, 7.10-7.11), the low-level supervisor (Fig. 4.5), the
mission's phases and the tiers of §4.2 (redistribution, mission adaptation)."""

from prolong.supervision.adaptation import (
    AdaptationLaw,
    InflectionSearch,
    RULTracking,
    inflection_rho,
)
from prolong.supervision.phases import Phase
from prolong.supervision.supervisor import (
    AdjustmentAuthority,
    LowLevelSupervisor,
    SupervisorDecision,
    SupervisorRecord,
    SupervisorWindow,
)
from prolong.supervision.tiers import Channel, MissionPhase, TiersOutcome, run_tiers

__all__ = [
    "AdaptationLaw",
    "AdjustmentAuthority",
    "Channel",
    "InflectionSearch",
    "LowLevelSupervisor",
    "MissionPhase",
    "Phase",
    "RULTracking",
    "SupervisorDecision",
    "SupervisorRecord",
    "SupervisorWindow",
    "TiersOutcome",
    "inflection_rho",
    "run_tiers",
]
