"""What each signal of a plant *is*: the roles that keep the core free of any one plant.

A :class:`System` is a :class:`~prolong.systems.linear.LinearPlant` with its roles
(:class:`PlantRoles`): which state follows the set-point, the units and long names of the
signals, the range outside which a measurement is a sensor fault, and how values are
shown to a person. The runner, the supervisor, the guard, the batch and the plots read
these instead of state indices, so a second plant needs no change to them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prolong._validation import FloatArray
from prolong.errors import ConfigError, ShapeError
from prolong.systems.linear import LinearPlant

__all__ = ["DisplayUnit", "PlantRoles", "System", "as_plant"]


@dataclass(frozen=True)
class DisplayUnit:
    """How a unit is shown: ``shown = factor * value`` in ``unit`` (e.g. rad as deg).

    Attributes
    ----------
    unit : str
        The unit the value is shown in (e.g. ``"deg"``).
    factor : float
        Multiplier from the signal's own unit to ``unit`` (1 when shown as is).

    Examples
    --------
    >>> import math
    >>> deg = DisplayUnit("deg", 180.0 / math.pi)
    >>> round(deg.factor * math.pi, 6)
    180.0
    """

    unit: str
    factor: float = 1.0


@dataclass(frozen=True, kw_only=True)
class PlantRoles:
    """The roles of a plant's signals.

    Attributes
    ----------
    tracked : str
        The state that follows the set-point (the EMA's load position ``theta_l``).
    units : mapping of str to str
        Unit of each named signal (states, reference, disturbances); missing ones are "".
    long_names : mapping of str to str
        A description of each signal for tables, plots and data files.
    plausible_range : mapping of str to (float, float)
        Per state, the range outside which a measurement is a sensor fault, not a state of
        the plant (the guard treats it as missing). States not named are not checked.
    display : mapping of str to DisplayUnit
        Unit conversions for people (the EMA: radians shown in degrees).

    Examples
    --------
    >>> roles = PlantRoles(tracked="x0", units={"x0": "m"})
    >>> roles.tracked, roles.units["x0"], dict(roles.plausible_range)
    ('x0', 'm', {})
    """

    tracked: str
    units: Mapping[str, str] = field(default_factory=dict)
    long_names: Mapping[str, str] = field(default_factory=dict)
    plausible_range: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    display: Mapping[str, DisplayUnit] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True, eq=False)
class System:
    """A plant and the roles of its signals, checked against each other.

    Parameters
    ----------
    name : str
        Short name (``x38_ema``, ``dc_motor``, ...).
    plant : LinearPlant or control.StateSpace
        A python-control ``StateSpace`` is converted by :func:`as_plant`.
    roles : PlantRoles
        The roles of the plant's signals (tracked state, units, plausible ranges, ...).
    description : str
        One line on the plant for tables and reports ("" by default).

    Raises
    ------
    ConfigError
        If a role names a signal the plant does not have, or a plausible range is empty.

    Examples
    --------
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> lag = System(name="lag", plant=plant, roles=PlantRoles(tracked="x0", units={"x0": "m"}))
    >>> lag.tracked_index, lag.unit("x0"), lag.signal_names
    (0, 'm', ('x0', 'r0'))
    """

    name: str
    plant: LinearPlant
    roles: PlantRoles
    description: str = ""

    def __post_init__(self) -> None:
        plant = as_plant(self.plant)
        object.__setattr__(self, "plant", plant)
        r = self.roles
        states = plant.state_names
        if r.tracked not in states:
            raise ConfigError(
                f"tracked state {r.tracked!r} is not a state of the plant; states: "
                f"{', '.join(states)}"
            )
        signals = set(self.signal_names)
        for what, table in (("units", r.units), ("long_names", r.long_names)):
            for key in table:
                if key not in signals:
                    raise ConfigError(
                        f"{what} names {key!r}, which is not a signal of the plant; signals: "
                        f"{', '.join(self.signal_names)}"
                    )
        for key, (lo, hi) in r.plausible_range.items():
            if key not in states:
                raise ConfigError(f"plausible_range names {key!r}, which is not a state")
            if not (lo < hi) or math.isnan(lo) or math.isnan(hi):
                raise ConfigError(f"plausible_range of {key!r} needs lo < hi; got [{lo}, {hi}]")

    @property
    def signal_names(self) -> tuple[str, ...]:
        """States, references and disturbances, in that order."""
        p = self.plant
        return p.state_names + p.reference_names + p.disturbance_names

    def index(self, state: str) -> int:
        """Column of state ``state`` in ``x``."""
        try:
            return self.plant.state_names.index(state)
        except ValueError:
            raise ConfigError(
                f"{state!r} is not a state of {self.name}; states: "
                f"{', '.join(self.plant.state_names)}"
            ) from None

    @property
    def tracked_index(self) -> int:
        """Column of the tracked state."""
        return self.index(self.roles.tracked)

    def unit(self, signal: str) -> str:
        """Unit of ``signal`` ("" when none is given)."""
        return self.roles.units.get(signal, "")

    @property
    def setpoint_unit(self) -> str:
        """Unit of the set-point (the reference input, else the tracked state's)."""
        return self.unit(self.plant.reference_names[0]) or self.unit(self.roles.tracked)

    def measurement_limits(self) -> tuple[FloatArray, FloatArray] | None:
        """Plausible range of every state as two arrays (``±inf`` where unchecked)."""
        if not self.roles.plausible_range:
            return None
        n = self.plant.n_x
        lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        for key, (a, b) in self.roles.plausible_range.items():
            j = self.index(key)
            lo[j], hi[j] = a, b
        return lo, hi

    def shown(self, unit: str) -> DisplayUnit:
        """How values in ``unit`` are shown to people."""
        return self.roles.display.get(unit, DisplayUnit(unit, 1.0))


def as_plant(plant: Any) -> LinearPlant:
    """A :class:`LinearPlant` from a ``LinearPlant``, a :class:`System` (its plant) or a
    continuous-time python-control ``StateSpace`` (its first input is the set-point, the
    others are disturbances).

    Parameters
    ----------
    plant : LinearPlant, System or control.StateSpace
        The plant to convert; a ``LinearPlant`` is returned as is.

    Returns
    -------
    LinearPlant
        The continuous-time plant of Eq. (5.2).

    Raises
    ------
    ConfigError
        If ``plant`` is neither, or is a discrete-time system.
    ShapeError
        If a ``StateSpace`` has no input.

    Examples
    --------
    >>> import control
    >>> plant = as_plant(control.ss([[-2.0]], [[1.0, 0.5]], [[1.0]], [[0.0, 0.0]]))
    >>> plant.n_x, plant.n_r, plant.n_v
    (1, 1, 1)
    """
    if isinstance(plant, LinearPlant):
        return plant
    if isinstance(plant, System):
        return plant.plant
    module = type(plant).__module__ or ""
    if module.startswith("control") and type(plant).__name__ == "StateSpace":
        if plant.dt not in (0, None):
            raise ConfigError(
                f"the StateSpace is discrete-time (dt = {plant.dt}); prolong needs the "
                "continuous-time plant (Eq. 5.2) and discretizes it itself"
            )
        if plant.ninputs < 1:
            raise ShapeError("the StateSpace has no input; its first input must be the set-point")
        return LinearPlant.from_statespace(
            plant, reference_inputs=[0], disturbance_inputs=list(range(1, plant.ninputs))
        )
    raise ConfigError(
        f"expected a LinearPlant or a python-control StateSpace; got {type(plant).__name__}"
    )
