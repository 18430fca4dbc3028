"""Scenarios: a TOML file describing one closed-loop experiment on any plant, validated at load.

The ``[plant]`` section says which system (``model = "x38_ema"``, the default, a registered
one such as ``"dc_motor"``, ``"statespace"`` with its matrices, or ``"python"`` with a
factory); the other sections are read against that plant's signal names: ``[load]`` has a
key per disturbance, ``[mpc.weights]`` and ``[constraints.state_max]`` a key per state,
``[fault]`` (or ``[[fault]]``, several modes) names its driver state. Values are in the
plant's own units; the X-38 EMA also keeps its keys in degrees, in*lbf and amperes
(``amplitude_deg``, ``torque_inlbf``, ``i_max_A``, ...), which are read into the same values.

Every key is checked: an unknown section or key, a value of the wrong type, a non-finite
number, a value out of range, a name that is not a signal of the plant, a non-Hurwitz
``A`` or a factory that does not import is a :class:`~prolong.errors.ConfigError` whose
message names the key and its value, raised before anything is simulated.
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from prolong.app.schema import (
    Key,
    Names,
    Table,
    at_most,
    between,
    non_negative,
    one_of,
    open_unit_half,
    positive,
    read_toml,
    shown,
    typed,
    typed_table,
    unit_interval,
    unknown_key,
    where,
)
from prolong.errors import ConfigError
from prolong.prognostics.faults import FaultModel
from prolong.systems.roles import System

__all__ = ["SCHEMA", "Scenario", "default_scenario", "load_scenario", "parse_scenario"]

Spec = Key | Table | Names

# The sections every plant has; values in the plant's units. ``None``: no default (required
# where it is used, or context-dependent).
SCHEMA: dict[str, dict[str, Spec]] = {
    "reference": {
        "kind": Key(
            str, "sine", one_of("sine", "ramp", "aperiodic", "csv"), "sine | ramp | aperiodic | csv"
        ),
        "frequency_hz": Key(float, 2.0, positive, "sine frequency [Hz]"),
        "amplitude": Key(float, None, non_negative, "sine / aperiodic amplitude [set-point unit]"),
        "phase_deg": Key(float, 0.0, None, "sine phase [deg]"),
        "offset": Key(float, 0.0, None, "constant offset added to sine / ramp [set-point unit]"),
        "scale": Key(
            float, 1.0, non_negative, "multiplies the whole reference (a channel's share, a phase)"
        ),
        "slope": Key(float, None, None, "ramp slope [set-point unit / s]"),
        "bandwidth_hz": Key(float, 3.0, positive, "aperiodic: highest frequency [Hz]"),
        "seed": Key(int, 0, non_negative, "aperiodic: random seed"),
        "rolloff": Key(float, 0.0, non_negative, "aperiodic: amplitudes fall as f^-rolloff"),
        "path": Key(str, None, None, "csv: file of (t [s], value) rows, relative to the scenario"),
    },
    "load": {},  # one key per disturbance of the plant (a constant value, default 0)
    "mpc": {
        "horizon": Key(int, 5, at_most(500), "prediction horizon p"),
        "rho": Key(float, 1.0e4, non_negative, "adaptation parameter rho (fixed)"),
        "Ts": Key(float, 0.02, at_most(10.0), "MPC sample time [s]"),
        "hold": Key(
            str, None, one_of("zoh", "foh"), "how Δu is applied and predicted between samples"
        ),
        "cost": Key(str, "samples", one_of("samples", "integrated"), "state cost"),
        "weights": Table("states", non_negative, doc="Q' of (7.6): weight per state"),
        "normalize": Table(
            "states", positive, doc="normalizing value per state (default state_max)"
        ),
    },
    "constraints": {
        "setpoint_max": Key(float, None, positive, "|u| limit [set-point unit]"),
        "du_max": Key(float, None, positive, "|Δu| limit [set-point unit]"),
        "rate_max": Key(float, None, positive, "|Δu change per sample| limit [set-point unit]"),
        "enforce_state_limits": Key(bool, True, None, "enforce state_max in the MPC (soft)"),
        "state_max": Table("states", positive, doc="|state| limit per state (soft)"),
    },
    "mission": {
        "t_mission_h": Key(float, 4700.0, positive, "mission time the RUL must cover [h]"),
        "phases": Key(list, None, None, "[[mission.phases]]: name, fraction, priority, ..."),
    },
    "prognostics": {
        "beta": Key(float, 0.025, open_unit_half, "type-II error; CL = 1 - 2 beta"),
        "initial_damage": Key(
            float, 0.0, non_negative, "life fraction L already consumed (every fault mode)"
        ),
        "driver_error_bound": Key(
            float, None, unit_interval, "relative driver error bound e (7.12)"
        ),
        "driver_sigma": Key(
            float, None, non_negative, "relative driver sigma: e = z(1-beta) sigma"
        ),
        "bound_rule": Key(
            str, "gain", one_of("gain", "envelope"), "gain | envelope ((5.33) as printed)"
        ),
        "estimator": Key(
            str,
            "particle_filter",
            one_of("particle_filter", "model"),
            "prolong mission's PHM: a particle filter over the damage and the fault's "
            "parameters from the sensors, or the model-based predictor dead-reckoning the damage",
        ),
        "particles": Key(int, 1000, between(20, 1_000_000), "particle filter: particles"),
    },
    "population": {
        "gain_band": Key(
            float,
            0.10,
            unit_interval,
            "prolong mission: 95 % band of the winding's thermal gain (relative) of the drawn "
            "actuators and the particle filter's prior",
        ),
        "activation_band": Key(
            float, 0.02, unit_interval, "likewise, of the activation temperature (relative)"
        ),
        "tau_band": Key(float, 0.10, unit_interval, "likewise, of the thermal time constant"),
        "ambient_band_K": Key(
            float, 10.0, between(0.0, 100.0), "likewise, of the ambient temperature [K]"
        ),
        "plant_bands": Key(
            str,
            "table_d1",
            one_of("table_d1", "none"),
            "draw the plant's parameters from Table D.1's 95 % bands, or keep them nominal",
        ),
        "window_periods": Key(int, 2, at_most(100), "reference periods in a fast window"),
        "jump_fraction": Key(
            float, 0.10, at_most(0.5), "a jump: this fraction of the life the rate leaves"
        ),
        "horizon_factor": Key(
            float,
            3.0,
            between(1.0, 100.0),
            "missions run to failure or this many times the mission",
        ),
    },
    "sensors": {
        "current_noise": Key(
            float, 0.05, non_negative, "σ of the fault driver's sensor (the motor current) [A]"
        ),
        "temperature": Key(bool, False, None, "a winding-temperature sensor is fitted"),
        "temperature_noise_K": Key(float, 2.0, non_negative, "σ of its samples [K]"),
        "state_noise": Table(
            "states", non_negative, doc="σ of the loop's sensor of each state [state unit]"
        ),
        "measured": Key(
            list,
            None,
            None,
            "the states the loop's sensors measure (default all); the others are estimated "
            "by the observer (5.12)",
        ),
        "observer_speedup": Key(
            float,
            3.0,
            between(1.0, 20.0),
            "the observer's poles: the model's slow ones this much faster",
        ),
        "dropout_probability": Key(
            float, 0.0, unit_interval, "chance a sample of the loop's sensors is lost"
        ),
        "nan_probability": Key(
            float, 0.0, unit_interval, "chance a sample of the loop's sensors reads NaN"
        ),
    },
    "supervisor": {
        "law": Key(
            str,
            "off",
            one_of("inflection", "rul_tracking", "off"),
            "inflection (7.10)-(7.11) | rul_tracking (4.18) | off",
        ),
        "period": Key(
            int,
            None,
            at_most(100_000),
            "samples between evaluations (N of 7.10); or give window_s",
        ),
        "window_s": Key(
            float,
            None,
            positive,
            "evaluation window [s]: a whole number of samples; default one period of a sine, "
            "else 0.5 s",
        ),
        "horizon_s": Key(
            float,
            None,
            positive,
            "duty the PHM sees at each evaluation [s], >= the window; default the window "
            "(for an aperiodic reference: one period of its slowest component)",
        ),
        "rho0": Key(float, 1.0, positive, "rho when reconfiguration starts"),
        "rho_min": Key(float, 1.0, positive, "Table 7.2"),
        "rho_max": Key(float, 1.0e5, positive, "Table 7.2"),
        "gain": Key(float, 1.0, positive, "gamma_rho, Table 7.2"),
        "variance": Key(float, 1.0e-2, non_negative, "sigma_w^2, Table 7.2"),
        "threshold": Key(float, 1.0e-3, non_negative, "epsilon_eta, Table 7.2"),
        "factor": Key(float, 1.5, positive, "rul_tracking: largest geometric step of rho"),
        "margin": Key(
            float,
            0.02,
            non_negative,
            "band above the mission: rul_tracking lowers rho beyond (1 + margin) t_mission; "
            "the production loop gets the duty back when the unadjusted duty leaves that much",
        ),
        "patience": Key(
            int,
            4,
            at_most(10_000),
            "evaluations with the mission missed and rho not rising (> 1 %) before the Δu "
            "bounds widen or the tier is exhausted",
        ),
        "du_start": Key(
            float,
            1.0,
            at_most(1.0),
            "fraction of [constraints] du_max adopted when reconfiguration starts (e+ of 4.14)",
        ),
        "du_growth": Key(float, 2.0, positive, "factor the Δu bounds widen by (> 1)"),
        "phm_input": Key(
            str,
            "measured",
            one_of("measured", "theorem_5_4"),
            "x_m of (4.16): the measured state, or x_nominal + Δx̂ of Theorem 5.4 (5.27)",
        ),
        "seed": Key(int, 0, non_negative, "seed of the random step of (7.10)"),
    },
    "safety": {
        "max_missing": Key(
            int, 3, non_negative, "missing samples replaced by the model's prediction"
        ),
        "max_frozen": Key(int, 5, positive, "identical samples before a sensor counts as frozen"),
        "deadline_ms": Key(
            float, None, positive, "longest allowed MPC solve [ms] (off by default)"
        ),
    },
    "simulation": {
        "duration_s": Key(float, 5.0, at_most(3600.0), "length of the run [s]"),
        "steady_from_s": Key(float, 1.0, non_negative, "start of the steady part for eta [s]"),
    },
}

PLANT_COMMON: dict[str, Key] = {
    "model": Key(str, "x38_ema", None, "x38_ema | dc_motor | ball_screw | statespace | python"),
    "mode": Key(str, "continuous", one_of("continuous", "discrete"), "plant simulation"),
    "substeps": Key(int, 100, at_most(100_000), "fine steps per sample (continuous)"),
}


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario on a built system.

    ``values[section][key]`` holds every key of :data:`SCHEMA` in the plant's units (the
    defaults filled in), ``values["plant"]`` the plant's keys; ``system`` is the plant with
    its roles, ``faults`` the fault modes; ``given`` is what the file said, in its own
    vocabulary, for the manifest.
    """

    values: Mapping[str, Mapping[str, Any]]
    system: System
    faults: tuple[FaultModel, ...]
    source: str = "<default>"
    base_dir: Path = field(default_factory=Path.cwd)
    given: Mapping[str, Any] = field(default_factory=dict)
    hierarchy: Any = None  # prolong.app.hierarchy.Hierarchy: channels and mission phases

    def __getitem__(self, section: str) -> Mapping[str, Any]:
        return self.values[section]

    @property
    def model(self) -> str:
        """``[plant] model``."""
        return str(self.values["plant"]["model"])

    @property
    def hold(self) -> str:
        """``[mpc] hold``; by default ``foh`` on the continuous plant, ``zoh`` on the discrete."""
        h = self.values["mpc"]["hold"]
        if h is not None:
            return str(h)
        return "foh" if self.values["plant"]["mode"] == "continuous" else "zoh"

    @property
    def driver(self) -> str:
        """The state driving the first fault mode (the cost state of η)."""
        return self.faults[0].driver

    def as_dict(self) -> dict[str, Any]:
        """What the scenario file said, the effective plant mode and hold filled in: a
        plain dict that loads back as the same scenario."""
        out = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in self.given.items()}
        plant = dict(out.get("plant", {}))
        plant.setdefault("model", self.model)
        plant.setdefault("mode", self.values["plant"]["mode"])
        out["plant"] = plant
        mpc = dict(out.get("mpc", {}))
        mpc["hold"] = self.hold
        out["mpc"] = mpc
        return out


_RENAMED = {"missions": "population"}  # old section name -> new


def _check_sections(data: Mapping[str, Any]) -> None:
    known = [*SCHEMA, "plant", "fault", "channels"]
    for section in data:
        if section in _RENAMED:
            raise ConfigError(
                f"scenario section [{section}] is now [{_RENAMED[section]}] (the drawn "
                "population of prolong mission; a mission is one actuator's duty): rename it"
            )
        if section not in known:
            raise ConfigError(
                f"scenario has an unknown section [{shown(section, 60)[1:-1]}]; known: "
                f"{', '.join(known)}"
            )
        value = data[section]
        if section in ("fault", "channels") and isinstance(value, list):
            continue
        if not isinstance(value, Mapping):
            raise ConfigError(f"scenario key {section} = {shown(value)}: expected a [section]")


def _read_section(
    section: str, given: Mapping[str, Any], specs: Mapping[str, Spec], system: System
) -> dict[str, Any]:
    names = {"states": system.plant.state_names, "disturbances": system.plant.disturbance_names}
    out: dict[str, Any] = {}
    for key, value in given.items():
        spec = specs.get(key)
        if spec is None:
            raise unknown_key(section, key, value, list(specs))
        if isinstance(spec, Table):
            out[key] = typed_table(section, key, spec, value, names[spec.names])
        elif isinstance(spec, Key):
            out[key] = typed(section, key, spec, value)
    return out


def parse_scenario(
    data: Mapping[str, Any], *, source: str = "<dict>", base_dir: Path | None = None
) -> Scenario:
    """Validate a scenario given as nested mappings (as read from TOML) and build its plant
    and fault modes.

    Raises
    ------
    ConfigError
        Naming the key and its value, for anything that is not a valid scenario.
    """
    from prolong.app.faults import build_faults
    from prolong.app.systems import check_hurwitz, plant_spec

    if not isinstance(data, Mapping):
        raise ConfigError("a scenario is a table of [sections]")
    _check_sections(data)
    base = base_dir or Path.cwd()
    plant_given = dict(data.get("plant", {}))
    spec = plant_spec(
        typed("plant", "model", PLANT_COMMON["model"], plant_given.get("model", "x38_ema"))
    )
    plant_keys: dict[str, Spec] = {**PLANT_COMMON, **spec.plant_keys}
    plant_values: dict[str, Any] = {}
    for key, value in plant_given.items():
        if key not in plant_keys:
            raise unknown_key("plant", key, value, list(plant_keys), f" for model {spec.name!r}")
        k = plant_keys[key]
        plant_values[key] = typed("plant", key, k, value) if isinstance(k, Key) else value
    for key, k in PLANT_COMMON.items():
        plant_values.setdefault(key, k.default)
    system = spec.build(plant_values, base)
    check_hurwitz(system.plant.A, f"scenario key [plant] model = {spec.name!r}: the plant is")

    values: dict[str, dict[str, Any]] = {"plant": plant_values}
    for section, specs in SCHEMA.items():
        given = data.get(section, {})
        allowed: dict[str, Spec] = {**specs, **spec.extra_keys.get(section, {})}
        allowed.update({a.key: a.spec for a in spec.aliases if a.section == section})
        if section == "load":
            allowed.update(
                {
                    n: Key(float, 0.0, None, "constant disturbance")
                    for n in system.plant.disturbance_names
                }
            )
        values[section] = _read_section(section, given, allowed, system)
    for alias in spec.aliases:
        alias.apply(values)
    _fill_defaults(values, spec.defaults, system, spec.extra_keys)
    _cross_checks(values, spec.name)
    faults = build_faults(
        data.get("fault"), values, system, spec, base, frozenset(data.get("prognostics", {}))
    )
    out = Scenario(
        values=values,
        system=system,
        faults=faults,
        source=source,
        base_dir=base,
        given={k: v for k, v in data.items()},
    )
    if data.get("channels") is not None or values["mission"]["phases"] is not None:
        from prolong.app.hierarchy import parse_hierarchy

        out = dataclasses.replace(out, hierarchy=parse_hierarchy(data, out))  # a new object
    return out


# sub-tables whose defaults stay unless the file names the same entry (the EMA's current limit)
_MERGED = (("constraints", "state_max"),)


def _fill_defaults(
    values: dict[str, dict[str, Any]],
    defaults: Mapping[tuple[str, str], Any],
    system: System,
    extra: Mapping[str, Mapping[str, Key]],
) -> None:
    for section, specs in SCHEMA.items():
        sec = values[section]
        for key, spec in {**specs, **extra.get(section, {})}.items():
            d = defaults.get((section, key))
            if key in sec:
                if (section, key) in _MERGED and isinstance(d, Mapping):
                    sec[key] = {**d, **sec[key]}
                continue
            if (section, key) in defaults:
                sec[key] = dict(d) if isinstance(d, Mapping) else d
            elif isinstance(spec, Table):
                sec[key] = {}
            elif isinstance(spec, Key):
                sec[key] = spec.default
    for name in system.plant.disturbance_names:
        values["load"].setdefault(name, defaults.get(("load", name), 0.0))


def _require(
    values: dict[str, dict[str, Any]], section: str, key: str, model: str, why: str
) -> None:
    if values[section][key] is None:
        raise ConfigError(
            f"{where(section, key, with_value=False)}: required for plant model {model!r} ({why})"
        )


def _cross_checks(values: dict[str, dict[str, Any]], model: str) -> None:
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
    if ref["kind"] in ("sine", "aperiodic"):
        _require(values, "reference", "amplitude", model, "in the set-point's unit")
    if ref["kind"] == "ramp":
        _require(values, "reference", "slope", model, "in the set-point's unit per second")
    for key in ("setpoint_max", "du_max", "rate_max"):
        _require(values, "constraints", key, model, "Table 7.1's limits, in the set-point's unit")
    prog = values["prognostics"]
    if prog["driver_error_bound"] is not None and prog.get("driver_sigma") is not None:
        raise ConfigError(
            "scenario key [prognostics] driver_sigma: give driver_error_bound or driver_sigma, "
            "not both"
        )
    if prog.get("driver_sigma") is not None:
        from scipy.stats import norm

        e = float(norm.ppf(1.0 - prog["beta"])) * prog["driver_sigma"]
        if not e < 1.0:
            raise ConfigError(
                f"{where('prognostics', 'driver_sigma', prog['driver_sigma'])}: with beta = "
                f"{prog['beta']!r} the error bound z(1 - beta) sigma = {e:.3g} is not below 1"
            )
    if sup["period"] is not None and sup["window_s"] is not None:
        raise ConfigError(
            "scenario key [supervisor] window_s: give window_s (seconds) or period (samples), "
            "not both"
        )
    if sup["window_s"] is not None:
        n = sup["window_s"] / values["mpc"]["Ts"]
        if round(n) < 1 or abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise ConfigError(
                f"{where('supervisor', 'window_s', sup['window_s'])}: must be a whole number "
                f"of samples Ts = {values['mpc']['Ts']!r} ({n:.4g} here)"
            )
        if round(n) > 100_000:
            raise ConfigError(
                f"{where('supervisor', 'window_s', sup['window_s'])}: at most 100,000 samples"
            )
    if sup["horizon_s"] is not None:
        n = sup["horizon_s"] / values["mpc"]["Ts"]
        if abs(n - round(n)) > 1e-6 * max(1.0, n) or round(n) > 10_000_000:
            raise ConfigError(
                f"{where('supervisor', 'horizon_s', sup['horizon_s'])}: must be a whole number "
                f"of samples Ts = {values['mpc']['Ts']!r} ({n:.4g} here), at most 1e7"
            )
        window = window_samples(values)
        if round(n) < window:
            raise ConfigError(
                f"{where('supervisor', 'horizon_s', sup['horizon_s'])}: must be at least the "
                f"evaluation window ({window} samples, {window * values['mpc']['Ts']:g} s)"
            )
    if sup["law"] == "rul_tracking" and not sup["factor"] > 1.0:
        raise ConfigError(
            f"{where('supervisor', 'factor', sup['factor'])}: must be > 1 (the geometric step)"
        )
    if not 1.05 <= sup["du_growth"] < 1e6:
        raise ConfigError(
            f"{where('supervisor', 'du_growth', sup['du_growth'])}: must lie in [1.05, 1e6) "
            "(the bounds widen by it)"
        )
    if not sup["rho_min"] <= sup["rho0"] <= sup["rho_max"]:
        raise ConfigError(
            f"{where('supervisor', 'rho0', sup['rho0'])}: must lie in [rho_min, rho_max] = "
            f"[{sup['rho_min']:g}, {sup['rho_max']:g}]"
        )
    if sup["law"] == "rul_tracking" and sup["margin"] < 1e-3:
        raise ConfigError(
            f"{where('supervisor', 'margin', sup['margin'])}: rul_tracking needs a band above "
            "the mission of at least 1e-3 (with none it cannot hold still)"
        )
    if sup["law"] == "rul_tracking" and sup["factor"] > 1e3:
        raise ConfigError(f"{where('supervisor', 'factor', sup['factor'])}: at most 1e3")


DEFAULT_WINDOW_S = 0.5  # the supervisor's window for a reference without a period [s]


def window_samples(values: Mapping[str, Mapping[str, Any]]) -> int:
    """The supervisor's evaluation window in samples: ``[supervisor] window_s`` or
    ``period``; by default one period of a sine reference (the duty the PHM takes as
    repeating; 25 samples for the X-38 case), else :data:`DEFAULT_WINDOW_S`."""
    sup, Ts, ref = values["supervisor"], values["mpc"]["Ts"], values["reference"]
    if sup["window_s"] is not None:
        return round(sup["window_s"] / Ts)
    if sup["period"] is not None:
        return int(sup["period"])
    if ref["kind"] == "sine":
        return max(1, round(1.0 / (ref["frequency_hz"] * Ts)))
    return max(1, round(DEFAULT_WINDOW_S / Ts))


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    data, folder = read_toml(path, "scenario file")
    return parse_scenario(data, source=str(path), base_dir=folder)


def default_scenario() -> Scenario:
    """The embedded X-38 EMA scenario of §7.2.3.2."""
    text = resources.files("prolong").joinpath("scenarios/default.toml").read_text("utf-8")
    return parse_scenario(tomllib.loads(text), source="<default: X-38 EMA, §7.2.3.2>")
