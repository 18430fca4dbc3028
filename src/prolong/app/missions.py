"""Whole missions of a scenario, counted (issue 13; the first part: see docs/missions.md).

Each mission draws a *true* actuator — the plant's uncertain parameters from their 95 %
bands (Table D.1 for the X-38), the fault's from assumed bands, the failure threshold
uniformly from the hazard zone — and runs it by the two-time-scale scheme of
:mod:`prolong.simulation.two_scale`: a window of ``window_periods`` reference periods of
the fast closed loop on the true plant as it is at that moment, then a jump over hours.

The plant drifts while the mission runs: the winding resistance follows its temperature
(copper, +0.393 %/K, at the window's mean temperature rise on the periodic orbit, solved
with the resistance it implies), and the insulation's damage costs torque constant (the
degradation term of this model: ``k_t``, ``k_e`` fall by :data:`KT_LOSS` × L, so a worn
winding draws more current for the same torque and heats faster). The controller keeps the
nominal model (the unmatched case of §5.4.2).

The controller's side: its PHM is the scenario's, with the nominal fault parameters, on
the measured window; it estimates the damage by integrating its own predicted rate (dead
reckoning, no sensor of the damage), predicts ``t_RUL(lb)``/``t_RUL(ub)`` from there, and
the reconfigured missions adapt ρ at every window by (4.18) on that prediction against the
mission time left. The nominal missions keep ρ = 0.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong.analysis.survival import kaplan_meier, survival_at
from prolong.app.scenario import Scenario
from prolong.errors import ConfigError
from prolong.prognostics.faults import ArrheniusThermal
from prolong.simulation.two_scale import MissionTrace, Spacing, Window, simulate_mission
from prolong.supervision.adaptation import RULTracking

__all__ = ["COPPER_PER_K", "KT_LOSS", "MissionReport", "run_missions"]

COPPER_PER_K = (
    0.00393  # copper's resistance coefficient [1/K] (at 20 °C; Table E.1's R_0 at ambient)
)
KT_LOSS = 0.15  # fraction of k_t and k_e lost at L = 1 (this model's degradation term)
_FAULT_BANDS = {"gain_K_per_unit2": 0.10, "activation_K": 0.02, "tau_s": 0.10}  # 95 %


@dataclass(frozen=True)
class _Truth:
    plant: dict[str, float]  # EMA parameter overrides
    fault: ArrheniusThermal
    threshold: float


def _draw(rng: np.random.Generator, s: Scenario) -> _Truth:
    from prolong.plants.ema import EMAParameters

    if s.model != "x38_ema":
        raise ConfigError("prolong mission runs the X-38 EMA's winding (its drift is modelled)")
    fault = s.faults[0]
    if not isinstance(fault, ArrheniusThermal):
        raise ConfigError("prolong mission needs an Arrhenius-thermal first fault mode")
    nominal = EMAParameters()

    def z() -> float:  # a 95 % band is 1.96 sigma; truncated at the band
        v = rng.standard_normal() / 1.96
        return float(min(max(v, -1.0), 1.0))

    plant = {
        f: getattr(nominal, f) * (1.0 + EMAParameters.uncertainty(f) * z())
        for f in EMAParameters.uncertain_fields()
    }
    changes = {k: getattr(fault, k) * (1.0 + band * z()) for k, band in _FAULT_BANDS.items()}
    zone = fault.zone
    threshold = (
        float(rng.uniform(zone.lower, zone.upper)) if zone.upper > zone.lower else zone.lower
    )
    return _Truth(plant, dataclasses.replace(fault, **changes), threshold)


class _Mission:
    """One mission's windows: the true plant at (t, L), the controller's view of it."""

    def __init__(self, s: Scenario, truth: _Truth, reconfigure: bool, periods: int) -> None:
        from prolong.app.runner import build_controller, build_phm, build_reference

        self.s, self.truth, self.reconfigure = s, truth, reconfigure
        self.reference = build_reference(s)
        f = getattr(self.reference, "frequency_hz", None)
        self.duration = periods / f if f else 1.0
        self.guard = build_controller(s)[0]
        self.phm = build_phm(s)
        self.j = s.system.index(s.driver)
        self.rho, self.L_hat, self.t_last, self.rate_hat = 0.0, 0.0, 0.0, 0.0
        self.law, self.moves = RULTracking(), [0.0]  # (4.18) with its band and step rule
        self.rng = np.random.default_rng(0)  # the law protocol's; RULTracking draws nothing
        self.dT = 0.0  # the last window's mean temperature rise [K]
        self.T = float(s["mission"]["t_mission_h"])

    def _plant(self, L: float) -> Any:
        from prolong.plants.ema import EMAParameters, ema_system

        p = dict(self.truth.plant)
        worn = 1.0 - KT_LOSS * min(L, 1.5)
        p["k_t"], p["k_e"] = p["k_t"] * worn, p["k_e"] * worn
        p["R_tt"] = p["R_tt"] * (1.0 + COPPER_PER_K * self.dT)
        return ema_system(EMAParameters(**p))

    def __call__(self, t: float, L: float) -> Window:
        from prolong.prognostics.phm import PrognosticInput
        from prolong.simulation.closed_loop import run_closed_loop

        self.L_hat += self.rate_hat * (t - self.t_last)  # dead reckoning since the last window
        self.t_last = t
        res = run_closed_loop(
            self._plant(L),
            self.reference,
            duration=self.duration,
            Ts=self.s["mpc"]["Ts"],
            controller=self.guard.fresh(),
            rho=self.rho,
            substeps=20,
        )
        f = getattr(self.reference, "frequency_hz", None)
        keep = res.t >= (res.t[-1] - 1.0 / f if f else 0.0) - 1e-12
        dt = float(res.t[1] - res.t[0])
        drv = res.x[keep, self.j]
        m2 = float(np.mean(drv**2))
        g = self.truth.fault.gain_K_per_unit2
        self.dT = g * m2 / max(1.0 - COPPER_PER_K * g * m2, 1e-6)  # copper: R(T) in the heating
        hot = dataclasses.replace(
            self.truth.fault, gain_K_per_unit2=g * (1.0 + COPPER_PER_K * self.dT)
        )
        rate = float(hot.mean_rate(drv, dt, np.zeros(1))[0]) * 3600.0
        pred = self.phm.predict(
            PrognosticInput(
                dt=dt,
                r=res.r[keep],
                delta_u=res.delta_u[keep],
                x_m=res.x[keep],
                steady_offset=np.zeros(res.x.shape[1]),
                damage=self.L_hat,
            )
        )
        nominal_fault = self.s.faults[0]
        assert isinstance(nominal_fault, ArrheniusThermal)  # checked by _draw
        self.rate_hat = float(nominal_fault.mean_rate(drv, dt, np.zeros(1))[0]) * 3600.0
        if self.reconfigure:
            self._adapt(pred.t_lb_h, self.T - t)
        return Window(rate, pred.t_lb_h, pred.t_ub_h)

    def _adapt(self, t_lb: float, left: float) -> None:
        """The supervisor's rule on the prediction against the mission time left: engage at
        ρ_min when it misses, then :class:`~prolong.supervision.adaptation.RULTracking`."""
        if self.rho == 0.0:
            self.rho = self.law.rho_min if t_lb < left else 0.0
            return
        before = self.rho
        self.rho = self.law.update(
            before,
            moves=tuple(self.moves[-8:]),
            t_rul_h=t_lb,
            t_mission_h=left,
            eta=0.0,
            eta_prev=0.0,
            rng=self.rng,
        )
        self.moves.append(math.log(self.rho / before))


@dataclass(frozen=True)
class MissionReport:
    """Counted survival of ``missions`` paired missions, nominal and reconfigured."""

    missions: int
    t_mission_h: float
    nominal: tuple[MissionTrace, ...]
    reconfigured: tuple[MissionTrace, ...]

    def to_json(self) -> dict[str, Any]:
        """The keys of ``prolong mission --json`` (docs/missions.md)."""
        T = self.t_mission_h
        out: dict[str, Any] = {"missions": self.missions, "t_mission_h": T}
        for name, traces in (("nominal", self.nominal), ("reconfigured", self.reconfigured)):
            failed = [tr.failed for tr in traces]
            times = [tr.t_failure_h for tr in traces]
            c = survival_at(T, failed, times)
            km = kaplan_meier(failed, times)
            out[f"survival_{name}"] = c.fraction
            out[f"survival_ci_{name}"] = list(c.ci)
            out[f"failure_time_quantiles_{name}_h"] = [
                _num(km.quantile(q)) for q in (0.05, 0.5, 0.95)
            ]
        covered = [
            (lb <= true <= ub)
            for tr in self.reconfigured
            for lb, ub, true in zip(tr.t_rul_lb_h, tr.t_rul_ub_h, tr.true_rul_h, strict=True)
            if math.isfinite(true)
        ]
        out["rul_coverage"] = float(np.mean(covered)) if covered else None
        out["windows_per_mission"] = float(np.mean([tr.windows for tr in self.reconfigured]))
        return out


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def run_missions(
    s: Scenario,
    missions: int,
    rng: np.random.Generator,
    *,
    window_periods: int = 2,
    horizon_factor: float = 3.0,
) -> MissionReport:
    """``missions`` paired missions of ``s``: each drawn actuator once without and once
    with reconfiguration, simulated until failure or ``horizon_factor`` × the mission."""
    if not (isinstance(missions, int) and 1 <= missions <= 100_000):
        raise ConfigError(f"--missions must be a whole number in [1, 100000]; got {missions!r}")
    T = float(s["mission"]["t_mission_h"])
    nominal: list[MissionTrace] = []
    reconf: list[MissionTrace] = []
    spacing = Spacing(fraction=0.05, min_step_h=1.0, max_step_h=0.05 * T)
    for _ in range(missions):
        truth = _draw(rng, s)
        for flag, out in ((False, nominal), (True, reconf)):
            m = _Mission(s, truth, flag, window_periods)
            out.append(
                simulate_mission(
                    m, threshold=truth.threshold, t_end_h=horizon_factor * T, spacing=spacing
                )
            )
    return MissionReport(missions, T, tuple(nominal), tuple(reconf))
