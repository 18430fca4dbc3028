"""Scenarios: a TOML file describing one closed-loop experiment, validated at load time.

Every key is checked: an unknown section or key, a value of the wrong type, a
non-finite number or a value out of range is a :class:`~prolong.errors.ConfigError`
whose message names the key and the value. The embedded default is the X-38 EMA
case of §7.2.3.2 (``prolong/scenarios/default.toml``).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from prolong.errors import ConfigError

__all__ = ["SCHEMA", "Scenario", "default_scenario", "load_scenario", "parse_scenario"]

Check = Callable[[Any], str | None]  # returns an error text, or None when fine


def _positive(v: Any) -> str | None:
    return None if v > 0 else "must be > 0"


def _non_negative(v: Any) -> str | None:
    return None if v >= 0 else "must be >= 0"


def _one_of(*options: str) -> Check:
    def check(v: Any) -> str | None:
        return None if v in options else "must be one of " + ", ".join(repr(o) for o in options)

    return check


def _open_unit_half(v: Any) -> str | None:
    return None if 0 < v < 0.5 else "must lie in (0, 0.5)"


def _at_most(limit: float) -> Check:
    def check(v: Any) -> str | None:
        return None if 0 < v <= limit else f"must lie in (0, {limit:g}]"

    return check


@dataclass(frozen=True)
class Key:
    """One scenario key: its type, default (``None``: required or context-dependent), check."""

    kind: type
    default: Any = None
    check: Check | None = None
    doc: str = ""


SCHEMA: dict[str, dict[str, Key]] = {
    "reference": {
        "kind": Key(
            str,
            "sine",
            _one_of("sine", "ramp", "aperiodic", "csv"),
            "sine | ramp | aperiodic | csv",
        ),
        "frequency_hz": Key(float, 2.0, _positive, "sine frequency [Hz]"),
        "amplitude_deg": Key(float, 60.0, _non_negative, "sine / aperiodic amplitude [deg]"),
        "phase_deg": Key(float, 0.0, None, "sine phase [deg]"),
        "offset_deg": Key(float, 0.0, None, "constant offset added to sine / ramp [deg]"),
        "slope_deg_s": Key(float, 20.0, None, "ramp slope [deg/s]"),
        "bandwidth_hz": Key(float, 3.0, _positive, "aperiodic: highest frequency [Hz]"),
        "seed": Key(int, 0, _non_negative, "aperiodic: random seed"),
        "rolloff": Key(float, 0.0, _non_negative, "aperiodic: amplitudes fall as f^-rolloff"),
        "path": Key(str, None, None, "csv: file of (t [s], theta_ref [deg]) rows"),
    },
    "load": {"torque_inlbf": Key(float, 0.0, None, "constant load torque [in*lbf]")},
    "mpc": {
        "horizon": Key(int, 5, _at_most(500), "prediction horizon p"),
        "rho": Key(float, 1.0e4, _non_negative, "adaptation parameter rho (fixed)"),
        "Ts": Key(float, 0.02, _at_most(10.0), "MPC sample time [s]"),
        "hold": Key(
            str, None, _one_of("zoh", "foh"), "how Δu is applied and predicted between samples"
        ),
        "cost": Key(str, "samples", _one_of("samples", "integrated"), "state cost"),
        "q_norm_current_A": Key(
            float, None, _positive, "current normalizing Q by (7.7) [A] (default i_max_A)"
        ),
    },
    "constraints": {
        "u_max_deg": Key(float, 60.0, _positive, "|u| limit [deg]"),
        "du_max_deg": Key(float, 5.0, _positive, "|Δu| limit [deg]"),
        "rate_max_deg": Key(float, 2.5, _positive, "|Δu change per sample| limit [deg]"),
        "i_max_A": Key(float, 20.0, _positive, "|motor current| limit [A]"),
        "enforce_current": Key(bool, True, None, "enforce i_max_A in the MPC"),
    },
    "plant": {
        "mode": Key(str, "continuous", _one_of("continuous", "discrete"), "plant simulation"),
        "substeps": Key(int, 100, _at_most(100_000), "fine steps per sample (continuous)"),
    },
    "mission": {
        "t_mission_h": Key(float, 4700.0, _positive, "mission time the RUL must cover [h]")
    },
    "prognostics": {
        "preset": Key(
            str,
            "dissertation_table_7_3",
            _one_of("dissertation_table_7_3", "as_printed", "as_printed_seconds"),
            "winding-insulation preset (c0 and hazard zone)",
        ),
        "beta": Key(float, 0.025, _open_unit_half, "type-II error; CL = 1 - 2 beta"),
        "ambient_K": Key(float, 300.0, _positive, "ambient temperature T_a [K]"),
        "uncertainty": Key(
            str,
            "dissertation",
            _one_of("dissertation", "table_d1"),
            "current spread: sigma = 0.2014 (§7.5) or from Table D.1",
        ),
        "current_sigma": Key(float, None, _non_negative, "explicit relative current sigma"),
        "bound_rule": Key(
            str,
            "gain",
            _one_of("gain", "envelope"),
            "gain: (1 +- e) on the load-free current; envelope: (5.33) as printed",
        ),
        "seed": Key(int, 0, _non_negative, "seed of the Table D.1 Monte Carlo"),
    },
    "supervisor": {
        "law": Key(
            str,
            "off",
            _one_of("inflection", "rul_tracking", "off"),
            "inflection (7.10)-(7.11) | rul_tracking (4.18) | off (fixed [mpc] rho)",
        ),
        "period": Key(int, 25, _at_most(100_000), "samples between evaluations (N of 7.10)"),
        "rho0": Key(float, 1.0, _positive, "rho when reconfiguration starts"),
        "rho_min": Key(float, 1.0, _positive, "Table 7.2"),
        "rho_max": Key(float, 1.0e5, _positive, "Table 7.2"),
        "gain": Key(float, 1.0, _positive, "gamma_rho, Table 7.2"),
        "variance": Key(float, 1.0e-2, _non_negative, "sigma_w^2, Table 7.2"),
        "threshold": Key(float, 1.0e-3, _non_negative, "epsilon_eta, Table 7.2"),
        "factor": Key(float, 1.5, _positive, "rul_tracking: geometric step of rho"),
        "seed": Key(int, 0, _non_negative, "seed of the random step of (7.10)"),
    },
    "safety": {
        "max_missing": Key(
            int,
            3,
            _non_negative,
            "missing samples replaced by the model's prediction before fallback",
        ),
        "max_frozen": Key(int, 5, _positive, "identical samples before a sensor counts as frozen"),
        "deadline_ms": Key(
            float,
            None,
            _positive,
            "longest allowed MPC solve [ms] (off by default: wall time varies)",
        ),
    },
    "simulation": {
        "duration_s": Key(float, 5.0, _at_most(3600.0), "length of the run [s]"),
        "steady_from_s": Key(float, 1.0, _non_negative, "start of the steady part for eta [s]"),
    },
}


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: ``values[section][key]`` with every default filled in."""

    values: Mapping[str, Mapping[str, Any]]
    source: str = "<default>"
    base_dir: Path = field(default_factory=Path.cwd)

    def __getitem__(self, section: str) -> Mapping[str, Any]:
        return self.values[section]

    @property
    def hold(self) -> str:
        """``[mpc] hold``; by default ``foh`` on the continuous plant, ``zoh`` on the discrete."""
        h = self.values["mpc"]["hold"]
        if h is not None:
            return str(h)
        return "foh" if self.values["plant"]["mode"] == "continuous" else "zoh"

    def as_dict(self) -> dict[str, dict[str, Any]]:
        """Plain nested dict (for the manifest and JSON output), the effective hold filled in."""
        out = {s: dict(v) for s, v in self.values.items()}
        out["mpc"]["hold"] = self.hold
        return out


def _typed(section: str, key: str, spec: Key, value: Any) -> Any:
    where = f"[{section}] {key} = {value!r}"
    if spec.kind is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"scenario key {where}: expected a number")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"scenario key {where}: must be finite")
    elif spec.kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"scenario key {where}: expected an integer")
    elif not isinstance(value, spec.kind):
        raise ConfigError(f"scenario key {where}: expected a {spec.kind.__name__}")
    if spec.check is not None:
        problem = spec.check(value)
        if problem:
            raise ConfigError(f"scenario key {where}: {problem}")
    return value


def parse_scenario(
    data: Mapping[str, Any], *, source: str = "<dict>", base_dir: Path | None = None
) -> Scenario:
    """Validate a scenario given as nested mappings (as read from TOML)."""
    values: dict[str, dict[str, Any]] = {}
    for section in data:
        if section not in SCHEMA:
            known = ", ".join(SCHEMA)
            raise ConfigError(f"scenario has an unknown section [{section}]; known: {known}")
        if not isinstance(data[section], Mapping):
            raise ConfigError(f"scenario key {section} = {data[section]!r}: expected a [section]")
    for section, keys in SCHEMA.items():
        given = data.get(section, {})
        for key in given:
            if key not in keys:
                known = ", ".join(keys)
                raise ConfigError(
                    f"scenario has an unknown key [{section}] {key} = {given[key]!r}; "
                    f"known keys of [{section}]: {known}"
                )
        values[section] = {
            key: (_typed(section, key, spec, given[key]) if key in given else spec.default)
            for key, spec in keys.items()
        }
    sim = values["simulation"]
    if sim["steady_from_s"] >= sim["duration_s"]:
        raise ConfigError(
            f"scenario key [simulation] steady_from_s = {sim['steady_from_s']!r}: must be "
            f"shorter than duration_s = {sim['duration_s']!r}"
        )
    if sim["duration_s"] < values["mpc"]["Ts"]:
        raise ConfigError(
            f"scenario key [simulation] duration_s = {sim['duration_s']!r}: shorter than one "
            f"sample Ts = {values['mpc']['Ts']!r}"
        )
    sup = values["supervisor"]
    if sup["law"] != "off" and not sup["rho_min"] < sup["rho_max"]:
        raise ConfigError(
            f"scenario key [supervisor] rho_max = {sup['rho_max']!r}: must exceed "
            f"rho_min = {sup['rho_min']!r}"
        )
    ref = values["reference"]
    if ref["kind"] == "csv" and not ref["path"]:
        raise ConfigError("scenario key [reference] path: required when kind = 'csv'")
    return Scenario(values=values, source=source, base_dir=base_dir or Path.cwd())


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"scenario file {str(p)!r} does not exist")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"scenario file {str(p)!r} is not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"scenario file {str(p)!r} is not UTF-8 text") from None
    return parse_scenario(data, source=str(p), base_dir=p.resolve().parent)


def default_scenario() -> Scenario:
    """The embedded X-38 EMA scenario of §7.2.3.2."""
    text = resources.files("prolong").joinpath("scenarios/default.toml").read_text("utf-8")
    return parse_scenario(tomllib.loads(text), source="<default: X-38 EMA, §7.2.3.2>")
