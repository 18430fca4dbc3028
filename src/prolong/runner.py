"""Run a scenario: the X-38 EMA nominal and reconfigured, side by side, with figures of merit."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from prolong.analysis.efficiency import ConstraintReport, check_constraints, efficiency
from prolong.analysis.uncertainty import current_uncertainty
from prolong.control.constraints import SetpointLimits
from prolong.control.guard import GuardConfig, GuardedController
from prolong.control.mpc import SetpointMPC, SolverFactory
from prolong.control.weights import normalized_weights
from prolong.plants.ema import EMA_PLAUSIBLE_RANGE, ema_plant
from prolong.prognostics.hazard import delta_t_rul, pui, rli
from prolong.prognostics.phm import (
    DISSERTATION_CURRENT_SIGMA,
    PrognosticInput,
    RULPrediction,
    WindingPHM,
    error_bound,
)
from prolong.prognostics.presets import prognostic_preset
from prolong.prognostics.winding import WindingInsulationModel
from prolong.scenario import Scenario
from prolong.simulation.closed_loop import ClosedLoopResult, ConstantLoad, run_closed_loop
from prolong.simulation.references import (
    Aperiodic,
    Ramp,
    Reference,
    Sine,
    Tabulated,
    nyquist_bound_hz,
)
from prolong.supervision.adaptation import AdaptationLaw, InflectionSearch, RULTracking
from prolong.supervision.supervisor import LowLevelSupervisor, SupervisorRecord
from prolong.systems.discretize import Hold, discretize
from prolong.systems.linear import LinearPlant

__all__ = [
    "PrognosticMetrics",
    "ScenarioMetrics",
    "ScenarioOutcome",
    "build_phm",
    "build_reference",
    "predict_rul",
    "run_scenario",
]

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
            amplitude=ref["amplitude_deg"] * DEG,
            bandwidth_hz=ref["bandwidth_hz"],
            seed=ref["seed"],
            rolloff=ref["rolloff"],
        )
    return Tabulated.from_csv(s.base_dir / ref["path"], scale=DEG)


def build_phm(s: Scenario) -> WindingPHM:
    """The PHM module of ``[prognostics]``: preset, ambient, error bound ``z_(1-β) σ``."""
    cfg = s["prognostics"]
    preset = prognostic_preset(cfg["preset"])
    sigma = cfg["current_sigma"]
    if sigma is None:
        if cfg["uncertainty"] == "dissertation":
            sigma = DISSERTATION_CURRENT_SIGMA
        else:
            study = current_uncertainty(np.random.default_rng(cfg["seed"]), samples=2000)
            sigma = float(study.sigma.max())
    return WindingPHM(
        WindingInsulationModel(preset.params),
        preset.zone,
        cfg["ambient_K"],
        error=error_bound(sigma, cfg["beta"]),
        current_index=I_M,
        rule=cfg["bound_rule"],
    )


def _build_law(cfg: Any) -> AdaptationLaw:
    if cfg["law"] == "inflection":
        return InflectionSearch(
            rho_min=cfg["rho_min"],
            rho_max=cfg["rho_max"],
            gain=cfg["gain"],
            variance=cfg["variance"],
            threshold=cfg["threshold"],
        )
    return RULTracking(rho_min=cfg["rho_min"], rho_max=cfg["rho_max"], factor=cfg["factor"])


@dataclass(frozen=True)
class ScenarioMetrics:
    """Control figures of merit of a run (angles in degrees, currents in amperes)."""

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
    rho_final: float


@dataclass(frozen=True)
class PrognosticMetrics:
    """RUL before and after reconfiguration (hours), with the metrics of §5.5.2."""

    t_mission_h: float
    t_rul_lb_nominal_h: float
    t_rul_ub_nominal_h: float
    t_rul_lb_reconfigured_h: float
    t_rul_ub_reconfigured_h: float
    delta_t_rul_h: float
    eps_rul_nominal_h: float
    eps_rul_reconfigured_h: float
    rli: float
    pui: float
    current_error_bound: float
    mission_met: bool
    mission_met_nominal: bool


@dataclass(frozen=True, eq=False)
class ScenarioOutcome:
    """Both runs of a scenario, their metrics and predictions, and warnings for the user."""

    scenario: Scenario
    nominal: ClosedLoopResult
    reconfigured: ClosedLoopResult
    metrics: ScenarioMetrics
    prognostics: PrognosticMetrics
    rul_nominal: RULPrediction
    rul_reconfigured: RULPrediction
    supervisor_history: tuple[SupervisorRecord, ...]
    constraints: ConstraintReport
    warnings: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        """One JSON-ready object: the metrics, status counts, warnings, the scenario."""
        flat: dict[str, Any] = {**asdict(self.metrics), **asdict(self.prognostics)}
        return {
            **{k: (v if isinstance(v, bool) else float(v)) for k, v in flat.items()},
            "status_counts": self.reconfigured.status_counts(),
            "hold": self.reconfigured.hold.value,
            "plant_mode": self.reconfigured.mode.value,
            "supervisor": [asdict(h) for h in self.supervisor_history],
            "warnings": list(self.warnings),
            "scenario": self.scenario.as_dict(),
        }


def _rms(result: ClosedLoopResult, t_from: float) -> float:
    return math.sqrt(result.mean_square(I_M, t_from))


def predict_rul(
    phm: WindingPHM, plant: LinearPlant, result: ClosedLoopResult, t_from: float, torque: float
) -> RULPrediction:
    """RUL if the steady part of ``result`` repeats until failure."""
    keep = result.t >= t_from - 1e-12
    dt = float(result.t[1] - result.t[0])
    offset = plant.steady_state_gains()[1] @ np.array([torque])
    return phm.predict(
        PrognosticInput(
            dt=dt,
            r=result.r[keep],
            delta_u=result.delta_u[keep],
            x_m=result.x[keep],
            steady_offset=offset,
        )
    )


def _warnings(s: Scenario, reference: Reference) -> list[str]:
    out: list[str] = []
    f_ub = nyquist_bound_hz(s["mpc"]["Ts"])
    if reference.max_frequency_hz > f_ub:
        out.append(
            f"reference frequency {reference.max_frequency_hz:g} Hz exceeds the aliasing bound "
            f"f_ub = 1/(2 Ts) = {f_ub:g} Hz (6.8): the adjustment cannot follow it"
        )
    if isinstance(reference, Tabulated) and reference.end_s < s["simulation"]["duration_s"]:
        out.append(f"reference table ends at {reference.end_s:g} s; its last value is held")
    return out


def ema_mpc(
    plant: LinearPlant,
    *,
    Ts: float,
    horizon: int,
    hold: str | Hold,
    limits: SetpointLimits,
    i_max_A: float,
    q_norm_A: float | None = None,
    current_limit: bool,
    cost: str = "samples",
    solver_factory: SolverFactory | None = None,
) -> SetpointMPC:
    """The set-point MPC on the EMA (§7.2.3.2): weights (7.7) normalized by the motor
    current ``q_norm_A`` (default ``i_max_A``, Table 7.1) and ``Δu_max``; with
    ``current_limit``, ``|i_m| <= i_max_A`` as soft state rows."""
    Q, R = normalized_weights(
        np.diag([1.0, 0, 0, 0, 0]), [[1.0]], [q_norm_A or i_max_A, 0, 0, 0, 0], [limits.du_max]
    )
    inf = np.inf
    rows = ([-i_max_A, -inf, -inf, -inf, -inf], [i_max_A, inf, inf, inf, inf])
    return SetpointMPC(
        discretize(plant, Ts, hold),
        horizon,
        Q,
        float(R[0, 0]),
        limits,
        state_limits=rows if current_limit else None,
        cost=cost,
        solver_factory=solver_factory,
    )


def _controller(s: Scenario, plant: LinearPlant) -> tuple[GuardedController, SetpointLimits]:
    mpc_cfg, lim_cfg = s["mpc"], s["constraints"]
    limits = SetpointLimits.symmetric(
        lim_cfg["u_max_deg"] * DEG, lim_cfg["du_max_deg"] * DEG, lim_cfg["rate_max_deg"] * DEG
    )
    mpc = ema_mpc(
        plant,
        Ts=mpc_cfg["Ts"],
        horizon=mpc_cfg["horizon"],
        hold=s.hold,
        limits=limits,
        i_max_A=lim_cfg["i_max_A"],
        q_norm_A=mpc_cfg["q_norm_current_A"],
        current_limit=lim_cfg["enforce_current"],
        cost=mpc_cfg["cost"],
    )
    safety = s["safety"]
    deadline = safety["deadline_ms"]
    config = GuardConfig(
        max_missing=safety["max_missing"],
        max_frozen=safety["max_frozen"],
        deadline_s=None if deadline is None else deadline / 1000.0,
        measurement_limits=EMA_PLAUSIBLE_RANGE,
    )
    return GuardedController(mpc, config), limits


def run_scenario(s: Scenario) -> ScenarioOutcome:
    """Run the nominal loop (Δu ≡ 0) and the reconfigured loop of scenario ``s``."""
    plant = ema_plant()
    reference = build_reference(s)
    sim_cfg, sup_cfg = s["simulation"], s["supervisor"]
    warnings = _warnings(s, reference)
    mpc, limits = _controller(s, plant)
    phm = build_phm(s)
    t_mission = s["mission"]["t_mission_h"]
    supervisor = None
    if sup_cfg["law"] != "off":
        supervisor = LowLevelSupervisor(
            law=_build_law(sup_cfg),
            phm=phm,
            t_mission_h=t_mission,
            period=sup_cfg["period"],
            rho0=sup_cfg["rho0"],
            rng=np.random.default_rng(sup_cfg["seed"]),
        )
    torque = s["load"]["torque_inlbf"]
    load = ConstantLoad(torque)

    common: dict[str, Any] = dict(
        duration=sim_cfg["duration_s"],
        Ts=s["mpc"]["Ts"],
        mode=s["plant"]["mode"],
        load=load,
        substeps=s["plant"]["substeps"],
    )
    nominal = run_closed_loop(plant, reference, hold=s.hold, **common)
    reconf = run_closed_loop(
        plant, reference, controller=mpc, rho=s["mpc"]["rho"], supervisor=supervisor, **common
    )
    t0 = sim_cfg["steady_from_s"]
    report = check_constraints(reconf, limits, state=I_M, state_limit=s["constraints"]["i_max_A"])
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
        nyquist_bound_hz=nyquist_bound_hz(s["mpc"]["Ts"]),
        rho_final=float(reconf.rho_k[-1]),
    )
    before = predict_rul(phm, plant, nominal, t0, torque)
    after = predict_rul(phm, plant, reconf, t0, torque)
    prog = PrognosticMetrics(
        t_mission_h=t_mission,
        t_rul_lb_nominal_h=before.t_lb_h,
        t_rul_ub_nominal_h=before.t_ub_h,
        t_rul_lb_reconfigured_h=after.t_lb_h,
        t_rul_ub_reconfigured_h=after.t_ub_h,
        delta_t_rul_h=delta_t_rul(before.estimate, after.estimate),
        eps_rul_nominal_h=before.estimate.width,
        eps_rul_reconfigured_h=after.estimate.width,
        rli=rli(before.estimate, after.estimate),
        pui=pui(before.estimate, after.estimate),
        current_error_bound=phm.error,
        mission_met=after.t_lb_h >= t_mission,
        mission_met_nominal=before.t_lb_h >= t_mission,
    )
    history = tuple(supervisor.history) if supervisor is not None else ()
    return ScenarioOutcome(
        scenario=s,
        nominal=nominal,
        reconfigured=reconf,
        metrics=metrics,
        prognostics=prog,
        rul_nominal=before,
        rul_reconfigured=after,
        supervisor_history=history,
        constraints=report,
        warnings=tuple(warnings),
    )
