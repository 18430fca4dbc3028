"""Independent computations for the framework's tests: no prolong numerics.

For a stable linear plant driven by ``r(t) = offset + a sin(w t + phase)`` and constant
disturbances ``v``, a state's steady response is ``dc + Im(a G e^{j(w t + phase)})`` with
``G = (jwI - A)^-1 B_r`` and ``dc = -A^-1 (B_r offset + B_v v)`` (numpy linear algebra).
The thermal Arrhenius orbit of ``tau dT/dt = -(T - T_a) + g d^2`` has the closed form of a
first-order filter on the harmonics of ``d^2``; lives follow by fine quadrature.
"""

import numpy as np

HOUR = 3600.0


def sine_response(A, B_r, B_v, state, *, offset, amplitude, frequency_hz, phase=0.0, v=()):
    """``(dc, c)`` of state ``state``: ``x(t) = dc + Im(c e^{j(w t + phase)})``."""
    A, B_r = np.asarray(A, float), np.asarray(B_r, float).reshape(-1)
    n = A.shape[0]
    rhs = B_r * offset
    if len(v):
        rhs = rhs + np.asarray(B_v, float).reshape(n, -1) @ np.asarray(v, float)
    dc = -np.linalg.solve(A, rhs)[state]
    w = 2 * np.pi * frequency_hz
    G = np.linalg.solve(1j * w * np.eye(n) - A, B_r.astype(complex))[state]
    return float(dc), complex(amplitude * G)


def rms(dc, c):
    """RMS of ``dc + Im(c e^{j w t})``."""
    return float(np.sqrt(dc**2 + abs(c) ** 2 / 2))


def orbit_samples(dc, c, frequency_hz, points=20_000, phase=0.0):
    """One period of ``dc + Im(c e^{j(w t + phase)})`` on a fine grid."""
    t = np.arange(points) / points / frequency_hz
    return t, dc + np.imag(c * np.exp(1j * (2 * np.pi * frequency_hz * t + phase)))


def arrhenius_life_h(dc, c, frequency_hz, *, tau_s, gain, activation_K, c0_s, ambient_K):
    """Life [h] on the periodic thermal orbit: d^2 = dc^2 + |c|^2/2 + 2 dc Im(c e^{jwt})
    - Re(c^2 e^{2jwt})/2, each harmonic k filtered by 1/(1 + j k w tau)."""
    w = 2 * np.pi * frequency_hz
    t = np.arange(20_000) / 20_000 / frequency_hz
    e1, e2 = np.exp(1j * w * t), np.exp(2j * w * t)
    d2 = (
        dc**2
        + abs(c) ** 2 / 2
        + 2 * dc * np.imag(c * e1 / (1 + 1j * w * tau_s))
        - np.real(c**2 * e2 / (1 + 2j * w * tau_s)) / 2
    )
    T = ambient_K + gain * d2
    return float(1.0 / (np.mean(np.exp(-activation_K / T)) / c0_s) / HOUR)


def power_law_life_h(dc, c, frequency_hz, *, k_per_s, exponent):
    """Life [h] of dL/dt = k |d|^m on the sinusoidal driver."""
    _, d = orbit_samples(dc, c, frequency_hz)
    return float(1.0 / (k_per_s * np.mean(np.abs(d) ** exponent)) / HOUR)
