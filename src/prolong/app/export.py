"""``prolong export``: a scenario's guarded set-point MPC as C (:mod:`prolong.codegen`)."""

from __future__ import annotations

from pathlib import Path

from prolong.app.builder import build
from prolong.app.scenario import Scenario
from prolong.codegen import ExportedC, export_c
from prolong.errors import ConfigError

__all__ = ["TARGETS", "export_scenario"]

TARGETS = ("c",)


def export_scenario(s: Scenario, out: str | Path, *, target: str = "c") -> ExportedC:
    """Write the guarded step of scenario ``s`` for ``target`` into the folder ``out``.

    Raises
    ------
    ConfigError
        If ``s`` is not a Scenario, the target is unknown, or the scenario has channels
        (export one channel's scenario: each channel's controller is its own).
    """
    if not isinstance(s, Scenario):
        raise ConfigError(
            f"export_scenario takes a Scenario (prolong.app.load_scenario); got {type(s).__name__}"
        )
    if target not in TARGETS:
        raise ConfigError(f"--target must be one of {', '.join(TARGETS)}; got {target!r:.40}")
    if s.hierarchy is not None:
        raise ConfigError(
            "prolong export writes one loop's controller: this scenario has [[channels]] or "
            "[[mission.phases]] (export each channel's own scenario)"
        )
    return export_c(build(s).controller, out)
