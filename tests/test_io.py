"""Output files: atomic writes, the manifest, and determinism of results."""

import json

import numpy as np
import pytest

from prolong._io import atomic_write, manifest, write_json
from prolong.app.runner import run_scenario
from prolong.app.scenario import parse_scenario
from prolong.experiments import faults


def test_interrupted_write_leaves_nothing_behind(tmp_path):
    target = tmp_path / "out" / "results.json"

    def broken(p):
        p.write_text('{"half": ')
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, broken)
    assert not target.exists()
    assert list(target.parent.iterdir()) == []  # no temporary file either
    write_json(target, {"a": 1})
    with pytest.raises(RuntimeError):
        atomic_write(target, lambda p: (_ for _ in ()).throw(RuntimeError("boom")))
    assert json.loads(target.read_text()) == {"a": 1}  # the old complete file survives


def test_written_files_get_ordinary_permissions(tmp_path):
    import os
    import stat

    f = write_json(tmp_path / "r.json", {"x": 1})
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(f.stat().st_mode) == 0o666 & ~mask


def test_manifest_lists_versions_and_hashes(tmp_path):
    f = write_json(tmp_path / "r.json", {"x": 1})
    m = manifest([str(f)], scenario={"mpc": {"horizon": 5}}, seeds={"s": 3})
    assert m["packages"]["numpy"] == np.__version__
    assert m["files"]["r.json"] == __import__("hashlib").sha256(f.read_bytes()).hexdigest()
    assert m["seeds"] == {"s": 3}


SHORT = {
    "supervisor": {"law": "inflection", "seed": 11},
    "reference": {"kind": "aperiodic", "seed": 5},
    "simulation": {"duration_s": 3.0, "steady_from_s": 1.0},
}


def test_same_scenario_and_seed_give_identical_results():
    a = run_scenario(parse_scenario(SHORT)).to_json()
    b = run_scenario(parse_scenario(SHORT)).to_json()
    assert a == b
    other = run_scenario(
        parse_scenario({**SHORT, "reference": {"kind": "aperiodic", "seed": 6}})
    ).to_json()
    assert other["rms_driver_nominal"] != a["rms_driver_nominal"]


def test_fault_campaign_is_deterministic():
    cfg = faults.FaultCampaignConfig(runs=2, steps_per_run=300)
    assert faults.run(cfg, np.random.default_rng(1)) == faults.run(cfg, np.random.default_rng(1))


def test_a_full_disk_names_the_file_the_user_asked_for(tmp_path):
    """#15: a disk-full error named no file (or a hidden temporary one)."""
    import errno

    import pytest

    def full(p):
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError) as info:
        atomic_write(tmp_path / "results.json", full)
    assert info.value.filename == str(tmp_path / "results.json")
    assert info.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []  # no temporary file left
