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
from importlib import resources
from pathlib import Path
from typing import Any

from prolong.app.hierarchy import parse_hierarchy
from prolong.app.loop import (
    DEFAULT_WINDOW_S,
    PLANT_COMMON,
    SCHEMA,
    Scenario,
    derive,
    read_loop,
    window_samples,
)
from prolong.app.schema import read_toml

__all__ = [
    "DEFAULT_WINDOW_S",
    "PLANT_COMMON",
    "SCHEMA",
    "Scenario",
    "default_scenario",
    "derive",
    "load_scenario",
    "parse_scenario",
    "window_samples",
]


def parse_scenario(
    data: Mapping[str, Any], *, source: str = "<dict>", base_dir: Path | None = None
) -> Scenario:
    """Validate a scenario given as nested mappings (as read from TOML) and build its plant
    and fault modes (:func:`~prolong.app.loop.read_loop`), and its channels and phases with
    each channel's loop in each phase (:func:`~prolong.app.hierarchy.parse_hierarchy`).

    Raises
    ------
    ConfigError
        Naming the key and its value, for anything that is not a valid scenario.
    """
    out = read_loop(data, source=source, base_dir=base_dir)
    if data.get("channels") is not None or out.config.mission.phases is not None:
        out = dataclasses.replace(out, hierarchy=parse_hierarchy(data, out))  # a new object
    return out


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    data, folder = read_toml(path, "scenario file")
    return parse_scenario(data, source=str(path), base_dir=folder)


def default_scenario() -> Scenario:
    """The embedded X-38 EMA scenario of §7.2.3.2."""
    text = resources.files("prolong").joinpath("scenarios/default.toml").read_text("utf-8")
    return parse_scenario(tomllib.loads(text), source="<default: X-38 EMA, §7.2.3.2>")
