"""The answers of the design flow of Fig. 7.1 as results: the set-point's reach of each
fault's driver, the authority the limits leave, and what η at ρ high buys against what the
mission needs (:class:`Feasibility`); η and RLI over a map of sines (:class:`FeasibilityMap`).

They are computed from a scenario by :func:`prolong.app.feasibility.feasibility` and
:func:`prolong.app.feasibility.feasibility_map`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["RHO_HIGH", "DriverReach", "Feasibility", "FeasibilityMap", "finite_or_none"]

RHO_HIGH = 1.0e5  # "rho high" of §7.1.3: the MPC's whole authority on the fault's driver


def finite_or_none(v: float) -> float | None:
    """JSON has no infinity: an infinite life is null."""
    return v if math.isfinite(v) else None


@dataclass(frozen=True)
class DriverReach:
    """How strongly the set-point reaches one fault's driver over the reference's band."""

    fault: str
    driver: str
    gain: float  # largest |G_driver(j 2 pi f)| over the reference's band [driver / set-point unit]
    driver_change: float  # gain * du_max: what the authority can move the driver by
    structurally_reachable: bool  # some Markov parameter c_d A^k B_r is non-zero
    measured: bool

    @property
    def controllable(self) -> bool:
        """Definition 4.1: the set-point moves the driver (structurally and measurably)."""
        return self.structurally_reachable and self.gain > 0.0


@dataclass(frozen=True)
class Feasibility:
    """The answers of Fig. 7.1 (times in hours)."""

    rul_controllable: bool
    rul_observable: bool
    rul_stabilizable: bool
    reach: tuple[DriverReach, ...]
    du_authority: float | None  # du_max / reference amplitude (None: the reference is constant)
    rate_authority: float | None  # rate_max / largest reference change per sample
    eta_high: float
    t_rul_lb_nominal_h: float
    t_rul_lb_high_h: float
    delta_t_rul_max_h: float
    rli_max: float | None
    required_delta_t_rul_h: float
    feasible: bool
    reason: str
    du_max_needed: float | None
    du_max: float
    setpoint_unit: str
    notes: tuple[str, ...] = field(default=())

    def to_json(self) -> dict[str, Any]:
        """JSON-ready keys (``du_max_needed`` null when no authority suffices or none is
        needed)."""
        fin = finite_or_none
        return {
            "rul_controllable": self.rul_controllable,
            "rul_observable": self.rul_observable,
            "rul_stabilizable": self.rul_stabilizable,
            "reach": [
                {
                    "fault": r.fault,
                    "driver": r.driver,
                    "gain": r.gain,
                    "driver_change": r.driver_change,
                    "controllable": r.controllable,
                    "measured": r.measured,
                }
                for r in self.reach
            ],
            "du_authority": self.du_authority,
            "rate_authority": self.rate_authority,
            "eta_high": fin(self.eta_high),
            "t_rul_lb_nominal_h": fin(self.t_rul_lb_nominal_h),
            "t_rul_lb_high_h": fin(self.t_rul_lb_high_h),
            "delta_t_rul_max_h": fin(self.delta_t_rul_max_h),
            "rli_max": self.rli_max,
            "required_delta_t_rul_h": fin(self.required_delta_t_rul_h),
            "feasible": self.feasible,
            "reason": self.reason,
            "du_max_needed": self.du_max_needed,
            "du_max": self.du_max,
            "setpoint_unit": self.setpoint_unit,
            "notes": list(self.notes),
        }


@dataclass(frozen=True, eq=False)
class FeasibilityMap:
    """η at ρ high and RLI over reference frequency x amplitude; where the mission is met."""

    frequency_hz: np.ndarray
    amplitude: np.ndarray
    eta_high: np.ndarray  # (F, A)
    rli: np.ndarray
    mission_met: np.ndarray
    setpoint_unit: str

    def plot(self) -> Any:
        """Fig. 7.1's map as a matplotlib figure (:func:`prolong.plotting.plot_feasibility_map`)."""
        from prolong.plotting.feasibility import plot_feasibility_map

        return plot_feasibility_map(self)
