"""The vectorized RUL path gives the numbers of the straightforward one."""

import numpy as np
import pytest

from prolong.plants import ema_matrices, sample_parameters
from prolong.plants.ema_studies import rul_monte_carlo
from prolong.prognostics import WindingInsulationModel, life_under_periodic_duty_h, preset
from prolong.prognostics.batch import life_batch_h, sample_winding_parameters


def test_fft_orbit_equals_the_exact_one_period_map():
    p = preset("dissertation_table_7_3")
    M = 256
    t = np.arange(M) / M * 0.5
    rng = np.random.default_rng(3)
    prm = sample_winding_parameters(rng, 4, p)
    rows = np.array([(a * np.sin(4 * np.pi * t) + b) ** 2 for a, b in rng.uniform(2, 9, (4, 2))])
    fast = life_batch_h(rows, 0.5, 300.0, prm)
    for s in range(4):
        ps = type(p)(**{k: float(v[s]) for k, v in prm.items()})
        slow = life_under_periodic_duty_h(WindingInsulationModel(ps), rows[s], 0.5 / M, 300.0)
        assert fast[s] == pytest.approx(slow, rel=1e-6)


def test_monte_carlo_equals_a_loop_over_samples():
    p = preset("dissertation_table_7_3")
    res = rul_monte_carlo(np.random.default_rng(5), samples=20, params=p)
    rng = np.random.default_rng(5)  # the same draws, one sample at a time
    batch = sample_parameters(rng, 20)
    prm = sample_winding_parameters(rng, 20, p)
    for s in (0, 7, 19):
        A, B, _ = ema_matrices(batch.at(s))
        g = np.linalg.solve(2j * np.pi * 2.0 * np.eye(5) - A, B.astype(complex))[0, 0]
        amp = abs(g) * np.pi / 3
        ps = type(p)(**{k: float(v[s]) for k, v in prm.items()})
        i = amp * np.sin(2 * np.pi * 2.0 * np.arange(128) / 128 * 0.5)
        life = life_under_periodic_duty_h(WindingInsulationModel(ps), i**2, 0.5 / 128, 300.0)
        assert res.lives_h[s] == pytest.approx(life, rel=1e-5)
    assert res.estimate.t_lb < np.median(res.lives_h) < res.estimate.t_ub


def test_fleet_rul_of_any_plant_and_fault_equals_the_closed_form():
    """Ball screws of varying stiffness wearing by the power law: each life is the
    frequency-response sinusoid's closed form (tests/_independent.py)."""
    from prolong.analysis.rul_mc import fleet_rul
    from prolong.plants.ball_screw import BallScrewParameters, ball_screw_fault, ball_screw_plant
    from tests._independent import power_law_life_h, sine_response

    plants = [ball_screw_plant(BallScrewParameters(k_s=k)) for k in (1.0e8, 1.5e8, 2.0e8)]
    fault = ball_screw_fault()
    res = fleet_rul(
        plants, fault, frequency_hz=2.0, amplitude=0.03, offset=0.15, load=[500.0], points=2000
    )
    for s, p in enumerate(plants):
        dc, c = sine_response(
            p.A, p.B_r, p.B_v, 2, offset=0.15, amplitude=0.03, frequency_hz=2.0, v=[500.0]
        )
        assert res.lives_h[s] == pytest.approx(
            power_law_life_h(dc, c, 2.0, k_per_s=fault.k_per_s, exponent=3.0), rel=1e-4
        )
    assert res.estimate.t_lb <= np.median(res.lives_h) <= res.estimate.t_ub
