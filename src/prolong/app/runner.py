"""Run a scenario on any plant: the nominal and the reconfigured loop, side by side.

Everything plant-specific comes from the scenario's system and its roles: the tracked
state (tracking error), the first fault's driver (η, the RMS driver, the supervisor's cost
state), the state limits, the plausible measurement range, the units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong._version import SCHEMA_VERSION
from prolong.analysis.efficiency import ConstraintReport
from prolong.analysis.reconfiguration import (
    ModeMetrics,
    PrognosticMetrics,
    Reconfiguration,
    ReconfigurationMetrics,
    json_safe,
    predict_rul,
)
from prolong.app.builder import build
from prolong.app.config import SupervisorSettings
from prolong.app.loop import Scenario
from prolong.prognostics.phm import RULPrediction
from prolong.simulation.closed_loop import ClosedLoopResult
from prolong.simulation.references import (
    Reference,
)
from prolong.supervision.phases import DutyWindow
from prolong.supervision.supervisor import (
    SupervisorDecision,
    SupervisorRecord,
)

__all__ = [
    "ModeMetrics",
    "PrognosticMetrics",
    "ScenarioOutcome",
    "predict_rul",
    "run_scenario",
]


@dataclass(frozen=True, eq=False)
class ScenarioOutcome:
    """A scenario's comparison (:class:`~prolong.analysis.reconfiguration.Reconfiguration`)
    with what the scenario adds: the scenario itself and warnings about how it was set."""

    scenario: Scenario
    comparison: Reconfiguration
    warnings: tuple[str, ...]

    @property
    def nominal(self) -> ClosedLoopResult:
        return self.comparison.nominal

    @property
    def reconfigured(self) -> ClosedLoopResult:
        return self.comparison.reconfigured

    @property
    def metrics(self) -> ReconfigurationMetrics:
        return self.comparison.metrics

    @property
    def prognostics(self) -> PrognosticMetrics:
        return self.comparison.prognostics

    @property
    def modes(self) -> tuple[ModeMetrics, ...]:
        return self.comparison.modes

    @property
    def rul_nominal(self) -> RULPrediction:
        return self.comparison.rul_nominal

    @property
    def rul_reconfigured(self) -> RULPrediction:
        return self.comparison.rul_reconfigured

    @property
    def supervisor_history(self) -> tuple[SupervisorRecord, ...]:
        return self.comparison.supervisor_history

    @property
    def supervisor_decisions(self) -> tuple[SupervisorDecision, ...]:
        return self.comparison.supervisor_decisions

    @property
    def constraints(self) -> ConstraintReport:
        return self.comparison.constraints

    @property
    def undefined(self) -> Mapping[str, str]:
        return self.comparison.undefined

    @property
    def saturation(self) -> str:
        return self.comparison.saturation

    @property
    def steady_from_s(self) -> float:
        return self.comparison.steady_from_s

    def duty_window(self, loop: str = "reconfigured", points: int | None = None) -> DutyWindow:
        """The steady window of one loop as the PHM takes it
        (:meth:`~prolong.analysis.reconfiguration.Reconfiguration.duty_window`)."""
        return self.comparison.duty_window(loop, points)

    def to_json(self) -> dict[str, Any]:
        """The comparison's JSON (:meth:`Reconfiguration.to_json`) with the plant's names and
        units, every warning and the scenario: the same keys for every plant
        (:class:`~prolong.app.records.RunRecord`)."""
        out = {"schema_version": SCHEMA_VERSION, **self.comparison.figures()}
        system = self.scenario.system
        out |= {
            "plant": system.name,
            "tracked": system.roles.tracked,
            "driver": self.scenario.driver,
            "units": {
                "setpoint": system.setpoint_unit,
                "driver": system.unit(self.scenario.driver),
            },
            **self.comparison.records(),
            "warnings": list(self.warnings),  # the scenario's and the comparison's
            "scenario": self.scenario.as_dict(),
        }
        return json_safe(out)


def _supervisor_warnings(
    history: tuple[SupervisorRecord, ...], decisions: Sequence[SupervisorDecision],
    cfg: SupervisorSettings, met: bool, t_lb_h: float, t_h: float,
) -> list[str]:  # fmt: skip
    """What a supervised run's end says about its figures (issue 16): ρ still moving, at its
    bound, switching back and forth, stalled, or the mission missed. Moves within the
    random step of (7.10) (three of its standard deviations, or 1 % of ρ) are dither, not
    adaptation."""
    out: list[str] = []
    if not history:
        return [
            "the supervisor never evaluated: its window or horizon is longer than the run "
            "(see [supervisor] window_s, period, horizon_s and [simulation] duration_s)"
        ]
    rhos = np.array([h.rho for h in history])
    last = history[-1]
    dither = 3.0 * math.sqrt(cfg.variance) if cfg.law == "inflection" else 0.0
    moves = np.diff(rhos)
    moves[np.abs(moves) <= np.maximum(0.01 * np.abs(rhos[1:]), dither)] = 0.0
    if last.active and moves.size and moves[-1] != 0.0:
        out.append(
            f"the supervisor's rho was still changing at the end of the run ({rhos[-2]:.4g} -> "
            f"{rhos[-1]:.4g} at t = {last.t:g} s): the figures are those of a loop still "
            "adapting; run longer"
        )
    if last.active and rhos[-1] >= cfg.rho_max:
        out.append(
            f"rho reached [supervisor] rho_max = {cfg.rho_max:g}: "
            + (
                "the mission is met only at the largest weight the law allows"
                if met
                else "low-level reconfiguration cannot give more life"
            )
        )
    steps = np.sign(moves)
    steps = steps[steps != 0]
    turns = int(np.count_nonzero(np.diff(steps)))
    if turns > 3:
        out.append(
            f"rho changed direction {turns} times (beyond the law's random step) over "
            f"{len(rhos)} evaluations: the adaptation chatters between values"
            + (
                "; (7.10) steps on the change of eta between windows, which a duty that "
                "differs from window to window moves by itself: law = 'rul_tracking' does "
                "not use eta"
                if cfg.law == "inflection"
                else ""
            )
        )
    stalled = (
        cfg.law == "inflection"
        and last.active
        and not met
        and float(rhos.max() - rhos[rhos > 0].min()) < 5.0 * cfg.gain
    )
    if stalled:
        out.append(
            f"the inflection law (7.10) never climbed (rho {rhos[rhos > 0].min():.3g} to "
            f"{rhos.max():.3g}): eta gained less than [supervisor] threshold = "
            f"{cfg.threshold:g} per step of rho (eta = {last.eta:.3g} at the end); try "
            "law = 'rul_tracking', or a larger weight on the driver"
        )
    releases = sum(d.action == "release" for d in decisions)
    if releases > 3:
        out.append(
            f"the supervisor engaged and released {releases} times: the RUL of its horizon "
            "swings about the mission; give it a longer [supervisor] horizon_s"
        )
    exhausted = [d for d in decisions if d.action == "exhausted"]
    if exhausted and not met:
        out.append(f"at t = {exhausted[-1].t:g} s {exhausted[-1].reason}")
    if not met:
        out.append(
            f"the mission is missed with the supervisor: t_RUL(lb) = {t_lb_h:,.0f} h < "
            f"{t_h:,.0f} h at rho = {rhos[-1]:.4g}"
        )
    return out


def _sample_grid_warning(history: Sequence[SupervisorRecord], t_lb_fine_h: float) -> list[str]:
    """The supervisor judges the RUL from the samples, the report from the fine grid; when
    they part by more than 2 % at the end (a reference with kinks between samples, such as
    a table at the sample rate, drives current the samples do not see), say so."""
    if not history or not (math.isfinite(t_lb_fine_h) and t_lb_fine_h > 0):
        return []
    seen = history[-1].t_rul_lb_h
    if not math.isfinite(seen) or abs(seen / t_lb_fine_h - 1.0) <= 0.02:
        return []
    return [
        f"the supervisor's last t_RUL(lb), from the samples, is {seen:,.0f} h; the fine grid "
        f"gives {t_lb_fine_h:,.0f} h ({seen / t_lb_fine_h - 1:+.1%}): its decisions rest on "
        "a duty the samples do not show whole (a reference with kinks between samples, e.g. "
        "a table at the sample rate)"
    ]


def run_scenario(s: Scenario, *, reference: Reference | None = None) -> ScenarioOutcome:
    """Run the nominal loop (Δu ≡ 0) and the reconfigured loop of scenario ``s``: build its
    objects (:func:`~prolong.app.builder.build`), then
    :func:`~prolong.analysis.reconfiguration.compare_reconfiguration`. ``reference``
    replaces the scenario's own (the tiers pass a phase's command scaled by a channel's
    share, without making a scenario of each)."""
    b = build(s, reference=reference)
    sup_cfg = s.config.supervisor
    t_mission = s.config.mission.t_mission_h
    comparison = b.compare()
    warnings = list(b.warnings)
    if b.period is not None:  # supervised
        after = comparison.rul_reconfigured
        warnings += _supervisor_warnings(
            comparison.supervisor_history,
            comparison.supervisor_decisions,
            sup_cfg,
            comparison.prognostics.mission_met,
            after.t_lb_h,
            t_mission,
        )
        warnings += _sample_grid_warning(comparison.supervisor_history, after.t_lb_h)
    if not math.isfinite(comparison.rul_nominal.t_lb_h):
        warnings.append(
            "the fault never progresses under this duty (t_RUL infinite without "
            "reconfiguration): check its driver, its inputs and its constants"
        )
    return ScenarioOutcome(
        scenario=s, comparison=comparison, warnings=tuple(warnings + list(comparison.warnings))
    )
