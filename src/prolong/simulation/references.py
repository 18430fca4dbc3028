"""Reference (set-point) signals: sine, ramp, a band-limited aperiodic profile, and tables.

Every reference is a frozen object called on an array of times [s] and returning
the reference there, in the plant's units (radians for the EMA). ``max_frequency_hz``
is the highest frequency it contains, for the aliasing bound (6.8).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from prolong._io import read_bytes
from prolong._validation import HUGE, FloatArray, check_positive
from prolong.errors import ConfigError

__all__ = [
    "MAX_CSV_BYTES",
    "Aperiodic",
    "Prefiltered",
    "Ramp",
    "Reference",
    "Sine",
    "Tabulated",
    "nyquist_bound_hz",
]

MAX_CSV_BYTES = 256 * 2**20  # a reference table (10 million rows of "t, value")


class Reference(Protocol):
    """A set-point signal ``r(t)``.

    Attributes
    ----------
    max_frequency_hz : float
        Highest frequency in the signal [Hz] (``inf`` if not band-limited), for the
        aliasing bound (6.8).

    Examples
    --------
    Every shipped reference is one:

    >>> ref: Reference = Sine(1.0, 2.0)
    >>> ref.max_frequency_hz, ref(np.array([0.0])).shape
    (2.0, (1,))
    """

    @property
    def max_frequency_hz(self) -> float:
        """Highest frequency in the signal [Hz] (``inf`` if not band-limited)."""
        ...

    def __call__(self, t: ArrayLike) -> FloatArray:
        """The reference at times ``t`` [s]."""
        ...


def nyquist_bound_hz(Ts: float) -> float:
    """Highest reference frequency that can be reconfigured, ``f_ub = 1/(2 Ts)`` (6.8).

    Parameters
    ----------
    Ts : float
        MPC sample time [s], > 0.

    Returns
    -------
    float
        The bound ``f_ub`` [Hz].

    Raises
    ------
    ConfigError
        If ``Ts`` is not a finite positive number.

    Examples
    --------
    >>> nyquist_bound_hz(0.02)
    25.0
    """
    return 0.5 / check_positive("Ts", Ts)


@dataclass(frozen=True)
class Sine:
    """``offset + amplitude sin(2π f t + phase)``.

    Attributes
    ----------
    amplitude : float
        Amplitude, >= 0 [plant units; rad for the EMA].
    frequency_hz : float
        Frequency ``f`` [Hz], > 0.
    phase : float
        Phase at ``t = 0`` [rad].
    offset : float
        Constant added [plant units].

    Raises
    ------
    ConfigError
        If the frequency is not positive or the amplitude is negative.

    Examples
    --------
    >>> round(float(Sine(1.0, 2.0)(0.125)), 6)
    1.0
    """

    amplitude: float
    frequency_hz: float
    phase: float = 0.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        check_positive("reference.frequency_hz", self.frequency_hz)
        check_positive("reference.amplitude", self.amplitude, allow_zero=True)

    @property
    def max_frequency_hz(self) -> float:
        """The sine's frequency."""
        return float(self.frequency_hz)

    def __call__(self, t: ArrayLike) -> FloatArray:
        """Evaluate at ``t``."""
        tt = np.asarray(t, dtype=float)
        return self.offset + self.amplitude * np.sin(
            2 * np.pi * self.frequency_hz * tt + self.phase
        )


@dataclass(frozen=True)
class Ramp:
    """``offset + slope (t - start)`` after ``start``, ``offset`` before (Fig. 7.3).

    Attributes
    ----------
    slope : float
        Rate of the ramp [plant units/s; rad/s for the EMA].
    start : float
        Time the ramp starts [s].
    offset : float
        Value before ``start`` [plant units].

    Examples
    --------
    >>> Ramp(0.5, start=1.0)([0.0, 2.0])
    array([0. , 0.5])
    """

    slope: float
    start: float = 0.0
    offset: float = 0.0

    @property
    def max_frequency_hz(self) -> float:
        """A ramp has a kink: not band-limited, but it is piecewise linear (FOH-exact)."""
        return 0.0

    def __call__(self, t: ArrayLike) -> FloatArray:
        """Evaluate at ``t``."""
        tt = np.asarray(t, dtype=float)
        return self.offset + self.slope * np.maximum(tt - self.start, 0.0)


@dataclass(frozen=True)
class Aperiodic:
    """A seeded band-limited profile in the spirit of Fig. 7.12a.

    A sum of ``components`` sinusoids with frequencies drawn uniformly in
    ``[low_hz, bandwidth_hz]``, random phases, and amplitudes proportional to
    ``f^-rolloff`` (flat by default), scaled so that their sum is ``amplitude``:
    ``|r(t)| <= amplitude`` always holds.

    Attributes
    ----------
    amplitude : float
        Bound on ``|r(t)|``, >= 0 [plant units; rad for the EMA].
    bandwidth_hz : float
        Highest frequency a component may have [Hz], > 0.
    seed : int
        Seed of the random frequencies and phases.
    components : int
        Number of sinusoids, >= 1.
    low_hz : float
        Lowest frequency a component may have [Hz], in (0, ``bandwidth_hz``).
    rolloff : float
        Exponent of the amplitudes' ``f^-rolloff`` law [-].

    Raises
    ------
    ConfigError
        If a bound is invalid, ``low_hz`` is not in (0, ``bandwidth_hz``) or
        ``components`` is not a positive integer.

    Examples
    --------
    >>> ref = Aperiodic(amplitude=0.5, bandwidth_hz=1.0, seed=1)
    >>> round(ref.max_frequency_hz, 6), bool(np.all(np.abs(ref(np.linspace(0, 10, 101))) <= 0.5))
    (0.955417, True)
    """

    amplitude: float
    bandwidth_hz: float
    seed: int = 0
    components: int = 6
    low_hz: float = 0.1
    rolloff: float = 0.0
    _freq: FloatArray = field(init=False, repr=False, compare=False)
    _amp: FloatArray = field(init=False, repr=False, compare=False)
    _phase: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_positive("reference.amplitude", self.amplitude, allow_zero=True)
        check_positive("reference.bandwidth_hz", self.bandwidth_hz)
        if not 0 < self.low_hz < self.bandwidth_hz:
            raise ConfigError(
                f"reference.low_hz must lie in (0, bandwidth_hz={self.bandwidth_hz}); "
                f"got {self.low_hz}"
            )
        if int(self.components) != self.components or self.components < 1:
            raise ConfigError(
                f"reference.components must be a positive integer; got {self.components!r}"
            )
        rng = np.random.default_rng(self.seed)
        f = np.sort(rng.uniform(self.low_hz, self.bandwidth_hz, int(self.components)))
        a = f ** (-float(self.rolloff))
        object.__setattr__(self, "_freq", f)
        object.__setattr__(self, "_amp", self.amplitude * a / a.sum())
        object.__setattr__(self, "_phase", rng.uniform(0, 2 * np.pi, int(self.components)))

    @property
    def max_frequency_hz(self) -> float:
        """The highest component frequency."""
        return float(self._freq.max())

    def __call__(self, t: ArrayLike) -> FloatArray:
        """Evaluate at ``t``."""
        tt = np.asarray(t, dtype=float)
        arg = 2 * np.pi * tt[..., None] * self._freq + self._phase
        return np.asarray(np.sum(self._amp * np.sin(arg), axis=-1))


@dataclass(frozen=True)
class Tabulated:
    """A reference given as samples ``(t_i, r_i)``, linear in between, held at the ends.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Strictly increasing times [s], N >= 2.
    values : ndarray, shape (N,)
        Reference at ``t`` [plant units; rad for the EMA].

    Raises
    ------
    ConfigError
        If there are fewer than two pairs, the shapes differ, a value is not finite or the
        times do not increase.

    Examples
    --------
    >>> ref = Tabulated(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0]))
    >>> ref([0.5, 3.0]), ref.end_s
    (array([0.5, 0. ]), 2.0)
    """

    t: FloatArray
    values: FloatArray
    _content_hz: float | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if t.ndim != 1 or t.shape != v.shape or t.size < 2:
            raise ConfigError("a tabulated reference needs at least two (t, value) pairs")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ConfigError("a tabulated reference contains NaN or infinite values")
        if np.any(np.diff(t) <= 0):
            raise ConfigError("a tabulated reference needs strictly increasing times")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "values", v)

    @property
    def max_frequency_hz(self) -> float:
        """The frequency below which 99 % of the table's varying content lies (an FFT of the
        table resampled at its finest spacing, mean and trend removed), at most the table's
        own Nyquist frequency: a smooth profile written at the sample rate is not, by
        being written so, a signal at the Nyquist frequency."""
        hz = self._content_hz
        if hz is None:
            hz = _content_bandwidth(self.t, self.values)
            object.__setattr__(self, "_content_hz", hz)
        return float(hz)

    @property
    def end_s(self) -> float:
        """Last time in the table."""
        return float(self.t[-1])

    def __call__(self, t: ArrayLike) -> FloatArray:
        """Evaluate at ``t``."""
        return np.interp(np.asarray(t, dtype=float), self.t, self.values)

    @classmethod
    def from_csv(cls, path: str | Path, *, scale: float = 1.0) -> Tabulated:
        """Read a two-column CSV ``t [s], value`` (UTF-8; a header line is allowed; lines
        starting with ``#`` are comments; at most :data:`MAX_CSV_BYTES`).

        ``scale`` multiplies the values (``pi/180`` for a file in degrees). Errors name the
        file and the line, never its contents.
        """
        p = Path(path)
        label = f"reference file {str(p)[:200]!r}"
        data = read_bytes(p, "reference file", MAX_CSV_BYTES)
        try:
            text = data.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise ConfigError(f"{label} is not UTF-8 text (byte {exc.start})") from None
        if "\x00" in text:
            raise ConfigError(f"{label} holds NUL bytes: not a text table")
        rows: list[tuple[float, float]] = []
        header_seen = False
        lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
        for lineno, line in enumerate(lines, start=1):
            row = [c.strip() for c in line.split(",")]
            if not line.strip() or row[0].startswith("#"):
                continue
            try:
                if len(row) != 2 or "_" in line:
                    raise ValueError
                t_i, v_i = float(row[0]), float(row[1])
            except ValueError:
                if not rows and not header_seen:
                    header_seen = True
                    continue  # the header: the first line that is not a comment
                raise ConfigError(
                    f"{label} line {lineno}: expected two numbers 't, value' separated by a "
                    f"comma, got {len(row)} field(s)"
                ) from None
            if not (math.isfinite(t_i) and math.isfinite(v_i)):
                raise ConfigError(f"{label} line {lineno}: a value that is not a finite number")
            if max(abs(t_i), abs(v_i)) >= HUGE:
                raise ConfigError(f"{label} line {lineno}: a magnitude of {HUGE:g} or more")
            if any(0.0 < abs(x) < 1.0 / HUGE for x in (t_i, v_i)):
                raise ConfigError(
                    f"{label} line {lineno}: a magnitude below {1.0 / HUGE:g} (other than 0)"
                )
            rows.append((t_i, v_i * scale))
        if len(rows) < 2:
            raise ConfigError(f"{label} holds {len(rows)} (t, value) row(s); a table needs two")
        arr = np.array(rows, dtype=float).reshape(-1, 2)
        try:
            return cls(t=arr[:, 0], values=arr[:, 1])
        except ConfigError as exc:
            raise ConfigError(f"{label}: {exc}") from None


_CONTENT_POINTS = 1 << 20  # the resampled table is capped at this many points


def _content_bandwidth(t: FloatArray, v: FloatArray, energy: float = 0.99) -> float:
    """See :attr:`Tabulated.max_frequency_hz`."""
    dt = float(np.min(np.diff(t)))
    span = float(t[-1] - t[0])
    nyquist = 0.5 / dt
    if not (math.isfinite(nyquist) and math.isfinite(span / dt)):
        return nyquist  # degenerate spacing: nothing better to say than the table's own
    n = int(min(_CONTENT_POINTS, max(8, round(span / dt) + 1)))
    grid = np.linspace(t[0], t[-1], n)
    x = np.interp(grid, t, v)
    x = x - (x[0] + (x[-1] - x[0]) * (grid - grid[0]) / span)  # the trend, end to end
    power = np.abs(np.fft.rfft(x)) ** 2
    power[0] = 0.0
    total = float(power.sum())
    if total <= 1e-20 * n * n * float(np.max(np.abs(v))) ** 2:  # constant, up to rounding
        return 0.0
    k = int(np.searchsorted(np.cumsum(power), energy * total))
    freq = np.fft.rfftfreq(n, d=(grid[-1] - grid[0]) / (n - 1))
    return float(min(freq[min(k, freq.size - 1)], nyquist))


@dataclass(frozen=True, eq=False)
class Prefiltered:
    """``reference`` through a first-order low-pass of cutoff ``cutoff_hz``, started at rest
    on its first value: computed once on ``[0, t_end]`` at step ``dt`` (exact for a command
    linear between those points), linear in between, held after ``t_end``.

    What an engineer would do to make an actuator last without a retrofit: smooth the duty
    (``[reference] prefilter_hz``; ``prolong compare``'s ``prefilter`` method).

    Examples
    --------
    A sine at the cutoff comes out 3 dB down, 45 degrees late (``1 / sqrt(2)`` at a quarter
    period past its peak's time plus an eighth):

    >>> f = Prefiltered(Sine(1.0, 1.0), 1.0, 6.0, 1e-3)
    >>> t = np.linspace(4.0, 5.0, 1001)
    >>> round(float(f(t).max()), 4), round(float(t[np.argmax(f(t))]), 3)
    (0.7071, 4.375)
    """

    reference: Reference
    cutoff_hz: float
    t_end: float
    dt: float
    _t: FloatArray = field(init=False, repr=False)
    _y: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        check_positive("prefilter cutoff_hz", self.cutoff_hz)
        check_positive("prefilter t_end", self.t_end)
        check_positive("prefilter dt", self.dt)
        n = math.ceil(self.t_end / self.dt) + 2
        t = np.arange(n) * self.dt
        r = np.asarray(self.reference(t), dtype=float)
        a = math.exp(-2.0 * math.pi * self.cutoff_hz * self.dt)
        # y' = w (r - y) with r linear over each step: exact recursion
        wdt = 2.0 * math.pi * self.cutoff_hz * self.dt
        b1 = 1.0 - (1.0 - a) / wdt  # weight of r at the step's end
        b0 = (1.0 - a) - b1  # of r at its start
        y = np.empty(n)
        y[0] = r[0]
        for i in range(n - 1):
            y[i + 1] = a * y[i] + b0 * r[i] + b1 * r[i + 1]
        object.__setattr__(self, "_t", t)
        object.__setattr__(self, "_y", y)

    @property
    def max_frequency_hz(self) -> float:
        """The command's (the filter adds none)."""
        return float(self.reference.max_frequency_hz)

    @property
    def frequency_hz(self) -> float | None:
        """A filtered sine's frequency (it repeats with the sine's period once the filter's
        start has died out); None for any other command."""
        f = getattr(self.reference, "frequency_hz", None)
        return None if f is None else float(f)

    def __call__(self, t: ArrayLike) -> FloatArray:
        """Evaluate at ``t``."""
        return np.interp(np.asarray(t, dtype=float), self._t, self._y)


def scaled(reference: Reference, scale: float) -> Reference:
    """``reference`` with its demand multiplied by ``scale`` (>= 0): the amplitude and offset
    of a sine, the amplitude of an aperiodic profile, the slope and offset of a ramp, the
    values of a table; of the same kind, so what is known of it (its period) stays."""
    a = float(scale)
    if not (math.isfinite(a) and a >= 0.0):
        raise ConfigError(f"a reference scale must be a number >= 0; got {scale!r}")
    if a == 1.0:
        return reference
    if isinstance(reference, Sine):
        return dataclasses.replace(reference, amplitude=a * reference.amplitude,
                                   offset=a * reference.offset)  # fmt: skip
    if isinstance(reference, Aperiodic):
        return dataclasses.replace(reference, amplitude=a * reference.amplitude)
    if isinstance(reference, Ramp):
        return dataclasses.replace(
            reference, slope=a * reference.slope, offset=a * reference.offset
        )
    if isinstance(reference, Tabulated):
        return Tabulated(reference.t, a * reference.values)
    if isinstance(reference, Prefiltered):  # the filter is linear: scale what it filters
        return Prefiltered(scaled(reference.reference, a), reference.cutoff_hz,
                           reference.t_end, reference.dt)  # fmt: skip
    raise ConfigError(f"cannot scale a reference of type {type(reference).__name__}")
