"""The output folder as a unit (#15, item 3): a staged folder swapped in at the end, a lock,
and a folder that is consistent after any kill."""

from __future__ import annotations

import hashlib
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from prolong._io import OutputFolder, folder_lock, manifest, write_json
from prolong.errors import ConfigError
from tests._cli import cpu_seconds


def _complete(out: Path) -> dict:
    """The folder's manifest, after checking that the folder is exactly the files it lists,
    each with its hash, and that ``results.json`` (when there) ran the manifest's scenario."""
    names = sorted(os.listdir(out))
    assert "manifest.json" in names, f"{out}: no manifest among {names}"
    m = json.loads((out / "manifest.json").read_text())
    assert sorted([*m["files"], "manifest.json"]) == names, (names, sorted(m["files"]))
    for name, digest in m["files"].items():
        assert hashlib.sha256((out / name).read_bytes()).hexdigest() == digest, name
    if "results.json" in names:
        res = json.loads((out / "results.json").read_text())
        assert res["scenario"]["reference"] == m["scenario"].get("reference", {}), "a mix"
    return m


def _stage_one(out: Path, text: str) -> None:
    with OutputFolder(out) as stage:
        f = write_json(stage / "a.json", {"text": text})
        write_json(stage / "manifest.json", manifest([str(f)], scenario={}, seeds={}))


def test_a_new_run_replaces_the_folder_as_a_whole(tmp_path):
    out = tmp_path / "o"
    with OutputFolder(out) as stage:
        files = [write_json(stage / "a.json", {}), write_json(stage / "stale.json", {})]
        write_json(
            stage / "manifest.json", manifest([str(f) for f in files], scenario={}, seeds={})
        )
    assert sorted(os.listdir(out)) == ["a.json", "manifest.json", "stale.json"]
    _stage_one(out, "second")
    assert sorted(os.listdir(out)) == ["a.json", "manifest.json"]  # no stale file survives
    assert json.loads((out / "a.json").read_text()) == {"text": "second"}
    assert [p.name for p in tmp_path.iterdir() if "prolong-" in p.name] == []


def test_an_error_leaves_the_previous_run(tmp_path):
    out = tmp_path / "o"
    _stage_one(out, "first")
    with pytest.raises(RuntimeError), OutputFolder(out) as stage:
        write_json(stage / "a.json", {"text": "half"})
        raise RuntimeError("the run failed")
    assert json.loads((out / "a.json").read_text()) == {"text": "first"}
    _complete(out)


def test_a_second_writer_is_refused_while_the_first_holds_the_folder(tmp_path):
    out = tmp_path / "o"
    lock = folder_lock(out)
    try:
        with pytest.raises(ConfigError, match="being written by another prolong command"):
            _stage_one(out, "x")
    finally:
        lock.release()
    _stage_one(out, "x")


@pytest.mark.parametrize("what", ["file", "foreign", "cwd"])
def test_folders_prolong_did_not_write_are_refused(tmp_path, monkeypatch, what):
    out = tmp_path / "o"
    if what == "file":
        out.write_text("not a folder")
        match = "not a folder"
    elif what == "foreign":
        out.mkdir()
        (out / "thesis.tex").write_text("mine")
        match = "thesis.tex.*did not write"
    else:
        (out / "sub").mkdir(parents=True)
        monkeypatch.chdir(out / "sub")
        match = "holds the current folder"
    with pytest.raises(ConfigError, match=match):
        _stage_one(out, "x")
    if what == "foreign":
        assert (out / "thesis.tex").read_text() == "mine"


def test_what_a_killed_swap_left_is_undone(tmp_path):
    out = tmp_path / "o"
    _stage_one(out, "first")
    # a kill between the two renames of the fallback swap: the previous run sits aside
    os.rename(out, tmp_path / ".o.prolong-old-abc")
    (tmp_path / ".o.prolong-new-def").mkdir()  # and a killed run's staging folder
    with OutputFolder(out) as stage:  # the next command restores, then tidies
        assert json.loads((out / "a.json").read_text()) == {"text": "first"}
        write_json(stage / "manifest.json", manifest([], scenario={}, seeds={}))
    assert sorted(p.name for p in tmp_path.iterdir()) == [".o.lock", "o"]


SCENARIOS = {
    "supervised": "[simulation]\nduration_s = 3.0\nsteady_from_s = 2.0\n"
    '[supervisor]\nlaw = "inflection"\n[reference]\nseed = 1\n',
    "fixed": "[simulation]\nduration_s = 3.0\nsteady_from_s = 2.0\n"
    '[supervisor]\nlaw = "off"\n[reference]\nseed = 2\n',
}


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _start(tmp: Path, k: int, out: Path) -> subprocess.Popen:
    name = ("supervised", "fixed")[k % 2]
    path = tmp / f"{name}.toml"
    path.write_text(SCENARIOS[name])
    args = ["run", str(path), "--out", str(out), "--timeseries", ("samples", "none")[k % 3 == 0]]
    return subprocess.Popen(
        [sys.executable, "-m", "prolong", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


@pytest.mark.campaign
def test_kill_at_random_moments_leaves_a_complete_run(tmp_path, full_campaigns):
    """50 `prolong run`s (10 in the short form) into two folders, each SIGKILLed or SIGINTed
    at a random moment (most of them late, in the writing): after each, the folder is one
    complete run. A moment is a fraction of the CPU time a full run took here: how far the
    run has got, whatever the load of the machine (a wall-clock moment is not)."""
    rng = np.random.default_rng(15)
    outs = [tmp_path / "a", tmp_path / "b"]
    full = []  # one full run of each kind first: the previous complete runs
    for k, out in enumerate(outs):
        c0 = _children_cpu()
        p = _start(tmp_path, k, out)
        assert p.wait(900) == 0, p.stderr.read() if p.stderr else ""
        full.append(_children_cpu() - c0)
        _complete(out)
    trials, codes = (50 if full_campaigns else 6), []
    for k in range(0, trials, 2):  # two at a time, one per folder
        procs = [_start(tmp_path, k + j, out) for j, out in enumerate(outs)]
        kills = [rng.uniform(0.2, 1.1) * full[j] for j in range(len(procs))]
        sigs = [(signal.SIGKILL, signal.SIGINT)[int(rng.integers(2))] for _ in procs]
        pending = list(zip(procs, kills, sigs, strict=True))
        while pending:
            for item in list(pending):
                p, at, sig = item
                try:
                    due = p.poll() is not None or cpu_seconds(p.pid) >= at
                except (OSError, IndexError):  # it ended between poll() and the read
                    due = True
                if due:
                    if p.poll() is None:
                        os.killpg(p.pid, sig)
                    pending.remove(item)
            time.sleep(0.01)
        for p in procs:
            codes.append(p.wait(900))
            err = p.stderr.read() if p.stderr else ""
            assert "Traceback" not in err, err
            assert codes[-1] in (0, 130, -signal.SIGKILL), (codes[-1], err)
        for out in outs:
            _complete(out)
            inside = [n for n in os.listdir(out) if n.startswith(".")]
            assert inside == [], inside
    assert len(codes) == trials
    assert {0, -signal.SIGKILL} <= set(codes) or {130, -signal.SIGKILL} <= set(codes), codes
    assert set(codes) <= {0, 130, -signal.SIGKILL}, codes
    for k, out in enumerate(outs):  # a clean run afterwards leaves nothing beside the folder
        assert _start(tmp_path, k, out).wait(900) == 0
    left = sorted(p.name for p in tmp_path.iterdir() if ".prolong-" in p.name)
    assert left == [], left


def test_what_a_replaced_folder_would_lose_is_refused(tmp_path):
    """Found by a hostile review: a prolong folder holding a user's file, a run inside
    another run's folder, a sweep and a run sharing one."""
    from prolong._io import sweep_folder

    out = tmp_path / "o"
    _stage_one(out, "first")
    (out / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="'notes.txt', which prolong did not write"):
        _stage_one(out, "second")
    assert (out / "notes.txt").read_text() == "mine"
    (out / "notes.txt").unlink()
    with pytest.raises(ConfigError, match="lies inside"):
        _stage_one(out / "sub", "nested")
    with pytest.raises(ConfigError, match="folder of a prolong run"):
        sweep_folder(out)
    swept = tmp_path / "sw"
    swept.mkdir()
    (swept / "sweep.json").write_text("{}")
    with pytest.raises(ConfigError, match="holds a sweep"):
        _stage_one(swept, "x")
