"""The ``prolong`` command, run as a user would (a subprocess of the installed entry point)."""

import json
import math

import numpy as np

from prolong.plants import ema_plant
from tests._cli import prolong


def _run(*args):
    return prolong(*args, timeout=120)


def test_model_json_has_the_documented_keys_and_values():
    out = _run("model", "--json")
    assert out.returncode == 0, out.stderr
    rep = json.loads(out.stdout)
    for key in (
        "A",
        "B_r",
        "B_v",
        "eigenvalues",
        "steady_state_per_setpoint",
        "steady_state_per_disturbance",
        "controllable",
        "observable",
    ):
        assert key in rep
    plant = ema_plant()
    np.testing.assert_allclose(rep["A"], plant.A)
    lam = np.array(rep["eigenvalues"])
    assert lam.shape == (5, 2) and np.all(lam[:, 0] < 0)
    assert rep["schema_version"] == 2 and "steady_state_per_rad" not in rep  # one key set
    np.testing.assert_allclose(rep["steady_state_per_setpoint"], [0, 8, 0, 1, 0], atol=1e-9)
    # round-off is printed as what it is: the current per unit set-point is exactly 0 (no
    # load, no friction: the motor holds its angle without current), not 6.5e-12 A
    per_load = rep["steady_state_per_disturbance"]["T_load"]
    assert rep["steady_state_per_setpoint"][0] == 0.0 and per_load[0] > 0.1
    assert rep["controllable"] is True and rep["observable"] is True


def test_model_readable_output():
    out = _run("model")
    assert out.returncode == 0, out.stderr
    for text in ("A_m (5.2)", "Eigenvalues", "Steady state", "controllable (B.1): True"):
        assert text in out.stdout


def test_help_and_unknown_command_exit_non_zero_without_traceback():
    assert _run("--help").returncode == 0
    bad = _run("no-such-command")
    assert bad.returncode != 0
    assert "Traceback" not in bad.stderr and "No such command" in bad.stderr


KEYS = """schema_version eta rms_driver_nominal rms_driver_reconfigured max_abs_delta_u
max_abs_delta_u_step max_abs_u tracking_error_max status_counts t_rul_lb_nominal_h
t_rul_lb_reconfigured_h t_rul_ub_nominal_h t_rul_ub_reconfigured_h delta_t_rul_h rli pui
rho_final mission_met""".split()


def test_run_default_json_and_files(tmp_path):
    out = _run("run", "--json", "--out", str(tmp_path / "o"))
    assert out.returncode == 0, out.stderr
    rep = json.loads(out.stdout)
    assert set(KEYS) <= set(rep)
    # the default mission is missed by the nominal loop and met after adaptation
    assert rep["mission_met"] is True and rep["mission_met_nominal"] is False
    assert rep["t_rul_lb_nominal_h"] < rep["t_mission_h"] <= rep["t_rul_lb_reconfigured_h"]
    assert rep["rli"] > 0 and 1.0 < rep["rho_final"] < 1e5
    assert rep["eta"] > 0.1
    deg = math.pi / 180.0  # the X-38's set-point is in rad (units.setpoint), its limits in deg
    assert rep["units"] == {"setpoint": "rad", "driver": "A"}
    assert rep["max_abs_delta_u"] <= 5.0 * deg + 1e-12
    assert rep["max_abs_delta_u_step"] <= 2.5 * deg + 1e-12
    assert rep["max_abs_u"] <= 60.0 * deg + 1e-12
    assert rep["rms_driver_reconfigured"] < rep["rms_driver_nominal"]
    for name in ("reconfiguration.png", "life_consumed.png", "adaptation.png"):
        assert (tmp_path / "o" / name).stat().st_size > 10_000
    assert json.loads((tmp_path / "o" / "results.json").read_text())["eta"] == rep["eta"]
    _readme_quotes(rep)


def _readme_quotes(rep: dict) -> None:
    """The README's "Expect:" figures are those of this run, to the digits it prints."""
    import re
    from pathlib import Path

    text = " ".join((Path(__file__).parents[1] / "README.md").read_text().split())
    m = re.search(
        r"Expect: nominal t_RUL\(lb\) ([\d,]+) h \(mission missed\), ρ climbing to ≈ ([\d.]+), "
        r"reconfigured t_RUL\(lb\) ([\d,]+) h \(mission met\), η = ([\d.]+), RLI ≈ ([\d.]+), "
        r"PUI ≈ −([\d.]+),",
        text,
    )
    assert m, "the README's Expect: sentence has changed its form"
    lb_nom, rho, lb_rec, eta, rli, pui = m.groups()
    assert round(rep["t_rul_lb_nominal_h"]) == int(lb_nom.replace(",", ""))
    assert f"{rep['rho_final']:.{len(rho.partition('.')[2])}f}" == rho
    assert round(rep["t_rul_lb_reconfigured_h"]) == int(lb_rec.replace(",", ""))
    assert f"{rep['eta']:.{len(eta) - 2}f}" == eta
    assert f"{rep['rli']:.{len(rli) - 2}f}" == rli
    assert f"{-rep['pui']:.{len(pui) - 2}f}" == pui
    assert rep["mission_met"] and not rep["mission_met_nominal"]
    m = re.search(r"`rms_driver_nominal` = ([\d.]+) A", text)
    assert m, "the README no longer quotes the nominal RMS current"
    assert f"{rep['rms_driver_nominal']:.{len(m.group(1)) - 2}f}" == m.group(1)
    assert rep["schema_version"] == 2 and "rms_current_nominal_A" not in rep


def test_run_readable_table_names_the_plot(tmp_path):
    out = _run("run", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "reconfiguration efficiency eta" in out.stdout
    assert "reconfiguration.png" in out.stdout


def test_run_bad_scenario_is_one_clear_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[mpc]\nhorizon = -1\n")
    out = _run("run", str(bad), "--out", str(tmp_path))
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert "[mpc] horizon = -1" in out.stderr
    missing = _run("run", str(tmp_path / "nope.toml"))
    assert missing.returncode == 2 and "does not exist" in missing.stderr


def test_run_fixed_rho_reaches_the_continuous_plant_target(tmp_path):
    """§7.2.3.2 at high ρ on the continuous plant with the FOH design: η >= 0.15."""
    sc = tmp_path / "fixed.toml"
    sc.write_text('[mpc]\nrho = 1.0e4\n[supervisor]\nlaw = "off"\n')
    out = _run("run", str(sc), "--json", "--no-plots", "--out", str(tmp_path / "o"))
    assert out.returncode == 0, out.stderr
    rep = json.loads(out.stdout)
    assert rep["eta"] >= 0.15 and rep["rho_final"] == 1.0e4 and rep["supervisor"] == []


def test_unwritable_output_folder_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    out = _run("run", "--no-plots", "--out", str(blocker / "sub"))
    assert out.returncode == 2
    assert "cannot write" in out.stderr and "Traceback" not in out.stderr


def test_run_writes_a_manifest(tmp_path):
    out = _run("run", "--no-plots", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert {"python", "platform", "packages", "scenario", "seeds", "files"} <= set(m)
    assert "results.json" in m["files"] and m["scenario"]["mpc"]["hold"] == "foh"


def test_faults_command():
    out = _run("inject", "--runs", "2", "--steps", "200", "--json")
    assert out.returncode == 0, out.stderr
    rep = json.loads(out.stdout)
    assert rep["steps"] == 400 and rep["runs_with_violation"] == 0
    bad = _run("inject", "--mode", "analog")
    assert bad.returncode == 2 and "--mode must be" in bad.stderr


def test_progress_is_silent_on_a_pipe_and_ctrl_c_leaves_a_partial_result():
    """`prolong inject` on a pipe prints no bar; SIGINT mid-campaign prints the runs that
    finished, labelled incomplete, one line on stderr and exit 130 (issue 14)."""
    import json as _json
    import resource
    import signal
    import subprocess
    import sys

    from tests._cli import wait_for_cpu

    def children_cpu() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    c0 = children_cpu()
    quick = subprocess.run(
        [sys.executable, "-m", "prolong", "inject", "--runs", "2", "--steps", "50", "--json"],
        capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    startup = children_cpu() - c0  # CPU time of imports, kernels and 2 short runs
    assert quick.returncode == 0 and quick.stderr == ""
    assert _json.loads(quick.stdout)["complete"] is True
    proc = subprocess.Popen(
        [sys.executable, "-m", "prolong", "inject", "--runs", "5000", "--steps", "500",
         "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    wait_for_cpu(proc, startup + max(2.0, startup))  # past its start-up, runs have finished
    assert proc.poll() is None, "5000 runs finished before the interrupt"
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=900)
    assert proc.returncode == 130, err
    rep = _json.loads(out)
    assert rep["complete"] is False and 0 < rep["runs"] < 5000
    assert err.strip().count("\n") == 0 and "interrupted" in err and "Traceback" not in err


def test_usage_errors_are_one_line_with_exit_2():
    """Issue 15: argument errors were 5-line boxes; now one line naming the fix."""
    for args, words in (
        (("run", "--bogus"), "No such option: --bogus"),
        (("sweep",), "Missing argument"),
        (("inject", "--runs", "0"), "--runs"),
        (("faults", "--runs", "2"), "now `prolong inject`"),
        (("faults", "--help"), "run `prolong inject --help`"),
        (("nope",), "No such command"),
    ):
        r = prolong(*args)
        assert r.returncode == 2, (args, r.stderr)
        assert r.stderr.count("\n") == 1 and words in r.stderr and "╭" not in r.stderr
        assert r.stderr.startswith("prolong: error: ")


def test_a_ctrl_c_that_python_wrapped_is_still_an_interrupt(monkeypatch, capsys):
    """Ctrl-C while a class body is being imported (matplotlib, lazily) comes out of Python
    as "RuntimeError: Error calling __set_name__" caused by the KeyboardInterrupt: exit 130
    and one line, no traceback (found by the kill test on a busy machine)."""
    import pytest

    from prolong import cli

    def wrapped(*a, **k):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as e:
            raise RuntimeError("Error calling __set_name__ on '_axis_method_wrapper'") from e

    monkeypatch.setattr(cli, "app", wrapped)
    with pytest.raises(SystemExit) as exc:
        cli.main(["run"])
    assert exc.value.code == 130
    assert capsys.readouterr().err == "prolong: interrupted\n"
    monkeypatch.setattr(cli, "app", lambda *a, **k: (_ for _ in ()).throw(RuntimeError("bug")))
    with pytest.raises(RuntimeError, match="bug"):  # a real bug is not hidden
        cli.main(["run"])


def test_every_command_has_one_shape():
    """#25 item 5: --json on every command that reports results, --out on every command
    that writes files (default folder prolong-<command>), --quiet on every command that
    shows progress; numeric flags checked one way (typer's ranges: one usage line, exit 2)."""
    import typer.main

    from prolong.cli import app

    group = typer.main.get_command(app)
    options = {
        name: {o for p in cmd.params for o in getattr(p, "opts", [])}
        for name, cmd in group.commands.items()
        if not cmd.hidden
    }
    writes = {"run", "mission", "sweep", "reproduce", "feasibility", "compare", "export"}
    progress = {"mission", "sweep", "reproduce", "feasibility", "inject", "bench", "compare"}
    for name, opts in options.items():
        assert "--json" in opts, name
        assert ("--out" in opts) == (name in writes), name
        assert ("--quiet" in opts) == (name in progress), name
    for name in writes - {"feasibility"}:  # feasibility writes its map only when asked
        (out,) = [p for p in group.commands[name].params if "--out" in getattr(p, "opts", [])]
        assert out.default == f"prolong-{name}", (name, out.default)
    out = _run("mission", "--seed", "-1")
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "--seed" in out.stderr
