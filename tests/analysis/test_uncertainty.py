"""§7.5 model uncertainty: the vectorized frequency-response Monte Carlo, checked two ways."""

import numpy as np
import pytest
import scipy.signal

from prolong.analysis.uncertainty import current_frequency_response
from prolong.plants import EMAParameters, ema_matrices, ema_plant, sample_parameters
from prolong.plants.ema_studies import current_uncertainty


def test_frequency_response_equals_time_simulation():
    """Steady-state amplitude of i_m under a 3 Hz sine, from lsim, vs |G_i(j 2π 3)|."""
    batch = sample_parameters(np.random.default_rng(9), 3)
    A, B, _ = ema_matrices(batch)
    g = current_frequency_response(A, B, [3.0])[0]
    for s in range(3):
        t = np.arange(0, 2.0, 2e-5)
        sys = scipy.signal.StateSpace(A[s], B[s], np.eye(5), np.zeros((5, 1)))
        _, _, x = scipy.signal.lsim(sys, np.sin(2 * np.pi * 3.0 * t), t, interp=True)
        amp = np.abs(x[t > 1.0, 0]).max()
        assert amp == pytest.approx(abs(g[s]), rel=1e-3)


def test_batched_equals_one_by_one_and_is_seeded():
    u1 = current_uncertainty(np.random.default_rng(4), samples=50, frequency_hz=[0.5, 2.0])
    u2 = current_uncertainty(np.random.default_rng(4), samples=50, frequency_hz=[0.5, 2.0])
    np.testing.assert_array_equal(u1.relative_change, u2.relative_change)
    batch = sample_parameters(np.random.default_rng(4), 50)
    g0 = current_frequency_response(*ema_matrices(EMAParameters())[:2], [2.0])[0]
    for s in (0, 17, 49):
        A, B, _ = ema_matrices(batch.at(s))
        gs = current_frequency_response(A, B, [2.0])[0]
        assert u1.relative_change[1, s] == pytest.approx(abs(gs - g0) / abs(g0), rel=1e-12)
    assert ema_plant().n_x == 5


def test_error_bound_versus_the_dissertation():
    """(7.12) prints |e_m| <= 0.395 î_m from 'a standard deviation below 0.2014' (§7.5).

    With Table D.1's 95% bands, the relative change of the current has a standard deviation
    of at most 0.067 over 0.1-10 Hz and a 95% bound of 0.137, about a third of 0.395. The
    printed 0.2014 matches instead the *largest* change over the draws (0.19-0.21 here):
    multiplying that by 1.96 over-states the bound. prolong keeps 0.395 as the
    dissertation's setting and offers the Table D.1 value.
    """
    u = current_uncertainty(np.random.default_rng(0), samples=2000)
    assert u.sigma.max() == pytest.approx(0.066, abs=0.005)
    assert u.bound(0.95) == pytest.approx(0.137, abs=0.006)
    assert u.max_relative_change.max() == pytest.approx(0.2014, abs=0.015)
    assert u.bound(0.95) < 0.395 / 2.5
