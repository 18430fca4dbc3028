"""The reproduction experiments, in the dissertation's order, and running them."""

from __future__ import annotations

import importlib
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from prolong.errors import ConfigError, Interrupted
from prolong.experiments.base import ExperimentResult, write_csv

__all__ = ["EXPERIMENTS", "Outcome", "experiment", "run_experiments"]

_MODULES = (
    "fig_6_3",
    "aliasing",
    "table_7_1",
    "steady_state",
    "fig_7_3",
    "fig_7_4",
    "fig_7_5",
    "fig_7_6",
    "table_7_2",
    "fig_7_7",
    "fig_7_8",
    "fig_7_9",
    "fig_7_10",
    "fig_7_11",
    "fig_7_12",
    "fig_7_13",
    "fig_7_14",
    "fig_7_15",
    "table_7_3",
    "fig_7_16",
)


def _load(name: str) -> ModuleType:
    return importlib.import_module(f"prolong.experiments.{name}")


EXPERIMENTS: dict[str, str] = {_load(m).ID: m for m in _MODULES}


def _canon(text: str) -> str:
    return re.sub(r"[^a-z0-9]", "", text.lower()).replace("figure", "fig")


def experiment(item: str) -> ModuleType:
    """The module of ``item``: "Figure 7.6", "figure_7_6", "fig_7_6", "Table 7.3", ...

    A bare number ("7.6") works when only one item carries it.
    """
    key = _canon(item)
    for ident, mod in EXPERIMENTS.items():
        if key in (_canon(ident), _canon(mod)):
            return _load(mod)
    bare = [mod for ident, mod in EXPERIMENTS.items() if re.sub(r"[^0-9]", "", ident) == key]
    if len(bare) == 1:
        return _load(bare[0])
    known = ", ".join(EXPERIMENTS)
    raise ConfigError(f"unknown reproduction item {item!r}; known: {known}")


@dataclass(frozen=True)
class Outcome:
    """One experiment's result, the files written for it, and how long it took."""

    result: ExperimentResult
    files: tuple[Path, ...]
    seconds: float


def run_experiments(
    items: Sequence[str] | None,
    outdir: Path,
    *,
    quick: bool = False,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> list[Outcome]:
    """Run and render the items (all when None), writing figures and CSVs to ``outdir``.

    Each experiment gets its own generator spawned from one seed (STYLE rule 5). Ctrl-C
    raises :class:`~prolong.errors.Interrupted` holding the outcomes that finished.
    """
    mods = [experiment(i) for i in items] if items else [_load(m) for m in _MODULES]
    seeds = np.random.SeedSequence(seed).spawn(len(mods))
    out: list[Outcome] = []
    outdir.mkdir(parents=True, exist_ok=True)
    try:
        for mod, ss in zip(mods, seeds, strict=True):
            if progress:
                progress(mod.ID)
            t0 = time.perf_counter()
            res = mod.run(mod.QUICK if quick else mod.FULL, np.random.default_rng(ss))
            files = list(mod.render(res, outdir))
            slug = mod.ID.lower().replace(" ", "_").replace(".", "_")
            for name, cols in res.tables.items():
                files.append(write_csv(outdir / f"{slug}__{name}.csv", cols))
            out.append(Outcome(res, tuple(files), time.perf_counter() - t0))
    except KeyboardInterrupt:
        raise Interrupted(out, f"{len(out)} of {len(mods)} items finished") from None
    return out
