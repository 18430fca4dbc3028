"""The ``prolong`` command, run as a user would (a subprocess of the installed entry point)."""

import json
import subprocess
import sys

import numpy as np

from prolong.plants import ema_plant


def _run(*args):
    return subprocess.run(
        [sys.executable, "-m", "prolong.cli", *args], capture_output=True, text=True, timeout=120
    )


def test_model_json_has_the_documented_keys_and_values():
    out = _run("model", "--json")
    assert out.returncode == 0, out.stderr
    rep = json.loads(out.stdout)
    for key in (
        "A",
        "B_r",
        "B_v",
        "eigenvalues",
        "steady_state_per_rad",
        "steady_state_per_inlbf",
        "controllable",
        "observable",
    ):
        assert key in rep
    plant = ema_plant()
    np.testing.assert_allclose(rep["A"], plant.A)
    lam = np.array(rep["eigenvalues"])
    assert lam.shape == (5, 2) and np.all(lam[:, 0] < 0)
    np.testing.assert_allclose(rep["steady_state_per_rad"], [0, 8, 0, 1, 0], atol=1e-9)
    assert rep["controllable"] is True and rep["observable"] is True


def test_model_readable_output():
    out = _run("model")
    assert out.returncode == 0, out.stderr
    for text in ("A_m (D.1)", "Eigenvalues", "Steady state", "controllable (B.1): True"):
        assert text in out.stdout


def test_help_and_unknown_command_exit_non_zero_without_traceback():
    assert _run("--help").returncode == 0
    bad = _run("no-such-command")
    assert bad.returncode != 0
    assert "Traceback" not in bad.stderr and "No such command" in bad.stderr
