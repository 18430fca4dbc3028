"""The tiers of §4.2 from objects (#25 item 3): prolong.supervision.tiers.run_tiers with
channels that simulate themselves (stage_runner), and its refusals."""

import dataclasses

import numpy as np
import pytest

from prolong.analysis.reconfiguration import compare_reconfiguration, stage_runner
from prolong.control import SetpointLimits
from prolong.control.builder import setpoint_mpc
from prolong.errors import ConfigError
from prolong.prognostics import FaultPHM, PowerLawWear
from prolong.simulation import Sine
from prolong.simulation.references import scaled
from prolong.supervision.phases import Phase
from prolong.supervision.tiers import Channel, MissionPhase, run_tiers
from prolong.systems import LinearPlant, PlantRoles, System


@pytest.fixture(scope="module")
def loop():
    J, b, K, R, L, Kp, Kd = 0.01, 0.1, 0.01, 1.0, 0.5, 5.0, 0.5
    plant = LinearPlant(
        A=[[0, 1, 0], [0, -b / J, K / J], [-Kp / L, -(K + Kd) / L, -R / L]],
        B_r=[[0], [0], [Kp / L]],
        B_v=np.zeros((3, 0)),
        C=np.eye(3),
        D_v=np.zeros((3, 0)),
        state_names=("theta", "omega", "i"),
        reference_names=("r",),
        disturbance_names=(),
    )
    system = System(name="motor", plant=plant, roles=PlantRoles(tracked="theta"))
    wear = PowerLawWear(driver="i", k_per_s=2e-8, exponent=3.0)
    phm = FaultPHM(modes=(wear,), state_names=plant.state_names, error=0.0)
    mpc = setpoint_mpc(
        system,
        Ts=0.01,
        horizon=20,
        hold="foh",
        limits=SetpointLimits.symmetric(1.0, 0.05, 0.0125),
        weights={"i": 1.0},
        state_max={"i": 2.0},
    )
    return system, mpc, phm


STAGE = {"duration_s": 6.0, "steady_from_s": 2.0, "rho": 1e3}
REF = Sine(amplitude=0.3, frequency_hz=0.5)


def _channel(loop, name, damage, T, **kw):
    system, mpc, phm = loop
    run = stage_runner(system, mpc, phm, t_mission_h=T, initial_damage=damage, **STAGE)
    return Channel(name=name, run=run, phm=phm, setpoint_max=1.0, initial_damage=damage, **kw)


def _phases(*fractions):
    return [
        MissionPhase(Phase(name=f"p{i}", fraction=f, priority=i + 1, min_scale=0.5), REF)
        for i, f in enumerate(fractions)
    ]


def _life(loop, share, damage, T):
    """One channel at ``share`` of the command on its own (effectiveness 1/2)."""
    system, mpc, phm = loop
    run = compare_reconfiguration(
        system, scaled(REF, share / 0.5), mpc, phm, t_mission_h=T, initial_damage=damage, **STAGE
    )
    return run.prognostics.t_rul_lb_reconfigured_h


def test_the_tiers_escalate_only_as_far_as_needed_and_the_result_holds_on_its_own(loop):
    healthy = _life(loop, 0.5, 0.0, 1.0)
    # a mission the healthy pair meets with the low-level tier: level "none" or
    # "reconfiguration", shares untouched
    easy = run_tiers(
        [_channel(loop, "a", 0.0, 0.5 * healthy), _channel(loop, "b", 0.0, 0.5 * healthy)],
        _phases(1.0),
        t_mission_h=0.5 * healthy,
        stage_s=6.0,
    )
    assert easy.level in ("none", "reconfiguration") and easy.mission_met
    assert [c.share for c in easy.channels] == [0.5, 0.5]
    # one channel aged: the shares move, and each channel at its new share meets the mission
    T = 0.8 * healthy
    out = run_tiers(
        [_channel(loop, "a", 0.0, T), _channel(loop, "b", 0.25, T)],
        _phases(1.0),
        t_mission_h=T,
        stage_s=6.0,
    )
    assert out.level == "redistribution" and out.mission_met, out.decisions
    a, b = out.channels
    assert b.share < 0.5 < a.share and a.share + b.share == pytest.approx(1.0)
    assert _life(loop, b.share, 0.25, T) >= T and _life(loop, a.share, 0.0, T) >= T
    assert out.effect_error_max < 1e-9  # the shares keep the commanded effect


def test_what_the_tiers_refuse(loop):
    T = 1000.0
    a, b = _channel(loop, "a", 0.0, T), _channel(loop, "b", 0.0, T)
    cases = [
        (lambda: ([a, a], _phases(1.0)), "same name"),
        (lambda: ([], _phases(1.0)), "Channel"),
        (lambda: (a, _phases(1.0)), "sequences"),
        (lambda: ([a, b], []), "MissionPhase"),
        (lambda: ([a, b], _phases(0.5, 0.4)), "sum"),
        (lambda: ([a, _channel(loop, "c", 0.0, T, share=0.5)], _phases(1.0)), "share"),
        (lambda: ([_channel(loop, "c", 1.0, T), b], _phases(1.0)), "initial_damage"),
        (lambda: ([_channel(loop, "c", 0.0, T, effectiveness=0.0), b], _phases(1.0)), "effect"),
        (lambda: ([_channel(loop, "c", 0.0, T, share=1e308), b], _phases(1.0)), "share"),
        (lambda: ([a, b], [MissionPhase(Phase(name="m", fraction=1.0), 3.0)]), "reference"),
        (lambda: ([a, b], [MissionPhase("m", REF)]), "Phase"),
    ]
    for make, words in cases:
        with pytest.raises(ConfigError, match=words):
            channels, phases = make()
            run_tiers(channels, phases, t_mission_h=T, stage_s=6.0)
    for bad in (0.0, -1.0, float("nan"), float("inf"), "x"):
        with pytest.raises(ConfigError, match="t_mission_h"):
            run_tiers([a, b], _phases(1.0), t_mission_h=bad, stage_s=6.0)
        with pytest.raises(ConfigError, match="stage_s"):
            run_tiers([a, b], _phases(1.0), t_mission_h=T, stage_s=bad)


def test_a_channel_whose_phm_is_not_its_plants_is_refused(loop):
    """The hostile review's case: a PHM with the plant's states in another order read the
    wrong columns and gave a life five times too long, silently."""
    system, mpc, phm = loop
    run = stage_runner(system, mpc, phm, t_mission_h=1.0, **STAGE)
    shuffled = FaultPHM(modes=phm.modes, state_names=("i", "omega", "theta"), error=0.0)
    with pytest.raises(ConfigError, match="PHM's states"):
        Channel(name="a", run=run, phm=shuffled, setpoint_max=1.0)
    with pytest.raises(ConfigError, match="phm must be a FaultPHM"):
        Channel(name="a", run=run, phm="x", setpoint_max=1.0)

    def garbage(phase, demand, reference):
        return 3

    c = Channel(name="a", run=garbage, phm=phm, setpoint_max=1.0)
    with pytest.raises(ConfigError, match="not a stage's run"):
        run_tiers([c], _phases(1.0), t_mission_h=1.0, stage_s=6.0)


def test_the_numbers_a_channel_and_its_run_share_must_agree(loop):
    """The newcomer's review: damage, mission and stage length were given two or three
    times and nothing checked they agree; shares not summing to 1 were normalized."""
    system, mpc, phm = loop
    T = 1000.0

    def channel(damage=0.0, run_damage=0.0, run_T=T, duration=6.0, **kw):
        run = stage_runner(
            system, mpc, phm, t_mission_h=run_T, initial_damage=run_damage,
            duration_s=duration, steady_from_s=2.0, rho=1e3,
        )  # fmt: skip
        return Channel(name="a", run=run, phm=phm, setpoint_max=1.0, initial_damage=damage, **kw)

    for c, words in [
        (channel(damage=0.4), "initial_damage"),
        (channel(run_T=2000.0), "t_mission_h"),
        (channel(duration=8.0), "duration_s"),
    ]:
        with pytest.raises(ConfigError, match=words):
            run_tiers([c], _phases(1.0), t_mission_h=T, stage_s=6.0)
    a = dataclasses.replace(channel(share=0.4), name="a")
    b = dataclasses.replace(channel(share=0.4), name="b")
    with pytest.raises(ConfigError, match="sum to 1"):
        run_tiers([a, b], _phases(1.0), t_mission_h=T, stage_s=6.0)
    for kw in ({"fraction": True}, {"priority": True}, {"name": 3}):
        with pytest.raises(ConfigError):
            Phase(**{"name": "p", "fraction": 1.0, **kw})


def _mission_life(loop, share, damage, T, phases, scales):
    """One channel's t_RUL(lb) over a mission, from single runs of each phase (no forecast,
    no tiers): each phase's damage rate is (H_lb - L0) / t_p, so 1 / Σ_p (f_p / t_p)."""
    system, mpc, phm = loop
    rate = 0.0
    for p, a in zip(phases, scales, strict=True):
        ref = scaled(p.reference, share / 0.5 * a)
        run = compare_reconfiguration(
            system, ref, mpc, phm, t_mission_h=T, initial_damage=damage, **STAGE
        )
        rate += p.phase.fraction / run.prognostics.t_rul_lb_reconfigured_h
    return 1.0 / rate


def test_mission_adaptation_finds_the_least_scale_that_meets(loop):
    """#27: the scale is the largest that meets on simulated lives (the supervisors engaged
    at the shares tried), within 1 %: the plan meets on runs of its own, and 1 % less
    adaptation does not (the two-rudder case also runs the tiers held there)."""
    phases = [
        MissionPhase(Phase(name="cruise", fraction=0.6, priority=1), REF),
        MissionPhase(
            Phase(name="train", fraction=0.4, priority=2, min_scale=0.5),
            Sine(amplitude=0.4, frequency_hz=0.5),
        ),
    ]
    T = 0.9 * _life(loop, 0.5, 0.0, 1.0)

    channels = [_channel(loop, "a", 0.0, T), _channel(loop, "b", 0.4, T)]
    out = run_tiers(channels, phases, t_mission_h=T, stage_s=6.0)
    assert out.level == "mission_adaptation" and out.mission_met, out.decisions
    cruise, train = out.scales
    assert cruise == 1.0 and 0.5 < train < 1.0
    lives = [
        _mission_life(loop, c.share, c.initial_damage, T, phases, out.scales) for c in out.channels
    ]
    assert min(lives) >= T
    np.testing.assert_allclose(lives, [c.t_rul_lb_h for c in out.channels], rtol=1e-6)
    # the smallest margin is within the search's tolerance of the mission
    assert min(lives) / T - 1.0 < 0.005
    # 1 % less adaptation: at the plan's shares both channels miss, so no split near it
    # meets (the channel given less would need more life, the other has none to spare)
    less = [1.0, 1.01 * train]
    assert all(
        _mission_life(loop, c.share, c.initial_damage, T, phases, less) < T for c in out.channels
    )
    searched = [d.reason for d in out.decisions if d.action == "scales"]
    assert len(searched) == 1 and "channel runs" in searched[0]


def test_a_channel_with_no_share_is_refused_before_anything_runs(loop):
    with pytest.raises(ConfigError, match="share must be a finite number > 0"):
        _channel(loop, "a", 0.0, 1.0, share=0.0)
