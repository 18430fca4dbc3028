"""prolong sweep: a grid on Dask (local and by address: the same Dataset), resumable after a
kill, points equal to single scenario runs, bad sweep files named."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from prolong.app.runner import run_scenario
from prolong.app.scenario import parse_scenario
from prolong.app.sweep import load_sweep, parse_sweep, run_sweep
from prolong.errors import ConfigError
from tests._cli import prolong

FAST = {
    "simulation.duration_s": 1.0,
    "simulation.steady_from_s": 0.5,
    "supervisor.law": "off",
}
GRID = {
    "reference.frequency_hz": [1.0, 2.0, 3.0, 4.0],
    "reference.amplitude_deg": [20.0, 30.0, 45.0, 60.0],
}


def _write(tmp: Path, grid=GRID, extra: str = "") -> Path:
    lines = ["[set]"] + [f'"{k}" = {json.dumps(v)}' for k, v in FAST.items()]
    lines += ["[grid]"] + [f'"{k}" = {json.dumps(v)}' for k, v in grid.items()]
    f = tmp / "sweep.toml"
    f.write_text("\n".join(lines) + "\n" + extra)
    return f


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as c:
        yield c


def test_local_cluster_and_cluster_by_address_give_the_same_dataset(tmp_path, cluster):
    sw = load_sweep(_write(tmp_path))
    assert sw.shape == (4, 4) and len(sw.points) == 16
    local = run_sweep(sw, tmp_path / "a", workers=2)
    remote = run_sweep(sw, tmp_path / "b", scheduler=cluster.scheduler_address)
    assert local.computed == remote.computed == 16 and local.complete
    xr.testing.assert_identical(local.dataset, remote.dataset)
    on_disk = xr.open_dataset(tmp_path / "a" / "sweep.nc", engine="scipy")
    xr.testing.assert_allclose(on_disk.load(), local.dataset)
    assert on_disk["eta"].attrs["long_name"].startswith("efficiency")
    assert on_disk.attrs["complete"] == 1


def test_a_point_is_the_scenario_run_it_names(tmp_path, cluster):
    """Independent evidence: the point at (3 Hz, 45 deg) equals parse_scenario + run_scenario
    of the same keys written by hand."""
    sw = load_sweep(_write(tmp_path))
    run = run_sweep(sw, tmp_path / "o", scheduler=cluster.scheduler_address)
    by_hand = parse_scenario(
        {
            "reference": {"frequency_hz": 3.0, "amplitude_deg": 45.0},
            "simulation": {"duration_s": 1.0, "steady_from_s": 0.5},
            "supervisor": {"law": "off"},
        }
    )
    ref = run_scenario(by_hand).to_json()
    pt = run.dataset.sel({"reference.frequency_hz": 3.0, "reference.amplitude_deg": 45.0})
    for m in ("eta", "t_rul_lb_reconfigured_h", "rms_driver_reconfigured"):
        np.testing.assert_allclose(float(pt[m]), ref[m], rtol=1e-12)
    assert float(pt["mission_met"]) == float(ref["mission_met"])


def test_a_rerun_computes_only_the_missing_points(tmp_path, cluster):
    sw = load_sweep(_write(tmp_path))
    first = run_sweep(sw, tmp_path / "o", scheduler=cluster.scheduler_address)
    files = sorted((tmp_path / "o" / "points").glob("*.json"))
    assert len(files) == 16
    for f in files[:5]:
        f.unlink()
    files[5].write_text("{ truncated")  # a damaged point file is computed again
    again = run_sweep(sw, tmp_path / "o", scheduler=cluster.scheduler_address)
    assert (again.computed, again.reused) == (6, 10)
    xr.testing.assert_identical(first.dataset, again.dataset)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_killing_a_sweep_halfway_loses_no_finished_point(tmp_path, sig):
    """SIGINT (or SIGKILL) a real `prolong sweep` once some points are on disk: SIGINT exits
    130 with a partial Dataset; either way the rerun computes only what is missing and the
    result is complete."""
    grid = {
        "reference.frequency_hz": [0.5 + 0.25 * i for i in range(4)],
        "load.torque_inlbf": [0.0, 5.0],
    }
    f = _write(tmp_path, grid)
    out = tmp_path / "o"
    proc = subprocess.Popen(
        [sys.executable, "-m", "prolong", "sweep", str(f), "--out", str(out),
         "--workers", "1", "--no-plots", "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 900  # waits on the third point, not on a guessed time
    while (
        time.monotonic() < deadline
        and proc.poll() is None
        and len(list((out / "points").glob("*.json"))) < 3
    ):
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=900)
    done = len(list((out / "points").glob("*.json")))
    if sig == signal.SIGKILL:
        for f in (out / "points").glob(".*"):
            f.unlink()  # a kill can leave a temporary file of the point being written
    assert not list((out / "points").glob(".*"))  # no temporary files left
    if sig == signal.SIGKILL:
        assert proc.returncode in (-signal.SIGKILL, 0)
    elif proc.returncode == 130:
        assert "interrupted" in err and "rerun" in err and "Traceback" not in err
        partial = xr.open_dataset(out / "sweep.nc", engine="scipy")
        assert partial.attrs["complete"] == 0
        assert int(np.isfinite(partial["eta"].values).sum()) == done
    else:  # it finished before the signal arrived
        assert proc.returncode == 0 and done == 8
    r = prolong(
        "sweep", str(f), "--out", str(out), "--workers", "2", "--no-plots", "--json", timeout=900
    )
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["complete"] and summary["reused"] == done
    assert summary["computed"] == 8 - done


def test_monte_carlo_draws_are_a_dimension_with_their_values(tmp_path, cluster):
    f = _write(
        tmp_path,
        {"reference.frequency_hz": [1.0, 2.0]},
        '[monte_carlo]\ndraws = 3\nseed = 4\n[monte_carlo.normal]\n"prognostics.ambient_K" = [300, 10]\n',
    )
    sw = load_sweep(f)
    run = run_sweep(sw, tmp_path / "o", scheduler=cluster.scheduler_address)
    ds = run.dataset
    assert ds["eta"].dims == ("reference.frequency_hz", "draw")
    drawn = np.random.default_rng(4).normal(300, 10, 3)
    np.testing.assert_allclose(ds["prognostics.ambient_K"].values, drawn)
    # a hotter ambient shortens the life at the same duty (Arrhenius): ordered like the draws
    lb = ds["t_rul_lb_nominal_h"].sel({"reference.frequency_hz": 2.0}).values
    assert np.all(np.argsort(lb) == np.argsort(-drawn))


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"grid": {"reference.frequency_hz": []}}, "must not be empty"),
        ({"grid": {"frequency_hz": [1.0]}}, 'write it as "section.key"'),
        ({"grid": {"reference.frequency_hz": [1.0, -2.0]}}, "sweep point"),
        ({"grid": {"reference.nonsense": [1.0]}}, "nonsense"),
        ({}, "varies nothing"),
        ({"gird": {}}, "no key gird"),
        ({"monte_carlo": {"draws": 0, "uniform": {"load.torque_inlbf": [0, 1]}}}, "draws = 0"),
        ({"monte_carlo": {"draws": 2, "uniform": {"load.torque_inlbf": [2, 1]}}}, "above high"),
        ({"grid": {"reference.frequency_hz": [1.0, 1.0]}}, "listed twice"),
        ({"scenario": "nowhere.toml", "grid": {"reference.frequency_hz": [1.0]}}, "does not exist"),
        ({"scenario": ".", "grid": {"reference.frequency_hz": [1.0]}}, "is a folder"),
        ({"monte_carlo": 5}, "expected a table"),
        ({"grid": {"load.torque_inlbf": [1, 1.0]}}, "listed twice"),
        ({"grid": {"load.torque_inlbf": [1, "2"]}}, "mix types"),
        ({"grid": {"reference": {"frequency_hz": [1.0]}}}, "in quotes"),
        ({"grid": {f"reference.k{i}": list(range(10)) for i in range(8)}}, "at most"),
        (
            {"set": {"load.torque_inlbf": 0.2}, "grid": {"load.torque_inlbf": [0.1, 0.3]}},
            "also on the",
        ),
        ({"monte_carlo": {"normal": {"load.torque_inlbf": [1, 1]}}}, r"draws: required$"),
    ],
)
def test_bad_sweeps_are_named_errors(tmp_path, spec, message):
    with pytest.raises(ConfigError, match=message):
        parse_sweep(spec, base_dir=tmp_path)


def test_incomplete_point_files_are_computed_again(tmp_path, cluster):
    sw = load_sweep(_write(tmp_path, {"reference.frequency_hz": [1.0, 2.0]}))
    run_sweep(sw, tmp_path / "o", scheduler=cluster.scheduler_address)
    f = sorted((tmp_path / "o" / "points").glob("*.json"))[0]
    f.write_text(json.dumps({"key": json.loads(f.read_text())["key"]}))  # no metrics
    again = run_sweep(sw, tmp_path / "o", scheduler=cluster.scheduler_address)
    assert (again.computed, again.reused) == (1, 1) and again.complete


def test_a_scheduler_address_that_is_no_address_is_a_named_error(tmp_path):
    r = prolong("sweep", str(_write(tmp_path)), "--scheduler", "foo", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "--scheduler 'foo'" in r.stderr and "Traceback" not in r.stderr


def test_cli_bad_sweep_is_one_line_and_exit_2(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('[grid]\n"reference.frequency_hz" = "fast"\n')
    r = prolong("sweep", str(f), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and "reference.frequency_hz" in r.stderr
    assert not os.path.exists(tmp_path / "o")
