"""The two-time-scale scheme against the continuous truth (issue 26): the loop run from rest
and cold through every sample of a time-compressed life, the plant drifting, the thermal
state and the damage integrated exactly. The bounds here are the ones docs/missions.md
states."""

import dataclasses

import numpy as np
import pytest

from prolong.bench import default_mission_case, hot_mission_case
from prolong.simulation.continuous import (
    compressed,
    continuous_mission,
    scheme_against_continuous,
)


def test_the_default_case_is_within_a_hundredth_of_a_percent_from_cold():
    check = scheme_against_continuous(*default_mission_case(), t_end_h=10.0)
    assert abs(check.error) <= 1e-4
    assert check.periods > 5000 and check.windows < 80  # the truth costs 100x the scheme


def test_the_hot_case_is_within_a_tenth_of_a_percent_from_cold():
    setup, truth = hot_mission_case()  # the bench's (a life of 1.84 h: 2.3e-4), cut 5x more
    check = scheme_against_continuous(setup, compressed(truth, 5.0), t_end_h=20.0)
    assert abs(check.error) <= 1e-3
    assert check.rate_growth >= 20.0  # the hot case: the rate grows >= 20x


def test_the_warm_up_and_the_lag_are_what_the_scheme_had_missed():
    """Without the warm-up's damage and the lag the scheme is off by the thermal time
    constant's share of the life: the corrections are real, not tuned."""
    from prolong.simulation import missions as m

    setup, truth = default_mission_case()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(m, "warm_up_damage", lambda *a, **k: 0.0)
        cold = scheme_against_continuous(setup, truth, t_end_h=10.0)
    fault = truth.fault
    tau_share = fault.tau_s / 3600.0 / cold.continuous_h
    assert cold.error < -0.2 * tau_share  # it dies too early by a part of tau


def test_a_wear_fault_without_temperature_runs_continuously_too():
    """The ball screw's power-law wear: no thermal state, the rate of each period from its
    samples; the scheme agrees to 0.1 %."""
    from prolong.app.missions import mission_setup
    from prolong.app.scenario import load_scenario

    setup = mission_setup(load_scenario("examples/ball_screw/scenario.toml"))
    truth = setup.population.draw(np.random.default_rng(0))
    fast = compressed(truth, 2e4)
    check = scheme_against_continuous(setup, fast, t_end_h=5.0)
    assert abs(check.error) <= 1e-3


def test_compression_refuses_what_it_cannot_speed_up():
    from prolong.errors import ConfigError

    setup, truth = default_mission_case()
    odd = dataclasses.replace(truth, fault=object())
    with pytest.raises(ConfigError, match="compress"):
        compressed(odd, 10.0)
    with pytest.raises(ConfigError, match="periods"):
        continuous_mission(setup, truth, t_end_h=1e6)
