"""Efficiency and constraint metrics (Eq. 7.4), the nominal-vs-reconfigured comparison,
the feasibility flow of Fig. 7.1, uncertainty studies."""

from prolong.analysis.efficiency import ConstraintReport, check_constraints, efficiency
from prolong.analysis.feasibility import (
    Feasibility,
    RunConditions,
    assess_feasibility,
    rho_high_run,
)
from prolong.analysis.missions import MissionReport, calibration_table
from prolong.analysis.paired import PairedOutcome, median_interval, paired_outcome
from prolong.analysis.reconfiguration import (
    Reconfiguration,
    compare_reconfiguration,
    predict_rul,
    stage_runner,
)

__all__ = [
    "ConstraintReport",
    "Feasibility",
    "MissionReport",
    "PairedOutcome",
    "Reconfiguration",
    "RunConditions",
    "assess_feasibility",
    "calibration_table",
    "check_constraints",
    "compare_reconfiguration",
    "efficiency",
    "median_interval",
    "paired_outcome",
    "predict_rul",
    "rho_high_run",
    "stage_runner",
]
