"""Prognostic presets: Table E.1's constants with a hazard zone.

The dissertation gives no hazard zone. ``as_printed`` and ``as_printed_seconds`` use a
sharp threshold at ``L = 1`` (the whole life consumed); ``dissertation_table_7_3``
uses ``[1, H_ub]`` with ``H_ub = 1.233`` fitted to §7.7.1's nominal confidence width
ε_RUL = 5393 h (:func:`prolong.prognostics.calibration.calibrate_hazard_upper`; a test
recomputes it).
"""

from __future__ import annotations

from dataclasses import dataclass

from prolong._validation import named
from prolong.prognostics.hazard import HazardZone
from prolong.prognostics.winding import PRESETS, WindingParameters

__all__ = ["PROGNOSTIC_PRESETS", "PrognosticPreset", "prognostic_preset"]

_H_UB_SECTION_7_7_1 = 1.232967


@dataclass(frozen=True)
class PrognosticPreset:
    """Winding parameters and the hazard zone that go with them.

    Attributes
    ----------
    name : str
        Name of the preset (its key in :data:`PROGNOSTIC_PRESETS`).
    params : WindingParameters
        Table E.1 constants of the preset.
    zone : HazardZone
        Hazard zone of the damage ``L`` [-].
    description : str
        Where the constants come from.

    Examples
    --------
    >>> p = PROGNOSTIC_PRESETS["as_printed"]
    >>> p.zone, p.params.tau_s
    (HazardZone(lower=1.0, upper=1.0), 7.5)
    """

    name: str
    params: WindingParameters
    zone: HazardZone
    description: str


PROGNOSTIC_PRESETS: dict[str, PrognosticPreset] = {
    "as_printed": PrognosticPreset(
        "as_printed",
        PRESETS["as_printed"],
        HazardZone(1.0, 1.0),
        "Table E.1 as printed, c0 read in hours; failure at L = 1",
    ),
    "as_printed_seconds": PrognosticPreset(
        "as_printed_seconds",
        PRESETS["as_printed_seconds"],
        HazardZone(1.0, 1.0),
        "Table E.1 with c0 read in seconds; failure at L = 1",
    ),
    "dissertation_table_7_3": PrognosticPreset(
        "dissertation_table_7_3",
        PRESETS["dissertation_table_7_3"],
        HazardZone(1.0, _H_UB_SECTION_7_7_1),
        "c0 calibrated to Table 7.3, hazard zone [1, 1.233] fitted to eps_RUL of §7.7.1",
    ),
}


def prognostic_preset(name: str) -> PrognosticPreset:
    """The named preset; see :data:`PROGNOSTIC_PRESETS`.

    Parameters
    ----------
    name : str
        ``"as_printed"``, ``"as_printed_seconds"`` or ``"dissertation_table_7_3"``.

    Returns
    -------
    PrognosticPreset
        The preset's parameters and hazard zone.

    Raises
    ------
    ConfigError
        If the name is not a preset.

    Examples
    --------
    >>> prognostic_preset("dissertation_table_7_3").zone
    HazardZone(lower=1.0, upper=1.232967)
    """
    return named("prognostic preset", PROGNOSTIC_PRESETS, name)
