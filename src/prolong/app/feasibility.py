"""The design flow of Fig. 7.1 for a scenario file: the objects built from it, then
:func:`prolong.analysis.feasibility.assess_feasibility` (the questions and their answers are
described there); the map of sines around the scenario's reference (:func:`feasibility_map`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from prolong.analysis.feasibility import (
    RHO_HIGH,
    DriverReach,
    Feasibility,
    FeasibilityMap,
    RunConditions,
    assess_feasibility,
    band_hz,
    rho_high_run,
)
from prolong.analysis.reconfiguration import Reconfiguration
from prolong.app.builder import (
    build,
    build_controller,
    build_phm,
    build_reference,
    loads,
    scenario_warnings,
)
from prolong.app.runner import run_scenario
from prolong.app.scenario import Scenario
from prolong.errors import ConfigError
from prolong.simulation.references import Sine

__all__ = [
    "DriverReach",
    "Feasibility",
    "FeasibilityMap",
    "conditions",
    "feasibility",
    "feasibility_map",
    "map_centre",
]


def conditions(s: Scenario) -> RunConditions:
    """The short runs' conditions of scenario ``s``."""
    c = s.config
    return RunConditions(
        t_mission_h=c.mission.t_mission_h,
        duration_s=c.simulation.duration_s,
        steady_from_s=c.simulation.steady_from_s,
        load=loads(s),
        mode=c.plant.mode,
        substeps=c.plant.substeps,
        hold=s.hold,
        state_limits=dict(c.constraints.state_max),
        initial_damage=c.prognostics.initial_damage,
        measured=None if c.sensors.measured is None else tuple(c.sensors.measured),
    )


def feasibility(s: Scenario, *, tolerance: float = 0.02) -> Feasibility:
    """Fig. 7.1's answers for scenario ``s`` (one loop; ``tolerance``: the relative
    precision of ``du_max_needed``).

    The verdict and ``du_max_needed`` are those of ``prolong run`` on ``s`` with the
    ``du_max`` tried (:func:`~prolong.app.runner.run_scenario`: the scenario's supervisor
    law, duration and grid); with ``[supervisor] law = "off"`` the run is at fixed
    ρ = :data:`~prolong.analysis.feasibility.RHO_HIGH` (the most a fixed ρ can buy)."""
    if s.hierarchy is not None:
        raise ConfigError(
            "feasibility answers for one loop; this scenario has [[channels]] or "
            "[[mission.phases]] (prolong run escalates through the tiers, docs/hierarchy.md)"
        )
    b = build(s)
    reference = b.reference
    off = s.config.supervisor.law == "off"
    base = s.config.replace(mpc={"rho": RHO_HIGH}) if off else s.config

    unsettled: set[float] = set()  # the du_max whose run ended with rho still changing

    def supervised(du_max: float) -> Reconfiguration:
        run = replace(s, config=base.replace(constraints={"du_max": float(du_max)}))
        out = run_scenario(run, reference=reference)
        if any("was still changing" in w for w in out.warnings):
            unsettled.add(float(du_max))
        return out.comparison

    rep = assess_feasibility(
        s.system,
        reference,
        b.controller,
        b.phm,
        conditions(s),
        tolerance=tolerance,
        notes=scenario_warnings(s, reference),
        supervised=supervised,
        law="rho high" if off else s.config.supervisor.law,
    )
    from prolong.simulation.labels import SignalLabels

    sp, unit = SignalLabels.for_system(s.system).setpoint()
    runs = [("the verdict's run", float(rep.du_max))]
    if rep.du_max_needed is not None:
        runs.append(("the run at du_max_needed", float(rep.du_max_needed)))
    for what, where in runs:
        if where in unsettled:
            note = (
                f"{what} (du_max = {where * sp:.4g} {unit}) ended with the supervisor's rho still "
                "changing: under a law that has not settled, life need not grow with du_max, "
                "so the verdict and the figure depend on the run's length; a longer "
                "[simulation] duration_s gives the settled answer"
            )
            rep = replace(rep, notes=(*rep.notes, note))
    return rep


def map_centre(s: Scenario) -> tuple[float, float]:
    """Frequency and amplitude the map of sines is centred on: the scenario's sine, or the
    middle of a non-sine reference's band and half its peak-to-peak."""
    ref = build_reference(s)
    if isinstance(ref, Sine):
        return float(ref.frequency_hz), float(ref.amplitude) or 1.0
    band = band_hz(ref, s.config.mpc.Ts, s.config.simulation.duration_s)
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
    guard, phm, run = build_controller(s)[0], build_phm(s), conditions(s)
    eta, rli, met = np.full((F, A), np.nan), np.full((F, A), np.nan), np.zeros((F, A), bool)
    for i, f in enumerate(frequencies_hz):
        for k, a in enumerate(amplitudes):
            sine = {"kind": "sine", "frequency_hz": float(f), "amplitude": float(a)}
            try:  # a period too long for a short run (or for the supervisor's window)
                ref = build_reference(replace(s, config=s.config.replace(reference=sine)))
                out = rho_high_run(s.system, ref, guard, phm, run, rho=RHO_HIGH)
            except ConfigError:  # the cell stays empty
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
