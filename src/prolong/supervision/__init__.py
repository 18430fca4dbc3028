"""Adaptation laws (4.17-4.19, 7.10-7.11) and the low-level supervisor (Fig. 4.5)."""

from prolong.supervision.adaptation import (
    AdaptationLaw,
    InflectionSearch,
    RULTracking,
    inflection_rho,
)
from prolong.supervision.supervisor import LowLevelSupervisor, SupervisorRecord, SupervisorWindow

__all__ = [
    "AdaptationLaw",
    "InflectionSearch",
    "LowLevelSupervisor",
    "RULTracking",
    "SupervisorRecord",
    "SupervisorWindow",
    "inflection_rho",
]
