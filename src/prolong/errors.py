"""Exceptions raised by prolong.

Every error prolong raises on purpose derives from :class:`ProlongError`, so a
caller (and the CLI) can tell a diagnosed problem from a bug. The subclasses
also derive from the built-in exception a Python user would expect
(``ValueError`` for bad input, ``RuntimeError`` for numerical failure).
"""

from __future__ import annotations

TYPE_CHECKING = False  # typing is not imported at run time (see prolong.__main__)
if TYPE_CHECKING:
    from typing import Any

__all__ = [
    "ConfigError",
    "Interrupted",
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


class Interrupted(KeyboardInterrupt):
    """A long study stopped by the user (Ctrl-C); ``partial`` holds what finished.

    Still a ``KeyboardInterrupt`` (it is not an error of the input), so code that does not
    know it stops as it would on Ctrl-C."""

    def __init__(self, partial: Any, what: str = "") -> None:
        super().__init__(what or "interrupted")
        self.partial = partial
