"""Adaptation laws (4.17-4.19, 7.10-7.11) and the low-level supervisor (Fig. 4.5)."""

from prolong.supervision.adaptation import (
    AdaptationLaw,
    InflectionSearch,
    RULTracking,
    inflection_rho,
)
from prolong.supervision.supervisor import (
    AdjustmentAuthority,
    LowLevelSupervisor,
    SupervisorDecision,
    SupervisorRecord,
    SupervisorWindow,
)

__all__ = [
    "AdaptationLaw",
    "AdjustmentAuthority",
    "InflectionSearch",
    "LowLevelSupervisor",
    "RULTracking",
    "SupervisorDecision",
    "SupervisorRecord",
    "SupervisorWindow",
    "inflection_rho",
]
