"""The batched closed loop equals the single-plant closed loop, plant by plant."""

import numpy as np
import pytest

from prolong.control.guard import GuardedController
from prolong.errors import ConfigError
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
        assert res.mean_square[s] == pytest.approx(one.mean_square(0, 0.2), rel=1e-9)
    assert sum(res.counts.get(k, 0) for k in ("ok", "state_limit_relaxed")) == 3 * 30


def _dc_factory():
    from prolong.control.builder import setpoint_mpc
    from prolong.control.constraints import SetpointLimits
    from prolong.plants.dc_motor import dc_motor_system

    return GuardedController(
        setpoint_mpc(
            dc_motor_system(),
            Ts=0.01,
            horizon=10,
            hold="foh",
            limits=SetpointLimits.symmetric(320.0, 8.0, 1.0),
            weights={"z": 0.0, "omega": 0.0, "i": 1.0},
            state_max={"i": 8.0},
        )
    )


def test_batch_of_any_plant_reports_the_named_state():
    """Perturbed DC motors (another plant, two of its states unweighted) with a load vector."""
    from prolong.plants.dc_motor import DCMotorParameters, dc_motor_plant
    from prolong.simulation import ConstantLoad

    plants = [dc_motor_plant(DCMotorParameters(R=R)) for R in (1.0, 1.2, 1.4)]
    ref = Sine(100.0, 1.0, offset=200.0)
    load = ConstantLoad((0.35,))
    res = run_batch(
        plants,
        ref,
        duration=0.5,
        Ts=0.01,
        controller_factory=_dc_factory,
        rho=1e4,
        load=load,
        substeps=10,
        t_from=0.2,
        state="i",
    )
    assert res.state == 0
    for s, plant in enumerate(plants):
        one = run_closed_loop(
            plant,
            ref,
            duration=0.5,
            Ts=0.01,
            controller=_dc_factory(),
            rho=1e4,
            load=load,
            substeps=10,
        )
        np.testing.assert_allclose(res.x_k[s], one.x[::10], rtol=1e-9, atol=1e-9)
        assert res.mean_square[s] == pytest.approx(one.mean_square("i", 0.2), rel=1e-9)
    with pytest.raises(ConfigError, match="not a state of the plants"):
        run_batch(
            plants, ref, duration=0.1, Ts=0.01, controller_factory=_dc_factory, rho=1.0, state="q"
        )


def test_a_batch_with_an_impossible_parameter_is_a_named_error():
    from prolong.plants.ema import EMAParameterBatch

    batch = sample_parameters(np.random.default_rng(1), 2)
    bad = batch.values.copy()
    bad[1, batch.names.index("J_m")] = -1.0
    with pytest.raises(ConfigError, match="finite and positive"):
        run_batch(
            EMAParameterBatch(names=batch.names, values=bad),
            Sine(60 * DEG, 2.0),
            duration=0.1,
            Ts=0.02,
            controller_factory=_factory,
            rho=1e3,
        )


def test_a_batch_that_would_not_fit_in_memory_is_refused(monkeypatch):
    monkeypatch.setenv("PROLONG_MEMORY_BUDGET_GB", "0.0001")
    with pytest.raises(ConfigError, match="a batch of 50 plants x 500 samples.*memory budget"):
        run_batch(
            sample_parameters(np.random.default_rng(1), 50),
            Sine(60 * DEG, 2.0),
            duration=10.0,
            Ts=0.02,
            controller_factory=_factory,
            rho=1e3,
        )
