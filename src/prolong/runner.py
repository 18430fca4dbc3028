"""Run a scenario: the X-38 EMA nominal and reconfigured, side by side, with figures of merit."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from prolong.analysis.efficiency import ConstraintReport, check_constraints, efficiency
from prolong.control.constraints import SetpointLimits
from prolong.control.mpc import SetpointMPC
from prolong.control.weights import normalized_weights
from prolong.plants.ema import ema_plant
from prolong.scenario import Scenario
from prolong.simulation.closed_loop import ClosedLoopResult, run_closed_loop
from prolong.simulation.references import (
    Aperiodic,
    Ramp,
    Reference,
    Sine,
    Tabulated,
    nyquist_bound_hz,
)
from prolong.systems.discretize import discretize

__all__ = ["ScenarioMetrics", "ScenarioOutcome", "build_reference", "run_scenario"]

DEG = math.pi / 180.0
I_M = 0  # index of the motor current in the EMA state
THETA_L = 3  # index of the load (actuator) position


def build_reference(s: Scenario) -> Reference:
    """The reference of ``[reference]`` in radians."""
    ref = s["reference"]
    kind = ref["kind"]
    if kind == "sine":
        return Sine(
            amplitude=ref["amplitude_deg"] * DEG,
            frequency_hz=ref["frequency_hz"],
            phase=ref["phase_deg"] * DEG,
            offset=ref["offset_deg"] * DEG,
        )
    if kind == "ramp":
        return Ramp(slope=ref["slope_deg_s"] * DEG, offset=ref["offset_deg"] * DEG)
    if kind == "aperiodic":
        return Aperiodic(
            amplitude=ref["amplitude_deg"] * DEG, bandwidth_hz=ref["bandwidth_hz"], seed=ref["seed"]
        )
    path = s.base_dir / ref["path"]
    return Tabulated.from_csv(path, scale=DEG)


@dataclass(frozen=True)
class ScenarioMetrics:
    """The figures of merit of a run (angles in degrees, currents in amperes)."""

    eta: float
    rms_current_nominal_A: float
    rms_current_reconfigured_A: float
    max_abs_current_nominal_A: float
    max_abs_current_reconfigured_A: float
    max_abs_delta_u_deg: float
    max_abs_delta_u_step_deg: float
    max_abs_u_deg: float
    tracking_error_max_deg: float
    tracking_error_max_nominal_deg: float
    constraint_violation: float
    nyquist_bound_hz: float

    def as_dict(self) -> dict[str, float]:
        """The metrics as a flat dict (the JSON keys of ``prolong run --json``)."""
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass(frozen=True, eq=False)
class ScenarioOutcome:
    """Both runs of a scenario, their metrics, and warnings for the user."""

    scenario: Scenario
    nominal: ClosedLoopResult
    reconfigured: ClosedLoopResult
    metrics: ScenarioMetrics
    constraints: ConstraintReport
    warnings: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        """One JSON-ready object: the metrics, status counts, warnings, the scenario."""
        return {
            **self.metrics.as_dict(),
            "status_counts": self.reconfigured.status_counts(),
            "hold": self.reconfigured.hold.value,
            "plant_mode": self.reconfigured.mode.value,
            "warnings": list(self.warnings),
            "scenario": self.scenario.as_dict(),
        }


def _rms(result: ClosedLoopResult, t_from: float) -> float:
    return math.sqrt(result.mean_square(I_M, t_from))


def run_scenario(s: Scenario) -> ScenarioOutcome:
    """Run the nominal loop (Δu ≡ 0) and the reconfigured loop of scenario ``s``."""
    plant = ema_plant()
    reference = build_reference(s)
    mpc_cfg, lim_cfg, sim_cfg = s["mpc"], s["constraints"], s["simulation"]
    Ts = mpc_cfg["Ts"]
    warnings: list[str] = []
    f_ub = nyquist_bound_hz(Ts)
    if reference.max_frequency_hz > f_ub:
        warnings.append(
            f"reference frequency {reference.max_frequency_hz:g} Hz exceeds the aliasing bound "
            f"f_ub = 1/(2 Ts) = {f_ub:g} Hz (6.8): the adjustment cannot follow it"
        )
    if isinstance(reference, Tabulated) and reference.end_s < sim_cfg["duration_s"]:
        warnings.append(f"reference table ends at {reference.end_s:g} s; its last value is held")
    limits = SetpointLimits.symmetric(
        lim_cfg["u_max_deg"] * DEG, lim_cfg["du_max_deg"] * DEG, lim_cfg["rate_max_deg"] * DEG
    )
    i_max = lim_cfg["i_max_A"]
    q_norm = mpc_cfg["q_norm_current_A"] or i_max
    Q, R = normalized_weights(
        np.diag([1.0, 0, 0, 0, 0]), [[1.0]], [q_norm, 0, 0, 0, 0], [limits.du_max]
    )
    state_limits = None
    if lim_cfg["enforce_current"]:
        inf = np.inf
        state_limits = ([-i_max, -inf, -inf, -inf, -inf], [i_max, inf, inf, inf, inf])
    mpc = SetpointMPC(
        discretize(plant, Ts, s.hold),
        mpc_cfg["horizon"],
        Q,
        float(R[0, 0]),
        limits,
        state_limits=state_limits,
        cost=mpc_cfg["cost"],
    )
    torque = s["load"]["torque_inlbf"]

    def load(t: np.ndarray) -> np.ndarray:
        return np.full(np.shape(t), torque)

    common: dict[str, Any] = dict(
        duration=sim_cfg["duration_s"],
        Ts=Ts,
        mode=s["plant"]["mode"],
        load=load,
        substeps=s["plant"]["substeps"],
    )
    nominal = run_closed_loop(plant, reference, hold=s.hold, **common)
    reconf = run_closed_loop(plant, reference, controller=mpc, rho=mpc_cfg["rho"], **common)
    t0 = sim_cfg["steady_from_s"]
    report = check_constraints(reconf, limits, state=I_M, state_limit=i_max)
    if report.violation > 0:
        warnings.append(f"a limit of Table 7.1 was exceeded by {report.violation:.3g}")
    metrics = ScenarioMetrics(
        eta=efficiency(nominal, reconf, state=I_M, t_from=t0),
        rms_current_nominal_A=_rms(nominal, t0),
        rms_current_reconfigured_A=_rms(reconf, t0),
        max_abs_current_nominal_A=float(np.abs(nominal.x[:, I_M]).max()),
        max_abs_current_reconfigured_A=report.max_abs_state,
        max_abs_delta_u_deg=report.max_abs_delta_u / DEG,
        max_abs_delta_u_step_deg=report.max_abs_delta_u_step / DEG,
        max_abs_u_deg=report.max_abs_u / DEG,
        tracking_error_max_deg=float(np.abs(reconf.r - reconf.x[:, THETA_L]).max()) / DEG,
        tracking_error_max_nominal_deg=float(np.abs(nominal.r - nominal.x[:, THETA_L]).max()) / DEG,
        constraint_violation=report.violation,
        nyquist_bound_hz=f_ub,
    )
    return ScenarioOutcome(
        scenario=s,
        nominal=nominal,
        reconfigured=reconf,
        metrics=metrics,
        constraints=report,
        warnings=tuple(warnings),
    )
