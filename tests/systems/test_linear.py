"""LinearPlant (Eq. 5.2): validation, conversion, steady state, controllability/observability."""

import control
import numpy as np
import pytest

from prolong.errors import ConfigError, ShapeError
from prolong.systems import LinearPlant


def _plant(n=3, m=1, seed=0):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) - 3 * np.eye(n)
    return LinearPlant(
        A=A,
        B_r=rng.standard_normal((n, m)),
        B_v=rng.standard_normal((n, 1)),
        C=np.eye(n),
        D_v=np.zeros((n, 1)),
    )


def test_shape_errors_name_matrix_and_both_shapes():
    with pytest.raises(ShapeError, match=r"B_r has shape \(4, 1\); expected \(5, k\)"):
        LinearPlant(A=np.eye(5), B_r=np.ones((4, 1)), B_v=np.zeros((5, 0)), C=np.eye(5), D_v=0)
    with pytest.raises(ShapeError, match=r"C has shape \(2, 4\); expected \(n_y, 5\)"):
        LinearPlant(
            A=np.eye(5), B_r=np.ones((5, 1)), B_v=np.zeros((5, 0)), C=np.ones((2, 4)), D_v=0
        )
    with pytest.raises(ShapeError, match=r"A has shape \(2, 3\)"):
        LinearPlant(A=np.ones((2, 3)), B_r=np.ones((2, 1)), B_v=[], C=np.eye(2), D_v=0)
    with pytest.raises(ShapeError, match=r"D_v has shape \(1, 2\); expected \(5, 1\)"):
        LinearPlant(
            A=np.eye(5), B_r=np.ones((5, 1)), B_v=np.ones((5, 1)), C=np.eye(5), D_v=np.ones((1, 2))
        )
    with pytest.raises(ConfigError, match="NaN"):
        LinearPlant(A=np.full((2, 2), np.nan), B_r=np.ones((2, 1)), B_v=[], C=np.eye(2), D_v=0)
    with pytest.raises(ShapeError, match="state_names has 2 names; expected 3"):
        LinearPlant(A=np.eye(3), B_r=np.ones(3), B_v=[], C=np.eye(3), D_v=0, state_names=("a", "b"))


def test_arrays_are_read_only_and_names_default():
    p = _plant()
    assert p.state_names == ("x0", "x1", "x2") and p.reference_names == ("r0",)
    with pytest.raises(ValueError):
        p.A[0, 0] = 1.0


def test_from_statespace_partition_roundtrip():
    p = _plant(n=4, m=2)
    sys = p.to_statespace()
    q = LinearPlant.from_statespace(sys, reference_inputs=[0, 1], disturbance_inputs=[2])
    np.testing.assert_array_equal(q.B_r, p.B_r)
    np.testing.assert_array_equal(q.B_v, p.B_v)
    # inputs may be partitioned in any order
    swapped = LinearPlant.from_statespace(sys, reference_inputs=[2], disturbance_inputs=[0, 1])
    np.testing.assert_array_equal(swapped.B_r, p.B_v)
    with pytest.raises(ConfigError, match="partition"):
        LinearPlant.from_statespace(sys, reference_inputs=[0], disturbance_inputs=[0])
    with pytest.raises(ConfigError, match="continuous-time"):
        LinearPlant.from_statespace(
            control.c2d(sys, 0.1), reference_inputs=[0, 1], disturbance_inputs=[2]
        )


def test_steady_state_is_an_equilibrium_and_matches_dcgain():
    p = _plant(n=4)
    x = p.steady_state([0.7], [-0.2])
    np.testing.assert_allclose(p.A @ x + p.B_r @ [0.7] + p.B_v @ [-0.2], 0, atol=1e-12)
    # python-control's DC gain of the output (C = I) is the same vector
    dc = control.dcgain(p.to_statespace())
    np.testing.assert_allclose(dc @ [0.7, -0.2], x, rtol=1e-10)


@pytest.mark.parametrize("seed", range(5))
def test_controllability_agrees_with_plain_kalman_rank_on_well_scaled_systems(seed):
    p = _plant(n=4, seed=seed)
    plain = np.linalg.matrix_rank(control.ctrb(p.A, p.B_r)) == 4
    assert p.is_controllable() == plain
    assert p.is_observable()


def test_uncontrollable_and_unobservable_detected():
    # second mode not reachable from the input, third not seen by the output (PBH by hand)
    A = np.diag([-1.0, -2.0, -3.0])
    p = LinearPlant(A=A, B_r=[[1.0], [0.0], [1.0]], B_v=[], C=[[1.0, 1.0, 0.0]], D_v=0)
    assert not p.is_controllable()
    assert not p.is_observable()


def test_stiff_system_where_plain_rank_fails():
    """A diagonal stiff system: controllable iff every B entry is non-zero (PBH test).

    With modes from -1 to -1e6 the plain Kalman rank misses it; the balanced test does not.
    """
    lam = -np.logspace(0, 6, 5)
    p = LinearPlant(A=np.diag(lam), B_r=np.ones(5), B_v=[], C=np.ones((1, 5)), D_v=0)
    assert np.linalg.matrix_rank(control.ctrb(p.A, p.B_r)) < 5
    assert p.is_controllable() and p.is_observable()


def test_one_state_observable_from_the_measured_ones():
    """#27 (Definition 4.2 for a driver): e_j' in the row space of the observability matrix
    of (A, C_m). Cases worked by hand, then the Kalman decomposition of python-control's
    obsv on well-scaled random plants, and the stiff EMA."""
    # x' = -x + w, d' = -2 d, w' = -3 w: x and w never see d (structural)
    A = [[-1.0, 0.0, 1.0], [0.0, -2.0, 0.0], [0.0, 0.0, -3.0]]
    p = LinearPlant(A=A, B_r=np.ones(3), B_v=[], C=np.eye(3), D_v=0)
    assert not p.observes(1, [0, 2]) and p.observes(2, [0]) and p.observes(1, [1])
    # numerically: x' = -x + b - c with b' = -2 b, c' = -2 c: x sees b - c only, so neither
    # b nor c alone, though both are connected to x
    A = [[-1.0, 1.0, -1.0], [0.0, -2.0, 0.0], [0.0, 0.0, -2.0]]
    p = LinearPlant(A=A, B_r=np.ones(3), B_v=[], C=np.eye(3), D_v=0)
    assert p.observes(0, [0]) and not p.observes(1, [0]) and not p.observes(2, [0])
    assert p.observes(1, [0, 2]) and p.observes(2, [0, 1])
    assert p.hidden_states([0]) == tuple(p.state_names[1:]) and p.hidden_states([0, 1]) == ()
    for seed in range(5):
        q = _plant(n=4, seed=seed)
        for j in range(4):
            obs = control.obsv(q.A, np.eye(4)[[0]])
            plain = np.linalg.matrix_rank(np.vstack([obs, np.eye(4)[j]])) == np.linalg.matrix_rank(
                obs
            )
            assert q.observes(j, [0]) == plain


def test_the_ema_current_is_observable_from_any_one_state():
    """Table D.1's plant is observable from each state alone (§D, Definition B.2), so its
    winding current, the fault's driver, is too; spread over 2.3e5 rad/s, a plain rank
    test would not say so."""
    from prolong.plants.ema import EMAParameters, ema_plant

    p = ema_plant(EMAParameters())
    for m in range(p.n_x):
        assert all(p.observes(j, [m]) for j in range(p.n_x))


def test_observes_refuses_what_is_not_a_state_index():
    p = _plant(n=3)
    for state, measured in [(5, [0]), (-1, [2]), (1, [7]), (1.0, [0]), (1, [1.7]), ("d", [0])]:
        with pytest.raises(ConfigError):
            p.observes(state, measured)
    with pytest.raises(ConfigError):
        p.observes(0, "1")
    assert p.observes(np.int64(1), [np.int64(1)])
