"""Sweeps: one scenario, many variants, each one scenario run, on a Dask cluster.

A sweep file (TOML) names a scenario and how to vary it::

    scenario = "my_case.toml"          # relative to the sweep file; omitted: the default X-38
    [set]                              # fixed overrides of scenario keys (optional)
    "simulation.duration_s" = 20
    [grid]                             # every combination of these values
    "reference.frequency_hz" = [0.5, 1, 2, 4]
    "load.torque_inlbf" = [0, 10]
    [monte_carlo]                      # and/or random draws (the same draws at every grid point)
    draws = 20
    seed = 1
    [monte_carlo.normal]               # key = [mean, standard deviation]
    "prognostics.ambient_K" = [300, 5]
    [monte_carlo.uniform]              # key = [low, high]
    "load.torque_inlbf" = [0, 20]

Keys are the scenario's own, ``section.key`` (``section.table.key`` inside a sub-table such
as ``constraints.state_max.i_m``). Every point is validated before anything runs.

A point is keyed by a hash of its whole scenario (and prolong's version): its result is
written to ``points/<hash>.json`` (atomically) as soon as it arrives, and a rerun into the
same folder computes only the points that have no such file, so an interrupted sweep loses
no finished point. The results gather into one ``xarray.Dataset`` whose dimensions are the
grid keys (and ``draw``), written as ``sweep.nc``.

Dask (``distributed``) runs the points: a ``LocalCluster`` of processes on this machine by
default, or an existing cluster at ``scheduler`` (``tcp://host:8786``); the same code path
either way. We use Dask rather than a process pool of our own because the same sweep then
leaves the machine unchanged: any Dask cluster (SSH, Kubernetes, HPC job queues through
dask-jobqueue) serves it.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import signal
import tomllib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import Field, PlainValidator, WithJsonSchema
from pydantic_core import PydanticCustomError

from prolong._environ import environment
from prolong._io import atomic_write, write_json
from prolong._version import __version__
from prolong.app.config import Count, Number, Section, read_section
from prolong.app.schema import read_toml
from prolong.errors import ConfigError, Interrupted

__all__ = [
    "METRICS",
    "MonteCarlo",
    "Sweep",
    "SweepFile",
    "SweepPoint",
    "SweepRun",
    "compute_points",
    "dask_client",
    "load_sweep",
    "parse_sweep",
    "run_point",
    "run_sweep",
    "sweep_dataset",
]

# metric of results.json -> (unit, long name); the data variables of the Dataset
METRICS: dict[str, tuple[str, str]] = {
    "eta": ("1", "efficiency eta of (7.4)"),
    "rli": ("1", "remaining life increase RLI"),
    "pui": ("1", "prognostic uncertainty increase PUI"),
    "t_rul_lb_reconfigured_h": ("h", "RUL lower bound, reconfigured"),
    "t_rul_ub_reconfigured_h": ("h", "RUL upper bound, reconfigured"),
    "t_rul_lb_nominal_h": ("h", "RUL lower bound, nominal"),
    "t_rul_ub_nominal_h": ("h", "RUL upper bound, nominal"),
    "delta_t_rul_h": ("h", "RUL gained"),
    "mission_met": ("1", "mission met (1) or missed (0), reconfigured"),
    "mission_met_nominal": ("1", "mission met (1) or missed (0), nominal"),
    "rho_final": ("1", "final adaptation parameter rho"),
    "rms_driver_nominal": ("<driver>", "RMS of the fault's driver, nominal"),
    "rms_driver_reconfigured": ("<driver>", "RMS of the fault's driver, reconfigured"),
    "max_abs_delta_u": ("<setpoint>", "largest set-point adjustment |delta_u|"),
    "tracking_error_max": ("<setpoint>", "largest tracking error, reconfigured"),
    "constraint_violation": ("", "largest constraint violation (in the violated limit's unit)"),
    "t_mission_h": ("h", "mission time"),
}
# "<driver>", "<setpoint>": the plant's own units, from the points' results

MAX_POINTS = 100_000  # every point is validated (a few ms each) before anything runs


def _scalar(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        raise PydanticCustomError("scalar", "is not a finite number")
    if not isinstance(value, bool | int | float | str):
        raise PydanticCustomError("scalar", "values must be numbers, strings or booleans")
    return value


# a scenario value a sweep sets (TOML's scalars)
Scalar = Annotated[
    Any,
    PlainValidator(_scalar),
    WithJsonSchema({"type": ["boolean", "integer", "number", "string"]}),
]
Pair = Annotated[list[Number], Field(min_length=2, max_length=2)]


class MonteCarlo(Section):
    """``[monte_carlo]``: random draws, the same at every grid point."""

    draws: Annotated[int, Field(ge=1, le=100_000)]
    """how many"""
    seed: Count = 0
    """of numpy's default generator"""
    normal: dict[str, Pair] = Field(default_factory=dict)
    """"section.key" = [mean, standard deviation]"""
    uniform: dict[str, Pair] = Field(default_factory=dict)
    """"section.key" = [low, high]"""


class SweepFile(Section):
    """A sweep file: a scenario and how to vary it (module docstring)."""

    scenario: str | None = None
    """the scenario file, relative to the sweep file (default: the X-38 of §7.2.3.2)"""
    set: dict[str, Scalar] = Field(default_factory=dict)
    """"section.key" = value: fixed overrides"""
    grid: dict[str, Annotated[list[Scalar], Field(min_length=1)]] = Field(default_factory=dict)
    """"section.key" = [values]: every combination"""
    monte_carlo: MonteCarlo | None = None
    """random draws"""


def _read(spec: Mapping[str, Any]) -> SweepFile:
    """``spec`` read as a :class:`SweepFile`; errors name the sweep key."""
    for key, values in (
        (spec.get("grid") or {}).items() if isinstance(spec.get("grid"), dict) else ()
    ):
        if isinstance(values, dict):  # grid.reference.frequency_hz = [...] without quotes
            dotted = f"{key}.{next(iter(values), 'key')}"
            raise ConfigError(
                f'[grid] {key!r} is a table: write a dotted key in quotes, "{dotted}" = [...], '
                f"not {dotted} = [...]"
            )
    try:
        mc = spec.get("monte_carlo")
        if isinstance(mc, dict):  # its own keys named as [monte_carlo] key
            read_section("monte_carlo", MonteCarlo, mc)
        return read_section("sweep", SweepFile, spec)
    except ConfigError as exc:
        text = str(exc).replace("scenario has an unknown key [sweep]", "sweep file has no key")
        text = text.replace("scenario has an unknown key", "sweep file has an unknown key")
        text = text.replace("scenario key [sweep.", "sweep key [")
        text = text.replace("scenario key [sweep] ", "sweep key ").replace(
            "scenario key ", "sweep key "
        )
        raise ConfigError(text) from None


@dataclass(frozen=True)
class SweepPoint:
    """One scenario of the sweep: its coordinates, its whole scenario data and hash."""

    index: tuple[int, ...]  # position on the grid (and draw)
    overrides: dict[str, Any]  # what differs from the base scenario
    data: dict[str, Any]  # the scenario as nested tables
    base_dir: str
    key: str  # hash of the scenario and prolong's version


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep: the grid's dimensions and coordinates, the draws, every point."""

    source: str
    dims: tuple[str, ...]
    coords: dict[str, list[Any]]
    draws: dict[str, np.ndarray]  # Monte Carlo key -> its value per draw
    points: tuple[SweepPoint, ...]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(self.coords[d]) for d in self.dims)


def _set_key(data: dict[str, Any], dotted: str, value: Any, origin: str) -> None:
    parts = dotted.split(".")
    if len(parts) < 2 or not all(parts):
        raise ConfigError(
            f'{origin}: {dotted!r} is not a scenario key; write it as "section.key" '
            '(e.g. "reference.frequency_hz")'
        )
    table = data
    for part in parts[:-1]:
        nxt = table.setdefault(part, {})
        if not isinstance(nxt, dict):
            raise ConfigError(f"{origin}: {dotted!r}: {part!r} is a value, not a table")
        table = nxt
    table[parts[-1]] = value


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _same(value: Any) -> Any:
    """A value as the duplicate check sees it: 1 and 1.0 are the same number."""
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else value


def _hash(data: Mapping[str, Any], base_dir: str) -> str:
    text = json.dumps({"v": __version__, "base": base_dir, "data": data}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _base_scenario(name: str | None, sweep_dir: Path) -> tuple[dict[str, Any], Path, str]:
    from importlib import resources

    if name is None:
        text = resources.files("prolong").joinpath("scenarios/default.toml").read_text("utf-8")
        return tomllib.loads(text), Path.cwd(), "<default: X-38 EMA>"
    path = (sweep_dir / name).resolve()
    try:
        data, folder = read_toml(path, "scenario file")
    except ConfigError as exc:
        raise ConfigError(f"sweep key scenario = {name!r}: {exc}") from None
    return data, folder, str(path)


def _draws(mc: MonteCarlo) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(mc.seed)
    out: dict[str, np.ndarray] = {}
    for kind, table in (("normal", mc.normal), ("uniform", mc.uniform)):
        for key, (a, b) in table.items():
            origin = f"[monte_carlo.{kind}] {key!r}"
            if key in out:
                raise ConfigError(f"{origin}: drawn twice")
            if kind == "normal":
                if b < 0:
                    raise ConfigError(f"{origin}: the standard deviation {b} is negative")
                out[key] = rng.normal(a, b, mc.draws)
            else:
                if not a <= b:
                    raise ConfigError(f"{origin}: low {a} is above high {b}")
                out[key] = rng.uniform(a, b, mc.draws)
    if not out:
        raise ConfigError("[monte_carlo] draws nothing: add [monte_carlo.normal] or .uniform keys")
    return out


def parse_sweep(spec: Mapping[str, Any], *, source: str = "<dict>", base_dir: Path) -> Sweep:
    """Validate a sweep (as read from TOML) and every scenario it makes.

    Raises
    ------
    ConfigError
        Naming the sweep key, or the point and its scenario key, that is not valid.
    """
    from prolong.app.scenario import parse_scenario

    sweep = _read(spec)
    data0, scen_dir, _ = _base_scenario(sweep.scenario, base_dir)
    for key, value in sweep.set.items():
        if key in sweep.grid:
            raise ConfigError(f"[set] {key!r} is also on the [grid]: give it in one of them")
        _set_key(data0, key, value, "[set]")
    coords: dict[str, list[Any]] = {}
    for key, values in sweep.grid.items():
        origin = f"[grid] {key!r}"
        coords[key] = list(values)
        if len({type(_same(v)) for v in coords[key]}) > 1:
            raise ConfigError(f"{origin} = {_short(values)}: the values mix types")
        if len({_same(v) for v in coords[key]}) != len(coords[key]):
            raise ConfigError(f"{origin} = {_short(values)}: a value is listed twice")
    draws = _draws(sweep.monte_carlo) if sweep.monte_carlo is not None else {}
    both = set(draws) & set(coords)
    if both:
        raise ConfigError(f"{sorted(both)[0]!r} is both on the grid and drawn")
    if not coords and not draws:
        raise ConfigError("the sweep varies nothing: add a [grid] or a [monte_carlo] table")
    dims = tuple(coords)
    n_draws = len(next(iter(draws.values()))) if draws else 0
    total = math.prod(len(v) for v in coords.values()) * max(n_draws, 1)
    if total > MAX_POINTS:
        raise ConfigError(f"the sweep has {total:,} points; at most {MAX_POINTS:,}")
    combos = list(itertools.product(*[range(len(coords[d])) for d in dims]))
    points = []
    base_str = str(scen_dir)
    for idx in combos:
        for draw in range(n_draws) if draws else [None]:
            over = {d: coords[d][i] for d, i in zip(dims, idx, strict=True)}
            if draw is not None:
                over.update({k: float(v[draw]) for k, v in draws.items()})
            data = copy.deepcopy(data0)
            for key, value in over.items():
                _set_key(data, key, value, "[grid]" if key in coords else "[monte_carlo]")
            where = ", ".join(f"{k} = {v!r}" for k, v in over.items())
            try:
                sc = parse_scenario(data, source=f"sweep point ({where})", base_dir=scen_dir)
            except ConfigError as exc:
                raise ConfigError(f"sweep point ({where}): {exc}") from None
            if sc.hierarchy is not None:
                raise ConfigError(
                    "a sweep runs single loops; its scenario has [[channels]] or "
                    "[[mission.phases]] (run it with prolong run, docs/hierarchy.md)"
                )
            index = (*idx, draw) if draw is not None else idx
            points.append(SweepPoint(index, over, data, base_str, _hash(data, base_str)))
    return Sweep(source, dims, coords, draws, tuple(points))


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep TOML file."""
    spec, folder = read_toml(path, "sweep file")
    return parse_sweep(spec, source=str(path), base_dir=folder)


def run_point(point: SweepPoint) -> dict[str, Any]:
    """Run one point (on a Dask worker): its metrics, or the error that stopped it."""
    import warnings

    from prolong.app.runner import run_scenario
    from prolong.app.scenario import parse_scenario
    from prolong.errors import ProlongError

    out: dict[str, Any] = {"key": point.key, "overrides": point.overrides}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            s = parse_scenario(point.data, source="sweep point", base_dir=Path(point.base_dir))
            res = run_scenario(s).to_json()
    except ProlongError as exc:
        return {**out, "error": str(exc)}
    out["metrics"] = {k: res.get(k) for k in METRICS}
    out["units"] = res.get("units", {})
    out["warnings"] = res.get("warnings", [])
    return out


@dataclass(frozen=True, eq=False)
class SweepRun:
    """What a sweep did: the Dataset, how many points were computed now or found done."""

    dataset: Any
    computed: int
    reused: int
    missing: int  # points without a result (an interrupted sweep)
    errors: dict[str, str]  # point (its overrides) -> the error it ended with

    @property
    def complete(self) -> bool:
        return self.missing == 0


def _point_file(outdir: Path, point: SweepPoint) -> Path:
    return outdir / "points" / f"{point.key}.json"


def _done(outdir: Path, point: SweepPoint) -> dict[str, Any] | None:
    f = _point_file(outdir, point)
    try:
        res = json.loads(f.read_text("utf-8"))
    except (OSError, ValueError):
        return None  # absent (or unreadable): computed again
    if not isinstance(res, dict) or res.get("key") != point.key:
        return None
    if isinstance(res.get("error"), str) or isinstance(res.get("metrics"), dict):
        return res
    return None  # incomplete: computed again


def dask_client(scheduler: str | None, workers: int | None) -> tuple[Any, Any]:
    """A Dask client and, without ``scheduler``, the LocalCluster of ``workers``
    processes it runs on (to close after it)."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise ConfigError(
                f"--scheduler {scheduler!r}: cannot connect to a Dask scheduler there "
                f"({exc}); give its address, e.g. tcp://host:8786"
            ) from None
    n = workers or os.cpu_count() or 1
    # Ctrl-C is blocked while the workers start and ignored by them once they run
    # (_dask_worker): a terminal sends it to every process of the group; this process then
    # stops them after keeping what finished, instead of each worker printing a traceback.
    # A Ctrl-C that came while they started is delivered here as soon as the cluster is up.
    sigint = {signal.SIGINT}
    signal.pthread_sigmask(signal.SIG_BLOCK, sigint)
    # one thread of BLAS/OpenMP per worker: the studies' small matrices gain nothing from
    # more, and two workers' threads fighting over two cores ran 3x slower (the workers
    # inherit these as they start; a value the user set is kept)
    threads = dict.fromkeys(
        ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"), "1"
    )
    try:
        with environment(threads, keep_given=True):
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # a free port: a second sweep does not collide
                silence_logs=logging.CRITICAL,
                preload=["prolong.app._dask_worker"],
            )
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, sigint)
    return Client(cluster), cluster


def run_sweep(
    sweep: Sweep,
    outdir: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SweepRun:
    """Run every point of ``sweep`` not yet done in ``outdir`` and gather the Dataset.

    ``scheduler``: address of a running Dask scheduler; default a ``LocalCluster`` of
    ``workers`` processes (this machine's cores). ``progress(done, total)`` is called as
    points finish. Ctrl-C leaves every finished point on disk, writes the partial Dataset
    (``attrs["complete"] = 0``) and raises :class:`~prolong.errors.Interrupted` holding
    the :class:`SweepRun`.
    """
    out = Path(outdir)
    (out / "points").mkdir(parents=True, exist_ok=True)
    results: dict[str, dict[str, Any]] = {}
    pending: dict[str, SweepPoint] = {}  # by key: equal scenarios run once
    for p in sweep.points:
        prev = _done(out, p)
        if prev is not None:
            results[p.key] = prev
        else:
            pending.setdefault(p.key, p)
    todo = list(pending.values())
    reused = len(results)
    total = len(sweep.points)
    if progress is not None:
        progress(reused, total)
    computed = 0
    interrupted: BaseException | None = None

    def arrived(res: dict[str, Any]) -> None:
        nonlocal computed
        write_json(_point_file(out, pending[res["key"]]), res)
        results[res["key"]] = res
        computed += 1
        if progress is not None:
            progress(reused + computed, total)

    if todo:
        client = cluster = None
        try:
            client, cluster = dask_client(scheduler, workers)
            compute_points(client, todo, arrived)
        except KeyboardInterrupt as exc:
            interrupted = exc
        try:  # (a Ctrl-C while the cluster stops still leaves the Dataset below)
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
        except KeyboardInterrupt as exc:
            interrupted = interrupted or exc
    ds = sweep_dataset(sweep, results)
    missing = sum(1 for p in sweep.points if p.key not in results)
    ds.attrs["complete"] = int(missing == 0)
    ds.attrs["points_missing"] = missing
    _write_dataset(ds, out / "sweep.nc")
    errors = {
        ", ".join(f"{k} = {v!r}" for k, v in r["overrides"].items()): r["error"]
        for r in results.values()
        if "error" in r
    }
    run = SweepRun(ds, computed, reused, missing, errors)
    if interrupted is not None:
        raise Interrupted(run, f"{total - missing} of {total} points finished") from interrupted
    return run


def compute_points(
    client: Any, points: Sequence[SweepPoint], arrived: Callable[[dict[str, Any]], None]
) -> None:
    """Run ``points`` on the Dask ``client``'s cluster; ``arrived(result)`` as each finishes
    (in the order they finish). The one path for a local and a remote cluster."""
    from distributed import as_completed

    futures = client.map(run_point, list(points), key=[f"prolong-point-{p.key}" for p in points])
    for fut in as_completed(futures):
        arrived(fut.result())


def _coord(values: Iterable[Any]) -> np.ndarray:
    vals = list(values)
    if all(isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=np.int8)
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=float)
    return np.array([str(v) for v in vals], dtype=object)


def sweep_dataset(sweep: Sweep, results: Mapping[str, Mapping[str, Any]]) -> Any:
    """The points' metrics as one ``xarray.Dataset``: dimensions the grid keys (and
    ``draw``), a variable per metric (NaN where a point has no result or failed), the drawn
    parameters as coordinates along ``draw``, ``failed`` marking points that raised."""
    import xarray as xr

    dims = list(sweep.dims)
    n_draws = len(next(iter(sweep.draws.values()))) if sweep.draws else 0
    shape = [*sweep.shape, *([n_draws] if n_draws else [])]
    if n_draws:
        dims.append("draw")
    data = {m: np.full(shape, np.nan) for m in METRICS}
    failed = np.zeros(shape, dtype=np.int8)
    for p in sweep.points:
        res = results.get(p.key)
        if res is None:
            continue
        if "error" in res:
            failed[p.index] = 1
            continue
        for m, v in res["metrics"].items():
            if m in data and v is not None:
                data[m][p.index] = float(v)
    units = next((r.get("units") for r in results.values() if r.get("units")), None) or {}

    def unit(m: str) -> str:
        u = METRICS[m][0]
        return str(units.get(u[1:-1], "")) if u.startswith("<") else u

    ds = xr.Dataset(
        {m: (dims, arr, {"units": unit(m), "long_name": METRICS[m][1]}) for m, arr in data.items()},
        coords={
            d: (d, _coord(sweep.coords[d]), {"long_name": f"scenario key {d} (swept)"})
            for d in sweep.dims
        },
    )
    ds["failed"] = (dims, failed, {"long_name": "the point ended with an error", "units": "1"})
    if n_draws:
        ds = ds.assign_coords(draw=np.arange(n_draws))
        for key, values in sweep.draws.items():
            attrs = {"long_name": f"scenario key {key} (drawn)"}
            ds = ds.assign_coords({key: ("draw", values, attrs)})
    ds.attrs.update({"source": sweep.source, "prolong_version": __version__})
    return ds


def _write_dataset(ds: Any, path: Path) -> None:
    def write(tmp: Path) -> None:
        ds.to_netcdf(tmp, engine="scipy")

    atomic_write(path, write)
