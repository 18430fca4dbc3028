"""The scenario schema: keys, their types, defaults and checks, and the typed reader.

A key is a :class:`Key` (a scalar of one type with an optional check), a :class:`Table`
(a sub-table ``[section.name]`` whose keys are signal names of the plant, each mapped to a
number or a pair), or a :class:`Matrix`/:class:`Names` (the arrays of a state-space plant).
Every error names the key and, shortened, its value.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from prolong._io import read_bytes
from prolong._validation import HUGE, finite_real
from prolong.errors import ConfigError

__all__ = [
    "Check",
    "Key",
    "Names",
    "Table",
    "at_most",
    "between",
    "non_negative",
    "one_of",
    "open_unit_half",
    "positive",
    "shown",
    "typed",
    "unit_interval",
    "unknown_key",
    "where",
]

Check = Callable[[Any], str | None]  # returns an error text, or None when fine


def positive(v: Any) -> str | None:
    """``v > 0``."""
    return None if v > 0 else "must be > 0"


def non_negative(v: Any) -> str | None:
    """``v >= 0``."""
    return None if v >= 0 else "must be >= 0"


def one_of(*options: str) -> Check:
    """``v`` is one of ``options``."""

    def check(v: Any) -> str | None:
        return None if v in options else "must be one of " + ", ".join(repr(o) for o in options)

    return check


def open_unit_half(v: Any) -> str | None:
    """``0 < v < 0.5`` (a type-II error β)."""
    return None if 0 < v < 0.5 else "must lie in (0, 0.5)"


def unit_interval(v: Any) -> str | None:
    """``0 <= v < 1`` (a relative error bound)."""
    return None if 0 <= v < 1 else "must lie in [0, 1)"


def at_most(limit: float) -> Check:
    """``0 < v <= limit``."""

    def check(v: Any) -> str | None:
        return None if 0 < v <= limit else f"must lie in (0, {limit:g}]"

    return check


def between(low: float, high: float) -> Check:
    """``low <= v <= high``."""

    def check(v: Any) -> str | None:
        return None if low <= v <= high else f"must lie in [{low:g}, {high:g}]"

    return check


def shown(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to ``limit`` characters."""
    try:
        text = repr(value)
    except RecursionError:  # a value nested thousands deep
        return "<nested too deeply to show>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def where(section: str, key: str, value: Any = None, *, with_value: bool = True) -> str:
    """``scenario key [section] key = value`` for messages."""
    section, key = _name(section), _name(key)
    if not with_value:
        return f"scenario key [{section}] {key}"
    return f"scenario key [{section}] {key} = {shown(value)}"


def _name(text: str, limit: int = 60) -> str:
    """A key or section name cut to ``limit`` characters (a file may hold any key)."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def unknown_key(
    section: str, key: str, value: Any, known: Sequence[str], context: str = ""
) -> ConfigError:
    """The error for a key the schema does not have, listing the ones it does."""
    return ConfigError(
        f"scenario has an unknown key [{_name(section)}] {_name(key)} = {shown(value)}{context}; "
        "known keys "
        f"of [{section}]: {', '.join(known) or 'none'}"
    )


@dataclass(frozen=True)
class Key:
    """One scalar key: its type, default (``None``: required or context-dependent), check."""

    kind: type
    default: Any = None
    check: Check | None = None
    doc: str = ""


@dataclass(frozen=True)
class Table:
    """A sub-table ``[section.key]`` whose keys are signal names of the plant.

    ``names`` says which: ``"states"`` or ``"disturbances"``; ``pair`` makes each value a
    ``[lo, hi]`` pair instead of a number; ``check`` applies to each number.
    """

    names: str
    check: Check | None = None
    pair: bool = False
    doc: str = ""


@dataclass(frozen=True)
class Names:
    """A list of distinct signal names (``[plant] states``)."""

    doc: str = ""


Spec = Key | Table | Names  # one key of a section, described


# the magnitudes a scenario number may have: beyond them squares, reciprocals and products
# of the run (weights 1/x², mean squares, time grids) overflow or vanish, and no physical
# quantity in any unit needs them (HUGE is the kernel's "absurd input" too)
TINY = 1.0 / HUGE


def _number(section: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where(section, key, value)}: expected a number")
    try:
        out = float(value)
    except OverflowError:  # an integer beyond any float
        out = math.inf
    if not math.isfinite(out):
        raise ConfigError(f"{where(section, key, value)}: must be finite")
    if out != 0.0 and not TINY <= abs(out) < HUGE:
        raise ConfigError(
            f"{where(section, key, value)}: its magnitude must lie in [{TINY:g}, {HUGE:g}) "
            "(or be 0)"
        )
    return out


def typed(section: str, key: str, spec: Key, value: Any) -> Any:
    """``value`` checked against ``spec``; a :class:`ConfigError` naming the key otherwise."""
    if spec.kind is float:
        value = _number(section, key, value)
    elif spec.kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where(section, key, value)}: expected an integer")
    elif spec.kind is list:
        if not isinstance(value, list):
            raise ConfigError(f"{where(section, key, value)}: expected a list")
    elif not isinstance(value, spec.kind):
        raise ConfigError(f"{where(section, key, value)}: expected a {spec.kind.__name__}")
    if spec.check is not None:
        problem = spec.check(value)
        if problem:
            raise ConfigError(f"{where(section, key, value)}: {problem}")
    return value


def typed_table(
    section: str, key: str, spec: Table, value: Any, allowed: Sequence[str]
) -> dict[str, Any]:
    """A sub-table of numbers (or pairs) keyed by the names in ``allowed``."""
    label = f"{section}.{key}"
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where(section, key, value)}: expected a table [{label}]")
    out: dict[str, Any] = {}
    for name, v in value.items():
        if name not in allowed:
            raise ConfigError(
                f"{where(label, name, v)}: {name!r} is not one of the plant's {spec.names}: "
                f"{', '.join(allowed) or 'none'}"
            )
        if spec.pair:
            if not isinstance(v, list) or len(v) != 2:
                raise ConfigError(f"{where(label, name, v)}: expected a pair [lo, hi]")
            lo, hi = (_number(label, name, x) for x in v)
            if not lo < hi:
                raise ConfigError(f"{where(label, name, v)}: needs lo < hi")
            out[name] = (lo, hi)
            continue
        num = _number(label, name, v)
        if spec.check is not None:
            problem = spec.check(num)
            if problem:
                raise ConfigError(f"{where(label, name, v)}: {problem}")
        out[name] = num
    return out


def typed_names(
    section: str, key: str, value: Any, *, allow_empty: bool = False
) -> tuple[str, ...]:
    """A list of distinct, non-empty names (at least one unless ``allow_empty``)."""
    if not isinstance(value, list) or not all(isinstance(v, str) and v.strip() for v in value):
        raise ConfigError(f"{where(section, key, value)}: expected a list of names")
    if not value and not allow_empty:
        raise ConfigError(f"{where(section, key, value)}: needs at least one name")
    if len(set(value)) != len(value):
        raise ConfigError(f"{where(section, key, value)}: names must be distinct")
    return tuple(value)


def typed_matrix(section: str, key: str, value: Any, rows: int, cols: int | None) -> np.ndarray:
    """A ``rows x cols`` matrix of finite numbers (a list of rows; a flat list of ``rows``
    numbers is one column). ``cols=None`` accepts any column count (at least one)."""
    bad = f"{where(section, key, value)}: expected a {rows} x {cols or 'k'} matrix of numbers"
    if not isinstance(value, list):
        raise ConfigError(bad)
    if value and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        value = [[v] for v in value]
    if len(value) != rows or not all(isinstance(r, list) for r in value):
        raise ConfigError(f"{bad}; got {len(value)} rows")
    widths = {len(r) for r in value}
    if len(widths) != 1 or (cols is not None and widths != {cols}) or widths == {0}:
        raise ConfigError(f"{bad}; got rows of lengths {sorted(widths)}")
    out = np.empty((rows, widths.pop()))
    for i, row in enumerate(value):
        for j, v in enumerate(row):
            if not finite_real(v):
                raise ConfigError(
                    f"{where(section, key, value)}: entry ({i}, {j}) = "
                    f"{shown(v)} is not a finite number"
                )
            if v != 0 and not TINY <= abs(v) < HUGE:
                raise ConfigError(
                    f"{where(section, key, value)}: entry ({i}, {j}) = {shown(v)}: its "
                    f"magnitude must lie in [{TINY:g}, {HUGE:g}) (or be 0)"
                )
            out[i, j] = float(v)
    return out


MAX_TOML_BYTES = 4 * 2**20  # a scenario or sweep file; a 100-state plant is ~0.3 MB


def read_toml(path: str | Path, what: str) -> tuple[dict[str, Any], Path]:
    """The tables of the TOML file at ``path`` and its resolved folder; a ConfigError
    naming ``what`` ("scenario file", "sweep file") and the path for a folder, a missing
    or unreadable file, one over :data:`MAX_TOML_BYTES`, invalid TOML, TOML nested too
    deeply to read, or text that is not UTF-8."""
    p = Path(path)
    label = f"{what} {shown(str(p), 200)}"
    data = read_bytes(p, what, MAX_TOML_BYTES)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{label} is not UTF-8 text (byte {exc.start})") from None
    try:
        return tomllib.loads(text), p.resolve().parent
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{label} is not valid TOML: {shown(str(exc), 200)}") from None
    except RecursionError:
        raise ConfigError(f"{label} nests arrays or tables too deeply to read") from None
