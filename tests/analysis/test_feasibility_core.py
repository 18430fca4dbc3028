"""Fig. 7.1's flow from objects (#25 item 3): prolong.analysis.feasibility.assess_feasibility
on a plant built in Python, against python-control's frequency response and against its
own recommendation run."""

import dataclasses

import control
import numpy as np
import pytest

from prolong.analysis.feasibility import RunConditions, assess_feasibility, rho_high_run
from prolong.control import SetpointLimits
from prolong.control.builder import setpoint_mpc
from prolong.errors import ConfigError
from prolong.prognostics import FaultPHM, PowerLawWear
from prolong.simulation import Sine
from prolong.systems import LinearPlant, PlantRoles, System


def _motor(extra_state: bool = False):
    """The UMich CTMS motor in a PD position loop (docs/api.md); with ``extra_state`` a
    fourth state the set-point never reaches (a decoupled, decaying mode)."""
    J, b, K, R, L, Kp, Kd = 0.01, 0.1, 0.01, 1.0, 0.5, 5.0, 0.5
    A = np.array([[0, 1, 0], [0, -b / J, K / J], [-Kp / L, -(K + Kd) / L, -R / L]], float)
    B = np.array([[0], [0], [Kp / L]], float)
    names = ("theta", "omega", "i")
    if extra_state:
        A = np.block([[A, np.zeros((3, 1))], [np.zeros((1, 3)), -np.ones((1, 1))]])
        B = np.vstack([B, [[0.0]]])
        names = (*names, "z")
    n = len(names)
    plant = LinearPlant(
        A=A,
        B_r=B,
        B_v=np.zeros((n, 0)),
        C=np.eye(n),
        D_v=np.zeros((n, 0)),
        state_names=names,
        reference_names=("r",),
        disturbance_names=(),
    )
    return System(name="motor", plant=plant, roles=PlantRoles(tracked="theta"))


def _loop(system, driver="i"):
    wear = PowerLawWear(driver=driver, k_per_s=1e-9, exponent=2.0)
    phm = FaultPHM(modes=(wear,), state_names=system.plant.state_names, error=0.0)
    mpc = setpoint_mpc(
        system,
        Ts=0.01,
        horizon=20,
        hold="foh",
        limits=SetpointLimits.symmetric(1.0, 0.05, 0.0125),
        weights={driver: 1.0},
        state_max={driver: 2.0},
    )
    return mpc, phm


def test_the_reach_is_the_frequency_response_python_control_computes():
    system = _motor()
    mpc, phm = _loop(system)
    ref = Sine(amplitude=0.3, frequency_hz=0.5)
    out = assess_feasibility(system, ref, mpc, phm, RunConditions(t_mission_h=1.0))
    sys = control.ss(system.plant.A, system.plant.B_r, np.eye(3), np.zeros((3, 1)))
    resp = control.frequency_response(sys, [2 * np.pi * 0.5])
    gain = float(np.abs(np.asarray(resp.complex).reshape(3, -1)[2, 0]))
    (reach,) = out.reach
    np.testing.assert_allclose(reach.gain, gain, rtol=1e-9)
    np.testing.assert_allclose(reach.driver_change, gain * 0.05, rtol=1e-9)
    np.testing.assert_allclose(out.du_authority, 0.05 / 0.3, rtol=1e-12)
    assert out.rul_stabilizable


def test_a_driver_the_setpoint_cannot_move_is_not_rul_controllable():
    system = _motor(extra_state=True)
    mpc, phm = _loop(system, driver="z")
    ref = Sine(amplitude=0.3, frequency_hz=0.5)
    # the decoupled state stays at 0: its wear is nil, so any mission is met without help
    out = assess_feasibility(system, ref, mpc, phm, RunConditions(t_mission_h=1.0))
    assert not out.rul_controllable and out.reach[0].gain == 0.0
    assert "none could help" in out.reason


def test_the_recommended_du_max_meets_the_mission_and_five_percent_less_does_not():
    system = _motor()
    mpc, phm = _loop(system)
    ref = Sine(amplitude=0.3, frequency_hz=0.5)
    base = rho_high_run(system, ref, mpc, phm, RunConditions(t_mission_h=1.0))
    g = base.prognostics
    # a mission halfway between what rho high buys now and twice that extension
    mission = g.t_rul_lb_reconfigured_h + 0.5 * g.delta_t_rul_h
    run = RunConditions(t_mission_h=mission)
    out = assess_feasibility(system, ref, mpc, phm, run, tolerance=0.01)
    assert not out.feasible and out.du_max_needed is not None
    assert out.du_max_needed > 0.05
    meets = rho_high_run(system, ref, mpc, phm, run, du_max=out.du_max_needed)
    short = rho_high_run(system, ref, mpc, phm, run, du_max=0.95 * out.du_max_needed)
    assert meets.prognostics.t_rul_lb_reconfigured_h >= mission
    assert short.prognostics.t_rul_lb_reconfigured_h < mission
    assert mpc.limits.du_max == 0.05  # the caller's controller is left as it was


@pytest.mark.parametrize("tolerance", [0.0, 1.0, -1.0, float("nan"), "x"])
def test_a_tolerance_outside_the_unit_interval_is_refused(tolerance):
    system = _motor()
    mpc, phm = _loop(system)
    with pytest.raises(ConfigError, match="tolerance"):
        assess_feasibility(
            system, Sine(0.3, 0.5), mpc, phm, RunConditions(t_mission_h=1.0), tolerance=tolerance
        )


def test_what_assess_feasibility_refuses_of_its_run_and_its_sensors():
    """The hostile review of #27: a run whose life is not a number, a law without a name,
    measured states given as an array or a generator (accepted), or as a text."""
    system = _motor()
    mpc, phm = _loop(system)
    ref = Sine(0.3, 0.5)
    run = RunConditions(t_mission_h=1e6)  # the production loop alone misses it
    real = rho_high_run(system, ref, mpc, phm, run)

    def with_life(v):
        p = dataclasses.replace(real.prognostics, t_rul_lb_reconfigured_h=v)
        return lambda d: dataclasses.replace(real, prognostics=p)

    for bad in (float("nan"), -5.0):
        with pytest.raises(ConfigError, match="a life is a number"):
            assess_feasibility(system, ref, mpc, phm, run, supervised=with_life(bad), law="x")
    with pytest.raises(ConfigError, match="non-empty"):
        assess_feasibility(system, ref, mpc, phm, run, supervised=with_life(1.0), law=" ")
    assert RunConditions(t_mission_h=1.0, measured=np.array(["i", "theta"])).measured == (
        "i",
        "theta",
    )
    assert RunConditions(t_mission_h=1.0, measured=(x for x in ["i"])).measured == ("i",)
    for bad in ("i", np.array([]), [], ["i", "i"], [3]):
        with pytest.raises(ConfigError, match="measured"):
            RunConditions(t_mission_h=1.0, measured=bad)
    with pytest.raises(ConfigError, match="not states"):
        assess_feasibility(
            system, ref, mpc, phm, RunConditions(t_mission_h=1.0, measured=["current"])
        )
    # measured from theta alone: i is observable, not measured, and the text says a
    # mission would need it measured
    seen = assess_feasibility(
        system, ref, mpc, phm, RunConditions(t_mission_h=1.0, measured=["theta"])
    )
    assert seen.rul_observable and not seen.reach[0].measured
    assert "a mission needs it measured" in seen.observability
