"""The sensors of a mission's windows: what the loop measures and the PHM reads, and how badly.

:class:`Sensors` is the data (noise per state, lost and NaN samples, the states measured,
the PHM's driver sensor and an optional temperature sensor); :class:`LoopSensor` is the
loop's sensor in one window (the ``sensor`` hook of
:func:`~prolong.simulation.closed_loop.run_closed_loop`), counting what it lost.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.control.observer import LuenbergerObserver
from prolong.errors import ConfigError
from prolong.systems.discretize import DiscreteLinearPlant

__all__ = ["LoopSensor", "Sensors"]


@dataclass(frozen=True, kw_only=True)
class Sensors:
    """What a mission's loop and PHM measure.

    Parameters
    ----------
    state_noise : ndarray, shape (n_x,)
        σ of the loop's sensor of each state [state unit].
    measured : tuple of int
        The states the loop measures (indices; the observer (5.12) estimates the others).
    driver_noise : float
        σ of the PHM's sensor of the fault's driver [driver unit].
    temperature : bool
        Whether a sensor of the fault's temperature is fitted (Arrhenius faults).
    temperature_noise_K : float
        σ of its samples [K].
    dropout_probability, nan_probability : float
        Chance a sample of the loop's sensors is lost, or one of its readings is NaN.
    observer_speedup : float
        The observer's poles: the model's slow ones this much faster.

    Examples
    --------
    >>> s = Sensors(state_noise=np.zeros(3), measured=(0, 2))
    >>> s.partial, s.loop_faults
    (True, True)
    """

    state_noise: FloatArray
    measured: tuple[int, ...]
    driver_noise: float = 0.0
    temperature: bool = False
    temperature_noise_K: float = 0.0
    dropout_probability: float = 0.0
    nan_probability: float = 0.0
    observer_speedup: float = 3.0

    def __post_init__(self) -> None:
        noise = np.asarray(self.state_noise, dtype=float)
        if noise.ndim != 1 or not np.all(np.isfinite(noise)) or np.any(noise < 0):
            raise ConfigError("Sensors.state_noise must be one σ >= 0 per state")
        object.__setattr__(self, "state_noise", noise)
        m = tuple(int(i) for i in self.measured)
        if not m or len(set(m)) != len(m) or not all(0 <= i < noise.size for i in m):
            raise ConfigError(
                f"Sensors.measured must list distinct state indices below {noise.size}; got {m}"
            )
        object.__setattr__(self, "measured", tuple(sorted(m)))
        for name in ("driver_noise", "temperature_noise_K"):
            check_positive(f"Sensors.{name}", getattr(self, name), allow_zero=True)
        for name in ("dropout_probability", "nan_probability"):
            v = getattr(self, name)
            if not 0.0 <= v < 1.0:
                raise ConfigError(f"Sensors.{name} must lie in [0, 1); got {v!r}")
        if self.observer_speedup < 1.0:
            raise ConfigError(f"Sensors.observer_speedup must be >= 1; got {self.observer_speedup}")

    @classmethod
    def perfect(cls, n_x: int) -> Sensors:
        """Every state measured exactly."""
        return cls(state_noise=np.zeros(n_x), measured=tuple(range(n_x)))

    @property
    def partial(self) -> bool:
        """Whether some states are not measured (the observer estimates them)."""
        return len(self.measured) < self.state_noise.size

    @property
    def loop_faults(self) -> bool:
        """Whether the loop's own measurement is disturbed or partial (else it sees the
        state)."""
        return bool(np.any(self.state_noise > 0) or self.dropout_probability > 0
                    or self.nan_probability > 0 or self.partial)  # fmt: skip

    def observer(self, model: DiscreteLinearPlant) -> LuenbergerObserver:
        """The sampled observer (5.12) on the controller's discretized model ``model``
        measuring these states, its poles from
        :func:`~prolong.control.observer.default_observer_poles`."""
        from prolong.control.observer import default_observer_poles, observer_gain
        from prolong.systems.discretize import discretize

        P = model.plant
        hidden = P.hidden_states(self.measured)
        if hidden:
            seen = ", ".join(P.state_names[i] for i in self.measured)
            raise ConfigError(
                f"[sensors] measured = {seen}: the states {', '.join(hidden)} are not observable "
                "from them, so the loop's observer (5.12) cannot be placed; measure one of "
                "them or a state they drive"
            )
        S = np.eye(P.n_x)[list(self.measured)]
        names = tuple(P.state_names[i] for i in self.measured)
        Pm = dataclasses.replace(P, C=S, D_v=np.zeros((S.shape[0], P.n_v)), output_names=names)
        d = discretize(Pm, model.Ts, model.hold)
        L = observer_gain(d, default_observer_poles(d, self.observer_speedup))
        return LuenbergerObserver(d, L)


class LoopSensor:
    """The loop's sensor in a window: the measured states with noise, lost samples (None:
    the guard holds or predicts, the observer only predicts) and NaN readings (the guard's
    rules); it counts what it lost.

    Parameters
    ----------
    sensors : Sensors
    rng : numpy.random.Generator
    driver : int
        The fault driver's state index (measured).
    """

    def __init__(self, sensors: Sensors, rng: np.random.Generator, driver: int) -> None:
        self.s, self.rng, self.lost = sensors, rng, 0
        self.rows = list(sensors.measured)
        # the driver's place in a reading (the setup makes sure it is measured)
        self.driver = self.rows.index(driver) if sensors.partial else driver
        self.noise: list[FloatArray] = []  # what each sample's reading added [measured]
        self.driver_lost: set[int] = set()  # samples whose driver reading was lost

    def __call__(self, k: int, x: FloatArray) -> FloatArray | None:
        """The reading of sample ``k`` of the state ``x`` (None: lost)."""
        s = self.s
        if self.rng.random() < s.dropout_probability:
            self.lost += 1
            self.driver_lost.add(k)
            return None
        n = s.state_noise * self.rng.standard_normal(x.size)
        self.noise.append(n[self.rows])
        y = x + n
        if s.partial:
            y = y[self.rows]
        if self.rng.random() < s.nan_probability:
            self.lost += 1
            bad = int(self.rng.integers(y.size))
            y[bad] = np.nan
            if bad == self.driver:
                self.driver_lost.add(k)
        return y
