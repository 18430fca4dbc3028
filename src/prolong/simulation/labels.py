"""How the signals of a run are named, labelled and scaled for people (tables, plots, files).

From a system's roles when one is given, else from the run's own names and units; the
display units (the EMA's radians shown in degrees) come from the roles. No matplotlib here:
the CLI's tables use it as well as the plots.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from prolong.systems.roles import DisplayUnit, System

if TYPE_CHECKING:  # the result imports this module inside its methods
    from prolong.simulation.closed_loop import ClosedLoopResult

__all__ = ["SignalLabels"]


@dataclass(frozen=True)
class SignalLabels:
    """How to label and scale the signals of a run for people: from a system's roles when
    one is given, else from the run's own names and units."""

    units: Mapping[str, str]
    long_names: Mapping[str, str]
    display: Mapping[str, DisplayUnit]
    setpoint_unit: str

    @classmethod
    def of(cls, result: ClosedLoopResult, system: System | None = None) -> SignalLabels:
        """Labels for ``result`` (and ``system``'s roles, when given)."""
        if system is not None:
            return cls.for_system(system)
        unit = result.units.get(result.tracked or "", "")
        return cls(result.units, {}, {}, unit)

    @classmethod
    def for_system(cls, system: System) -> SignalLabels:
        """Labels from ``system``'s roles."""
        r = system.roles
        return cls(r.units, r.long_names, r.display, system.setpoint_unit)

    def scale(self, unit: str) -> tuple[float, str]:
        """``(factor, shown unit)`` for values in ``unit``."""
        d = self.display.get(unit)
        return (d.factor, d.unit) if d is not None else (1.0, unit)

    def head(self, name: str) -> str:
        """``long name name`` (just the name when it has no long name)."""
        text = self.long_names.get(name, "")
        return f"{text} {name}" if text and text != name else name

    def label(self, name: str) -> str:
        """``long name name [unit]`` with the displayed unit."""
        _, unit = self.scale(self.units.get(name, ""))
        return f"{self.head(name)} [{unit}]" if unit else self.head(name)

    def setpoint(self) -> tuple[float, str]:
        """Scale and shown unit of the set-point."""
        return self.scale(self.setpoint_unit)
