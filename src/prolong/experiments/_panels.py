"""Panel layouts shared by several figures (descriptions only: plotting draws them)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from prolong.plotting.figures import Band, Panel, Series


def setpoint_panels(
    c: Mapping[str, np.ndarray],
    currents: Sequence[Series],
    current_title: str,
    bands: Sequence[Band] = (),
) -> list[Panel]:
    """(a) reference and set-point, (b) adjustment Δu, (c) motor current (Fig. 7.10, 7.12)."""
    t = c["t_s"]
    return [
        Panel(
            [
                Series(t, c["reference_deg"], "reference", "--", "0.5"),
                Series(t, c["u_deg"], "set-point u", color="C1"),
            ],
            "time [s]",
            "position [deg]",
            "(a) actuator position",
            legend="upper right",
        ),
        Panel(
            [Series(t, c["delta_u_deg"], "Δu", color="C3")],
            "time [s]",
            "Δu [deg]",
            "(b) applied set-point adjustment",
        ),
        Panel(
            currents,
            "time [s]",
            "motor current [A]",
            current_title,
            bands=bands,
            legend="upper right",
        ),
    ]
