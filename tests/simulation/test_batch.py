"""The batched closed loop equals the single-plant closed loop, plant by plant."""

import numpy as np
import pytest

from prolong.control.guard import GuardedController
from prolong.experiments._common import mpc
from prolong.plants import ema_plant, sample_parameters
from prolong.simulation import Sine, run_closed_loop
from prolong.simulation.batch import run_batch

DEG = np.pi / 180


def _factory():
    return GuardedController(mpc("foh", current_limit=True))


def _load(t):
    return np.full(np.shape(t), 5.0)


@pytest.mark.parametrize("workers", [1, 2])
def test_batch_equals_one_plant_at_a_time(workers):
    batch = sample_parameters(np.random.default_rng(4), 3)
    ref = Sine(60 * DEG, 2.0)
    res = run_batch(
        batch,
        ref,
        duration=0.6,
        Ts=0.02,
        controller_factory=_factory,
        rho=1e3,
        load=_load,
        substeps=20,
        t_from=0.2,
        workers=workers,
    )
    for s in range(3):
        plant = ema_plant(batch.at(s))
        one = run_closed_loop(
            plant,
            ref,
            duration=0.6,
            Ts=0.02,
            controller=_factory(),
            rho=1e3,
            load=_load,
            substeps=20,
        )
        np.testing.assert_allclose(res.x_k[s], one.x[::20], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(res.delta_u_k[s], one.delta_u_k, rtol=1e-9, atol=1e-15)
        assert res.mean_square_state0[s] == pytest.approx(one.mean_square(0, 0.2), rel=1e-9)
    assert sum(res.counts.get(k, 0) for k in ("ok", "state_limit_relaxed")) == 3 * 30
