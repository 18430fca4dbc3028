"""numba's ``njit(cache=True)``, or without the cache where none can be written.

numba keeps compiled kernels beside the sources (``__pycache__``) or in the user's cache
folder; where neither is writable (a read-only install run by a user without a home) it
refuses ``cache=True`` at import with "cannot cache function ...: no locator available".
prolong then compiles each kernel on first use instead (slower to start, same results).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba

__all__ = ["njit", "vectorize"]


def njit(**options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(cache=True, **options)``, falling back to no cache (see the module)."""

    def decorate(fn: Callable[..., Any]) -> Any:
        try:
            return numba.njit(cache=True, **options)(fn)
        except RuntimeError as exc:
            if "no locator available" not in str(exc):
                raise
            return numba.njit(cache=False, **options)(fn)

    return decorate


def vectorize(signatures: list[str]) -> Callable[[Callable[..., Any]], Any]:
    """``numba.vectorize(signatures, cache=True)``, falling back to no cache likewise."""

    def decorate(fn: Callable[..., Any]) -> Any:
        try:
            return numba.vectorize(signatures, cache=True)(fn)
        except RuntimeError as exc:
            if "no locator available" not in str(exc):
                raise
            return numba.vectorize(signatures)(fn)

    return decorate
