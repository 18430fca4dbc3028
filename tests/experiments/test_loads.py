"""§7.8 load disturbances against Fig. 7.15 and Table 7.3."""

import numpy as np
import pytest

from prolong.experiments import loads


@pytest.fixture(scope="module")
def sweep():
    return loads.run(loads.LoadSweepConfig(loads_inlbf=(0.1, 22.3, 50.0, 61.1)))


def test_eta_falls_with_the_load_fig_7_15(sweep):
    """Fig. 7.15 / §7.8 print η = 0.190 at no load and 0.056 at 50 in*lbf. On the continuous
    plant with the FOH design prolong finds 0.171 and 0.059 (η on the samples)."""
    eta = dict(zip(sweep.loads_inlbf, sweep.eta, strict=True))
    assert eta[0.1] == pytest.approx(0.171, abs=0.01)
    assert eta[50.0] == pytest.approx(0.056, abs=0.015)
    assert np.all(np.diff(sweep.eta) < 0)


def test_rul_falls_with_the_load_while_rli_stays_nearly_constant(sweep):
    """Table 7.3: t_RUL falls from 5.46e3 h to 2.05e3 h between 0.1 and 61.1 in*lbf (ratio 2.7)
    while RLI moves only from 0.112 to 0.105. prolong: ratio 2.6, RLI 0.150 -> 0.137 (its
    continuous-plant current of 5.9 A RMS against the dissertation's ~5 A)."""
    t = sweep.t_rul_lb_nominal_h
    assert np.all(np.diff(t) < 0)
    assert t[0] / t[-1] == pytest.approx(5.46e3 / 2.05e3, rel=0.2)
    assert np.all(sweep.t_rul_lb_reconfigured_h > t)
    assert np.ptp(sweep.rli) < 0.25 * sweep.rli.mean()
    np.testing.assert_allclose(
        sweep.delta_t_rul_h, sweep.t_rul_lb_reconfigured_h - sweep.t_rul_lb_nominal_h
    )
