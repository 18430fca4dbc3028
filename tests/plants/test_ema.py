"""The X-38 EMA of Appendix D against the dissertation's printed numbers and hand derivations."""

from dataclasses import fields

import numpy as np
import pytest

from prolong.errors import ConfigError
from prolong.plants import EMAParameters, ema_matrices, ema_plant, sample_parameters

P = EMAParameters()


def test_table_d1_units_and_uncertainties():
    assert EMAParameters.unit("k_t") == "in*lbf/A"
    assert EMAParameters.uncertainty("J_m") == pytest.approx(0.20)
    assert EMAParameters.uncertainty("k_cs") == 0.0
    assert set(EMAParameters.uncertain_fields()) == {
        "b_l",
        "b_m",
        "k_e",
        "k_t",
        "J_l",
        "J_m",
        "L_tt",
        "R_tt",
    }
    for f in fields(EMAParameters):
        assert f.metadata["unit"] and f.metadata["description"]
    with pytest.raises(ConfigError, match="EMAParameters.J_m must be > 0"):
        EMAParameters(J_m=0.0)


def test_steady_state_per_rad_is_0_8_0_1_0():
    """§7.2.3.1, eq. (7.5): x̄ = [0 8 0 1 0]ᵀ θ_ref (theta_m = k5 theta_ref, k5 = 8)."""
    per_rad, _ = ema_plant().steady_state_gains()
    np.testing.assert_allclose(per_rad[:, 0], [0, 8, 0, 1, 0], atol=1e-9)


def test_load_column_of_7_19():
    """Load column of (7.19) and what Table D.1 implies.

    Hand derivation at equilibrium (rows 1, 3, 5 of (D.1) with omega = 0):
    row 5: theta_l = theta_m N_cl/N_cm ... = theta_m / 8 - T / k_cs;
    row 3: k_t i_m = k_cs theta_m / 64 - k_cs theta_l / 8 = T / 8  ->  i_m = T / (8 k_t);
    row 1: theta_m = 8 theta_ref - (R_tt + k1 k2) i_m / (k1 k3 k4).
    """
    _, per_load = ema_plant().steady_state_gains()
    g = per_load[:, 0]
    i_hand = 1.0 / (8 * P.k_t)
    th_m = -(P.R_tt + P.k1 * P.k2) * i_hand / (P.k1 * P.k3 * P.k4)
    th_l = th_m / 8 - 1.0 / P.k_cs
    np.testing.assert_allclose(g, [i_hand, th_m, 0, th_l, 0], rtol=1e-9, atol=1e-15)
    # (7.19) prints 1.51e-1 A and -1.10e-3 rad per in*lbf: both hold to the printed digits
    assert g[0] == pytest.approx(1.51e-1, rel=5e-3)
    assert g[1] == pytest.approx(-1.10e-3, rel=1.5e-2)
    # theta_l: Table D.1 gives -1.39e-4 rad per in*lbf; (7.19)'s printed -1.00e-4 does not hold
    assert g[3] == pytest.approx(-1.39e-4, rel=5e-3)
    assert abs(g[3] - (-1.00e-4)) / 1.00e-4 > 0.35
    # §7.8: 50 in*lbf gives 7.56 A steady current
    assert 50 * g[0] == pytest.approx(7.56, abs=0.01)


def test_eigenvalues_stable_and_stiff():
    lam = ema_plant().eigenvalues()
    assert np.all(lam.real < 0)
    # the fastest mode is the current loop, ~ a11 = -(R_tt + k1 k2)/L_tt = -2.346e5 rad/s
    assert lam[0].real == pytest.approx(-2.335e5, rel=1e-3)
    assert lam[0].real == pytest.approx(-(P.R_tt + P.k1 * P.k2) / P.L_tt, rel=0.01)


def test_controllable_and_observable():
    """§7.2.1.1: controllable from theta_ref and observable (C_m = I, and from theta_l alone)."""
    plant = ema_plant()
    assert plant.is_controllable() and plant.is_observable()


def test_coefficients_d2_by_hand():
    A, B_r, B_v = ema_matrices(P)
    assert A[0, 0] == pytest.approx(-(0.378 + 1230 * 0.0754) / 3.97e-4)
    assert A[2, 3] == pytest.approx(4e5 / 8 / 1.6e-3)
    assert A[4, 3] == pytest.approx(-4e5 / 0.02)
    assert B_r[0, 0] == pytest.approx(1230 * 0.153 * 68.7 * 8 / 3.97e-4)
    assert B_v[4, 0] == pytest.approx(-1 / 0.02)


@pytest.mark.parametrize("dist", ["gaussian", "uniform"])
def test_samples_stay_in_the_95_percent_band(dist):
    rng = np.random.default_rng(7)
    batch = sample_parameters(rng, 20_000, distribution=dist)
    for f in fields(EMAParameters):
        nominal, band = getattr(P, f.name), f.metadata["uncertainty"]
        col = batch.column(f.name)
        if band == 0:
            assert np.all(col == nominal)
        else:
            rel = col / nominal - 1
            assert np.all(np.abs(rel) <= band + 1e-12)
            assert np.abs(rel).max() > 0.95 * band


def test_untruncated_gaussian_has_band_as_1_96_sigma():
    rng = np.random.default_rng(3)
    col = sample_parameters(rng, 200_000, truncate=False).column("J_m")
    rel = col / P.J_m - 1
    assert rel.std() == pytest.approx(0.20 / 1.96, rel=0.01)
    assert np.mean(np.abs(rel) <= 0.20) == pytest.approx(0.95, abs=0.003)


def test_batch_matrices_equal_one_at_a_time_and_draws_are_seeded():
    b1 = sample_parameters(np.random.default_rng(5), 4)
    b2 = sample_parameters(np.random.default_rng(5), 4)
    np.testing.assert_array_equal(b1.values, b2.values)
    A, B_r, B_v = ema_matrices(b1)
    assert A.shape == (4, 5, 5) and B_r.shape == (4, 5, 1)
    for s in range(4):
        As, Brs, Bvs = ema_matrices(b1.at(s))
        np.testing.assert_array_equal(A[s], As)
        np.testing.assert_array_equal(B_v[s], Bvs)
    with pytest.raises(ConfigError, match="size must be a positive integer"):
        sample_parameters(np.random.default_rng(0), 0)


def test_ramp_current_fig_7_3():
    """Fig. 7.3 / §7.2.3.2 print 1.8 A of motor current per rad/s of ramp slope.

    Hand derivation: on a steady ramp of slope s every speed is constant (omega_m = 8 s,
    omega_l = s), so the motor torque k_t i_m balances the damping, b_m omega_m + b_l
    omega_l / N_cm: i_m = (8 b_m + b_l / 8) s / k_t = 0.596 s. Table D.1 gives 0.60 A, not
    1.8 A, per rad/s; the simulation agrees with the derivation.
    """
    from prolong.systems import simulate

    plant = ema_plant()
    t = np.arange(0.0, 0.5, 1e-4)
    x = simulate(plant, t, 10.0 * t)
    per_slope = (8 * P.b_m + P.b_l / 8) / P.k_t
    assert x[-1, 0] / 10.0 == pytest.approx(per_slope, rel=1e-4)
    assert per_slope == pytest.approx(0.596, abs=1e-3)
    assert abs(per_slope - 1.8) / 1.8 > 0.6
