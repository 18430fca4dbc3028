"""A memory budget: a run that would not fit is refused before it allocates anything.

The budget is half the memory the system reports available (``MemAvailable`` on Linux,
else the physical memory), or ``PROLONG_MEMORY_BUDGET_GB`` when set.
"""

from __future__ import annotations

import os

from prolong.errors import ConfigError

__all__ = ["budget_bytes", "check_budget"]


def _available_bytes() -> float:
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except (OSError, ValueError, IndexError):
        pass
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):
        return 8.0 * 2**30


def budget_bytes() -> float:
    """The budget [bytes]: ``PROLONG_MEMORY_BUDGET_GB`` or half the available memory."""
    given = os.environ.get("PROLONG_MEMORY_BUDGET_GB")
    if given is not None:
        try:
            gb = float(given)
        except ValueError:
            gb = -1.0
        if not gb > 0:
            raise ConfigError(
                f"PROLONG_MEMORY_BUDGET_GB = {given!r:.30}: must be a positive number of GB"
            )
        return gb * 2**30
    return 0.5 * _available_bytes()


def _gib(n: float) -> str:
    gib = n / 2**30
    return f"{gib:,.1f}" if gib < 1e6 else f"{gib:.3g}"


def check_budget(needed: float, what: str, keys: str) -> None:
    """Raise a :class:`ConfigError` when ``needed`` bytes exceed the budget; ``what`` says
    what would have been made, ``keys`` which settings size it."""
    budget = budget_bytes()
    if needed > budget:
        raise ConfigError(
            f"{what} needs about {_gib(needed)} GiB, more than the memory budget of "
            f"{budget / 2**30:,.1f} GiB: reduce {keys} (or set PROLONG_MEMORY_BUDGET_GB)"
        )
