"""Weight normalization (7.7) against (7.8) and Table 7.1."""

import numpy as np
import pytest

from prolong.control import normalized_weights
from prolong.errors import ConfigError

DEG = np.pi / 180


def test_normalization_with_table_7_1():
    """(7.7) with i_m,max = 20 A and Δu_max = 5 deg: Q = 1/20² = 2.5e-3, R = 1/(5 deg)² = 131.3.

    (7.8) prints R = 131.3, which holds, and Q = 1.778e-4, which does not: 1/1.778e-4 = 75²,
    so the printed Q normalizes by x_max = 75 A, not by Table 7.1's 20 A.
    """
    Q, R = normalized_weights(np.diag([1.0, 0, 0, 0, 0]), [[1.0]], [20, 0, 0, 0, 0], [5 * DEG])
    assert Q[0, 0] == pytest.approx(2.5e-3)
    assert np.count_nonzero(Q) == 1
    assert R[0, 0] == pytest.approx(131.3, abs=0.05)
    assert 1.0 / np.sqrt(1.778e-4) == pytest.approx(75.0, abs=0.01)
    Q75, _ = normalized_weights(np.diag([1.0, 0, 0, 0, 0]), [[1.0]], [75, 0, 0, 0, 0], [5 * DEG])
    assert Q75[0, 0] == pytest.approx(1.778e-4, rel=1e-3)


def test_dont_care_entries_do_not_matter_and_zero_norm_is_an_error():
    a, _ = normalized_weights(np.diag([1.0, 0]), [[1.0]], [20, 0], [1.0])
    b, _ = normalized_weights(np.diag([1.0, 0]), [[1.0]], [20, 1e9], [1.0])
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ConfigError, match="x_max' Q' x_max must be > 0"):
        normalized_weights(np.diag([1.0, 0]), [[1.0]], [0, 5], [1.0])
