"""Constraints of Appendix C.3."""

import numpy as np
import pytest

from prolong.control import SetpointLimits, rate_matrix, stack_constraints
from prolong.errors import ConfigError


def test_rate_matrix_is_c2():
    np.testing.assert_array_equal(rate_matrix(3), [[1, 0, 0], [-1, 1, 0], [0, -1, 1]])


def test_box_c11_c12_and_rate_c3_c4():
    lim = SetpointLimits.symmetric(60.0, 5.0, 2.5)
    lb, ub = lim.box(np.array([0.0, 57.0, -58.0, 70.0]))
    np.testing.assert_array_equal(lb, [-5, -5, -2, -5])
    np.testing.assert_array_equal(ub, [5, 3, 5, -10])  # 70 > 65: the box is empty (lb > ub)
    rlb, rub = lim.rate(1.0, 3)
    np.testing.assert_array_equal(rlb, [-1.5, -2.5, -2.5])
    np.testing.assert_array_equal(rub, [3.5, 2.5, 2.5])


def test_stacked_form_c14_c15_equals_the_bounds():
    """M z <= c holds exactly when both the box and the rate bounds hold (random points)."""
    lim = SetpointLimits.symmetric(60.0, 5.0, 2.5)
    r = np.array([10.0, 40.0, 58.0, 59.0])
    blb, bub = lim.box(r)
    rlb, rub = lim.rate(-1.0, 4)
    M, c = stack_constraints(blb, bub, rate_matrix(4), rlb, rub)
    assert M.shape == (16, 4)
    rng = np.random.default_rng(0)
    for z in rng.uniform(-6, 6, (2000, 4)):
        direct = np.all(z >= blb) and np.all(z <= bub)
        dz = rate_matrix(4) @ z
        direct = direct and np.all(dz >= rlb) and np.all(dz <= rub)
        assert direct == bool(np.all(M @ z <= c))


def test_project_prefers_the_box_and_validates():
    lim = SetpointLimits.symmetric(60.0, 5.0, 2.5)
    assert lim.project(0.0, 4.0, 10.0, 10.0) == pytest.approx(1.5)  # rate-limited toward 0
    assert lim.project(0.0, 4.0, 58.0, 58.0) == pytest.approx(1.5)
    assert lim.project(4.0, 4.0, 59.0, 59.0) == pytest.approx(1.0)  # the box wins
    with pytest.raises(ConfigError, match="need du_min <= 0 <= du_max"):
        SetpointLimits(u_min=-1, u_max=1, du_min=0.5, du_max=1, delta_min=-1, delta_max=1)
    with pytest.raises(ConfigError, match="must be a finite number"):
        SetpointLimits.symmetric(float("nan"), 1.0, 1.0)


def test_tracking_error_mapping_4_13_4_14():
    """Δu_min = e_min+ - e_min, Δu_max = e_max+ - e_max: a nominal band of ±2 deg extended to
    ±7 deg allows ±5 deg of adjustment (Table 7.1's values)."""
    lim = SetpointLimits.from_tracking_error(
        u_min=-60, u_max=60, e_min=-2, e_max=2, e_min_plus=-7, e_max_plus=7, delta_max=2.5
    )
    assert (lim.du_min, lim.du_max) == (-5, 5)
    with pytest.raises(ConfigError, match="Assumption 4.7"):
        SetpointLimits.from_tracking_error(
            u_min=-60, u_max=60, e_min=-2, e_max=2, e_min_plus=-1, e_max_plus=7, delta_max=2.5
        )


from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_f = st.floats(-100.0, 100.0)


@given(
    r=st.lists(_f, min_size=1, max_size=8),
    prev=st.floats(-5.0, 5.0),
    value=_f,
    z=st.lists(st.floats(-10, 10), min_size=8, max_size=8),
)
def test_constraint_builder_properties(r, prev, value, z):
    lim = SetpointLimits.symmetric(60.0, 5.0, 2.5)
    r_arr = np.array(r)
    lb, ub = lim.box(r_arr)
    assert np.all(lb >= lim.du_min) and np.all(ub <= lim.du_max)
    feasible = lb <= ub
    assert np.all(feasible == (np.abs(r_arr) <= 65.0))
    p = r_arr.size
    rlb, rub = lim.rate(prev, p)
    M, c = stack_constraints(lb, ub, rate_matrix(p), rlb, rub)
    zz = np.array(z[:p])
    direct = (
        np.all(zz >= lb)
        and np.all(zz <= ub)
        and np.all(rate_matrix(p) @ zz >= rlb)
        and np.all(rate_matrix(p) @ zz <= rub)
    )
    assert direct == bool(np.all(M @ zz <= c))
    if abs(r[0]) <= 55.0:  # box and rate compatible
        v = lim.project(value, prev, r[0], r[0])
        assert lb[0] - 1e-12 <= v <= ub[0] + 1e-12
        assert -2.5 - 1e-12 <= v - prev <= 2.5 + 1e-12
