"""Whole missions of drawn actuators, by two time scales, for any plant and fault model.

A mission study draws *true* actuators from an
:class:`~prolong.simulation.population.ActuatorPopulation` and runs each by the scheme of
:mod:`prolong.simulation.two_scale` until it fails, once without and once with
reconfiguration (the same actuator, the same draws: a *pair*). :class:`MissionWindows` is
one mission's fast window: the true plant as it has drifted at ``(t, L)``, the guarded
set-point MPC on its nominal model, the loop's sensors
(:class:`~prolong.simulation.sensors.Sensors`), and the PHM — the particle filter of
:mod:`prolong.prognostics.particle` or the model-based predictor dead-reckoning the
damage — whose ``t_RUL(lb)`` against the mission time left adapts ρ by (4.18) at every
window. At every window Theorem 5.3's bound (and with an observer Theorem 5.2's) meets the
simulated error.

:func:`run_missions` runs the pairs here or on a Dask cluster (``client``); each mission
draws from its own child of the generator, so the result does not depend on where it ran.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.control.guard import GuardedController
from prolong.errors import ConfigError
from prolong.prognostics.faults import ArrheniusThermal
from prolong.prognostics.particle import ParticleFilterConfig
from prolong.prognostics.phm import FaultPHM
from prolong.simulation.population import (
    ActuatorPopulation,
    TrueActuator,
    warm_up_damage,
    window_rate,
)
from prolong.simulation.references import Reference
from prolong.simulation.sensors import LoopSensor, Sensors
from prolong.simulation.two_scale import MissionTrace, Spacing, Window, simulate_mission
from prolong.supervision.adaptation import RULTracking
from prolong.systems.roles import System

__all__ = [
    "MissionPair",
    "MissionSetup",
    "MissionWindows",
    "ModelPredictor",
    "ParticleFilterPHM",
    "one_mission",
    "run_missions",
]

_DRAWS = 64  # RUL draws kept per window (the metrics' samples)


@dataclass(frozen=True, kw_only=True)
class ModelPredictor:
    """The model-based PHM: the damage dead-reckoned from its own predicted rate (the
    nominal fault), ``t_RUL`` bounds from ``phm`` on the measured window."""

    phm: FaultPHM
    name: str = "model"


@dataclass(frozen=True, kw_only=True)
class ParticleFilterPHM:
    """The particle filter over the damage and an Arrhenius fault's uncertain constants
    (:class:`~prolong.prognostics.particle.WindingParticleFilter`).

    ``indicator_loss``: the relative fall of the driver's gain at ``L = 1`` the filter's
    current indicator assumes (the X-38's torque-constant loss; 0: the driver says nothing
    of the damage, the filter weighs by temperature and survival alone)."""

    config: ParticleFilterConfig = field(default_factory=ParticleFilterConfig)
    indicator_loss: float = 0.0
    name: str = "particle_filter"


@dataclass(frozen=True, kw_only=True, eq=False)
class MissionSetup:
    """Everything a mission study needs, as objects (picklable: it runs on a cluster).

    Parameters
    ----------
    system : System
        The plant as the controller knows it (nominal).
    reference : Reference
        The duty: the set-point of every window.
    controller : GuardedController
        The guarded set-point MPC on the nominal model.
    population : ActuatorPopulation
        The true actuators and how they drift.
    t_mission_h : float
        The mission [h].
    law : RULTracking
        The supervisor's rule (4.18) on the prediction against the mission time left.
    phm : ModelPredictor or ParticleFilterPHM
        The PHM of every window.
    sensors : Sensors, optional
        The loop's and the PHM's sensors (default: every state, exactly).
    beta : float
        The RUL bounds' tail probability.
    damage0 : float
        The damage at the start (known).
    window_periods : int
        Reference periods in a fast window.
    spacing : Spacing
        The scheme's jumps.
    horizon_factor : float
        Missions run to failure or this many times the mission.
    substeps : int
        Fine steps per MPC sample in a window.
    load : tuple of float
        One constant per disturbance of the plant.
    start_rise_K : float
        The fault's temperature rise at the start [K] (0: the actuator starts cold).

    Raises
    ------
    ConfigError
        If the fault's driver is not a state, the initial damage is in the hazard zone,
        the particle filter is asked of a fault it cannot estimate, the sensors do not
        measure the driver, or a count is out of its range.

    Examples
    --------
    docs/api.md ("Whole missions from objects") builds one for the X-38 from objects;
    ``prolong.app.missions.mission_setup`` makes one from a scenario.
    """

    system: System
    reference: Reference
    controller: GuardedController
    population: ActuatorPopulation
    t_mission_h: float
    law: RULTracking
    phm: ModelPredictor | ParticleFilterPHM
    sensors: Sensors | None = None
    beta: float = 0.025
    damage0: float = 0.0
    window_periods: int = 2
    spacing: Spacing | None = None
    horizon_factor: float = 3.0
    substeps: int = 20
    load: tuple[float, ...] = ()
    start_rise_K: float = 0.0

    def __post_init__(self) -> None:
        check_positive("MissionSetup.t_mission_h", self.t_mission_h)
        fault = self.population.fault
        names = self.system.plant.state_names
        if fault.driver not in names:
            raise ConfigError(
                f"the fault's driver {fault.driver!r} is not a state of the plant "
                f"({', '.join(names)})"
            )
        zone = fault.zone
        if not (isinstance(self.damage0, int | float) and math.isfinite(self.damage0)
                and self.damage0 >= 0.0):  # fmt: skip
            raise ConfigError(f"initial damage must be a number >= 0; got {self.damage0!r}")
        if not 0.0 < self.beta < 0.5:
            raise ConfigError(f"beta must lie in (0, 0.5); got {self.beta!r}")
        if not 0.0 <= self.damage0 < zone.lower:
            raise ConfigError(
                f"initial damage {self.damage0:g} is in the hazard zone [{zone.lower:g}, "
                f"{zone.upper:g}] already: the actuator may have failed before the mission"
            )
        if isinstance(self.phm, ParticleFilterPHM) and not isinstance(fault, ArrheniusThermal):
            raise ConfigError(
                "the particle filter estimates an Arrhenius-thermal fault; the fault is "
                f"{type(fault).__name__}: use the model-based predictor (estimator = 'model')"
            )
        s = self.sensors
        if s is not None:
            if s.state_noise.size != len(names):
                raise ConfigError(
                    f"Sensors.state_noise has {s.state_noise.size} entries; the plant has "
                    f"{len(names)} states"
                )
            if names.index(fault.driver) not in s.measured:
                raise ConfigError(
                    f"the PHM reads the fault's driver {fault.driver!r}: the sensors must "
                    "measure it"
                )
        if not (isinstance(self.window_periods, int) and 1 <= self.window_periods <= 100):
            raise ConfigError(f"window_periods must be in [1, 100]; got {self.window_periods!r}")
        if not 1.0 <= self.horizon_factor <= 100.0:
            raise ConfigError(f"horizon_factor must lie in [1, 100]; got {self.horizon_factor!r}")
        n_v = self.system.plant.n_v
        if len(self.load) not in (0, n_v):
            raise ConfigError(f"load has {len(self.load)} values; the plant has {n_v} disturbances")

    @property
    def driver(self) -> int:
        """The fault driver's state index."""
        return self.system.plant.state_names.index(self.population.fault.driver)

    @property
    def the_sensors(self) -> Sensors:
        """The sensors (every state, exactly, when none were given)."""
        return self.sensors or Sensors.perfect(self.system.plant.n_x)

    @property
    def the_spacing(self) -> Spacing:
        """The jumps: as given, else a tenth of the life left within [0.2 %, 5 %] of the
        mission."""
        T = self.t_mission_h
        return self.spacing or Spacing(fraction=0.1, min_step_h=0.002 * T, max_step_h=0.05 * T)


class MissionWindows:
    """One mission's windows: the true plant at ``(t, L)``, the controller's view of it
    (``windows(t_h, damage) -> Window``, for
    :func:`~prolong.simulation.two_scale.simulate_mission`).

    Parameters
    ----------
    setup : MissionSetup
    truth : TrueActuator
        The drawn actuator.
    reconfigure : bool
        Whether the supervisor adapts ρ (else ρ stays at ``rho``).
    rng : numpy.random.Generator
        The mission's sensors' and filter's draws.
    rho : float
        ρ without reconfiguration: 0, the production loop alone; > 0, the set-point MPC at
        that fixed weight (``prolong compare``'s ``fixed_rho`` counted over missions).
    """

    def __init__(self, setup: MissionSetup, truth: TrueActuator, reconfigure: bool,
                 rng: np.random.Generator, rho: float = 0.0) -> None:  # fmt: skip
        from prolong.systems.discretize import discretize

        self.setup, self.truth, self.reconfigure, self.rng = setup, truth, reconfigure, rng
        f = getattr(setup.reference, "frequency_hz", None)
        self.period = 1.0 / f if f else 1.0
        self.duration = setup.window_periods * self.period
        self.guard = setup.controller
        mpc = self.guard.mpc
        self.Ts = float(mpc.model.Ts)
        self.sub = int(setup.substeps)
        self.model = discretize(mpc.model.plant, self.Ts, mpc.hold)
        self.model_fine = discretize(mpc.model.plant, self.Ts / self.sub, "foh")
        self.sensors = setup.the_sensors
        self.observer = self.sensors.observer(self.model) if self.sensors.partial else None
        self.j = setup.driver
        if reconfigure and rho:
            raise ConfigError("a mission either adapts rho (reconfigure) or holds it (rho)")
        self.rho, self.t_last, self.rate_hat = float(rho), 0.0, 0.0
        self.L_hat = float(setup.damage0)  # the model's dead reckoning
        self.moves = [0.0]
        self.rise = float(setup.start_rise_K)  # the last window's mean temperature rise [K]
        self.first = True
        self.pf = _filter(setup, rng) if isinstance(setup.phm, ParticleFilterPHM) else None

    def __call__(self, t: float, L: float) -> Window:
        """The window at mission time ``t`` [h] with the true damage ``L``."""
        from prolong.simulation.closed_loop import run_closed_loop

        s = self.setup
        sensor = LoopSensor(self.sensors, self.rng, self.j) if self.sensors.loop_faults else None
        plant = self.truth.system(L, self.rise)
        res = run_closed_loop(
            plant, s.reference, duration=self.duration, Ts=self.Ts,
            controller=self.guard.fresh(), rho=self.rho, substeps=self.sub, sensor=sensor,
            observer=self.observer, load=s.load or None,
        )  # fmt: skip
        dt = float(res.t[1] - res.t[0])
        # the last period, on its orbit: M samples, its end point not repeated (the periodic
        # rate closes the period itself; M + 1 counted the end point twice)
        keep = res.t > res.t[-1] - self.period + 0.5 * dt
        drv = res.x[keep, self.j]
        rate, self.rise = self.truth.rate_per_h(drv, dt, L)
        fallbacks = sum(1 for st in res.status if st.startswith("fallback"))
        lost = sensor.lost if sensor is not None else 0
        if self.pf is not None:
            w = self._filtered(t, res, sensor)
        else:
            w = self._dead_reckoned(t, res, keep, dt)
        if self.reconfigure:
            self._adapt(w.t_rul_lb_h, s.t_mission_h - t)
        warm, lag = 0.0, 0.0
        if self.first:  # the warm-up from the start and the rate's lag (two_scale)
            self.first = False
            fault = self.truth.fault
            heat = self.truth.population.self_heating_per_K
            warm = warm_up_damage(fault, drv, dt, heat, s.start_rise_K)
            lag = fault.tau_s / 3600.0 if isinstance(fault, ArrheniusThermal) else 0.0
        return dataclasses.replace(w, rate_per_h=rate, lost_samples=lost, fallbacks=fallbacks,
                                   prediction_error=self._theorem_5_3(plant, res),
                                   observer_error=self._theorem_5_2(res, sensor),
                                   warmup_damage=warm, lag_h=lag)  # fmt: skip

    def _theorem_5_2(self, res: Any, sensor: LoopSensor | None) -> tuple[float, float, float]:
        """The observer's error ``||x - x̂||`` over the window's samples against Theorem 5.2's
        bound on its offsets: the model's one-step residual on the true trajectory and the
        gain times the sensor's noise (nan without an observer or after a lost sample,
        where the error's dynamics are not ``A_d - L C``)."""
        from prolong.prognostics.state_bounds import observer_error_bound, one_step_residuals

        nan = (math.nan, math.nan, math.nan)
        if self.observer is None or sensor is None or sensor.lost:
            return nan
        at = np.arange(0, res.t.size, self.sub)[: res.x_hat_k.shape[0] + 1]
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

    def _theorem_5_3(self, plant: System, res: Any) -> tuple[float, float, float]:
        """The model's error over the MPC's horizon in this window (2-norm of the state),
        simulated from every sample on the simulation grid with the applied set-points,
        against Theorem 5.3's bound as printed and as it holds, on the window's drift
        (true plant against the nominal model)."""
        from prolong.prognostics.state_bounds import horizon_errors, prediction_error_bound

        p = self.guard.horizon
        # on the simulation grid, where the model with a first-order hold is the plant's
        # own discretization (8e-12 apart when matched): what is left is the drift's
        sim = horizon_errors(self.model_fine, res.x, res.u, res.v, p * self.sub, self.sub)
        b = prediction_error_bound(plant.plant, self.guard.mpc.model.plant, res.x, res.u,
                                   res.v, p * self.Ts)  # fmt: skip
        err = float(sim.max())
        if err <= 1e-9 * max(float(np.abs(res.x).max()), 1.0):  # rounding: no drift to bound
            err = 0.0
        return err, b.printed, b.corrected

    def _filtered(self, t: float, res: Any, sensor: LoopSensor | None) -> Window:
        """The particle filter's window: advance to ``t``, weigh by the sensors' features
        over the last period (at the MPC's samples), estimate."""
        from prolong.prognostics.particle import WindowFeatures

        assert self.pf is not None
        self.pf.advance(t - self.t_last)
        self.t_last = t
        at = np.arange(0, res.t.size, self.sub)  # the samples
        xm = self._model_run(res)[at]  # the model driven by the same set-points
        per = round(self.period / self.Ts)
        last = slice(at.size - 1 - per, at.size - 1)
        sn = self.sensors
        d = res.x[at[last], self.j] + sn.driver_noise * self.rng.standard_normal(per)
        if sensor is not None:  # the readings of the driver the loop's sensor lost
            k = np.arange(at.size)[last]
            d[np.isin(k, list(sensor.driver_lost))] = np.nan
        T_w = None  # the fault's mean temperature over the period, ambient included
        if sn.temperature:
            fault = self.truth.fault
            assert isinstance(fault, ArrheniusThermal)  # the setup makes sure
            noise = sn.temperature_noise_K * float(np.mean(self.rng.standard_normal(per)))
            T_w = fault.ambient_K + self.rise + noise
        self.pf.update(WindowFeatures(
            dt=self.Ts, driver=d, driver_model=xm[last, self.j],
            driver_noise=sn.driver_noise, temperature_K=T_w, temperature_samples=per,
            temperature_noise_K=sn.temperature_noise_K,
        ))  # fmt: skip
        e = self.pf.estimate(self.setup.beta, draws=_DRAWS)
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
        phm = self.setup.phm
        assert isinstance(phm, ModelPredictor)
        pred = phm.phm.predict(PrognosticInput(
            dt=dt, r=res.r[keep], delta_u=res.delta_u[keep], x_m=res.x[keep],
            steady_offset=np.zeros(res.x.shape[1]), damage=self.L_hat,
        ))  # fmt: skip
        drv = res.x[keep, self.j]
        self.rate_hat = window_rate(self.setup.population.fault, drv, dt, self.L_hat)[0]
        med = pred.t_expected_h
        return Window(0.0, pred.t_lb_h, pred.t_ub_h, med, self.L_hat, 0.0,
                      np.asarray([med], np.float32), self.rho)  # fmt: skip

    def _adapt(self, t_lb: float, left: float) -> None:
        """The supervisor's rule on the prediction against the mission time left: engage at
        ρ_min when it misses, then :class:`~prolong.supervision.adaptation.RULTracking`."""
        law = self.setup.law
        if left <= 0.0:  # the mission is over: the rest only shows when it would fail
            self.rho = 0.0
            return
        if self.rho == 0.0:
            self.rho = law.rho_min if t_lb < left else 0.0
            return
        before = self.rho
        self.rho = law.update(
            before, moves=tuple(self.moves[-8:]), t_rul_h=t_lb, t_mission_h=left, eta=0.0,
            eta_prev=0.0, rng=self.rng,
        )  # fmt: skip
        self.moves.append(math.log(self.rho / before))


def _filter(setup: MissionSetup, rng: np.random.Generator) -> Any:
    from prolong.prognostics.particle import WindingParticleFilter

    fault, phm = setup.population.fault, setup.phm
    assert isinstance(fault, ArrheniusThermal) and isinstance(phm, ParticleFilterPHM)
    return WindingParticleFilter(
        fault, phm.config, kt_loss=phm.indicator_loss,
        copper_per_K=setup.population.self_heating_per_K, damage0=float(setup.damage0), rng=rng,
    )  # fmt: skip


def one_mission(
    setup: MissionSetup, truth: TrueActuator, reconfigure: bool, rng: np.random.Generator, *,
    spacing: Spacing | None = None, t_end_h: float | None = None, rho: float = 0.0,
) -> MissionTrace:  # fmt: skip
    """One drawn actuator ``truth`` through the mission, until it fails or ``t_end_h``
    (default ``horizon_factor`` × the mission); without ``reconfigure``, at the fixed
    ``rho`` (0: the production loop alone).

    Examples
    --------
    See :func:`run_missions`.
    """
    end = setup.horizon_factor * setup.t_mission_h if t_end_h is None else t_end_h
    return simulate_mission(
        MissionWindows(setup, truth, reconfigure, rng, rho), threshold=truth.threshold,
        t_end_h=end, spacing=spacing or setup.the_spacing, damage0=float(setup.damage0),
    )  # fmt: skip


@dataclass(frozen=True, eq=False)
class MissionPair:
    """One drawn actuator, once without and once with reconfiguration.

    Attributes
    ----------
    index : int
        The mission's place in its study (its generator is the study's ``index``-th child).
    drawn : mapping of str to float
        What was drawn, by name (:attr:`~prolong.simulation.population.TrueActuator.drawn`).
    nominal, reconfigured : MissionTrace
        The two arms.
    scheme_error : float
        The scheme's error estimate (the first mission of a study; nan otherwise).

    Examples
    --------
    See :func:`run_missions`.
    """

    index: int
    drawn: Mapping[str, float]
    nominal: MissionTrace
    reconfigured: MissionTrace
    scheme_error: float = math.nan


def mission_pair(setup: MissionSetup, index: int, rng: np.random.Generator,
                 check: bool = False) -> MissionPair:  # fmt: skip
    """Mission ``index`` of a study: one actuator drawn from ``rng``, without and with
    reconfiguration (the generator is the mission's own, so results do not depend on where
    it ran); ``check`` also estimates the scheme's error on it: its nominal mission run to
    failure with the jumps as set and halved, the difference doubled (Richardson's estimate
    for a scheme of first order in the jump; the continuous reference of
    :mod:`prolong.simulation.continuous` measures it on compressed cases)."""
    truth = setup.population.draw(rng)
    nominal, reconfigured = (one_mission(setup, truth, flag, rng) for flag in (False, True))
    err = math.nan
    if check:
        sp = setup.the_spacing
        half = dataclasses.replace(sp, fraction=sp.fraction / 2, min_step_h=sp.min_step_h / 2)
        ends = [one_mission(setup, truth, False, np.random.default_rng(0), spacing=x,
                            t_end_h=50.0 * setup.t_mission_h) for x in (sp, half)]  # fmt: skip
        if all(tr.failed for tr in ends) and ends[1].t_failure_h > 0.0:
            err = 2.0 * abs(ends[0].t_failure_h - ends[1].t_failure_h) / ends[1].t_failure_h
    return MissionPair(index, truth.drawn, nominal, reconfigured, err)


def run_missions(
    setup: MissionSetup,
    missions: int,
    rng: np.random.Generator,
    *,
    client: Any = None,
    done: Mapping[int, MissionPair] | None = None,
    arrived: Callable[[MissionPair], None] | None = None,
) -> tuple[MissionPair, ...]:
    """``missions`` paired missions of ``setup``, here or on a Dask ``client``'s cluster.

    Mission ``i`` draws from ``rng.spawn(missions)[i]`` (its own stream: the result does
    not depend on the workers, nor on ``missions``), and mission 0 also estimates the
    scheme's error.

    Parameters
    ----------
    setup : MissionSetup
    missions : int
        Pairs to run, in [1, 100,000].
    rng : numpy.random.Generator
    client : distributed.Client, optional
        Run on its cluster (default: here, one after another).
    done : mapping of int to MissionPair, optional
        Pairs already run (by index): kept, not run again.
    arrived : callable, optional
        ``arrived(pair)`` as each pair finishes (in the order they finish).

    Returns
    -------
    tuple of MissionPair
        By index.

    Raises
    ------
    ConfigError
        If ``missions`` is out of range.

    Examples
    --------
    docs/api.md runs two X-38 pairs from objects; on a cluster::

        from distributed import Client
        pairs = run_missions(setup, 1000, np.random.default_rng(0), client=Client(address))
    """
    if not (isinstance(missions, int) and not isinstance(missions, bool)
            and 1 <= missions <= 100_000):  # fmt: skip
        raise ConfigError(f"missions must be a whole number in [1, 100000]; got {missions!r}")
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng must be a numpy.random.Generator; got {type(rng).__name__}")
    have = {i: p for i, p in (done or {}).items() if 0 <= i < missions}
    children = rng.spawn(missions)
    todo = [i for i in range(missions) if i not in have]
    if client is None:
        for i in todo:
            pair = mission_pair(setup, i, children[i], i == 0)
            have[i] = pair
            if arrived is not None:
                arrived(pair)
    elif todo:
        from distributed import as_completed

        remote = client.scatter(setup, broadcast=True)
        futures = [client.submit(mission_pair, remote, i, children[i], i == 0,
                                 key=f"prolong-mission-{i}-{id(setup):x}", pure=False)
                   for i in todo]  # fmt: skip
        for fut in as_completed(futures):
            pair = fut.result()
            have[pair.index] = pair
            if arrived is not None:
                arrived(pair)
    return tuple(have[i] for i in range(missions))
