"""The results files as records: one frozen model per file and per nested object, the one
source of their JSON Schemas.

``results.json`` of ``prolong run`` (:class:`RunRecord`; a scenario with channels or phases
writes :class:`HierarchyRecord`), ``mission.json`` of ``prolong mission``
(:class:`MissionRecord`) and ``compare.json`` of ``prolong compare``
(:class:`CompareRecord`). The schemas shipped in ``prolong/schemas/`` are generated from
these models (``python -m prolong.app.records --write``; a test regenerates them and
fails when one is not current), and the tests validate every output against its model,
so a key added to a result and not here, or described here and not written, fails them.
Every plant writes the same keys; ``schema_version`` (:data:`SCHEMA_VERSION`) changes when
they do (CHANGELOG.md).
"""

from __future__ import annotations

import json
import sys
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from prolong._version import SCHEMA_VERSION

__all__ = [
    "FILES",
    "SCHEMA_VERSION",
    "CompareRecord",
    "HierarchyRecord",
    "MissionRecord",
    "Record",
    "RunRecord",
    "schema",
    "write",
]


class Record(BaseModel):
    """A JSON object of a results file: no key beyond those described."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, strict=True, allow_inf_nan=False, use_attribute_docstrings=True
    )


# ------------------------------------------------------------------------ results
class Units(Record):
    """The unit of each signal of the run (the plant's own)."""

    setpoint: str
    driver: str


class FaultModeRecord(Record):
    """One fault mode of the run: its driver's RMS and its own RUL bounds [h]."""

    rms_driver_nominal: float | None
    rms_driver_reconfigured: float | None
    t_rul_lb_nominal_h: float | None
    t_rul_ub_nominal_h: float | None
    t_rul_lb_reconfigured_h: float | None
    t_rul_ub_reconfigured_h: float | None
    name: str
    driver: str


class SupervisorEvaluation(Record):
    """One evaluation of the supervisor (Fig. 4.5)."""

    t: float
    rho: float
    t_rul_lb_h: float | None
    t_rul_ub_h: float | None
    eta: float
    active: bool


class SupervisorDecisionRecord(Record):
    """One change of course of the low-level supervisor."""

    t: float
    tier: Literal["reconfiguration"]
    action: Literal["engage", "release", "widen", "exhausted"]
    reason: str


class RunRecord(Record):
    """prolong run: results.json"""

    schema_version: Literal[2]
    """The format of this file (CHANGELOG.md says what each version changed)."""

    eta: float | None
    """Reconfiguration efficiency eta (7.4) of the first fault's driver over the steady window, on
    the MPC's samples (the supervisor's definition): 1 - sum(x_d^2)_reconfigured /
    sum(x_d^2)_nominal; null when the nominal loop hardly drives the fault (undefined.eta says
    why)."""
    rms_driver_nominal: float
    """RMS of the first fault's driver over the steady window, nominal loop (driver's unit)."""
    rms_driver_reconfigured: float
    """RMS of the first fault's driver over the steady window, reconfigured loop (driver's unit)."""
    max_abs_driver_nominal: float
    """Largest |driver| over the whole nominal run (driver's unit)."""
    max_abs_driver_reconfigured: float
    """Largest |driver| over the whole reconfigured run (driver's unit)."""
    max_abs_delta_u: float
    """Largest |delta_u| at any grid point (set-point unit); limit [constraints] du_max."""
    max_abs_delta_u_step: float
    """Largest change of delta_u between two MPC samples (set-point unit); limit rate_max."""
    max_abs_u: float
    """Largest |u| = |r + delta_u| commanded at any grid point (set-point unit); limit
    setpoint_max."""
    tracking_error_max: float
    """Largest |r - x_tracked| of the reconfigured run (set-point unit)."""
    tracking_error_max_nominal: float
    """Largest |r - x_tracked| of the nominal run (set-point unit)."""
    constraint_violation: float
    """Largest excess over any limit of [constraints] at any grid point (0 when every limit
    held)."""
    nyquist_bound_hz: float
    """Aliasing bound f_ub = 1/(2 Ts) (6.8) [Hz]."""
    rho_final: float
    """Adaptation parameter rho at the last MPC step."""
    saturated: bool
    """The reconfigured loop saturated over the steady window: its set-point was clipped to [u_min,
    u_max] or a limit of [constraints] was exceeded (saturation says how); eta and the life
    gained then count what the limits cut off."""
    t_mission_h: float
    """Mission time the RUL lower bound must cover [h]."""
    t_rul_lb_nominal_h: float | None
    """t_RUL(lb) of the plant (first fault mode to fail), nominal duty [h]."""
    t_rul_ub_nominal_h: float | None
    """t_RUL(ub) of the plant, nominal duty [h]."""
    t_rul_lb_reconfigured_h: float | None
    """t_RUL(lb) of the plant, reconfigured duty [h]."""
    t_rul_ub_reconfigured_h: float | None
    """t_RUL(ub) of the plant, reconfigured duty [h]."""
    delta_t_rul_h: float | None
    """Life gained, t*_RUL(lb) - t_RUL(lb) (5.37) [h]."""
    eps_rul_nominal_h: float | None
    """Confidence width eps_RUL = t_RUL(ub) - t_RUL(lb) (2.7), nominal [h]."""
    eps_rul_reconfigured_h: float | None
    """Confidence width eps*_RUL, reconfigured [h]."""
    rli: float | None
    """Remaining life increase (5.39); null when t_RUL(lb) is 0 or infinite (undefined.rli says
    why)."""
    pui: float | None
    """Prediction uncertainty increase (5.40); null when eps_RUL is 0 or infinite (undefined.pui
    says why)."""
    driver_error_bound: float
    """Relative driver error bound e of (7.12) the PHM used."""
    mission_met: bool
    """Reconfigured t_RUL(lb) >= t_mission_h."""
    mission_met_nominal: bool
    """Nominal t_RUL(lb) >= t_mission_h."""
    plant: str
    """Name of the system ([plant] model, or the factory's System name)."""
    tracked: str
    """The state that follows the set-point."""
    driver: str
    """The state that drives the first fault mode (eta and the RMS figures)."""
    units: Units
    """Units of the set-point and of the driver."""
    fault_modes: list[FaultModeRecord]
    """Each fault mode: name, driver, its driver's RMS nominal and reconfigured, its own RUL bounds
    [h]."""
    status_counts: dict[str, Annotated[int, Field(ge=0)]]
    """How many MPC steps ended in each status (ok, nominal, state_limit_relaxed, predicted_state,
    fallback_*), and setpoint_clipped: how many of those steps also clipped the set-point (a flag
    beside the statuses)."""
    hold: Literal["zoh", "foh"]
    """How delta_u is held between samples: zoh or foh."""
    plant_mode: Literal["continuous", "discrete"]
    """How the plant was simulated: continuous or discrete."""
    supervisor: list[SupervisorEvaluation]
    """The supervisor's evaluations (Fig. 4.5): time [s], rho decided, predicted t_RUL(lb/ub) [h],
    eta of the window, whether reconfiguration is active."""
    supervisor_decisions: list[SupervisorDecisionRecord]
    """The supervisor's changes of course (Fig. 4.5): time [s], tier of the hierarchy, action
    (engage, release to the production loop, widen the delta_u bounds: new e_min+/e_max+,
    exhausted: the tier can give no more life) and the reason with its numbers."""
    level: Literal["none", "reconfiguration", "infeasible"]
    """The tier of §4.2 the run needed (one loop: the upper tiers need [[channels]] or
    [[mission.phases]], docs/hierarchy.md): none (the production loop alone meets the mission),
    reconfiguration (the reconfigured loop does), infeasible (neither does)."""
    warnings: list[str]
    """Warnings of the run, one sentence each."""
    undefined: dict[str, str]
    """For each figure reported as null because it is undefined (eta, rli, pui), why."""
    saturation: str
    """How the reconfigured loop saturated (empty when saturated is false)."""
    scenario: dict[str, Any]
    """The scenario as the file gave it (its own vocabulary), with the plant model, mode and hold
    filled in: loads back as the same scenario."""
    files: list[str] | None = None
    """--json only: the files written."""


# ------------------------------------------------------------------------ hierarchy
class ChannelRecord(Record):
    """One channel of the tiers."""

    name: str
    share: float
    effectiveness: float
    initial_damage: float
    t_rul_lb_h: float | None
    t_rul_ub_h: float | None
    mission_met: bool
    rho_final: list[float]
    """Per phase, the final stage's rho at its last MPC step: 0 where that phase's
    supervisor never engaged (the production loop alone)."""


class PhaseRecord(Record):
    """One mission phase and the demand scale the run ended with."""

    name: str
    priority: int
    fraction: float
    min_scale: float
    scale: float


class TierDecisionRecord(Record):
    """One decision of a tier of §4.2."""

    t: float
    tier: str
    action: str
    reason: str


class StageRecord(Record):
    """One stage of the escalation."""

    t_start: float
    tier: str
    shares: list[float]
    scales: list[float]


class HierarchyRecord(Record):
    """prolong run --json for a scenario with [[channels]] or [[mission.phases]]"""

    schema_version: Literal[2]
    """The format of this file (CHANGELOG.md says what each version changed)."""

    level: Literal["none", "reconfiguration", "redistribution", "mission_adaptation", "infeasible"]
    """The highest tier of §4.2 the run needed: none (the production loops alone meet the mission),
    reconfiguration (the low-level supervisors), redistribution (new shares), mission_adaptation
    (scaled phases), or infeasible (even the smallest scales miss)."""
    mission_met: bool
    """Every channel's t_RUL(lb) over the whole mission covers t_mission_h, from the final stage's
    simulated windows."""
    t_mission_h: float
    """The mission time [h] ([mission] t_mission_h)."""
    infeasible_by_h: float
    """How far [h] the weakest channel's t_RUL(lb) falls short of the mission (0 when met)."""
    channels: list[ChannelRecord]
    """Per channel: name, share of the command, effectiveness (normalized), initial_damage,
    t_rul_lb_h and t_rul_ub_h over the mission [h], mission_met, rho_final (per phase)."""
    phases: list[PhaseRecord]
    """Per mission phase: name, priority, fraction of the mission, min_scale, and the demand scale
    the run ended with."""
    decisions: list[TierDecisionRecord]
    """Every decision of every tier: t [s] on the run's clock (stage k starts at k x duration_s),
    tier, action, reason with its numbers."""
    stages: list[StageRecord]
    """The stages of the escalation: t_start [s], the tier that set them, the shares and the phase
    scales simulated."""
    constraint_violation: float
    """The largest excess over any limit of Table 7.1 in any channel, phase and grid point of the
    final stage (0: every limit held)."""
    effect_error_max: float
    """The largest |sum e_i r_i - sigma_p r_p| over the final stage's grids where no channel's
    reference saturates: the allocation preserves the commanded effect (0 up to rounding)."""
    effect_setpoint_error_max: float
    """The largest |sum e_i u_i - sigma_p r_p| of the set-points the channels applied (their MPCs'
    adjustments and any saturation included), over the final stage's grids: what the channels
    command together, against the command."""
    warnings: list[str]
    """The final stage's warnings, each prefixed by its channel (and phase)."""
    scenario: dict[str, Any]
    """The scenario as run (the file's vocabulary)."""
    files: list[str] | None = None
    """The files written (--json on the command line)."""


# ------------------------------------------------------------------------ mission
class TheoremCheck(Record):
    """A theorem's bound as printed and corrected, against the simulated errors."""

    windows: Annotated[int, Field(ge=1)]
    printed_held: Annotated[float, Field(ge=0, le=1)]
    corrected_held: Annotated[float, Field(ge=0, le=1)]
    simulated_over_printed_max: float | None
    simulated_over_corrected_max: float | None


class PairedDifference(Record):
    """A paired difference of failure times and its interval."""

    median: float | None
    """[h]"""
    low: float | None
    """[h]"""
    high: float | None
    """[h]"""
    pairs: Annotated[int, Field(ge=0)]
    """pairs compared"""


class CalibrationBin(Record):
    """One tenth of the life: how often the nominal arm's bounds missed."""

    life_fraction_low: Annotated[float, Field(ge=0, le=1)]
    """the bin's lower edge of t / t_failure"""
    life_fraction_high: Annotated[float, Field(ge=0, le=1)]
    """its upper edge"""
    predictions: Annotated[int, Field(ge=0)]
    """nominal predictions made in the bin"""
    hours: Annotated[float, Field(ge=0)]
    """the time they stand for [h]"""
    miss_below_lb: float | None
    """time-weighted share whose true remaining life fell below t_RUL(lb)"""
    miss_above_ub: float | None
    """likewise, above t_RUL(ub)"""
    margin: float | None
    """one-sided binomial 95 % margin on beta at the bin's effective sample size"""
    calibrated: bool | None
    """miss_below_lb <= beta + margin"""
    median_width_h: float | None
    """median t_RUL(ub) - t_RUL(lb) [h]"""


class MissionRecord(Record):
    """prolong mission --json (mission.json)"""

    schema_version: Literal[2]
    """The format of this file (CHANGELOG.md says what each version changed)."""

    missions: Annotated[int, Field(ge=1)]
    """Paired missions drawn (each actuator once nominal, once reconfigured)."""
    t_mission_h: float
    """The mission time [h]."""
    beta: float
    """[prognostics] beta: t_RUL(lb), t_RUL(ub) are the beta and 1 - beta quantiles."""
    estimator: Literal["particle_filter", "model"]
    """The PHM of the missions."""
    survival_nominal: Annotated[float, Field(ge=0, le=1)]
    """Fraction of the nominal missions alive at t_mission_h."""
    survival_reconfigured: Annotated[float, Field(ge=0, le=1)]
    """Fraction of the reconfigured missions alive at t_mission_h."""
    survival_ci_nominal: Annotated[
        list[Annotated[float, Field(ge=0, le=1)]], Field(min_length=2, max_length=2)
    ]
    """Clopper-Pearson 95 % interval of survival_nominal."""
    survival_ci_reconfigured: Annotated[
        list[Annotated[float, Field(ge=0, le=1)]], Field(min_length=2, max_length=2)
    ]
    """Clopper-Pearson 95 % interval of survival_reconfigured."""
    failure_time_quantiles_nominal_h: Annotated[
        list[float | None], Field(min_length=3, max_length=3)
    ]
    """5/50/95 % failure times [h] from the Kaplan-Meier curve (null where it never falls that
    low)."""
    failure_time_quantiles_reconfigured_h: Annotated[
        list[float | None], Field(min_length=3, max_length=3)
    ]
    """Likewise for the reconfigured missions."""
    rul_coverage: Annotated[float, Field(ge=0, le=1)] | None
    """Fraction of predictions, in missions whose failure was seen, whose [t_RUL(lb), t_RUL(ub)]
    holds the true remaining life."""
    rul_coverage_nominal: Annotated[float, Field(ge=0, le=1)] | None
    """rul_coverage over the nominal missions."""
    rul_coverage_reconfigured: Annotated[float, Field(ge=0, le=1)] | None
    """rul_coverage over the reconfigured missions."""
    metrics_missions: Annotated[int, Field(ge=0)]
    """Missions (both arms) whose failure was seen, over which the prediction metrics are taken."""
    alpha_lambda: Annotated[float, Field(ge=0, le=1)] | None
    """Fraction of those passing alpha-lambda (alpha = 0.2, lambda = 0.5, half the draws inside)."""
    relative_accuracy: float | None
    """Mean relative accuracy at lambda = 0.5 (Saxena, on the remaining life)."""
    prognostic_horizon_h: float | None
    """Median prognostic horizon [h] (Saxena's fixed-width alpha-bounds, alpha = 0.2, beta =
    0.5)."""
    prognostic_horizon_found: Annotated[float, Field(ge=0, le=1)] | None
    """Fraction of those missions that have a prognostic horizon."""
    damage_error_rms: float | None
    """RMS of the PHM's damage estimate minus the true damage over every window."""
    damage_within_2sigma: Annotated[float, Field(ge=0, le=1)] | None
    """Fraction of windows whose true damage lies within the estimate's 2 sigma (null without a
    spread)."""
    windows_per_mission: float
    """Mean fast windows per mission."""
    lost_samples: Annotated[int, Field(ge=0)]
    """Samples the loop's sensors lost or read as NaN, over all missions."""
    guard_fallbacks: Annotated[int, Field(ge=0)]
    """Controller steps that fell back (the guard's rules)."""
    two_scale_error: float | None
    """Richardson's estimate of the scheme's relative error in the first actuator's nominal failure
    time: the change with the jumps halved, doubled (first order in the jump); null if it did not
    fail."""
    theorem_5_3: TheoremCheck | None
    """Theorem 5.3's bound as printed and corrected against the simulated prediction errors over the
    MPC horizon."""
    theorem_5_2: TheoremCheck | None
    """Theorem 5.2 for the observer (null without partial measurement)."""
    files: list[str] | None = None
    """The files written (--json only)."""
    missions_saved: Annotated[int, Field(ge=0)]
    """pairs whose nominal twin failed before the mission's end and whose reconfigured twin did
    not"""
    missions_lost: Annotated[int, Field(ge=0)]
    """pairs whose reconfigured twin failed before the mission's end and whose nominal twin did
    not"""
    mcnemar_p: Annotated[float, Field(ge=0, le=1)]
    """exact McNemar p-value of saved against lost (1 when both are 0)"""
    failure_time_difference_h: PairedDifference
    """median of the paired failure-time differences (reconfigured - nominal) [h] over the pairs
    whose both twins failed, and its distribution-free 95 % interval (null below 6 pairs)"""
    calibration: Annotated[list[CalibrationBin], Field(min_length=10, max_length=10)]
    """the nominal arm's predictions by tenth of the life, each weighted by the time it stands
    for"""
    verdict: str
    """one line: saved, lost, McNemar, the paired difference"""
    warnings: list[str]
    """what the study's set-up makes doubtful (e.g. a particle filter with nothing that depends on
    the damage)"""


# ------------------------------------------------------------------------ compare
class ComparePoint(Record):
    """One run of one method at one knob value (the figures as ``prolong run`` takes them)."""

    knob: float | None
    """the method's knob (k, cutoff [Hz], rho, mission [h], the limit's driver RMS budget)"""
    tracking_rms: float
    """RMS error of the tracked state against the original command over the steady window"""
    pui: float | None
    """RUL interval width relative to the production loop's, minus 1 (5.40); null if undefined"""
    t_rul_lb_h: float | None
    """t_RUL(lb) if the steady window repeats until failure [h] (null: infinite)"""
    t_rul_ub_h: float | None
    """t_RUL(ub) [h] (null: infinite)"""
    rms_driver: float
    """RMS of the fault's driver [its unit]"""
    max_abs_delta_u: float
    """largest adjustment of the set-point from the original command [set-point unit]"""
    limits_held: bool
    """Table 7.1's and the state limits held over the whole run"""
    limit_broken: str
    """the limit broken most ("" when held)"""
    rho: float | None
    """the MPC's rho at the end (null without an MPC)"""
    settled: bool | None
    """a supervised run: its supervisor had stopped moving rho by the end (null without one)"""
    survival: Annotated[float, Field(ge=0, le=1)] | None
    """with --missions: the fraction of the drawn actuators alive at the mission's end under this
    point's policy (null without, and for the limit)"""


class CompareMethod(Record):
    """One method's curve."""

    name: str
    """production, derate, prefilter, fixed_rho, supervised, supervised_<law>, limit"""
    knob: Literal["-", "k", "cutoff_hz", "rho", "t_mission_h", "rms_driver_budget"]
    """what the points' knob is"""
    causal: bool
    """false for the limit (it knows the whole command)"""
    marked: Annotated[int, Field(ge=0)] | None
    """index of the point the method is known by (the mildest derating that meets; prolong's
    mission or rho)"""
    note: str
    """what the method is"""
    points: Annotated[list[ComparePoint], Field(min_length=1)]
    """its points in the order of the knob"""


class ProlongPoint(ComparePoint):
    """prolong as the scenario configures it."""

    method: Literal["supervised", "fixed_rho"]
    """the method the point belongs to"""


class MethodSummaryRecord(Record):
    """Where one method stands against prolong's point."""

    name: str
    life_ratio: float | None
    """its t_RUL(lb) at prolong's tracking loss over prolong's (null: out of its range)"""
    tracking_ratio: float | None
    """its tracking loss at prolong's t_RUL(lb) over prolong's (null: out of its range); 1 for
    prolong's own method"""
    tracking_at_mission: float | None
    """its tracking loss where its t_RUL(lb) reaches the mission: what meeting the mission costs
    with it [the tracked state's unit] (null: it does not reach the mission)"""
    within_limits: Annotated[list[bool], Field(min_length=3, max_length=3)]
    """for life_ratio, tracking_ratio and tracking_at_mission: whether it comes from points that
    hold Table 7.1's and the state limits"""


class CompareUnits(Record):
    """Units of the tracked state, the driver and the set-point."""

    tracked: str
    driver: str
    setpoint: str


class CompareRecord(Record):
    """prolong compare --json (compare.json)"""

    schema_version: Literal[2]
    """The format of this file (CHANGELOG.md says what each version changed)."""
    t_mission_h: float
    """the mission [h]"""
    tracked: str
    """the tracked state"""
    driver: str
    """the fault's driver"""
    units: CompareUnits
    methods: Annotated[list[CompareMethod], Field(min_length=5)]
    """every method's points"""
    prolong: ProlongPoint
    """prolong's point"""
    summary: list[MethodSummaryRecord]
    """every method against prolong's point"""
    derate_needed: float | None
    """the mildest derating k that meets the mission (null: none in (0, 1])"""
    below_limit: list[str]
    """causal points within the limits below the limit front beyond its tolerance (empty if the
    front is right)"""
    limit_tolerance: float
    """relative tolerance of that check"""
    verdict: str
    """one line: prolong against derating and against the limit"""
    warnings: list[str]
    """points that break a limit, what the scenario's settings earn"""
    missions: Annotated[int, Field(ge=0)]
    """drawn actuators each causal point's survival is counted over (0: not counted)"""
    files: list[str] | None = None
    """The files written (--json only)."""


# file name in prolong/schemas -> (model, title)
FILES: dict[str, tuple[type[Record], str]] = {
    "results.schema.json": (RunRecord, "prolong run: results.json"),
    "hierarchy.schema.json": (
        HierarchyRecord,
        "prolong run --json for a scenario with [[channels]] or [[mission.phases]]",
    ),
    "mission.schema.json": (MissionRecord, "prolong mission --json (mission.json)"),
    "compare.schema.json": (CompareRecord, "prolong compare --json (compare.json)"),
}


def schema(name: str) -> dict[str, Any]:
    """The JSON Schema (Draft 2020-12) of results file ``name`` (a key of :data:`FILES`),
    generated from its model."""
    model, title = FILES[name]
    out = _one_line(model.model_json_schema(mode="serialization"))
    out = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": f"prolong/{name}",
        **out,
        "title": title,
    }
    return out


def _one_line(node: Any) -> Any:
    """The schema with each description on one line (the docstrings wrap), without the
    titles pydantic makes of the keys' names."""
    if isinstance(node, dict):
        return {
            k: " ".join(v.split()) if k == "description" and isinstance(v, str) else _one_line(v)
            for k, v in node.items()
            if k != "title" or not isinstance(v, str)
        }
    if isinstance(node, list):
        return [_one_line(v) for v in node]
    return node


def text(name: str) -> str:
    """:func:`schema` as the file's text."""
    return json.dumps(schema(name), indent=2, ensure_ascii=False) + "\n"


def write(folder: Path) -> list[str]:
    """Write every schema into ``folder``; the names of those that changed."""
    changed = []
    for name in FILES:
        path = folder / name
        new = text(name)
        if not path.exists() or path.read_text(encoding="utf-8") != new:
            path.write_text(new, encoding="utf-8")
            changed.append(name)
    return changed


if __name__ == "__main__":  # pragma: no cover - a maintainer's command
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python -m prolong.app.records --write")
    folder = Path(str(resources.files("prolong").joinpath("schemas")))
    print("\n".join(write(folder)) or "current")
