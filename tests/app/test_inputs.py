"""No traceback from any input (#15, item 1): the bad-input corpus of prolong.app.corpus
through the real command, in this process; and the causes of a traceback the hostile test
found, each by name."""

from __future__ import annotations

import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import prolong.simulation.closed_loop as closed_loop
from prolong.app.corpus import cases, check, to_toml
from prolong.app.scenario import SCHEMA
from prolong.cli import _invoke

BUDGET_GB = 1.0


def test_the_corpus_covers_every_key_with_over_a_thousand_cases():
    corpus = cases()
    assert len(corpus) >= 1000
    names = " ".join(c.name for c in corpus)
    for section, keys in SCHEMA.items():
        for key in keys:
            assert f"[{section}] {key}" in names or f"[{section}.{key}]" in names, (section, key)
    for word in ("CSV reference", "latin-1", "utf-16", "nested", "huge", "fifo", "folder"):
        assert word in names, word


def _short_form(corpus: list) -> list:
    """The campaign's short form: every case that is not one more value of a key already
    tried (arguments, environment, files, special paths), and of each key's values the first
    and every fifth: every key, about a quarter of the cases."""
    seen: dict[str, int] = {}
    out = []
    for case in corpus:
        key, sep, _ = case.name.partition(" = ")
        n = seen[key] = seen.get(key, -1) + 1
        if not sep or n % 5 == 0:
            out.append(case)
    return out


def test_the_short_form_of_the_corpus_keeps_every_key():
    corpus = cases()
    short = _short_form(corpus)
    assert {c.name.partition(" = ")[0] for c in short} == {
        c.name.partition(" = ")[0] for c in corpus
    }
    assert len(corpus) / 6 < len(short) < len(corpus) / 2, (len(short), len(corpus))


@pytest.mark.campaign
def test_every_bad_input_is_one_line_naming_its_key_before_anything_is_simulated(
    tmp_path, monkeypatch, full_campaigns
):
    """0 tracebacks; every refusal one line that names its key or file and echoes no long
    value; no refusal after the simulation has started; the process stays in the budget.
    The whole corpus with ``--full-campaigns``; its short form (every key) otherwise."""
    monkeypatch.setenv("PROLONG_MEMORY_BUDGET_GB", str(BUDGET_GB))
    started = {"now": False}
    over = closed_loop._Schedule.over.__func__

    def probe(cls, *args, **kwargs):  # the simulation's first step: everything is checked
        started["now"] = True
        return over(cls, *args, **kwargs)

    monkeypatch.setattr(closed_loop._Schedule, "over", classmethod(probe))
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    problems, codes = {}, {0: 0, 2: 0}
    corpus = cases() if full_campaigns else _short_form(cases())
    for i, case in enumerate(corpus):
        started["now"] = False
        code, problem = check(case, tmp_path / f"c{i}", _invoke)
        shutil.rmtree(tmp_path / f"c{i}", ignore_errors=True)
        codes[code] = codes.get(code, 0) + 1
        if not problem and code == 2 and started["now"]:
            problem = "refused only after the simulation started"
        if problem:
            problems[case.name] = problem
    assert problems == {}
    n = len(corpus)  # most refused; extremes that fit, run
    assert codes[2] > n / 2 and codes[0] > n / 20, codes
    grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - rss0
    assert grown < BUDGET_GB * 2**30, grown


def _run(tmp_path: Path, scenario: dict, extra: dict[str, bytes] | None = None) -> tuple:
    (tmp_path / "s.toml").write_text(to_toml(scenario))
    for name, body in (extra or {}).items():
        (tmp_path / name).write_bytes(body)
    return _invoke(["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")], {})


@pytest.mark.parametrize(
    ("scenario", "files", "message"),
    [
        ({"mpc": {"Ts": 1e-300}}, {}, "[mpc] Ts"),
        ({"mpc": {"Ts": 5e-324}}, {}, "[mpc] Ts"),
        ({"prognostics": {"beta": 1e-300}}, {}, "[prognostics] beta"),
        ({"prognostics": {"beta": 1e-12}}, {}, "[prognostics] beta"),
        ({"reference": {"kind": "csv", "path": "r.csv"}}, {"r.csv": bytes(range(256))}, "UTF-8"),
        (
            {"reference": {"kind": "csv", "path": "r.csv"}},
            {"r.csv": "0,1\n1,\xe9\n".encode("latin-1")},
            "UTF-8",
        ),
        (
            {"reference": {"kind": "csv", "path": "r.csv"}},
            {"r.csv": "0,1\n1,2\n".encode("utf-16")},
            "UTF-8",
        ),
        (
            {"reference": {"kind": "csv", "path": "r.csv"}},
            {"r.csv": b"0," + b"1" * 200_000 + b"\n1,2\n"},  # over csv's field limit
            "line 1: a value that is not a finite number",
        ),
        (
            {"reference": {"kind": "csv", "path": "r.csv"}},
            {"r.csv": b"root:x:0:0:root:/root:/bin/bash\n0,1\n"},
            "holds 1 (t, value) row",
        ),
    ],
)
def test_the_causes_of_a_traceback_are_one_line_errors(tmp_path, scenario, files, message):
    short = {"simulation": {"duration_s": 1.0, "steady_from_s": 0.5}}
    code, _, err = _run(tmp_path, {**short, **scenario}, files)
    assert code == 2 and "Traceback" not in err, err
    assert err.count("\n") == 1 and message in err, err
    assert "root:x" not in err  # a line of the file is never printed


def test_an_ambient_of_a_millikelvin_is_refused_and_its_life_is_infinite_not_a_division(
    tmp_path,
):
    """It raised ZeroDivisionError in phm.py. A scenario's ambient is now refused outside
    (100, 1000] K (#31: plausibility, not only finiteness); the core still says that the
    Arrhenius life at 1e-3 K is infinite rather than dividing by zero."""
    import math

    import numpy as np

    from prolong.prognostics import ArrheniusThermal

    short = {"simulation": {"duration_s": 1.0, "steady_from_s": 0.5}}
    (tmp_path / "s.toml").write_text(to_toml({**short, "prognostics": {"ambient_K": 1e-3}}))
    code, out, err = _invoke(
        ["run", str(tmp_path / "s.toml"), "--json", "--no-plots", "--out", str(tmp_path / "o")], {}
    )
    assert code == 2 and "Traceback" not in err and "(100, 1000]" in err, err
    cold = ArrheniusThermal(driver="i", tau_s=7.5, gain_K_per_unit2=0.1, activation_K=9000.0,
                            c0_s=1e-6, ambient_K=1e-3)  # fmt: skip
    assert math.isinf(cold.life(np.ones(8), 0.1, 0.0).time_to(1.0))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (b"x = " + b"[" * 5000 + b"]" * 5000 + b"\n", "nests arrays or tables too deeply"),
        (b"x = " + b"{a=" * 5000 + b"1" + b"}" * 5000 + b"\n", "nests arrays or tables too deeply"),
        ("[mpc]\n# \xe9\n".encode("latin-1"), "is not UTF-8 text"),
    ],
)
def test_scenario_files_that_cannot_be_read_are_named(tmp_path, text, message):
    (tmp_path / "s.toml").write_bytes(text)
    code, _, err = _invoke(["run", str(tmp_path / "s.toml")], {})
    assert code == 2 and message in err and "s.toml" in err, err


def test_a_huge_scenario_file_is_refused_before_it_is_read(tmp_path):
    big = tmp_path / "s.toml"
    with open(big, "wb") as f:
        f.truncate(4 * 2**30)  # sparse: nothing on disk
    code, _, err = _invoke(["run", str(big)], {})
    assert code == 2 and "4,294,967,296 bytes, more than the 4,194,304" in err, err


def test_no_writable_numba_cache_still_runs(tmp_path):
    """numba refuses cache=True at import where it can write no cache ("no locator
    available", a read-only install): prolong's kernels compile without the cache instead
    (the error came at import, so importing them and running one is the test)."""
    code = (
        "import numba.core.caching as c\n"
        "c.CacheImpl._locator_classes = []\n"
        "import prolong.control._gi, prolong.control._kernel\n"
        "from prolong.simulation import _fast\n"
        "print(_fast.command(0.5, 0.7, -1.0, 1.0))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=600, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "1.0"
