"""The worked systems under examples/: each against an independent computation."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

from prolong.app import load_scenario, run_scenario
from tests._independent import arrhenius_life_h, power_law_life_h, rms, sine_response

EXAMPLES = Path(__file__).parents[1] / "examples"


def test_dc_motor_example_against_its_physics():
    """The speed loop written out from its three equations (not from prolong.plants)."""
    path = EXAMPLES / "dc_motor" / "scenario.toml"
    data = tomllib.loads(path.read_text())
    p = {"L": 2.5e-3, "b": 1.0e-4, **data["plant"]["parameters"]}
    R, L, k, J, b, Kp, Ki = (p[n] for n in ("R", "L", "k", "J", "b", "Kp", "Ki"))
    # L di/dt = -R i - k w + Kp (r - w) + Ki z;  J dw/dt = k i - b w - T;  dz/dt = r - w
    A = np.array([[-R / L, -(k + Kp) / L, Ki / L], [k / J, -b / J, 0.0], [0.0, -1.0, 0.0]])
    B_r, B_v = np.array([Kp / L, 0.0, 1.0]), np.array([[0.0], [-1.0 / J], [0.0]])
    ref, f = data["reference"], data["fault"]
    dc, c = sine_response(
        A,
        B_r,
        B_v,
        0,
        offset=ref["offset"],
        amplitude=ref["amplitude"],
        frequency_hz=ref["frequency_hz"],
        v=[data["load"]["T_load"]],
    )
    T_c = 155.0 + 273.15  # class F: 20,000 h at T_c, half at T_c + 10 K
    act = np.log(2.0) * T_c * (T_c + 10.0) / 10.0
    c0 = 20_000.0 * 3600.0 / np.exp(act / T_c)
    life = arrhenius_life_h(
        dc,
        c,
        ref["frequency_hz"],
        tau_s=f["tau_s"],
        gain=f["gain_K_per_unit2"],
        activation_K=act,
        c0_s=c0,
        ambient_K=f["ambient_K"],
    )
    out = run_scenario(load_scenario(path))
    assert out.metrics.rms_driver_nominal == pytest.approx(rms(dc, c), rel=2e-3)
    assert out.prognostics.t_rul_lb_nominal_h == pytest.approx(life, rel=5e-3)
    assert not out.prognostics.mission_met_nominal and out.prognostics.mission_met
    assert out.constraints.ok
    np.testing.assert_allclose(out.scenario.system.plant.A, A, rtol=1e-15)


def test_ball_screw_example_is_the_registered_plant_and_matches_its_frequency_response():
    from prolong.plants.ball_screw import ball_screw_fault, ball_screw_plant

    path = EXAMPLES / "ball_screw" / "scenario.toml"
    data = tomllib.loads(path.read_text())
    plant = ball_screw_plant()
    np.testing.assert_array_equal(np.array(data["plant"]["A"]), plant.A)
    np.testing.assert_array_equal(np.array(data["plant"]["B_r"]), plant.B_r)
    assert data["fault"]["k_per_s"] == ball_screw_fault().k_per_s
    ref = data["reference"]
    F = data["plant"]["states"].index("F")
    dc, c = sine_response(
        data["plant"]["A"],
        data["plant"]["B_r"],
        data["plant"]["B_v"],
        F,
        offset=ref["offset"],
        amplitude=ref["amplitude"],
        frequency_hz=ref["frequency_hz"],
        phase=np.deg2rad(ref["phase_deg"]),
        v=[data["load"]["F_ext"]],
    )
    life = power_law_life_h(
        dc, c, ref["frequency_hz"], k_per_s=data["fault"]["k_per_s"], exponent=3.0
    )
    out = run_scenario(load_scenario(path))
    assert out.metrics.rms_driver_nominal == pytest.approx(rms(dc, c), rel=2e-3)
    assert out.prognostics.t_rul_lb_nominal_h == pytest.approx(life, rel=5e-3)
    assert not out.prognostics.mission_met_nominal and out.prognostics.mission_met
    assert out.constraints.ok
    # the MPC trades tracking for force: less RMS force, at most du_max more error
    assert out.metrics.rms_driver_reconfigured < out.metrics.rms_driver_nominal
    assert (
        out.metrics.tracking_error_max
        <= out.metrics.tracking_error_max_nominal + data["constraints"]["du_max"]
    )
