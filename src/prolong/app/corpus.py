"""A corpus of bad inputs for the ``prolong`` command (issue 15): every scenario key, sub-table
and file input, fed wrong types, extremes, encodings, nesting, sizes and paths.

:func:`cases` makes the corpus (deterministic, no randomness); :func:`check` runs one case
through a caller's ``invoke(argv) -> (exit code, stdout, stderr)`` and says what is wrong with
the outcome: a traceback, an exit code other than 0 / 2, an error line that names neither the
scenario key nor the file, an error longer than :data:`MAX_MESSAGE` characters (a value echoed
back), or, with ``check_only``, an error that ``prolong run`` raises only after simulating.
``prolong inject --inputs`` runs it; so does the test suite.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["MAX_MESSAGE", "Case", "cases", "check", "to_toml"]

MAX_MESSAGE = 600  # an error line longer than this echoes too much of its input

# a valid, quick scenario every case starts from (1 s, fixed rho, no supervisor)
BASE: dict[str, dict[str, Any]] = {
    "simulation": {"duration_s": 1.0, "steady_from_s": 0.5},
    "supervisor": {"law": "off"},
}


@dataclass(frozen=True)
class Case:
    """One input: the files to create (name -> bytes; ``scenario.toml`` is the scenario),
    the command's arguments (``{dir}`` is replaced by the case's folder) and the words of
    which at least one must appear in an error line (a key, a file name; ``a&b``: both)."""

    name: str
    files: Mapping[str, bytes]
    args: tuple[str, ...] = ("run", "{dir}/scenario.toml")
    names: tuple[str, ...] = ()
    special: str = ""  # "fifo", "folder", "missing", "huge" (made by :func:`materialize`)
    env: Mapping[str, str] = field(default_factory=dict)


# ------------------------------------------------------------------------------------ TOML


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{json.dumps(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(data: Mapping[str, Any]) -> str:
    """A scenario (sections of keys; ``[[fault]]`` lists) as TOML text."""
    lines: list[str] = []
    for section, body in data.items():
        if isinstance(body, list):
            for item in body:
                lines.append(f"[[{section}]]")
                lines += [f"{json.dumps(k)} = {_value(v)}" for k, v in item.items()]
            continue
        if not isinstance(body, Mapping):
            lines.insert(0, f"{json.dumps(section)} = {_value(body)}")
            continue
        lines.append(f"[{section}]")
        lines += [f"{json.dumps(k)} = {_value(v)}" for k, v in body.items()]
    return "\n".join(lines) + "\n"


def _scenario(changes: Mapping[str, Mapping[str, Any]], base: Mapping[str, Any] = BASE) -> bytes:
    data: dict[str, Any] = {k: dict(v) for k, v in base.items()}
    for section, keys in changes.items():
        if not isinstance(keys, Mapping):
            data[section] = keys
            continue
        data.setdefault(section, {}).update(keys)
    return to_toml(data).encode()


# ------------------------------------------------------------------------- bad values by type

_BIG = "x" * 3_000_000  # a 3 MB value (the file stays under its limit): never echoed back

_COMMON: list[Any] = [
    "text",
    "",
    True,
    [1.0, 2.0],
    {"a": 1.0},
    [],
    _BIG,
    "\u00e9\u4e2d\U0001f600",
]
_FLOATS: list[Any] = [
    math.nan,
    math.inf,
    -math.inf,
    0.0,
    -1.0,
    -0.0,
    5e-324,
    1e-300,
    1e-12,
    1e-3,
    1e300,
    -1e300,
    1.7976931348623157e308,
    2**63,
    10**30,
    "1.0",
]
_INTS: list[Any] = [0, -1, 1, 2, 1.5, 2**63 - 1, -(2**63), 10**9, "3", 1e300, math.nan]
_STRINGS: list[Any] = [1, 1.5, "none", "SINE", " sine", "\x00", "../../etc/passwd", True]
_BOOLS: list[Any] = ["yes", 1, 0, "true"]


def _bad_values(kind: type) -> list[Any]:
    if kind is float:
        return _FLOATS + _COMMON[:6]
    if kind is int:
        return _INTS + _COMMON[:6]
    if kind is bool:
        return _BOOLS + _COMMON[3:6]
    return _STRINGS + _COMMON[3:7]


def _key_cases() -> Iterator[Case]:
    """Every key of every section, for the X-38 and the other built-in plants."""
    from prolong.app.scenario import PLANT_COMMON, SCHEMA
    from prolong.app.schema import Key, Table
    from prolong.app.systems import plant_spec

    ema = plant_spec("x38_ema")
    sections: dict[str, dict[str, Any]] = {s: dict(k) for s, k in SCHEMA.items()}
    for section, extra in ema.extra_keys.items():
        sections.setdefault(section, {}).update(extra)
    aliased = {(a.section, a.key): a.target for a in ema.aliases}
    for a in ema.aliases:
        sections.setdefault(a.section, {})[a.key] = a.spec
    sections["plant"] = dict(PLANT_COMMON)
    for section, specs in sections.items():
        for key, spec in specs.items():
            if key == "model":
                continue
            names: tuple[str, ...] = (
                f"[{section}] {key}",
                f"[{section}.{key}]",
                f"[{section}]&{key}",
            )
            if (section, key) in aliased:  # a message may name the generic key it is read into
                t = aliased[(section, key)]
                names = (*names, f"[{t[0]}]&{t[-1]}", f"[{'.'.join(t[:-1])}]&{t[-1]}")
            if isinstance(spec, Table):
                entry = "i_m" if spec.names == "states" else "T_load"
                for v in [*_FLOATS[:8], "text", [1.0, 2.0], 1.0]:
                    yield Case(
                        f"[{section}.{key}] {entry} = {_short(v)}",
                        {"scenario.toml": _scenario({section: {key: {entry: v}}})},
                        names=(*names, f"[{section}.{key}] {entry}"),
                    )
                yield Case(
                    f"[{section}.{key}] nosuch = 1",
                    {"scenario.toml": _scenario({section: {key: {"nosuch": 1.0}}})},
                    names=(*names, "nosuch"),
                )
                continue
            kind = spec.kind if isinstance(spec, Key) else str
            for v in _bad_values(kind):
                yield Case(
                    f"[{section}] {key} = {_short(v)}",
                    {"scenario.toml": _scenario({section: {key: v}})},
                    names=names,
                )
        yield Case(
            f"[{section}] unknown key",
            {"scenario.toml": _scenario({section: {"no_such_key": 1.0}})},
            names=("no_such_key",),
        )


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 30 else text[:27] + "..."


def _plant_cases() -> Iterator[Case]:
    """Other plants: the registered ones' keys, and ``statespace`` matrices gone wrong."""
    from prolong.app.systems import plant_spec

    for model in ("dc_motor", "ball_screw"):
        for key in plant_spec(model).plant_keys:
            for v in [math.nan, -1.0, 0.0, 1e300, 1e-300, "text", [1.0]]:
                yield Case(
                    f"[plant] model = {model}, {key} = {_short(v)}",
                    {"scenario.toml": _scenario({"plant": {"model": model, key: v}}, base={})},
                    names=(f"[plant] {key}", "[plant]"),
                )
    good = {
        "model": "statespace",
        "states": ["x", "v"],
        "A": [[0.0, 1.0], [-4.0, -2.0]],
        "B_r": [[0.0], [4.0]],
        "tracked": "x",
    }
    ref = {"reference": {"amplitude": 0.5}}
    lim = {"constraints": {"setpoint_max": 1.0, "du_max": 0.2, "rate_max": 0.1}}
    fault = {
        "fault": {
            "model": "power_law_wear",
            "driver": "v",
            "rated_driver": 1.0,
            "rated_life_h": 1000.0,
        }
    }
    ss_base = {**BASE, **ref, **lim, **fault}
    bad_plants: list[tuple[str, dict[str, Any], tuple[str, ...]]] = [
        ("A not square", {"A": [[0.0, 1.0]]}, ("[plant] A",)),
        ("A with NaN", {"A": [[0.0, 1.0], [math.nan, -2.0]]}, ("[plant] A",)),
        ("A huge", {"A": [[0.0, 1.0], [-1e300, -1e300]]}, ("[plant] A", "[plant]")),
        ("A unstable", {"A": [[0.0, 1.0], [4.0, 2.0]]}, ("[plant]",)),
        ("A text", {"A": "eye"}, ("[plant] A",)),
        ("A ragged", {"A": [[0.0], [1.0, 2.0]]}, ("[plant] A",)),
        ("A nested", {"A": [[[0.0]]]}, ("[plant] A",)),
        ("B_r wrong rows", {"B_r": [[1.0]]}, ("[plant] B_r",)),
        ("B_r zero", {"B_r": [[0.0], [0.0]]}, ("[plant]", "B_r")),
        ("states duplicated", {"states": ["x", "x"]}, ("[plant] states",)),
        ("states empty", {"states": []}, ("[plant] states",)),
        ("states not names", {"states": [1, 2]}, ("[plant] states",)),
        ("tracked unknown", {"tracked": "nope"}, ("[plant] tracked", "nope")),
        ("A 1e-300", {"A": [[-1e-300, 0.0], [0.0, -1e-300]]}, ("[plant]",)),
        ("C wrong", {"C": [[1.0, 2.0, 3.0]]}, ("[plant] C",)),
        ("B_v text", {"B_v": "x"}, ("[plant] B_v",)),
        ("factory bad", {"model": "python", "factory": "no.such:module"}, ("[plant] factory",)),
        ("factory file", {"model": "python", "factory": "/etc/passwd:f"}, ("[plant] factory",)),
        ("factory text", {"model": "python", "factory": "no colon"}, ("[plant] factory",)),
    ]
    for name, change, names in bad_plants:
        plant = {**good, **change}
        if plant["model"] == "python":
            plant = {k: v for k, v in plant.items() if k in ("model", "factory", "tracked")}
        yield Case(
            f"statespace: {name}",
            {"scenario.toml": _scenario({"plant": plant}, base=ss_base)},
            names=names,
        )
    from prolong.app.faults import FAULT_KEYS
    from prolong.app.schema import Key

    valid = {
        "arrhenius_thermal": {
            "model": "arrhenius_thermal",
            "driver": "v",
            "tau_s": 100.0,
            "gain_K_per_unit2": 1.0,
            "insulation_class": "F",
        },
        "power_law_wear": fault["fault"],
    }
    for model, keys in FAULT_KEYS.items():
        if model not in valid:
            continue
        for key, spec in keys.items():
            if not isinstance(spec, Key) or key == "model":
                continue
            for v in _bad_values(spec.kind)[:12]:
                yield Case(
                    f"[fault] model = {model}, {key} = {_short(v)}",
                    {
                        "scenario.toml": _scenario(
                            {"plant": good, "fault": {**valid[model], key: v}},
                            base={**BASE, **ref, **lim},
                        )
                    },
                    names=(f"[fault] {key}", f"[fault]&{key}"),
                )


def _csv_cases() -> Iterator[Case]:
    """The CSV reference: encodings, sizes, shapes, values; errors name the file only."""
    sc = _scenario({"reference": {"kind": "csv", "path": "ref.csv"}})
    bodies: dict[str, bytes] = {
        "empty": b"",
        "header only": b"t,value\n",
        "one row": b"0,1\n",
        "binary": bytes(range(256)) * 4,
        "latin-1": "t,v\n0,1\n1,\xe9\n".encode("latin-1"),
        "utf-16": "t,v\n0,1\n1,2\n".encode("utf-16"),
        "NUL bytes": b"0,1\x00\n1,2\n",
        "field of 200,000 characters": b"0," + b"1" * 200_000 + b"\n1,2\n",
        "text values": b"0,a\n1,b\n",
        "NaN": b"0,nan\n1,2\n",
        "inf": b"0,inf\n1,2\n",
        "huge values": b"0,1e300\n1,-1e300\n",
        "times not increasing": b"0,1\n0,2\n",
        "times decreasing": b"1,1\n0,2\n",
        "negative times": b"-5,1\n-4,2\n",
        "three columns": b"0,1,2\n1,2,3\n",
        "one column": b"0\n1\n",
        "ragged": b"0,1\n1\n2,3,4\n",
        "semicolons": b"0;1\n1;2\n",
        "passwd-like": b"root:x:0:0:root:/root:/bin/bash\n",
        "a million rows": b"".join(b"%d,%d\n" % (i, i % 7) for i in range(1_000_000)),
        "times 1e300": b"0,1\n1e300,2\n",
        "times 5e-324 apart": b"0,1\n5e-324,2\n",
    }
    for name, body in bodies.items():
        yield Case(
            f"CSV reference: {name}", {"scenario.toml": sc, "ref.csv": body}, names=("ref.csv",)
        )
    for path in ("nope.csv", "/dev/null", ".", "/etc/shadow", "ref.csv/x", "\x01.csv", ""):
        yield Case(
            f"CSV reference path = {path!r}",
            {"scenario.toml": _scenario({"reference": {"kind": "csv", "path": path}})},
            names=("[reference] path", "ref.csv", path or "path"),
        )


def _file_cases() -> Iterator[Case]:
    """The scenario file itself: encodings, nesting, sizes, paths."""
    sc = "scenario.toml"
    texts: dict[str, bytes] = {
        "latin-1": "[reference]\n# \xe9\nkind = 'sine'\n".encode("latin-1"),
        "utf-16": "[reference]\nkind = 'sine'\n".encode("utf-16"),
        "binary": bytes(range(256)) * 16,
        "NUL": b"[mpc]\x00\nhorizon = 5\n",
        "BOM": b"\xef\xbb\xbf[mpc]\nhorizon = 5\n",
        "empty": b"",
        "not TOML": b"this is not toml\n",
        "JSON": b'{"mpc": {"horizon": 5}}',
        "nested arrays, depth 5,000": b"x = " + b"[" * 5000 + b"]" * 5000 + b"\n",
        "nested tables, depth 5,000": b"x = " + b"{a=" * 5000 + b"1" + b"}" * 5000 + b"\n",
        "dotted key, depth 3,000": b".".join([b"a"] * 3000) + b" = 1\n",
        "a top-level number": b"x = 1\n",
        "a section as a value": b"mpc = 5\n",
        "fault as a number": b"fault = 5\n",
        "fault as a list of numbers": b"fault = [1, 2]\n",
        "fault list of many": b"".join(
            b'[[fault]]\nmodel = "power_law"\ndriver = "i_m"\nlife_h = 1.0\n' for _ in range(2000)
        ),
        "duplicate key": b"[mpc]\nhorizon = 5\nhorizon = 6\n",
        "long line": b"# " + b"x" * 5_000_000 + b"\n",
        "many sections": b"".join(b"[s%d]\n" % i for i in range(10_000)),
        "a 10 MB key": b'"' + b"k" * 10_000_000 + b'" = 1\n',
        "unknown section": b"[nosuch]\nx = 1\n",
        "surrogate escape": b'[reference]\nkind = "\\ud800"\n',
    }
    for name, body in texts.items():
        yield Case(f"scenario file: {name}", {sc: body}, names=(sc, "scenario"))
    for special in ("missing", "folder", "fifo", "huge", "symlink loop", "no read permission"):
        yield Case(f"scenario file: {special}", {}, names=(sc,), special=special)
    yield Case(
        "a sweep file that is a scenario",
        {sc: _scenario({})},
        args=("sweep", "{dir}/scenario.toml", "--out", "{dir}/sw"),
        names=("scenario.toml", "sweep"),
    )


def _derived_cases() -> Iterator[Case]:
    """Values fine one by one, wrong together: derived steps, grids, temperatures, bounds."""
    combos: list[tuple[str, dict[str, dict[str, Any]], tuple[str, ...]]] = [
        ("Ts > duration", {"mpc": {"Ts": 2.0}}, ("[simulation] duration_s", "[mpc] Ts")),
        (
            "steady_from = duration",
            {"simulation": {"duration_s": 1.0, "steady_from_s": 1.0}},
            ("[simulation] steady_from_s",),
        ),
        ("Ts tiny", {"mpc": {"Ts": 1e-9}}, ("[mpc] Ts", "[simulation] duration_s")),
        ("Ts 1e-300", {"mpc": {"Ts": 1e-300}}, ("[mpc] Ts",)),
        ("Ts 5e-324", {"mpc": {"Ts": 5e-324}}, ("[mpc] Ts",)),
        (
            "substeps huge",
            {"plant": {"substeps": 100_000}, "simulation": {"duration_s": 3600.0}},
            ("[plant] substeps", "[simulation] duration_s"),
        ),
        ("ambient 1e-3 K", {"prognostics": {"ambient_K": 1e-3}}, ("[prognostics] ambient_K",)),
        ("ambient 1e6 K", {"prognostics": {"ambient_K": 1e6}}, ("[prognostics] ambient_K",)),
        ("ambient 1 K", {"prognostics": {"ambient_K": 1.0}}, ("[prognostics] ambient_K",)),
        ("offset 9e99 deg", {"reference": {"offset_deg": 9e99}}, ("[reference]",)),
        ("current noise 9e99 A", {"sensors": {"current_noise": 9e99}}, ("current_noise",)),
        (
            "frequency 9.9e99 Hz",
            {"reference": {"frequency_hz": 9.9e99}},
            ("[reference] frequency_hz",),
        ),
        ("ambient 7 K", {"prognostics": {"ambient_K": 7.0}}, ("[prognostics] ambient_K",)),
        (
            "current_sigma beyond the bound",
            {"prognostics": {"current_sigma": 7.0}},
            ("[prognostics] current_sigma",),
        ),
        ("beta tiny", {"prognostics": {"beta": 1e-300}}, ("[prognostics] beta",)),
        (
            "sigma with tiny beta",
            {"prognostics": {"beta": 1e-300, "driver_sigma": 0.1}},
            ("[prognostics] beta", "[prognostics] driver_sigma"),
        ),
        ("mission 1e300 h", {"mission": {"t_mission_h": 1e300}}, ("[mission] t_mission_h",)),
        ("mission 1e-300 h", {"mission": {"t_mission_h": 1e-300}}, ("[mission] t_mission_h",)),
        (
            "supervisor period > run",
            {"supervisor": {"law": "inflection", "period": 100_000}},
            ("[supervisor] period",),
        ),
        (
            "rho_min = rho_max",
            {"supervisor": {"law": "inflection", "rho_min": 5.0, "rho_max": 5.0}},
            ("[supervisor] rho_max",),
        ),
        ("frequency 1e6 Hz", {"reference": {"frequency_hz": 1e6}}, ("[reference] frequency_hz",)),
        (
            "frequency 1e-300",
            {"reference": {"frequency_hz": 1e-300}},
            ("[reference] frequency_hz",),
        ),
        (
            "amplitude 1e300 deg",
            {"reference": {"amplitude_deg": 1e300}},
            ("[reference] amplitude",),
        ),
        ("load 1e300", {"load": {"torque_inlbf": 1e300}}, ("[load] torque_inlbf",)),
        ("du_max > setpoint_max", {"constraints": {"du_max_deg": 100.0}}, ("[constraints]",)),
        ("i_max 1e-300", {"constraints": {"i_max_A": 1e-300}}, ("[constraints]", "i_max_A")),
        ("weights all zero", {"mpc": {"weights": {"i_m": 0.0}}}, ("[mpc.weights]", "[mpc]")),
        ("horizon 500", {"mpc": {"horizon": 500}}, ("[mpc] horizon",)),
        ("deadline 1e-300 ms", {"safety": {"deadline_ms": 1e-300}}, ("[safety] deadline_ms",)),
        (
            "aperiodic bandwidth 1e6",
            {"reference": {"kind": "aperiodic", "amplitude_deg": 5.0, "bandwidth_hz": 1e6}},
            ("[reference] bandwidth_hz",),
        ),
        (
            "aperiodic rolloff 1e300",
            {"reference": {"kind": "aperiodic", "amplitude_deg": 5.0, "rolloff": 1e300}},
            ("[reference] rolloff",),
        ),
        (
            "ramp slope 1e300",
            {"reference": {"kind": "ramp", "slope_deg_s": 1e300}},
            ("[reference] slope",),
        ),
    ]
    for name, change, names in combos:
        yield Case(f"derived: {name}", {"scenario.toml": _scenario(change)}, names=names)


def _argument_cases() -> Iterator[Case]:
    """Command-line values and output folders."""
    sc = {"scenario.toml": _scenario({})}
    argsets: list[tuple[str, tuple[str, ...], tuple[str, ...]]] = [
        ("--timeseries nope", ("--timeseries", "nope"), ("--timeseries",)),
        ("--out is a file", ("--out", "{dir}/scenario.toml"), ("--out",)),
        ("--out under a file", ("--out", "{dir}/scenario.toml/sub"), ("scenario.toml",)),
        ("--out /proc", ("--out", "/proc/prolong-run"), ("/proc",)),
        ("--out empty", ("--out", ""), ("--out",)),
        ("unknown option", ("--frobnicate",), ("--frobnicate",)),
    ]
    for name, extra, names in argsets:
        yield Case(
            f"argument: {name}", sc, args=("run", "{dir}/scenario.toml", *extra), names=names
        )
    for cmd in (("model",), ("feasibility",), ("reproduce", "Figure 9.9"), ("sweep",)):
        yield Case(
            f"argument: {' '.join(cmd)} with bad input",
            {"scenario.toml": _scenario({"mpc": {"horizon": -1}})},
            args=(*cmd, "{dir}/scenario.toml") if cmd != ("reproduce", "Figure 9.9") else cmd,
            names=("[mpc] horizon", "9.9", "sweep", "scenario.toml"),
        )
    yield Case(
        "environment: PROLONG_MEMORY_BUDGET_GB = -1",
        sc,
        names=("PROLONG_MEMORY_BUDGET_GB",),
        env={"PROLONG_MEMORY_BUDGET_GB": "-1"},
    )
    yield Case(
        "environment: memory budget of 1 kB",
        sc,
        names=("memory budget",),
        env={"PROLONG_MEMORY_BUDGET_GB": "1e-6"},
    )


def cases() -> list[Case]:
    """The whole corpus, in a fixed order."""
    return [
        *_key_cases(),
        *_plant_cases(),
        *_csv_cases(),
        *_file_cases(),
        *_derived_cases(),
        *_argument_cases(),
    ]


# ----------------------------------------------------------------------------- running one


def materialize(case: Case, folder: Path) -> tuple[str, ...]:
    """Write the case's files into ``folder``; its arguments with ``{dir}`` filled in."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, body in case.files.items():
        (folder / name).write_bytes(body)
    target = folder / "scenario.toml"
    if case.special == "folder":
        target.mkdir()
    elif case.special == "fifo":
        os.mkfifo(target)
    elif case.special == "huge":  # sparse: 5 GB on paper, nothing on disk
        with open(target, "wb") as f:
            f.truncate(5 * 2**30)
    elif case.special == "symlink loop":
        target.symlink_to(target)
    elif case.special == "no read permission":
        target.write_bytes(b"[mpc]\nhorizon = 5\n")
        target.chmod(0)
    args = tuple(a.replace("{dir}", str(folder)) for a in case.args)
    if args and args[0] == "run" and "--out" not in args:
        args = (*args, "--out", str(folder / "out"), "--no-plots", "--timeseries", "none")
    return args


Invoke = Callable[[Sequence[str], Mapping[str, str]], tuple[int, str, str]]


def check(case: Case, folder: Path, invoke: Invoke) -> tuple[int, str]:
    """Run ``case`` in ``folder``: its exit code, and "" when its outcome keeps the contract,
    else what is wrong."""
    args = materialize(case, folder)
    code, _out, err = invoke(args, case.env)
    return code, _problem(case, code, err)


def _problem(case: Case, code: int, err: str) -> str:
    if "Traceback" in err or code not in (0, 2):
        return f"exit {code}: {err[-400:]!r}"
    lines = [ln for ln in err.splitlines() if ln.startswith("prolong: error:")]
    if code == 2:
        if len(lines) != 1:
            return f"exit 2 without one error line: {err[-400:]!r}"
        line = lines[0]
        if len(line) > MAX_MESSAGE:
            return f"error of {len(line)} characters: {line[:200]!r}..."
        if case.names and not any(all(p in line for p in n.split("&")) for n in case.names):
            return f"error names none of {case.names}: {line!r}"
    return ""
