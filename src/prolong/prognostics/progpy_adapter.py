"""A NASA ProgPy ``PrognosticsModel`` as a prolong fault mode (optional extra ``progpy``).

ProgPy models degradation as a state-space model with inputs and events, whose event
state runs from 1 (healthy) to 0 (the event has happened). :class:`ProgPyFault` feeds one
of its inputs with a plant state (the fault's driver) and reads the damage as
``L = 1 - event_state``. Lives of thousands of hours under a duty of seconds cannot be
stepped sample by sample, so the adapter uses *cycle jumping*, the standard method of
fatigue analysis: it simulates two periods of the repeated window with the model's own
``next_state``, measures the change of every state over each (the fast states become
periodic, the slow ones drift steadily), and, once the change per period is steady, jumps
as many periods ahead as keep the damage step below ``max_step`` and the extrapolation
error of every state small. Rates that change with the damage are followed because every
jump re-measures the period at the state reached.

ProgPy is imported only by the code that builds a model; this module needs nothing from
it but the model object.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.errors import ConfigError
from prolong.prognostics.faults import LifeCurve, _window
from prolong.prognostics.hazard import HazardZone
from prolong.prognostics.winding import HOUR

__all__ = ["ProgPyFault"]


def _aitken(d1: FloatArray, d2: FloatArray, v2: FloatArray) -> FloatArray | None:
    """States that converge geometrically (``Δ₂ = q Δ₁``, ``0 < q < 0.99``) moved to their
    limit ``v₂ + Δ₂ q / (1 - q)`` (Aitken's Δ², exact for a linear settling state); None
    when no state is settling that way."""
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(d1 != 0, d2 / d1, 0.0)
    settling = (q > 0) & (q < 0.99) & (np.abs(d2 - d1) > 0.01 * np.abs(d2))
    if not np.any(settling):
        return None
    out = v2.copy()
    out[settling] += d2[settling] * q[settling] / (1.0 - q[settling])
    return out


class ProgPyFault:
    """A ProgPy model driven by one plant state, as a prolong fault mode (``FaultModel``).

    Parameters
    ----------
    model : progpy.PrognosticsModel
        The degradation model (continuous or discrete).
    driver : str
        The plant state fed to the model's input ``input``.
    input : str
        Name of the ProgPy input that receives the driver.
    event : str, optional
        The ProgPy event whose event state is ``1 - L`` (default: the model's first event).
    zone : HazardZone
        Hazard zone of ``L`` (default ``[1, 1]``: the event).
    name : str, optional
    other_inputs : mapping of str to float
        Constant values of the model's other inputs (every one must be given).
    samples_per_window : int
        The window (one or more periods of the duty) is resampled to at most this many model steps.
    warmup_periods : int
        Periods simulated before the first measurement (the fast states settle).
    max_step : float
        Largest damage increase of one jump.
    max_jumps : int
        Jumps after which the curve is extended with its last slope.
    rtol, atol : float
        How steady each state's change per period must be before a jump (see ``_jump``).
    """

    def __init__(
        self,
        model: Any,
        *,
        driver: str,
        input: str,
        event: str | None = None,
        zone: HazardZone = HazardZone(1.0, 1.0),  # noqa: B008 - frozen value
        name: str | None = None,
        other_inputs: Mapping[str, float] | None = None,
        samples_per_window: int = 200,
        warmup_periods: int = 3,
        max_step: float = 0.02,
        max_jumps: int = 2000,
        rtol: float = 1e-4,
        atol: float = 1e-12,
    ) -> None:
        for attr in ("inputs", "states", "events", "initialize", "next_state", "event_state"):
            if not hasattr(model, attr):
                raise ConfigError(f"the ProgPy model has no {attr!r}: is it a PrognosticsModel?")
        if input not in model.inputs:
            raise ConfigError(
                f"the ProgPy model has no input {input!r}; its inputs: {', '.join(model.inputs)}"
            )
        events = list(model.events)
        if not events:
            raise ConfigError("the ProgPy model has no event to read the damage from")
        if event is not None and event not in events:
            raise ConfigError(
                f"the ProgPy model has no event {event!r}; its events: {', '.join(events)}"
            )
        others = dict(other_inputs or {})
        for key in others:
            if key not in model.inputs:
                raise ConfigError(f"other_inputs names {key!r}, which is not an input of the model")
        unset = [k for k in model.inputs if k != input and k not in others]
        if unset:  # fed 0 silently, a pump without its flow never wears (issue 26)
            raise ConfigError(
                f"the ProgPy model's input(s) {', '.join(map(repr, unset))} get no value: give "
                f"each in other_inputs (a constant); the driver feeds {input!r} only"
            )
        if not 0.0 < zone.upper <= 1.0:
            raise ConfigError(
                f"a ProgPy event state lies in [0, 1], so the hazard zone must too; got "
                f"[{zone.lower}, {zone.upper}]"
            )
        if int(samples_per_window) != samples_per_window or samples_per_window < 4:
            raise ConfigError(
                f"samples_per_window must be an integer >= 4; got {samples_per_window}"
            )
        check_positive("max_step", max_step)
        self.model = model
        self.driver = driver
        self.input = input
        self.event = event or events[0]
        self.zone = zone
        self.name = name or type(model).__name__
        self.other_inputs = others
        self.samples_per_window = int(samples_per_window)
        self.warmup_periods = int(warmup_periods)
        self.max_step = float(max_step)
        self.max_jumps = int(max_jumps)
        self.rtol = check_positive("rtol", rtol)
        self.atol = check_positive("atol", atol)

    # ------------------------------------------------------------------ helpers
    def _inputs(self, value: float) -> Any:
        u = {k: float(self.other_inputs.get(k, 0.0)) for k in self.model.inputs}
        u[self.input] = float(value)
        return self.model.InputContainer(u)

    def _vector(self, x: Any) -> FloatArray:
        return np.array([float(x[k]) for k in self.model.states])

    def _state(self, v: FloatArray) -> Any:
        return self.model.StateContainer(
            {k: float(a) for k, a in zip(self.model.states, v, strict=True)}
        )

    def _damage(self, x: Any) -> float:
        return 1.0 - float(self.model.event_state(x)[self.event])

    def _period(self, x: Any, inputs: list[Any], h: float) -> Any:
        for u in inputs:
            x = self.model.next_state(x, u, h)
        return x

    # ---------------------------------------------------------------------- life
    def _jump(self, v0: FloatArray, d1: FloatArray, d2: FloatArray, dL: float, goal: float) -> int:
        """Periods to jump. The damage step stays within ``goal``; a state whose change per
        period is steady (two consecutive periods agree to 1 %) is extrapolated linearly
        without limit, one still settling may move by at most ``rtol |x| + atol``."""
        n = goal / dL
        unsteady = np.abs(d2 - d1) > 0.01 * np.abs(d2)
        room = self.rtol * np.abs(v0) + self.atol
        with np.errstate(divide="ignore"):
            limit = np.where(unsteady & (d2 != 0), room / np.abs(d2), np.inf)
        return max(1, int(min(n, float(limit.min()))))

    def life(self, driver: FloatArray, dt: float, L0: float) -> LifeCurve:
        """Life consumed from ``L0`` under the repeated window, by cycle jumping."""
        d = _window(driver)
        period = d.size * check_positive("dt", dt)
        m = min(d.size, self.samples_per_window)
        t = np.arange(m) * (period / m)
        samples = np.interp(t, np.arange(d.size) * dt, d, period=period)
        inputs = [self._inputs(v) for v in samples]
        h = period / m
        x = self.model.initialize(inputs[0])
        for _ in range(self.warmup_periods):
            x = self._period(x, inputs, h)
        top = self.zone.upper  # the event state lies in [0, 1]: L cannot pass 1
        elapsed = 0.0
        times: list[float] = []
        levels: list[float] = []
        for _ in range(self.max_jumps):
            L = self._damage(x)
            if L >= L0 and not times:
                times, levels, elapsed = [0.0], [L], 0.0
            if L >= top:
                break
            x1 = self._period(x, inputs, h)
            x2 = self._period(x1, inputs, h)
            v0, v1, v2 = self._vector(x), self._vector(x1), self._vector(x2)
            dL = (self._damage(x2) - L) / 2.0
            if not (math.isfinite(dL) and dL > 0):
                break  # no further damage under this duty
            settled = _aitken(v1 - v0, v2 - v1, v2)
            elapsed += 2 * period
            if settled is not None:  # a state still settling geometrically: to its orbit
                x = self._state(settled)
            else:
                goal = min(self.max_step, (top if times else L0) - L)
                n = self._jump(v0, v1 - v0, v2 - v1, dL, goal)
                x = self._state(v2 + (n - 2) * (v2 - v1)) if n > 2 else x2
                elapsed += max(n - 2, 0) * period
            if times:
                times.append(elapsed / HOUR)
                levels.append(self._damage(x))
        if len(times) < 2:
            return LifeCurve.constant(max(L0, levels[0] if levels else L0), 0.0)
        L_arr = np.maximum.accumulate(np.asarray(levels))
        return LifeCurve(L0=float(L_arr[0]), t_h=np.asarray(times), L=L_arr)
