"""What every reproduction experiment returns, and the registry of experiments.

An experiment is a module with ``ID`` (the dissertation's name: "Figure 7.6"), ``TITLE``,
``SECTION``, ``run(config, rng) -> ExperimentResult`` and ``render(result, outdir)``.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from prolong._io import atomic_write

__all__ = ["Comparison", "ExperimentResult", "write_csv"]


@dataclass(frozen=True)
class Comparison:
    """One number of ours beside the dissertation's printed one.

    ``printed`` is None where the dissertation gives no number (then the row documents a
    setting or a value of ours only).
    """

    quantity: str
    printed: float | None
    ours: float
    unit: str = ""
    source: str = ""
    note: str = ""

    @property
    def relative_difference(self) -> float:
        """``(ours - printed) / |printed|``; nan without a printed value (or printed 0)."""
        if self.printed is None or self.printed == 0:
            return math.nan
        return (self.ours - self.printed) / abs(self.printed)


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """Data behind a figure or table, the comparisons, and an explanation of differences.

    ``tables`` maps a CSV name to columns (name -> 1-D array of equal length).
    """

    id: str
    title: str
    section: str
    comparisons: Sequence[Comparison]
    tables: Mapping[str, Mapping[str, np.ndarray]] = field(default_factory=dict)
    notes: str = ""
    quick: bool = False


def write_csv(path: Path, columns: Mapping[str, np.ndarray]) -> Path:
    """Write equal-length columns as a CSV with a header line (atomically)."""
    names = list(columns)
    arrays = [np.asarray(columns[n]).reshape(-1) for n in names]
    rows = max((a.size for a in arrays), default=0)

    def write(p: Path) -> None:
        with p.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            for i in range(rows):
                w.writerow(
                    [
                        f"{a[i]:.10g}"
                        if i < a.size and np.issubdtype(a.dtype, np.number)
                        else (str(a[i]) if i < a.size else "")
                        for a in arrays
                    ]
                )

    return atomic_write(path, write)
