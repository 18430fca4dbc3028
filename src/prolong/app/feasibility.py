"""The design flow of Fig. 7.1 for any plant: will reconfiguration buy enough life?

Before any supervised run, §7.1 asks three questions (§7.2.1-7.2.3 answer them by hand for
the EMA):

(a) *System model and evaluation* — is the system RUL stabilizable (Definitions 4.1-4.3)?
    RUL controllable: the set-point reaches each fault's driver, measured as the gain from
    the set-point to the driver over the reference's band and the driver change the
    authority ``du_max`` can buy (not only a rank test); RUL observable: each driver is
    measured (prolong measures every state, §7.5) and the fault's inputs (ambient
    temperature) are known.
(b) *Constraints and operating conditions* — the authority the limits leave: ``du_max``
    against the reference's amplitude, ``rate_max`` against its slope per sample.
(c) *RUL feasibility* — η at ρ high (7.4) from a short fixed-ρ run, the largest Δt_RUL and
    RLI it buys against the extension the mission needs; when it is not enough, the
    smallest ``du_max`` that would be (bisection over short runs), or the statement that
    none within the set-point limits is.

The runs are short (a few periods of the reference, coarse fine grid): seconds, not the
supervised loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from prolong.analysis.feasibility import (
    RHO_HIGH,
    DriverReach,
    Feasibility,
    FeasibilityMap,
)
from prolong.analysis.uncertainty import current_frequency_response
from prolong.app.runner import build_limits, build_reference, run_scenario
from prolong.app.scenario import Scenario
from prolong.errors import ConfigError
from prolong.simulation.references import Sine

__all__ = [
    "DriverReach",
    "Feasibility",
    "FeasibilityMap",
    "feasibility",
    "feasibility_map",
    "map_centre",
]

MAX_SHORT_S = 120.0  # longest simulated time of one short run [s]


def _band_hz(s: Scenario) -> np.ndarray:
    """The reference's frequencies: a sine's own; else a log grid from one cycle per run to
    the reference's highest frequency (or the aliasing bound (6.8) when it has none)."""
    ref = build_reference(s)
    if isinstance(ref, Sine):
        return np.array([float(ref.frequency_hz)])
    f_ub = 0.5 / s.config.mpc.Ts
    top = float(ref.max_frequency_hz)
    top = top if 0.0 < top < math.inf else f_ub
    low = min(1.0 / s.config.simulation.duration_s, 0.5 * top)
    return np.geomspace(low, min(top, f_ub), 24)


def _reach(s: Scenario) -> tuple[DriverReach, ...]:
    plant = s.system.plant
    band = _band_hz(s)
    du = build_limits(s).du_max
    out = []
    for fault in s.faults:
        j = s.system.index(fault.driver)
        moved = plant.reaches(j)
        gain = float(np.abs(current_frequency_response(plant.A, plant.B_r, band, j)).max())
        gain = gain if moved else 0.0
        out.append(DriverReach(fault.name, fault.driver, gain, gain * du, moved, True))
    return tuple(out)


def _short(s: Scenario, *, rho: float, du_max: float | None = None, periods: int = 3) -> Any:
    """The scenario with ρ fixed. A sine: a few of its periods after the plant settles (at
    most MAX_SHORT_S, with one period when three do not fit), on a coarser fine grid; any
    other reference: the scenario's own run, whose window is what the user chose."""
    c = s.config
    changes: dict[str, dict[str, Any]] = {
        "supervisor": {"law": "off"},
        "mpc": {"rho": rho},
        "plant": {"substeps": min(c.plant.substeps, 20)},
    }
    if du_max is not None:
        changes["constraints"] = {"du_max": du_max}
    if isinstance(build_reference(s), Sine):
        period = 1.0 / float(_band_hz(s)[0])
        settle = min(max(period, 5.0 * _slowest_time_constant(s)), MAX_SHORT_S / 2)
        n = periods if settle + periods * period <= MAX_SHORT_S else 1
        steady = n * period
        if settle + steady > MAX_SHORT_S:
            raise ConfigError(
                f"one period of the {1 / period:g} Hz reference ({period:g} s) is too long for "
                f"a short run (at most {MAX_SHORT_S:g} s)"
            )
        changes["simulation"] = {"duration_s": settle + steady, "steady_from_s": settle}
    return run_scenario(replace(s, config=c.replace(**changes)))


def _slowest_time_constant(s: Scenario) -> float:
    lam = np.linalg.eigvals(s.system.plant.A)
    return float(1.0 / np.min(np.abs(lam.real)))


def _authority(s: Scenario) -> tuple[float | None, float | None]:
    """``du_max`` over the reference's amplitude and ``rate_max`` over its largest change
    per sample (None where the reference does not move)."""
    ref = build_reference(s)
    Ts = s.config.mpc.Ts
    c = s.config.constraints
    if isinstance(ref, Sine):
        amplitude = float(ref.amplitude)
        step = amplitude * 2.0 * math.pi * float(ref.frequency_hz) * Ts
    else:
        dur = s.config.simulation.duration_s
        t = np.linspace(0.0, dur, max(2001, int(min(dur / Ts, 1e6)) + 1))
        r = ref(t)
        amplitude = 0.5 * float(np.ptp(r))
        step = float(np.max(np.abs(np.diff(r)) / np.diff(t))) * Ts
    du = float(c.du_max or 0.0) / amplitude if amplitude > 0 else None
    rate = float(c.rate_max or 0.0) / step if step > 0 else None
    return du, rate


def feasibility(s: Scenario, *, tolerance: float = 0.02) -> Feasibility:
    """Answer Fig. 7.1's three questions for scenario ``s`` (see the module docstring).

    ``tolerance`` is the relative precision of ``du_max_needed``.
    """
    if s.hierarchy is not None:
        raise ConfigError(
            "feasibility answers for one loop; this scenario has [[channels]] or "
            "[[mission.phases]] (prolong run escalates through the tiers, docs/hierarchy.md)"
        )
    reach = _reach(s)
    controllable = all(r.controllable for r in reach)
    observable = all(r.measured for r in reach)
    du_auth, rate_auth = _authority(s)
    mission = s.config.mission.t_mission_h
    high = _short(s, rho=RHO_HIGH)
    g = high.prognostics
    required = max(0.0, mission - g.t_rul_lb_nominal_h)
    feasible = g.t_rul_lb_reconfigured_h >= mission
    notes = [w for w in high.warnings if "is undefined" not in w]
    du = build_limits(s).du_max
    needed: float | None = None
    if g.mission_met_nominal:
        reason = "the production loop alone meets the mission: no reconfiguration is needed"
        if not controllable:
            reason += " (and none could help: not RUL controllable)"
    elif not controllable:
        bad = ", ".join(r.driver for r in reach if not r.controllable)
        reason = f"not RUL controllable: the set-point cannot move {bad} (Definition 4.1)"
        feasible = False
    elif feasible:
        reason = (
            f"rho high buys {g.delta_t_rul_h:,.0f} h of the {required:,.0f} h the mission needs"
        )
    else:
        needed = _du_needed(s, du, mission, tolerance)
        if needed is None:
            reason = (
                f"rho high buys {g.delta_t_rul_h:,.0f} h of the {required:,.0f} h needed, and no "
                f"du_max up to setpoint_max = {build_limits(s).u_max:.4g} suffices "
                f"(with rate_max = {build_limits(s).delta_max:.4g} per sample)"
            )
        else:
            reason = (
                f"rho high buys {g.delta_t_rul_h:,.0f} h of the {required:,.0f} h needed; "
                f"du_max = {needed:.4g} would suffice"
            )
    return Feasibility(
        rul_controllable=controllable,
        rul_observable=observable,
        rul_stabilizable=controllable and observable,
        reach=reach,
        du_authority=du_auth,
        rate_authority=rate_auth,
        eta_high=np.nan if high.metrics.eta is None else high.metrics.eta,
        t_rul_lb_nominal_h=g.t_rul_lb_nominal_h,
        t_rul_lb_high_h=g.t_rul_lb_reconfigured_h,
        delta_t_rul_max_h=g.delta_t_rul_h,
        rli_max=g.rli,
        required_delta_t_rul_h=required,
        feasible=bool(feasible),
        reason=reason,
        du_max_needed=needed,
        du_max=du,
        setpoint_unit=s.system.setpoint_unit,
        notes=tuple(notes),
    )


def _du_needed(s: Scenario, du: float, mission: float, tolerance: float) -> float | None:
    """Smallest ``du_max`` in (du, setpoint_max] whose ρ-high run meets the mission."""
    top = build_limits(s).u_max

    def meets(d: float) -> bool:
        return bool(
            _short(s, rho=RHO_HIGH, du_max=d).prognostics.t_rul_lb_reconfigured_h >= mission
        )

    if not meets(top):
        return None
    lo, hi = du, top
    while hi - lo > tolerance * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if meets(mid) else (mid, hi)
    return hi


def map_centre(s: Scenario) -> tuple[float, float]:
    """Frequency and amplitude the map of sines is centred on: the scenario's sine, or the
    middle of a non-sine reference's band and half its peak-to-peak."""
    ref = build_reference(s)
    if isinstance(ref, Sine):
        return float(ref.frequency_hz), float(ref.amplitude) or 1.0
    band = _band_hz(s)
    t = np.linspace(0.0, s.config.simulation.duration_s, 4001)
    return float(np.sqrt(band[0] * band[-1])), 0.5 * float(np.ptp(ref(t))) or 1.0


def feasibility_map(
    s: Scenario,
    frequencies_hz: Sequence[float],
    amplitudes: Sequence[float],
    *,
    progress: Callable[[int, int], None] | None = None,
) -> FeasibilityMap:
    """Short ρ-high runs of ``s`` with a sine of each frequency and amplitude (a map of
    sines whatever the scenario's reference; cells whose period is too long stay NaN)."""
    F, A = len(frequencies_hz), len(amplitudes)
    eta, rli, met = np.full((F, A), np.nan), np.full((F, A), np.nan), np.zeros((F, A), bool)
    for i, f in enumerate(frequencies_hz):
        for k, a in enumerate(amplitudes):
            sine = {"kind": "sine", "frequency_hz": float(f), "amplitude": float(a)}
            try:
                out = _short(replace(s, config=s.config.replace(reference=sine)), rho=RHO_HIGH)
            except ConfigError:  # a period too long for a short run: the cell stays empty
                continue
            eta[i, k] = np.nan if out.metrics.eta is None else out.metrics.eta
            rli[i, k] = np.nan if out.prognostics.rli is None else out.prognostics.rli
            met[i, k] = out.prognostics.mission_met
            if progress is not None:
                progress(i * A + k + 1, F * A)
    return FeasibilityMap(
        np.asarray(frequencies_hz, float),
        np.asarray(amplitudes, float),
        eta,
        rli,
        met,
        s.system.setpoint_unit,
    )
