"""One mission's fast windows: the true actuator as it drifts, the controller's view of it.

A mission (:mod:`prolong.app.missions`) draws a *true* actuator — the plant's uncertain
parameters from their 95 % bands (Table D.1 for the X-38, or nominal), the winding fault's
thermal gain, activation temperature, time constant and the ambient from ``[population]``'s
bands, the failure threshold uniformly from the hazard zone — and asks :class:`_Mission`
for a window of ``[population] window_periods`` reference periods of the fast closed loop at
mission time ``t`` and damage ``L`` (:mod:`prolong.simulation.two_scale`).

The plant drifts while the mission runs: the winding resistance follows its temperature
(copper, +0.393 %/K, at the window's mean temperature rise on the periodic orbit, solved
with the resistance it implies), and the insulation's damage costs torque constant (the
degradation term of this model: ``k_t``, ``k_e`` fall by :data:`KT_LOSS` × L, so a worn
winding draws more current for the same torque and heats faster). The controller keeps the
nominal model (the unmatched case of §5.4.2).

The controller's side: the loop's sensors (``[sensors]``: noise, lost and NaN samples, the
states measured — the observer (5.12) estimates the rest), and a PHM that estimates the
damage — the particle filter of :mod:`prolong.prognostics.particle` from the motor
current (and a winding-temperature sensor), or the scenario's model-based PHM dead-
reckoning it — and predicts ``t_RUL(lb)``/``t_RUL(ub)``; the reconfigured missions adapt ρ
at every window by (4.18) on that prediction against the mission time left. At every
window Theorem 5.3's bound (and with an observer Theorem 5.2's) meets the simulated error.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong._validation import FloatArray
from prolong.app.scenario import Scenario
from prolong.errors import ConfigError
from prolong.prognostics.faults import ArrheniusThermal
from prolong.simulation.two_scale import Window

__all__ = ["COPPER_PER_K", "KT_LOSS", "Sensors"]

COPPER_PER_K = (
    0.00393  # copper's resistance coefficient [1/K] (at 20 °C; Table E.1's R_0 at ambient)
)
KT_LOSS = 0.15  # fraction of k_t and k_e lost at L = 1 (this model's degradation term)
_SUBSTEPS = 20  # fine steps per MPC sample in a window
_DRAWS = 64  # RUL draws kept per window (the metrics' samples)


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
    if s.hierarchy is not None:
        raise ConfigError(
            "prolong mission runs one actuator over one duty; [[channels]] and "
            "[[mission.phases]] are for prolong run (docs/hierarchy.md)"
        )
    L0 = float(s.config.prognostics.initial_damage)
    if L0 >= fault.zone.lower:
        raise ConfigError(
            f"[prognostics] initial_damage = {L0:g} is in the hazard zone [{fault.zone.lower:g}, "
            f"{fault.zone.upper:g}] already: the actuator may have failed before the mission"
        )
    nominal = EMAParameters()

    def z() -> float:  # a 95 % band is 1.96 sigma; truncated at the band
        v = rng.standard_normal() / 1.96
        return float(min(max(v, -1.0), 1.0))

    c = s.config.population
    plant = {
        f: getattr(nominal, f) * (1.0 + EMAParameters.uncertainty(f) * z())
        for f in EMAParameters.uncertain_fields()
    }
    if c.plant_bands == "none":
        plant = {f: getattr(nominal, f) for f in plant}
    bands = {"gain_K_per_unit2": c.gain_band, "activation_K": c.activation_band,
             "tau_s": c.tau_band}  # fmt: skip
    changes = {k: getattr(fault, k) * (1.0 + band * z()) for k, band in bands.items()}
    changes["ambient_K"] = fault.ambient_K + c.ambient_band_K * z()
    zone = fault.zone
    threshold = (
        float(rng.uniform(zone.lower, zone.upper)) if zone.upper > zone.lower else zone.lower
    )
    return _Truth(plant, dataclasses.replace(fault, **changes), threshold)


@dataclass(frozen=True)
class Sensors:
    """``[sensors]``: the PHM's current sensor and optional winding-temperature sensor,
    the states the loop measures (the observer (5.12) estimates the rest) and the loop's
    sensor faults (noise per state, lost and NaN samples)."""

    current_noise: float  # σ of the driver's sensor [A]
    temperature: bool  # a winding-temperature sensor is fitted
    temperature_noise_K: float  # σ of its samples [K]
    state_noise: FloatArray  # σ of the loop's sensor of each state [state unit]
    dropout_probability: float  # per sample
    nan_probability: float  # per sample
    measured: tuple[int, ...]  # the states the loop measures (indices)
    observer_speedup: float  # the observer's slow poles this much faster

    @classmethod
    def of(cls, s: Scenario) -> Sensors:
        c = s.config.sensors
        names = s.system.plant.state_names
        noise = np.zeros(len(names))
        for name, v in (c.state_noise or {}).items():
            noise[s.system.index(name)] = float(v)
        given = c.measured
        if given is None:
            measured = tuple(range(len(names)))
        else:
            bad = [m for m in given if not isinstance(m, str) or m not in names]
            if bad or not given or len(set(given)) != len(given):
                raise ConfigError(
                    f"[sensors] measured must list distinct states of the plant; got {given!r} "
                    f"(states: {', '.join(names)})"
                )
            if s.driver not in given:
                raise ConfigError(
                    f"[sensors] measured: the PHM reads the fault's driver {s.driver!r}; measure it"
                )
            measured = tuple(sorted(names.index(m) for m in given))
        return cls(
            float(c.current_noise), bool(c.temperature), float(c.temperature_noise_K),
            noise, float(c.dropout_probability), float(c.nan_probability), measured,
            float(c.observer_speedup),
        )  # fmt: skip

    @property
    def partial(self) -> bool:
        """Whether some states are not measured (the observer estimates them)."""
        return len(self.measured) < self.state_noise.size

    @property
    def loop_faults(self) -> bool:
        """Whether the loop's own measurement is disturbed or partial (else it sees the
        state)."""
        return bool(np.any(self.state_noise > 0) or self.dropout_probability > 0
                    or self.nan_probability > 0 or self.partial)  # fmt: skip

    def observer(self, model: Any) -> Any:
        """The sampled observer (5.12) on the controller's model ``model`` (discretized)
        measuring these states, its poles from
        :func:`~prolong.control.observer.default_observer_poles`."""
        from prolong.control.observer import (
            LuenbergerObserver,
            default_observer_poles,
            observer_gain,
        )
        from prolong.systems.discretize import discretize

        P = model.plant
        S = np.eye(P.n_x)[list(self.measured)]
        names = tuple(P.state_names[i] for i in self.measured)
        Pm = dataclasses.replace(P, C=S, D_v=np.zeros((S.shape[0], P.n_v)), output_names=names)
        d = discretize(Pm, model.Ts, model.hold)
        L = observer_gain(d, default_observer_poles(d, self.observer_speedup))
        return LuenbergerObserver(d, L)


class _LoopSensor:
    """The loop's sensor in a window: the measured states with noise, lost samples (None:
    the guard holds or predicts, the observer only predicts) and NaN readings (the guard's
    rules); it counts what it lost."""

    def __init__(self, sensors: Sensors, rng: np.random.Generator, driver: int) -> None:
        self.s, self.rng, self.lost = sensors, rng, 0
        self.rows = list(sensors.measured)
        # the driver's place in a reading (Sensors.of makes sure it is measured)
        self.driver = self.rows.index(driver) if sensors.partial else driver
        self.noise: list[FloatArray] = []  # what each sample's reading added [measured]
        self.driver_lost: set[int] = set()  # samples whose driver reading was lost

    def __call__(self, k: int, x: FloatArray) -> FloatArray | None:
        s = self.s
        if self.rng.random() < s.dropout_probability:
            self.lost += 1
            self.driver_lost.add(k)
            return None
        n = s.state_noise * self.rng.standard_normal(x.size)
        self.noise.append(n[self.rows])
        y = x + n
        if s.partial:
            y = y[self.rows]
        if self.rng.random() < s.nan_probability:
            self.lost += 1
            bad = int(self.rng.integers(y.size))
            y[bad] = np.nan
            if bad == self.driver:
                self.driver_lost.add(k)
        return y


class _Mission:
    """One mission's windows: the true plant at (t, L), the controller's view of it."""

    def __init__(self, s: Scenario, truth: _Truth, reconfigure: bool,
                 rng: np.random.Generator) -> None:  # fmt: skip
        from prolong.app.runner import build_controller, build_phm, build_reference
        from prolong.systems.discretize import discretize

        self.s, self.truth, self.reconfigure, self.rng = s, truth, reconfigure, rng
        self.reference = build_reference(s)
        f = getattr(self.reference, "frequency_hz", None)
        self.period = 1.0 / f if f else 1.0
        self.duration = int(s.config.population.window_periods) * self.period
        self.guard = build_controller(s)[0]
        self.model = discretize(self.guard.mpc.model.plant, s.config.mpc.Ts, s.hold)
        fine = float(s.config.mpc.Ts) / _SUBSTEPS
        self.model_fine = discretize(self.guard.mpc.model.plant, fine, "foh")
        self.phm = build_phm(s) if s.config.prognostics.estimator == "model" else None
        self.sensors = Sensors.of(s)
        self.observer = self.sensors.observer(self.model) if self.sensors.partial else None
        self.j = s.system.index(s.driver)
        self.beta = float(s.config.prognostics.beta)
        self.rho, self.t_last, self.rate_hat = 0.0, 0.0, 0.0
        self.L_hat = float(s.config.prognostics.initial_damage)  # the model's dead reckoning
        from prolong.app.runner import build_law

        # (4.18) with its band and step rule, [supervisor]'s rho_min, rho_max, factor, margin
        self.law = build_law(s.config.supervisor, law="rul_tracking")
        self.moves = [0.0]
        self.dT = 0.0  # the last window's mean temperature rise [K]
        self.T = float(s.config.mission.t_mission_h)
        self.pf = _filter(s, rng) if s.config.prognostics.estimator == "particle_filter" else None

    def _plant(self, L: float) -> Any:
        from prolong.plants.ema import EMAParameters, ema_system

        p = dict(self.truth.plant)
        worn = 1.0 - KT_LOSS * min(L, 1.5)
        p["k_t"], p["k_e"] = p["k_t"] * worn, p["k_e"] * worn
        p["R_tt"] = p["R_tt"] * (1.0 + COPPER_PER_K * self.dT)
        return ema_system(EMAParameters(**p))

    def __call__(self, t: float, L: float) -> Window:
        from prolong.simulation.closed_loop import run_closed_loop

        sensor = _LoopSensor(self.sensors, self.rng, self.j) if self.sensors.loop_faults else None
        plant = self._plant(L)
        res = run_closed_loop(
            plant, self.reference, duration=self.duration, Ts=self.s.config.mpc.Ts,
            controller=self.guard.fresh(), rho=self.rho, substeps=_SUBSTEPS, sensor=sensor,
            observer=self.observer,
        )  # fmt: skip
        keep = res.t >= res.t[-1] - self.period - 1e-12  # the last period: on its orbit
        dt = float(res.t[1] - res.t[0])
        drv = res.x[keep, self.j]
        rate = self._truth_rate(drv, dt)
        fallbacks = sum(1 for st in res.status if st.startswith("fallback"))
        lost = sensor.lost if sensor is not None else 0
        if self.pf is not None:
            w = self._filtered(t, res, sensor)
        else:
            w = self._dead_reckoned(t, res, keep, dt)
        if self.reconfigure:
            self._adapt(w.t_rul_lb_h, self.T - t)
        return dataclasses.replace(w, rate_per_h=rate, lost_samples=lost, fallbacks=fallbacks,
                                   prediction_error=self._theorem_5_3(plant, res),
                                   observer_error=self._theorem_5_2(res, sensor))  # fmt: skip

    def _theorem_5_2(self, res: Any, sensor: _LoopSensor | None) -> tuple[float, float, float]:
        """The observer's error ``||x - x̂||`` over the window's samples against Theorem 5.2's
        bound on its offsets: the model's one-step residual on the true trajectory and the
        gain times the sensor's noise (nan without an observer or after a lost sample,
        where the error's dynamics are not ``A_d - L C``)."""
        from prolong.prognostics.state_bounds import observer_error_bound, one_step_residuals

        nan = (math.nan, math.nan, math.nan)
        if self.observer is None or sensor is None or sensor.lost:
            return nan
        at = np.arange(0, res.t.size, _SUBSTEPS)[: res.x_hat_k.shape[0] + 1]
        X = res.x[at]
        d, L = self.observer.model, self.observer.L
        delta = one_step_residuals(d, X, res.u[at], res.v[at])
        delta -= np.asarray(sensor.noise[: delta.shape[0]]) @ L.T  # e' = M e + δ - L n
        b = observer_error_bound(d.Ad - L @ d.C, delta)
        err = np.linalg.norm(X[: res.x_hat_k.shape[0]] - res.x_hat_k, axis=1)
        return float(err.max()), b.printed, b.corrected

    def _model_run(self, res: Any) -> FloatArray:
        """The controller's model from the window's initial state driven by the applied
        set-points and loads, on the simulation grid (where its first-order hold is the
        plant's own discretization: sample for sample it differs from the plant by the
        drift alone — on the MPC's samples a hold's error of ±1.8 A at 2 Hz would scatter
        the indicator of a window whose samples were partly lost)."""
        from prolong.simulation._fast import linear_run

        d = self.model_fine
        u = np.column_stack([res.u, res.v])
        B0, B1 = np.hstack([d.Br0, d.Bv0]), np.hstack([d.Br1, d.Bv1])
        drive = np.ascontiguousarray(u[:-1] @ B0.T + u[1:] @ B1.T)
        out = np.empty((u.shape[0], d.Ad.shape[0]))
        return np.asarray(linear_run(np.asarray(res.x[0], float), d.Ad, drive, out))

    def _theorem_5_3(self, plant: Any, res: Any) -> tuple[float, float, float]:
        """The model's error over the MPC's horizon in this window (2-norm of the state),
        simulated from every sample on the simulation grid with the applied set-points,
        against Theorem 5.3's bound as printed and as it holds, on the window's drift
        (true plant against the nominal model)."""
        from prolong.prognostics.state_bounds import horizon_errors, prediction_error_bound

        p = self.guard.horizon
        # on the simulation grid, where the model with a first-order hold is the plant's
        # own discretization (8e-12 apart when matched): what is left is the drift's
        sim = horizon_errors(self.model_fine, res.x, res.u, res.v, p * _SUBSTEPS, _SUBSTEPS)
        b = prediction_error_bound(plant.plant, self.guard.mpc.model.plant, res.x, res.u,
                                   res.v, p * float(self.s.config.mpc.Ts))  # fmt: skip
        return float(sim.max()), b.printed, b.corrected

    def _truth_rate(self, drv: FloatArray, dt: float) -> float:
        """The true damage rate [1/h] of the window (copper: R(T) in the heating)."""
        m2 = float(np.mean(drv**2))
        g = self.truth.fault.gain_K_per_unit2
        self.dT = g * m2 / max(1.0 - COPPER_PER_K * g * m2, 1e-6)
        hot = dataclasses.replace(
            self.truth.fault, gain_K_per_unit2=g * (1.0 + COPPER_PER_K * self.dT)
        )
        return float(hot.mean_rate(drv, dt, np.zeros(1))[0]) * 3600.0

    def _filtered(self, t: float, res: Any, sensor: _LoopSensor | None) -> Window:
        """The particle filter's window: advance to ``t``, weigh by the sensors' features
        over the last period (at the MPC's samples), estimate."""
        from prolong.prognostics.particle import WindowFeatures

        assert self.pf is not None
        self.pf.advance(t - self.t_last)
        self.t_last = t
        at = np.arange(0, res.t.size, _SUBSTEPS)  # the samples
        xm = self._model_run(res)[at]  # the model driven by the same set-points
        per = round(self.period / self.s.config.mpc.Ts)
        last = slice(at.size - 1 - per, at.size - 1)
        sn = self.sensors
        d = res.x[at[last], self.j] + sn.current_noise * self.rng.standard_normal(per)
        if sensor is not None:  # the readings of the current the loop's sensor lost
            k = np.arange(at.size)[last]
            d[np.isin(k, list(sensor.driver_lost))] = np.nan
        T_w = None  # the winding's mean temperature over the period, ambient included
        if sn.temperature:
            noise = sn.temperature_noise_K * float(np.mean(self.rng.standard_normal(per)))
            T_w = self.truth.fault.ambient_K + self.dT + noise
        self.pf.update(WindowFeatures(
            dt=float(self.s.config.mpc.Ts), driver=d, driver_model=xm[last, self.j],
            driver_noise=sn.current_noise, temperature_K=T_w, temperature_samples=per,
            temperature_noise_K=sn.temperature_noise_K,
        ))  # fmt: skip
        e = self.pf.estimate(self.beta, draws=_DRAWS)
        return Window(
            0.0, e.t_rul_lb_h, e.t_rul_ub_h, e.t_rul_median_h, e.damage_mean, e.damage_std,
            e.rul_samples_h.astype(np.float32), self.rho,
        )  # fmt: skip

    def _dead_reckoned(self, t: float, res: Any, keep: np.ndarray, dt: float) -> Window:
        """The model-based predictor: the damage integrated from its own predicted rate,
        the nominal fault parameters, the measured window."""
        from prolong.prognostics.phm import PrognosticInput

        self.L_hat += self.rate_hat * (t - self.t_last)
        self.t_last = t
        assert self.phm is not None
        pred = self.phm.predict(PrognosticInput(
            dt=dt, r=res.r[keep], delta_u=res.delta_u[keep], x_m=res.x[keep],
            steady_offset=np.zeros(res.x.shape[1]), damage=self.L_hat,
        ))  # fmt: skip
        nominal_fault = self.s.faults[0]
        assert isinstance(nominal_fault, ArrheniusThermal)  # checked by _draw
        drv = res.x[keep, self.j]
        self.rate_hat = float(nominal_fault.mean_rate(drv, dt, np.zeros(1))[0]) * 3600.0
        med = pred.t_expected_h
        return Window(0.0, pred.t_lb_h, pred.t_ub_h, med, self.L_hat, 0.0,
                      np.asarray([med], np.float32), self.rho)  # fmt: skip

    def _adapt(self, t_lb: float, left: float) -> None:
        """The supervisor's rule on the prediction against the mission time left: engage at
        ρ_min when it misses, then :class:`~prolong.supervision.adaptation.RULTracking`."""
        if left <= 0.0:  # the mission is over: the rest only shows when it would fail
            self.rho = 0.0
            return
        if self.rho == 0.0:
            self.rho = self.law.rho_min if t_lb < left else 0.0
            return
        before = self.rho
        self.rho = self.law.update(
            before, moves=tuple(self.moves[-8:]), t_rul_h=t_lb, t_mission_h=left, eta=0.0,
            eta_prev=0.0, rng=self.rng,
        )  # fmt: skip
        self.moves.append(math.log(self.rho / before))


def _filter_config(s: Scenario) -> Any:
    """The particle filter's settings of ``s`` (``[prognostics] particles``, the
    ``[population]`` bands as its priors), refused with the key's section named."""
    from prolong.prognostics.particle import ParticleFilterConfig

    c = s.config.population
    try:
        return ParticleFilterConfig(
            particles=int(s.config.prognostics.particles), gain_band=c.gain_band,
            activation_band=c.activation_band, ambient_band_K=c.ambient_band_K,
        )  # fmt: skip
    except ConfigError as e:
        raise ConfigError(f"[prognostics] {e}") from None


def _filter(s: Scenario, rng: np.random.Generator) -> Any:
    from prolong.prognostics.particle import WindingParticleFilter

    fault = s.faults[0]
    assert isinstance(fault, ArrheniusThermal)
    return WindingParticleFilter(
        fault, _filter_config(s), kt_loss=KT_LOSS, copper_per_K=COPPER_PER_K,
        damage0=float(s.config.prognostics.initial_damage), rng=rng,
    )  # fmt: skip


def check_missions(s: Scenario) -> None:
    """Refuse a scenario ``prolong mission`` cannot run, before any mission (a worker's
    refusal would come after the pool has started): the plant and fault, the initial
    damage, the filter's settings, the sensors and, with partial measurement, the
    observer's poles."""
    from prolong.app.runner import build_controller
    from prolong.systems.discretize import discretize

    _draw(np.random.default_rng(0), s)
    if s.config.prognostics.estimator == "particle_filter":
        _filter_config(s)
    sensors = Sensors.of(s)
    if sensors.partial:
        model = build_controller(s)[0].mpc.model.plant
        sensors.observer(discretize(model, s.config.mpc.Ts, s.hold))
