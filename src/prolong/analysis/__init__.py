"""Feasibility and efficiency metrics (Fig. 7.1, Eq. 7.4), uncertainty studies."""

from prolong.analysis.efficiency import ConstraintReport, check_constraints, efficiency

__all__ = ["ConstraintReport", "check_constraints", "efficiency"]
