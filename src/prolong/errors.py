"""Exceptions raised by prolong.

Every error prolong raises on purpose derives from :class:`ProlongError`, so a
caller (and the CLI) can tell a diagnosed problem from a bug. The subclasses
also derive from the built-in exception a Python user would expect
(``ValueError`` for bad input, ``RuntimeError`` for numerical failure).
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "NumericalError",
    "ProlongError",
    "ShapeError",
]


class ProlongError(Exception):
    """Base class of every error prolong raises deliberately."""


class ShapeError(ProlongError, ValueError):
    """An array has the wrong shape; the message names the array and both shapes."""


class ConfigError(ProlongError, ValueError):
    """A parameter, scenario key or command-line value is invalid; the message names it."""


class NumericalError(ProlongError, RuntimeError):
    """A numerical procedure failed (singular matrix, non-finite result, ...)."""
