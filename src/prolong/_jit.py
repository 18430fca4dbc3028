"""numba's ``njit(cache=True)``, or without the cache where none can be written.

numba keeps compiled kernels beside the sources (``__pycache__``) or in the user's cache
folder; where neither is writable (a read-only install run by a user without a home) it
refuses ``cache=True`` at import with "cannot cache function ...: no locator available".
prolong then compiles each kernel on first use instead (slower to start, same results).

numba tells a cached kernel out of date by the stamp (time and size) of the file that
defines it, not of the files it calls into: a kernel in ``simulation/_fast.py`` cached with
the ``guard_step`` of an older ``control/_kernel.py`` would go on running that one (with an
older layout of its work arrays). Every cached kernel's stamp here is therefore the digest
of all of prolong's compiled sources (:data:`SOURCES`): a change to any of them recompiles
them all.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba

__all__ = ["SOURCES", "njit", "vectorize"]

# the modules whose functions are compiled (each calls into the others), and the module
# whose constants they take in as compile-time values (HUGE)
SOURCES = (
    "control/_gi.py", "control/_rules.py", "control/_kernel.py", "simulation/_fast.py",
    "_validation.py",
)  # fmt: skip


def _digest() -> str:
    h = hashlib.sha256()
    root = Path(__file__).parent
    for name in SOURCES:
        try:
            h.update((root / name).read_bytes())
        except OSError:  # not installed as files: numba cannot cache it either
            h.update(name.encode())
    return h.hexdigest()


_DIGEST = _digest()


def _stamp_all(dispatcher: Any) -> Any:
    """Give a cached kernel the stamp of all compiled sources (see the module)."""
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    if cache_file is not None and hasattr(cache_file, "_source_stamp"):
        cache_file._source_stamp = (cache_file._source_stamp, _DIGEST)
    return dispatcher


def njit(**options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(cache=True, **options)``, falling back to no cache (see the module)."""

    def decorate(fn: Callable[..., Any]) -> Any:
        try:
            return _stamp_all(numba.njit(cache=True, **options)(fn))
        except RuntimeError as exc:
            if "no locator available" not in str(exc):
                raise
            return numba.njit(cache=False, **options)(fn)

    return decorate


def vectorize(signatures: list[str]) -> Callable[[Callable[..., Any]], Any]:
    """``numba.vectorize(signatures, cache=True)``, falling back to no cache likewise."""

    def decorate(fn: Callable[..., Any]) -> Any:
        try:
            return _stamp_all(numba.vectorize(signatures, cache=True)(fn))
        except RuntimeError as exc:
            if "no locator available" not in str(exc):
                raise
            return numba.vectorize(signatures)(fn)

    return decorate
