"""Reference signals."""

import numpy as np
import pytest

from prolong.errors import ConfigError
from prolong.simulation import Aperiodic, Ramp, Sine, Tabulated, nyquist_bound_hz


def test_sine_and_ramp_are_what_they_say():
    t = np.linspace(0, 1, 101)
    np.testing.assert_allclose(Sine(2.0, 1.5)(t), 2.0 * np.sin(3 * np.pi * t))
    np.testing.assert_allclose(Ramp(3.0, start=0.5)(t), 3.0 * np.maximum(t - 0.5, 0))
    assert nyquist_bound_hz(0.02) == pytest.approx(25.0)


def test_aperiodic_is_seeded_bounded_and_band_limited():
    a, b, c = Aperiodic(1.0, 3.0, seed=4), Aperiodic(1.0, 3.0, seed=4), Aperiodic(1.0, 3.0, seed=5)
    t = np.linspace(0, 60, 60_001)
    ra = a(t)
    np.testing.assert_array_equal(ra, b(t))
    assert not np.allclose(ra, c(t))
    assert np.abs(ra).max() <= 1.0
    assert np.abs(ra).max() > 0.5
    spec = np.abs(np.fft.rfft(ra * np.hanning(t.size)))  # windowed: no leakage
    f = np.fft.rfftfreq(t.size, t[1] - t[0])
    assert spec[f > 3.2].max() < 1e-3 * spec.max()  # nothing above the band
    assert a.max_frequency_hz <= 3.0


def test_tabulated_from_csv(tmp_path):
    path = tmp_path / "ref.csv"
    path.write_text("t_s,theta_ref_deg\n0,0\n1,10\n2,-10\n")
    ref = Tabulated.from_csv(path, scale=np.pi / 180)
    np.testing.assert_allclose(ref(np.array([0.5, 1.5, 5.0])), np.deg2rad([5.0, 0.0, -10.0]))
    assert ref.end_s == 2.0
    bad = tmp_path / "bad.csv"
    bad.write_text("0,0\n1,abc\n")
    with pytest.raises(ConfigError, match=r"line 2: expected two numbers"):
        Tabulated.from_csv(bad)
    with pytest.raises(ConfigError, match="does not exist"):
        Tabulated.from_csv(tmp_path / "missing.csv")
    desc = tmp_path / "desc.csv"
    desc.write_text("0,0\n2,1\n1,3\n")
    with pytest.raises(ConfigError, match="strictly increasing"):
        Tabulated.from_csv(desc)


def test_a_table_at_the_sample_rate_has_the_frequency_of_its_content():
    """A smooth 2 Hz profile tabulated every 0.02 s is a 2 Hz signal, not a 25 Hz one (the
    aliasing warning said 25 Hz, a hostile finding); a 20 Hz table is still 20 Hz."""
    import numpy as np

    from prolong.simulation.references import Tabulated

    t = np.arange(0.0, 20.0, 0.02)
    assert Tabulated(t, np.sin(2 * np.pi * 2.0 * t)).max_frequency_hz == pytest.approx(2.0, abs=0.1)
    fast = Tabulated(t, np.sin(2 * np.pi * 20.0 * t))
    assert fast.max_frequency_hz == pytest.approx(20.0, abs=0.2)
    assert Tabulated(t, np.full(t.shape, 3.0)).max_frequency_hz == 0.0
