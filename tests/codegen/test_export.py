"""The exported C controller (prolong.codegen): it compiles warnings-clean and clean under
the sanitizers, equals the Python step over long hostile closed loops, and never leaves
its envelope under a million fuzzed steps."""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from prolong.app.builder import build
from prolong.app.scenario import default_scenario, load_scenario
from prolong.codegen import export_c, load
from prolong.codegen.proof import prove_equal
from prolong.control import SetpointLimits
from prolong.control.mpc import StepStatus
from prolong.errors import ConfigError, ShapeError
from tests._cli import prolong
from tests.control.test_guard import input_sequences

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = {
    "x38": None,
    "dc_motor": ROOT / "examples" / "dc_motor" / "scenario.toml",
    "ball_screw": ROOT / "examples" / "ball_screw" / "scenario.toml",
}


@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    """name -> (built scenario, export folder, loaded C controller)."""
    made = {}
    for name, path in SCENARIOS.items():
        s = default_scenario() if path is None else load_scenario(path)
        b = build(s)
        out = tmp_path_factory.mktemp(name)
        export_c(b.controller, out)
        made[name] = (b, out, load(out))
    return made


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_the_export_builds_warnings_clean_and_runs_clean_under_the_sanitizers(exports, name):
    """`make` with -std=c99 -Wall -Wextra -Werror -pedantic, then both programs built with
    AddressSanitizer and UBSan: the fuzz program's hostile steps and a replay run clean."""
    _, out, _ = exports[name]
    done = subprocess.run(["make", "-C", str(out), "-s", "all", "sanitize"],
                          capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stderr == "", done.stderr  # no warning either
    fuzz = subprocess.run([str(out / "fuzz-sanitized"), "5000", "3"], capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert fuzz.returncode == 0, fuzz.stdout + fuzz.stderr
    assert fuzz.stdout.splitlines()[0].split(",")[1] == "0"  # no violation


def _rows(b, steps, rng):
    """Hostile inputs of the replay program, and the same as step arguments."""
    g = b.controller
    p, n = g.horizon, g.mpc.pred.n_x
    n_v = g.mpc.model.plant.n_v
    u = g.mpc.limits
    lines, args = [], []
    for k in range(steps):
        rho = float(rng.choice([0.0, 1.0, 1e3, 10.0 ** rng.uniform(-3, 6), np.nan]))
        y = None if rng.random() < 0.05 else rng.normal(0.0, 0.01, n)
        r = u.u_max * np.sin(0.05 * k + 0.1 * np.arange(p + 1)) * rng.uniform(0.2, 1.5)
        v = rng.normal(0.0, 1.0, (p + 1) * n_v) if rng.random() < 0.5 else None
        hi = lo = None
        if rng.random() < 0.3:
            hi, lo = np.maximum(r[:-1], r[1:]), np.minimum(r[:-1], r[1:])

        def cells(a, size):
            return [""] * size if a is None else [repr(float(x)) for x in a]

        fields = [repr(rho), *cells(y, n), *cells(r, p + 1), *cells(v, (p + 1) * n_v),
                  *cells(hi, p), *cells(lo, p)]  # fmt: skip
        lines.append(",".join(fields))
        args.append((y, r, v, rho, hi, lo))
    return "\n".join(lines) + "\n", args


@pytest.mark.parametrize("name", ["x38", "dc_motor"])
def test_the_replay_program_answers_as_the_python_step(exports, name):
    """The replay program reads hostile rows (missing samples, NaN rho, previews beyond the
    limits, interval extremes given or not) and writes what the Python step returns."""
    b, out, _ = exports[name]
    subprocess.run(["make", "-C", str(out), "-s", "replay"], check=True)
    text, args = _rows(b, 400, np.random.default_rng(5))
    done = subprocess.run([str(out / "replay")], input=text, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    got = [line.split(",") for line in done.stdout.splitlines()]
    assert len(got) == len(args)
    g = b.controller.fresh()
    statuses = list(StepStatus)
    for (y, r, v, rho, hi, lo), row in zip(args, got, strict=True):
        a = g.step(y, r, v, rho=rho, r_interval_max=hi, r_interval_min=lo)
        assert abs(a.delta_u - float(row[0])) <= 1e-9
        assert abs(a.u_command - float(row[1])) <= 1e-9
        assert a.status is statuses[int(row[2])]
        assert a.clipped == bool(int(row[3]))
    bad = subprocess.run([str(out / "replay")], input="1,2,x\n", capture_output=True, text=True)
    assert bad.returncode == 2 and "line 1" in bad.stderr


# the step counts docs/embedded.md and the README state (a test below holds them equal)
PROOF_STEPS = {"x38": 100_000, "dc_motor": 100_000, "ball_screw": 10_000}
FUZZ_STEPS = {"x38": 1_000_000, "dc_motor": 200_000, "ball_screw": 100_000}


@pytest.mark.parametrize(("name", "steps"), list(PROOF_STEPS.items()))
def test_the_c_step_equals_the_python_step_over_hostile_closed_loops(exports, name, steps):
    """The continuous plant in closed loop with lost, NaN, implausible and frozen samples,
    previews with NaN and absurd values and references beyond the limits, rho changed at
    random over nine decades, the limits narrowed and widened: every C set-point equals
    Python's to 1e-9 and every status is the same."""
    b, _, c = exports[name]
    s = b.scenario.config
    eq = prove_equal(b.system, b.reference, b.controller, c, steps=steps, seed=11,
                     load=b.load, mode=s.plant.mode)  # fmt: skip
    assert eq.steps == steps
    assert eq.holds(1e-9), eq
    # the run met the faults it was made for: at least seven kinds of step
    met = {k for k, v in eq.statuses.items() if v > 0}
    assert {"ok", "nominal", "predicted_state", "fallback_measurement", "fallback_input"} <= met
    assert len(met) >= 7, eq.statuses


@pytest.mark.parametrize(("name", "steps"), list(FUZZ_STEPS.items()))
def test_fuzzed_steps_never_leave_the_envelope(exports, name, steps):
    """The fuzz program (random and hostile measurements, previews, rho; limits narrowed,
    widened and refused): the set-point inside [u_min, u_max], the rate limit exact,
    Δu inside its box unless moving into a narrowed one at the rate limit."""
    _, out, _ = exports[name]
    subprocess.run(["make", "-C", str(out), "-s", "fuzz"], check=True)
    done = subprocess.run([str(out / "fuzz"), str(steps), "7"], capture_output=True, text=True,
                          timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    total, violations, refused = (int(x) for x in done.stdout.splitlines()[0].split(","))
    counts = [int(x) for x in done.stdout.splitlines()[1].split(",")]
    assert (total, violations) == (steps, 0)
    assert refused > 0  # limits beyond the exported ones were tried, and refused
    assert sum(counts) == steps and sum(1 for x in counts if x) >= 6, counts


def test_the_run_time_interface(exports):
    """set_limits inside the exported envelope, refused beyond it; a rho that is none is a
    fallback_input step, not an error; reset starts over; the plan is Python's."""
    b, _, c = exports["x38"]
    c.reset()
    lim = b.limits
    narrow = SetpointLimits.symmetric(lim.u_max / 2, lim.du_max / 2, lim.delta_max / 2)
    c.set_limits(narrow)
    assert np.allclose(c.limits_vector[:6], narrow.vector()[:6])
    with pytest.raises(ConfigError, match="leave the exported envelope"):
        c.set_limits(SetpointLimits.symmetric(lim.u_max * 2, lim.du_max, lim.delta_max))
    c.set_limits(lim)
    g = b.controller.fresh()
    x = np.array([0.1, 0.0, 0.0, 0.0, 0.0])
    r = np.full(6, 0.3)
    for rho in (1.0, float("nan"), -1.0, 1e3):
        a, s = g.step(x, r, rho=rho), c.step(x, r, rho=rho)
        assert a.status is s.status and abs(a.delta_u - s.delta_u) <= 1e-12
        if a.mpc is not None and a.status is StepStatus.OK:
            assert np.allclose(a.mpc.plan, s.mpc.plan, atol=1e-9)
    assert c.step(x, r, rho=float("nan")).status is StepStatus.FALLBACK_INPUT
    moved = c.step(np.array([0.0, 0.1, 0.0, 0.0, 0.0]), r, rho=1.0)
    assert moved.delta_u != 0.0 and c.du_prev == moved.delta_u
    c.reset()
    assert c.du_prev == 0.0
    with pytest.raises(ConfigError, match="rho must be a real number"):
        c.step(x, r, rho="high")
    with pytest.raises(ShapeError, match=r"y has shape \(4,\); expected \(5,\)"):
        c.step(np.zeros(4), r, rho=1.0)


def test_a_controller_of_a_solver_of_ones_own_is_not_exported(tmp_path):
    from prolong.control.guard import GuardedController
    from prolong.control.qp import DaqpSolver

    g = build(default_scenario()).controller
    mpc = type(g.mpc)(
        g.mpc.model, g.mpc.horizon, g.mpc.Q, g.mpc.R, g.mpc.limits, solver_factory=DaqpSolver
    )
    with pytest.raises(ConfigError, match="solver_factory"):
        export_c(GuardedController(mpc), tmp_path / "out")
    with pytest.raises(ConfigError, match="holds no exported controller"):
        load(tmp_path)


def test_prolong_export_writes_a_folder_that_builds(tmp_path):
    """The command as a user runs it: the files, the sizes, a refusal of bad input."""
    out = tmp_path / "c"
    done = prolong("export", "--out", str(out), "--json")
    assert done.returncode == 0, done.stderr
    rep = json.loads(done.stdout)
    assert rep["horizon"] == 5 and rep["text_bytes"] > 0 and rep["data_bytes"] > 0
    names = {Path(f).name for f in rep["files"]}
    assert {"prolong_mpc.c", "prolong_data.h", "Makefile", "manifest.json"} <= names
    assert subprocess.run(["make", "-C", str(out), "-s"], capture_output=True).returncode == 0
    again = prolong("export", "--out", str(out))  # what make built is the export's own
    assert again.returncode == 0, again.stderr
    (out / "notes.txt").write_text("mine")
    mine = prolong("export", "--out", str(out))
    assert mine.returncode == 2 and "notes.txt" in mine.stderr
    bad = prolong("export", "--target", "vhdl", "--out", str(tmp_path / "d"))
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1
    assert "--target must be one of c" in bad.stderr
    two = prolong("export", str(ROOT / "examples" / "two_rudders" / "reconfiguration.toml"),
                  "--out", str(tmp_path / "e"))  # fmt: skip
    assert two.returncode == 2 and "one loop's controller" in two.stderr


def test_the_figures_of_the_embedded_page_are_what_export_reports(exports):
    """docs/embedded.md's sizes of the X-38 default's step: the RAM exactly, the code and
    data within 25 % (they depend on the compiler)."""
    import re

    from prolong.codegen.load import code_size

    _, out, _ = exports["x38"]
    text = (ROOT / "docs" / "embedded.md").read_text()
    m = re.search(r"about (\d+) kB of code and (\d+) kB of constant data, and one controller "
                  r"takes ([\d,]+) bytes of RAM", " ".join(text.split()))  # fmt: skip
    assert m, "the sizes sentence of docs/embedded.md"
    sizes = code_size(out)
    assert sizes["ram"] == int(m.group(3).replace(",", ""))
    assert abs(sizes["text"] / 1e3 - int(m.group(1))) <= 0.25 * int(m.group(1))
    assert abs(sizes["data"] / 1e3 - int(m.group(2))) <= 0.25 * int(m.group(2))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow,
          HealthCheck.function_scoped_fixture])  # fmt: skip
@given(data=input_sequences)
def test_any_input_sequence_gets_the_same_answer_from_c(exports, data):
    """tests/control/test_guard.py's envelope property on the C step, which answers as
    Python for any sequence of inputs (NaN, infinities, 1e308, missing samples)."""
    b, _, c = exports["x38"]
    c.reset()
    c.set_limits(b.limits)
    g = b.controller.fresh()
    lim = b.limits
    for y, r, v, rho in data:
        prev = c.du_prev
        args = (None if y is None else np.array(y), np.array(r), None if v is None else np.array(v))
        a, s = g.step(*args, rho=rho), c.step(*args, rho=rho)
        assert a.status is s.status
        assert abs(a.delta_u - s.delta_u) <= 1e-9 and abs(a.u_command - s.u_command) <= 1e-9
        assert a.clipped == s.clipped
        assert lim.du_min <= s.delta_u <= lim.du_max
        assert lim.delta_min - 1e-15 <= s.delta_u - prev <= lim.delta_max + 1e-15
        assert lim.u_min <= s.u_command <= lim.u_max


def test_the_docs_state_the_step_counts_the_tests_run():
    """The counts of steps docs/embedded.md and the README give are this file's."""
    page = " ".join((ROOT / "docs" / "embedded.md").read_text().split())
    readme = " ".join((ROOT / "README.md").read_text().split())
    p, f = PROOF_STEPS, FUZZ_STEPS
    assert f"Over {p['x38']:,} steps of the X-38 and of the DC motor" in page
    assert p["x38"] == p["dc_motor"]
    assert f"({p['ball_screw']:,} of the ball screw)" in page
    assert f"fuzz program's {f['x38']:,} steps on the X-38 ({f['dc_motor']:,} on" in page
    assert f"the DC motor, {f['ball_screw']:,} on the ball screw)" in page
    assert f"over {p['x38']:,} hostile closed-loop steps of the X-38 and of the DC motor" in readme
    assert "a million fuzzed steps" in readme and f["x38"] == 1_000_000


def test_export_c_replaces_only_an_exports_own_files(tmp_path):
    """The Python API refuses a folder holding a file of the user's; a horizon beyond the
    Python controller's compiled solve (p > 40: daqp there) is said to agree only to
    daqp's tolerance."""
    g = build(default_scenario()).controller
    (tmp_path / "Makefile").write_text("mine")
    with pytest.raises(ConfigError, match="not part of an export"):
        export_c(g, tmp_path)
    assert (tmp_path / "Makefile").read_text() == "mine"
    text = SCENARIOS["dc_motor"].read_text()
    assert "\nhorizon = 20" in text
    (tmp_path / "p41.toml").write_text(text.replace("\nhorizon = 20", "\nhorizon = 41"))
    long = load_scenario(tmp_path / "p41.toml")
    exported = export_c(build(long).controller, tmp_path / "p41")
    assert any("daqp" in n and "horizon 41" in n for n in exported.notes), exported.notes
