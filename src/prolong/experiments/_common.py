"""Shared building blocks of the reproduction experiments (the X-38 EMA of Chapter 7)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from prolong.analysis.efficiency import efficiency
from prolong.control.builder import setpoint_mpc
from prolong.control.constraints import SetpointLimits
from prolong.control.mpc import SetpointMPC, SolverFactory
from prolong.plants.ema import ema_phm, ema_system
from prolong.prognostics.phm import FaultPHM
from prolong.prognostics.presets import prognostic_preset
from prolong.prognostics.winding import WindingInsulationModel
from prolong.simulation.closed_loop import ClosedLoopResult, ConstantLoad, run_closed_loop
from prolong.simulation.references import Reference, Sine

DEG = math.pi / 180.0
SYSTEM = ema_system()
PLANT = SYSTEM.plant
LIMITS = SetpointLimits.symmetric(60 * DEG, 5 * DEG, 2.5 * DEG)  # Table 7.1
I_MAX_A = 20.0  # Table 7.1
TS = 0.02


def mpc(
    hold: str = "foh",
    horizon: int = 5,
    *,
    current_limit: bool = False,
    solver_factory: SolverFactory | None = None,
    q_norm_A: float | None = None,
) -> SetpointMPC:
    """The set-point MPC of §7.2.3.2 (p = 5, Ts = 0.02 s, Table 7.1): weights (7.7) on the
    motor current normalized by Table 7.1's 20 A (or by ``q_norm_A``: (7.8)'s printed
    Q = 1.778e-4 is 1/75²), optionally that limit as soft rows."""
    return setpoint_mpc(
        SYSTEM,
        Ts=TS,
        horizon=horizon,
        hold=hold,
        limits=LIMITS,
        weights={"i_m": 1.0},
        normalize=None if q_norm_A is None else {"i_m": q_norm_A},
        state_max={"i_m": I_MAX_A},
        enforce_state_limits=current_limit,
        solver_factory=solver_factory,
    )


@dataclass(frozen=True, eq=False)
class Pair:
    """A nominal and a reconfigured run of the same case, and η over the steady part."""

    nominal: ClosedLoopResult
    reconfigured: ClosedLoopResult
    eta: float
    t_from: float


def pair(
    reference: Reference,
    *,
    mode: str = "continuous",
    hold: str = "foh",
    rho: float = 1e5,
    duration: float = 3.0,
    t_from: float = 1.0,
    torque: float = 0.0,
    controller: SetpointMPC | None = None,
) -> Pair:
    """Run nominal and reconfigured; η (7.4) over ``t >= t_from``."""

    load = ConstantLoad(torque)
    kw = dict(duration=duration, Ts=TS, mode=mode, load=load)
    nominal = run_closed_loop(PLANT, reference, hold=hold, **kw)  # type: ignore[arg-type]
    rec = run_closed_loop(PLANT, reference, controller=controller or mpc(hold), rho=rho, **kw)  # type: ignore[arg-type]
    return Pair(nominal, rec, efficiency(nominal, rec, state=0, t_from=t_from), t_from)


def sine(frequency_hz: float = 2.0, amplitude_deg: float = 60.0, phase: float = 0.0) -> Sine:
    """The sinusoidal reference of Chapter 7."""
    return Sine(amplitude=amplitude_deg * DEG, frequency_hz=frequency_hz, phase=phase)


def phm(error: float = 0.395) -> FaultPHM:
    """The PHM module with the dissertation_table_7_3 preset at T_a = 300 K (§7.7.1)."""
    p = prognostic_preset("dissertation_table_7_3")
    return ema_phm(WindingInsulationModel(p.params), p.zone, 300.0, error=error)


def window(result: ClosedLoopResult, t_from: float) -> slice:
    """Index range of ``t >= t_from``."""
    i = int(np.searchsorted(result.t, t_from - 1e-12))
    return slice(i, None)
