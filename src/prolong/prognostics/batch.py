"""Vectorized RUL over many parameter sets: the periodic orbit by FFT, Monte Carlo to failure.

For a periodic squared current the thermal state (E.2) on its periodic orbit is the
periodic solution of a first-order linear ODE: in the Fourier domain
``T_k = K P_k / (1 + j ω_k τ)`` with ``K = R_wa R_0`` and ``τ = R_wa C_wa``. With the
period sampled at M points this is exact for the trigonometric interpolant of the
samples, and vectorizes over S parameter sets at once (shape (S, M)). The mean damage
rate over the period is then a periodic trapezoidal mean (spectrally accurate), and the
life is ``L_fail / rate``.

Table E.1 gives no uncertainties for the prognostic parameters; :class:`WindingUncertainty`
holds the bands prolong assumes (documented, adjustable).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.errors import ShapeError
from prolong.prognostics.winding import HOUR, WindingParameters

__all__ = [
    "WindingUncertainty",
    "life_batch_h",
    "periodic_damage_rate_batch",
    "sample_winding_parameters",
]


@dataclass(frozen=True, kw_only=True)
class WindingUncertainty:
    """Assumed relative 95% bands of Table E.1's parameters (Table E.1 prints none)."""

    c0_s: float = 0.0  # calibrated: its uncertainty is the calibration's, not modelled here
    E_a: float = 0.02  # activation energy [eV]: ±2% (±16 meV)
    C_wa: float = 0.10  # thermal capacitance: ±10%
    R_0: float = 0.05  # winding resistance: ±5%, as R_tt in Table D.1
    R_wa: float = 0.10  # thermal resistance: ±10%

    def __post_init__(self) -> None:
        for f in fields(self):
            check_positive(f"WindingUncertainty.{f.name}", getattr(self, f.name), allow_zero=True)


def sample_winding_parameters(
    rng: np.random.Generator,
    size: int,
    nominal: WindingParameters,
    bands: WindingUncertainty | None = None,
) -> dict[str, FloatArray]:
    """Gaussian draws (band = 1.96 σ, truncated at the band) of the uncertain parameters."""
    bands = bands or WindingUncertainty()
    out: dict[str, FloatArray] = {}
    for f in fields(WindingParameters):
        value = float(getattr(nominal, f.name))
        band = float(getattr(bands, f.name, 0.0))
        z = rng.standard_normal(size) / 1.96
        bad = np.abs(z) > 1.0
        while np.any(bad):
            z[bad] = rng.standard_normal(int(bad.sum())) / 1.96
            bad = np.abs(z) > 1.0
        out[f.name] = value * (1.0 + band * z)
    return out


def periodic_damage_rate_batch(
    i_m2: FloatArray, period_s: float, T_a: float, params: dict[str, FloatArray]
) -> FloatArray:
    """Mean damage rate [1/s] on the periodic orbit, for S rows at once.

    Parameters
    ----------
    i_m2 : ndarray, shape (S, M)
        Squared current over one period (M equally spaced samples, the period open).
    period_s : float
    T_a : float
        Ambient temperature [K].
    params : dict of name -> ndarray (S,)
        Parameter sets (names of :class:`WindingParameters`).
    """
    P = np.atleast_2d(np.asarray(i_m2, dtype=float))
    if P.ndim != 2:
        raise ShapeError(f"i_m2 has shape {P.shape}; expected (S, M)")
    M = P.shape[1]
    check_positive("period_s", period_s)
    K = (params["R_wa"] * params["R_0"]).reshape(-1, 1)
    tau = (params["R_wa"] * params["C_wa"]).reshape(-1, 1)
    w = 2 * np.pi * np.fft.rfftfreq(M, d=period_s / M)
    T = np.fft.irfft(np.fft.rfft(P, axis=1) * K / (1.0 + 1j * w * tau), n=M, axis=1)
    act = (params["E_a"] / params["k_B"]).reshape(-1, 1)
    rate = np.exp(-act / (T + T_a)).mean(axis=1) / params["c0_s"]
    return np.asarray(rate)


def life_batch_h(
    i_m2: FloatArray,
    period_s: float,
    T_a: float,
    params: dict[str, FloatArray],
    L_fail: float = 1.0,
) -> FloatArray:
    """Hours to consume ``L_fail`` of the life under the repeated duty, per row."""
    return np.asarray(L_fail / periodic_damage_rate_batch(i_m2, period_s, T_a, params) / HOUR)
