"""``prolong mission``: a scenario's whole missions, counted (docs/missions.md).

The scenario becomes a :class:`~prolong.simulation.missions.MissionSetup` (the plant's
named parameters, ``[population]``'s bands and drift, ``[sensors]``, the PHM of
``[prognostics] estimator``); :func:`prolong.simulation.missions.run_missions` runs the
pairs here or on Dask (the sweep's client: a ``LocalCluster`` of ``workers`` processes or
the cluster at ``scheduler``); :class:`~prolong.analysis.missions.MissionReport` counts
them. Each finished pair is kept beside the output folder until the study completes, so
an interrupted study resumes without running a finished mission again.
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from prolong.analysis.missions import MissionReport
from prolong.app.population import check_population, plant_parameters, population_of
from prolong.app.scenario import Scenario
from prolong.errors import ConfigError
from prolong.simulation.missions import (
    MissionPair,
    MissionSetup,
    ModelPredictor,
    ParticleFilterPHM,
    run_missions,
)
from prolong.simulation.two_scale import MissionTrace, Spacing

__all__ = [
    "MissionReport",
    "mission_setup",
    "mission_study",
    "run_mission_study",
    "write_records",
]


def _phm(s: Scenario, indicator_loss: float) -> tuple[ModelPredictor | ParticleFilterPHM,
                                                      list[str]]:  # fmt: skip
    """The PHM ``[prognostics] estimator`` names (default: the particle filter where it has
    a measurement that depends on the damage, else the model-based predictor), and the
    warnings it earns."""
    from prolong.app.builder import build_phm
    from prolong.prognostics.faults import ArrheniusThermal
    from prolong.prognostics.particle import ParticleFilterConfig

    thermal = isinstance(s.faults[0], ArrheniusThermal)
    informed = indicator_loss > 0.0 or bool(s.config.sensors.temperature)
    est = s.config.prognostics.estimator
    if est is None:
        est = "particle_filter" if thermal and informed else "model"
    if est == "model":
        phm = build_phm(s)
        zero = [] if phm.error > 0.0 else [
            "[prognostics] estimator = 'model' with a driver error bound of 0 "
            "([prognostics] driver_error_bound or driver_sigma): t_RUL(lb) = t_RUL(ub), an "
            "interval of no width that holds the truth only by chance"
        ]  # fmt: skip
        return ModelPredictor(phm=phm), zero
    if not thermal:
        raise ConfigError(
            f"scenario key [prognostics] estimator = 'particle_filter': the filter estimates an "
            f"Arrhenius-thermal fault; the fault is {type(s.faults[0]).__name__}: give "
            "estimator = 'model'"
        )
    warnings = [] if informed else [
        "[prognostics] estimator = 'particle_filter': nothing it measures depends on the "
        "damage (the plant's drift does not change the driver with L, and no [sensors] "
        "temperature): it predicts from its priors and the actuator's survival alone, and "
        "its bounds are not calibrated (see the calibration table)"
    ]  # fmt: skip
    c = s.config.population
    try:
        config = ParticleFilterConfig(
            particles=int(s.config.prognostics.particles), gain_band=c.gain_band,
            activation_band=c.activation_band, ambient_band_K=c.ambient_band_K,
        )  # fmt: skip
    except ConfigError as e:
        raise ConfigError(f"[prognostics] {e}") from None
    return ParticleFilterPHM(config=config, indicator_loss=indicator_loss), warnings


def mission_setup(s: Scenario) -> MissionSetup:
    """The mission study of ``s`` as objects (:func:`mission_study`, without its warnings)."""
    return mission_study(s)[0]


def mission_study(s: Scenario) -> tuple[MissionSetup, list[str]]:
    """The mission study of ``s`` as objects (module docstring), and what its report should
    warn of.

    Raises
    ------
    ConfigError
        A scenario ``prolong mission`` cannot run: channels or phases, several fault modes,
        bands or drift naming no parameter, a drift that makes the plant unstable, the
        particle filter on a fault it cannot estimate, the sensors, the observer's poles.
    """
    from prolong.app.builder import build, build_law

    if s.hierarchy is not None:
        raise ConfigError(
            "prolong mission runs one actuator over one duty; [[channels]] and "
            "[[mission.phases]] are for prolong run (docs/hierarchy.md)"
        )
    if len(s.faults) != 1:
        names = ", ".join(f.name for f in s.faults)
        raise ConfigError(
            f"prolong mission runs one fault mode; the scenario has {len(s.faults)} ({names}): "
            "keep the one to study"
        )
    params = plant_parameters(s)
    population = population_of(s, params)
    check_population(population)
    T = float(s.config.mission.t_mission_h)
    c = s.config.population
    phm, warnings = _phm(s, params.indicator_loss)
    b = build(s)
    setup = MissionSetup(
        system=s.system, reference=b.reference, controller=b.controller,
        population=population, t_mission_h=T,
        law=build_law(s.config.supervisor, law="rul_tracking"),  # type: ignore[arg-type]
        phm=phm, sensors=b.sensors,
        beta=float(s.config.prognostics.beta),
        damage0=float(s.config.prognostics.initial_damage), window_periods=c.window_periods,
        spacing=Spacing(fraction=c.jump_fraction, min_step_h=0.002 * T, max_step_h=0.05 * T),
    horizon_factor=c.horizon_factor, load=b.load,
    )  # fmt: skip
    if setup.the_sensors.partial:
        setup.the_sensors.observer(setup.controller.mpc.model)  # its poles can be placed
    return setup, warnings


# ------------------------------------------------------------------ finished pairs, kept
_TRACE = [f for f in MissionTrace.__dataclass_fields__]


def _save(path: Path, pair: MissionPair) -> None:
    from prolong._io import atomic_write

    arrays: dict[str, Any] = {}
    for arm in ("nominal", "reconfigured"):
        tr = getattr(pair, arm)
        for f in _TRACE:
            arrays[f"{arm}.{f}"] = np.asarray(getattr(tr, f))
    meta = {"index": pair.index, "drawn": dict(pair.drawn), "scheme_error": pair.scheme_error}
    arrays["meta"] = np.asarray(json.dumps(meta))

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)

    atomic_write(path, write)


def _load(path: Path) -> MissionPair | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            arms = {}
            for arm in ("nominal", "reconfigured"):
                kw = {f: z[f"{arm}.{f}"] for f in _TRACE}
                for f in ("failed",):
                    kw[f] = bool(kw[f])
                for f in ("t_failure_h", "threshold", "t_end_h"):
                    kw[f] = float(kw[f])
                arms[arm] = MissionTrace(**kw)
    except (OSError, ValueError, KeyError, TypeError):
        return None  # unreadable: run again
    err = meta.get("scheme_error")
    return MissionPair(int(meta["index"]), meta["drawn"], arms["nominal"], arms["reconfigured"],
                       math.nan if err is None else float(err))  # fmt: skip


def _cache(out: Path, s: Scenario, seed: int) -> Path:
    key = hashlib.sha256(json.dumps([s.as_dict(), seed], sort_keys=True, default=str).encode())
    return out.parent / f".{out.name}.missions" / key.hexdigest()[:16]


def run_mission_study(
    s: Scenario,
    missions: int,
    seed: int,
    *,
    out: str | Path | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> MissionReport:
    """``missions`` paired missions of ``s`` from ``seed``: here (``workers = 1``), on a
    ``LocalCluster`` of ``workers`` processes, or on the Dask cluster at ``scheduler``.

    With ``out`` (the command's folder) each finished pair is kept in a hidden folder
    beside it, reused by the same study (scenario and seed) after an interruption and
    removed when the study completes. ``progress(done, total)`` as pairs finish.
    """
    from prolong.app.sweep import dask_client

    setup, warnings = mission_study(s)
    cache = _cache(Path(out), s, seed) if out is not None else None
    done: dict[int, MissionPair] = {}
    if cache is not None and cache.is_dir():
        for f in sorted(cache.glob("*.npz")):
            pair = _load(f)
            if pair is not None and 0 <= pair.index < missions:
                done[pair.index] = pair
    count = len(done)
    if progress is not None and count:
        progress(count, missions)

    def arrived(pair: MissionPair) -> None:
        nonlocal count
        if cache is not None:
            cache.mkdir(parents=True, exist_ok=True)
            _save(cache / f"{pair.index:06d}.npz", pair)
        count += 1
        if progress is not None:
            progress(count, missions)

    client = cluster = None
    try:
        if (workers > 1 or scheduler is not None) and len(done) < missions:
            client, cluster = dask_client(scheduler, workers)
        pairs = run_missions(setup, missions, np.random.default_rng(seed), client=client,
                             done=done, arrived=arrived)  # fmt: skip
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    report = MissionReport.of(pairs, t_mission_h=setup.t_mission_h, beta=setup.beta,
                              estimator=setup.phm.name, warnings=warnings)  # fmt: skip
    if cache is not None:
        shutil.rmtree(cache, ignore_errors=True)
        try:
            cache.parent.rmdir()
        except OSError:
            pass
    return report


def write_records(report: MissionReport, path: Path) -> Path:
    """``missions.nc``: :meth:`MissionReport.to_xarray`, written atomically (netCDF 3)."""
    from prolong._io import atomic_write

    ds = report.to_xarray()

    def write(tmp: Path) -> None:
        ds.to_netcdf(tmp, engine="scipy")

    return atomic_write(path, write)
