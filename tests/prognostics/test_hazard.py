"""RUL definitions 2.5-2.10 and the metrics RLI (5.39), PUI (5.40)."""

import numpy as np
import pytest

from prolong.errors import ConfigError
from prolong.prognostics import (
    HazardZone,
    RULStatus,
    confidence_level,
    crossing_time,
    delta_t_rul,
    failure_probability,
    pui,
    rli,
    rul_from_bounds,
    rul_from_samples,
)
from prolong.prognostics.hazard import RULEstimate


def test_crossing_time_interpolates_and_reports_never():
    t = np.linspace(0, 10, 11)
    y = np.stack([0.1 * t, 0.05 * t, 0.5 + 0 * t])
    tc = crossing_time(t, y, 0.45)
    np.testing.assert_allclose(tc, [4.5, 9.0, 0.0])
    assert crossing_time(t, 0.01 * t, 1.0) == np.inf


def test_sample_rul_is_the_failure_time_quantile_for_a_sharp_threshold():
    """L_s(t) = t / T_s fails at T_s; t_RUL(lb/ub) are the beta and 1-beta quantiles of T_s."""
    rng = np.random.default_rng(0)
    T_s = rng.lognormal(np.log(5000.0), 0.3, 4000)
    t = np.linspace(0, 30000, 30001)
    L = t[None, :] / T_s[:, None]
    est = rul_from_samples(t, L, HazardZone(1.0, 1.0), beta=0.05)
    # min t with F(t) >= beta is the inverted-CDF quantile; tolerance: one grid step
    assert est.t_lb == pytest.approx(np.quantile(T_s, 0.05, method="inverted_cdf"), abs=1.0)
    assert est.t_ub == pytest.approx(np.quantile(T_s, 0.95, method="inverted_cdf"), abs=1.0)
    assert est.confidence_level == pytest.approx(0.90)
    assert est.width == pytest.approx(est.t_ub - est.t_lb)


def test_uniform_hazard_zone_single_trajectory():
    """One trajectory L = t / 100 and a threshold uniform on [0.8, 1.2]:
    P(failed by t) = (t/100 - 0.8) / 0.4, so beta = 0.1 is reached at t = 84 and 0.9 at 116."""
    t = np.linspace(0, 200, 2001)
    est = rul_from_samples(t, t / 100.0, HazardZone(0.8, 1.2), beta=0.1)
    assert est.t_lb == pytest.approx(84.0, abs=1e-9)
    assert est.t_ub == pytest.approx(116.0, abs=1e-9)
    cumulative, in_zone = failure_probability(np.atleast_2d(t / 100.0), HazardZone(0.8, 1.2))
    assert cumulative[1000] == pytest.approx(0.5)
    assert in_zone[1000] == 1.0 and in_zone[1500] == 0.0  # (2.2) read literally


def test_beyond_horizon_and_bad_beta():
    t = np.linspace(0, 10, 11)
    est = rul_from_samples(t, 0.01 * t, HazardZone(1.0, 1.0))
    assert est.status is RULStatus.BEYOND_HORIZON and est.t_lb == np.inf
    with pytest.raises(ConfigError, match=r"beta must lie in \(0, 0.5\)"):
        rul_from_samples(t, 0.01 * t, HazardZone(1.0, 1.0), beta=0.6)
    with pytest.raises(ConfigError, match="H_lb <= H_ub"):
        HazardZone(1.0, 0.5)
    assert confidence_level(0.025) == pytest.approx(0.95)


def test_deterministic_bounds_fig_5_2():
    t = np.linspace(0, 1000, 100001)
    est = rul_from_bounds(t, t / 400.0, t / 600.0, HazardZone(0.9, 1.1))
    assert est.t_lb == pytest.approx(360.0, abs=1e-6)
    assert est.t_ub == pytest.approx(660.0, abs=1e-6)
    with pytest.raises(ConfigError, match="swap"):
        rul_from_bounds(t, t / 600.0, t / 400.0, HazardZone(1.0, 1.0))


def test_metrics_against_section_7_7_1():
    """§7.7.1 prints Δt_RUL = 617.8 h, ε = 5393 h, ε* = 5003 h, RLI = 0.116, PUI = -0.080.

    Table 7.3 gives t_RUL = 5.46e3 h at (near) zero load. From those, (5.39) gives
    RLI = 617.8 / 5460 = 0.113, and (5.40) gives PUI = (5003 - 5393) / 5393 = -0.072: the
    printed PUI (-0.080) does not follow from the printed widths. Both are recorded here.
    """
    before = RULEstimate(t_lb=5460.0, t_ub=5460.0 + 5393.0, beta=np.nan, status=RULStatus.OK)
    after = RULEstimate(
        t_lb=5460.0 + 617.8, t_ub=5460.0 + 617.8 + 5003.0, beta=np.nan, status=RULStatus.OK
    )
    assert delta_t_rul(before, after) == pytest.approx(617.8)
    assert rli(before, after) == pytest.approx(0.113, abs=5e-4)
    assert abs(rli(before, after) - 0.116) > 0.002  # the printed RLI needs t_RUL = 5,326 h
    assert pui(before, after) == pytest.approx(-0.0723, abs=5e-4)
    assert abs(pui(before, after) - (-0.080)) > 0.005
