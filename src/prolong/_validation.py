"""Small input checks shared by the parameter dataclasses and plant objects."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from prolong.errors import ConfigError, ShapeError

FloatArray = NDArray[np.floating[Any]]
T = TypeVar("T")

# The largest magnitude prolong takes as data, in any unit and on every path: a scenario
# number or CSV value at or beyond it is refused, a controller input beyond it is absurd
# (the guard's fallback). Squares, reciprocals and products of the run stay finite below it.
HUGE = 1e100


def as_matrix(name: str, value: ArrayLike, shape: tuple[int, int] | None = None) -> FloatArray:
    """Return ``value`` as a finite, C-contiguous float64 2-D array.

    Raises
    ------
    ShapeError
        If the array is not 2-D or (when ``shape`` is given) has another shape.
    ConfigError
        If it holds NaN or infinite entries.
    """
    arr = np.array(value, dtype=np.float64, order="C", copy=True)
    if arr.ndim != 2:
        raise ShapeError(f"{name} must be a 2-D array; got {arr.ndim}-D with shape {arr.shape}")
    if shape is not None and arr.shape != shape:
        raise ShapeError(f"{name} has shape {arr.shape}; expected {shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} contains NaN or infinite entries")
    arr.setflags(write=False)
    return arr


def finite_real(value: object) -> bool:
    """``value`` is a real number (not a bool) that is finite as a float: an integer too
    large for a float is not (``math.isfinite`` would raise on it)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``float(value)`` after checking it is finite and positive."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number; got {value!r:.60}") from None
    except OverflowError:  # an integer beyond any float
        raise ConfigError(f"{name} must be finite; got an integer beyond any float") from None
    if not math.isfinite(v):
        raise ConfigError(f"{name} must be finite; got {value!r}")
    if v < 0 or (v == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ConfigError(f"{name} must be {bound}; got {value!r}")
    return v


def check_names(what: str, names: Sequence[str], count: int) -> tuple[str, ...]:
    """Return ``names`` as a tuple after checking there are ``count`` distinct ones."""
    out = tuple(str(n) for n in names)
    if len(out) != count:
        raise ShapeError(f"{what} has {len(out)} names; expected {count}")
    if len(set(out)) != len(out):
        raise ConfigError(f"{what} must be distinct; got {out}")
    return out


def named(what: str, table: Mapping[str, T], name: str) -> T:
    """``table[name]``, or a :class:`ConfigError` that lists the names there are."""
    try:
        return table[name]
    except KeyError:
        options = ", ".join(repr(k) for k in table)
        raise ConfigError(f"unknown {what} {name!r}; choose one of {options}") from None
