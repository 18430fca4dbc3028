"""The X-38 EMA in a scenario file: its own keys and defaults, as plain data.

The application's registry (:mod:`prolong.app.systems`) reads these to make
``[plant] model = "x38_ema"``: the keys of the EMA's own vocabulary (units in their names:
degrees, in*lbf, amperes) and the generic keys they are read into, the defaults of the
generic keys in the plant's units (radians, in*lbf, amperes), the keys it adds to
``[prognostics]`` for its built-in winding fault (Appendix E), and how that fault and its
error bound (7.12) are made. Nothing here imports the application: a plant is data the
application reads, not the other way round.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong.prognostics.faults import FaultModel

__all__ = [
    "ALIASES",
    "CSV_SCALE",
    "DEFAULTS",
    "DESCRIPTION",
    "PROGNOSTICS_KEYS",
    "KeyAlias",
    "builtin_faults",
    "current_sigma",
]

DEG = math.pi / 180.0
DESCRIPTION = "X-38 rudder EMA (Appendix D) with winding insulation (Appendix E)"
CSV_SCALE = DEG  # a CSV reference of the EMA is in degrees


@dataclass(frozen=True)
class KeyAlias:
    """A key of the EMA's vocabulary read into a generic one: ``target = scale * value``.

    Attributes
    ----------
    section, key : str
        Where the file gives it (``[reference] amplitude_deg``).
    target : tuple of str
        The generic key: ``(section, key)`` or ``(section, table, entry)``.
    kind : str
        ``"number"``, ``"non_negative"``, ``"positive"`` or ``"bool"``.
    doc : str
        Its unit or meaning.
    scale : float
        Into the plant's unit (degrees to radians: π/180).

    Examples
    --------
    >>> ALIASES[0].key, ALIASES[0].target
    ('amplitude_deg', ('reference', 'amplitude'))
    """

    section: str
    key: str
    target: tuple[str, ...]
    kind: str
    doc: str = ""
    scale: float = 1.0


ALIASES: tuple[KeyAlias, ...] = (
    KeyAlias(
        "reference", "amplitude_deg", ("reference", "amplitude"), "non_negative", "[deg]", DEG
    ),
    KeyAlias("reference", "offset_deg", ("reference", "offset"), "number", "[deg]", DEG),
    KeyAlias("reference", "slope_deg_s", ("reference", "slope"), "number", "[deg/s]", DEG),
    KeyAlias("load", "torque_inlbf", ("load", "T_load"), "number", "load torque [in*lbf]"),
    KeyAlias("constraints", "u_max_deg", ("constraints", "setpoint_max"), "positive", "[deg]", DEG),
    KeyAlias("constraints", "du_max_deg", ("constraints", "du_max"), "positive", "[deg]", DEG),
    KeyAlias("constraints", "rate_max_deg", ("constraints", "rate_max"), "positive", "[deg]", DEG),
    KeyAlias("constraints", "i_max_A", ("constraints", "state_max", "i_m"), "positive", "[A]"),
    KeyAlias("constraints", "enforce_current", ("constraints", "enforce_state_limits"), "bool"),
    KeyAlias("mpc", "q_norm_current_A", ("mpc", "normalize", "i_m"), "positive", "[A]"),
    KeyAlias("prognostics", "current_sigma", ("prognostics", "driver_sigma"), "non_negative"),
    KeyAlias(
        "sensors",
        "current_noise",
        ("sensors", "driver_noise"),
        "non_negative",
        "σ of the motor-current sensor the PHM reads [A]",
    ),
)

#: defaults of generic keys in the plant's units (§7.2.3.2, Table 7.1)
DEFAULTS: dict[tuple[str, str], Any] = {
    ("reference", "amplitude"): 60.0 * DEG,
    ("reference", "slope"): 20.0 * DEG,
    ("constraints", "setpoint_max"): 60.0 * DEG,
    ("constraints", "du_max"): 5.0 * DEG,
    ("constraints", "rate_max"): 2.5 * DEG,
    ("constraints", "state_max"): {"i_m": 20.0},
    ("mpc", "weights"): {"i_m": 1.0},
    ("sensors", "driver_noise"): 0.05,
}

#: the keys the EMA adds to ``[prognostics]``: name -> (kind, default, doc, choices)
PROGNOSTICS_KEYS: dict[str, tuple[str, Any, str, tuple[str, ...]]] = {
    "preset": (
        "choice",
        "dissertation_table_7_3",
        "winding-insulation preset",
        ("dissertation_table_7_3", "as_printed", "as_printed_seconds"),
    ),
    "ambient_K": ("kelvin", 300.0, "ambient temperature T_a [K], in (100, 1000]", ()),
    "uncertainty": (
        "choice",
        "dissertation",
        "sigma = 0.2014 (§7.5) | table_d1",
        ("dissertation", "table_d1"),
    ),
    "seed": ("count", 0, "seed of the Table D.1 Monte Carlo", ()),
}


def builtin_faults(preset: str, ambient_K: float) -> tuple[FaultModel, ...]:
    """The EMA's winding insulation (Appendix E, ``preset``) on the motor current.

    Parameters
    ----------
    preset : str
        One of ``PROGNOSTICS_KEYS["preset"]``'s choices.
    ambient_K : float
        The ambient temperature T_a [K].

    Returns
    -------
    tuple of FaultModel
        The one fault mode.

    Examples
    --------
    >>> builtin_faults("dissertation_table_7_3", 300.0)[0].driver
    'i_m'
    """
    from prolong.prognostics.faults import arrhenius_preset

    return (arrhenius_preset(preset, driver="i_m", ambient_K=ambient_K),)


def current_sigma(uncertainty: str, seed: int) -> float:
    """The relative σ of the motor current the error bound (7.12) is made from: §7.5's
    0.2014 (``"dissertation"``), or the largest of the Table D.1 Monte Carlo
    (``"table_d1"``, 2,000 draws from ``seed``).

    Parameters
    ----------
    uncertainty : {"dissertation", "table_d1"}
    seed : int
        Seed of the Monte Carlo.

    Returns
    -------
    float
        The relative σ.

    Examples
    --------
    >>> current_sigma("dissertation", 0)
    0.2014
    """
    from prolong.prognostics.phm import DISSERTATION_CURRENT_SIGMA

    if uncertainty == "dissertation":
        return DISSERTATION_CURRENT_SIGMA
    from prolong.plants.ema_studies import current_uncertainty

    study = current_uncertainty(np.random.default_rng(seed), samples=2000)
    return float(study.sigma.max())
