"""Any plant, any fault model, through the scenario file: checked against independent
computations (frequency response, closed-form periodic orbits) and for bad input."""

import json
import math
import textwrap
import tomllib

import numpy as np
import pytest

from prolong.app import load_scenario, parse_scenario, run_scenario
from prolong.errors import ConfigError
from tests._cli import prolong
from tests._independent import arrhenius_life_h, power_law_life_h, rms, sine_response

# A voice-coil positioner nobody tuned for prolong: mass m on a coil (force k_f i), a PD
# position loop commanding the coil current through a first-order current loop.
M, KF, C, TAU, KP, KD = 0.2, 2.0, 1.0, 0.002, 400.0, 30.0
A = [[0.0, 1.0, 0.0], [0.0, -C / M, KF / M], [-KP / TAU, -KD / TAU, -1.0 / TAU]]
B_R = [[0.0], [0.0], [KP / TAU]]
B_V = [[0.0], [-1.0 / M], [0.0]]
REF = dict(offset=0.002, amplitude=0.01, frequency_hz=1.5)
LOAD = 0.3  # N


def voice_coil(fault: str, extra: str = "") -> str:
    return textwrap.dedent(
        f"""
        [plant]
        model = "statespace"
        states = ["x", "v", "i"]
        A = {A}
        B_r = {B_R}
        B_v = {B_V}
        disturbances = ["F_load"]
        tracked = "x"
        units = {{ x = "m", v = "m/s", i = "A", F_load = "N", r = "m" }}

        [reference]
        kind = "sine"
        frequency_hz = {REF["frequency_hz"]}
        amplitude = {REF["amplitude"]}
        offset = {REF["offset"]}

        [load]
        F_load = {LOAD}

        [mpc]
        Ts = 0.005
        horizon = 10
        rho = 1.0e4

        [constraints]
        setpoint_max = 0.05
        du_max = 0.001
        rate_max = 0.0002

        [constraints.state_max]
        i = 3.0

        [prognostics]
        driver_error_bound = 0.0

        [simulation]
        duration_s = 3.0
        steady_from_s = 2.0
        {extra}
        {fault}
        """
    )


ARRHENIUS = dict(tau_s=30.0, gain=60.0, activation_K=11000.0, c0_s=2e-8, ambient_K=330.0)
ARRHENIUS_TOML = f"""
[fault]
model = "arrhenius_thermal"
driver = "i"
tau_s = {ARRHENIUS["tau_s"]}
gain_K_per_unit2 = {ARRHENIUS["gain"]}
activation_K = {ARRHENIUS["activation_K"]}
c0_s = {ARRHENIUS["c0_s"]}
ambient_K = {ARRHENIUS["ambient_K"]}
hazard = [1.0, 1.0]
"""


def _independent(state: int):
    return sine_response(A, B_R, B_V, state, v=[LOAD], **REF)


def test_statespace_arrhenius_agrees_with_the_frequency_response_and_periodic_orbit():
    s = parse_scenario(tomllib.loads(voice_coil(ARRHENIUS_TOML)))
    out = run_scenario(s)
    dc, c = _independent(2)
    assert out.metrics.rms_driver_nominal == pytest.approx(rms(dc, c), rel=0.02)
    life = arrhenius_life_h(dc, c, REF["frequency_hz"], **ARRHENIUS)
    assert out.prognostics.t_rul_lb_nominal_h == pytest.approx(life, rel=0.03)
    assert out.prognostics.t_rul_ub_nominal_h == out.prognostics.t_rul_lb_nominal_h
    assert out.constraints.ok and out.metrics.max_abs_delta_u <= 0.001 + 1e-12
    # the tracking error is measured on the tracked state x, not on a fixed index
    x = out.nominal.state("x")
    assert out.metrics.tracking_error_max_nominal == pytest.approx(np.abs(out.nominal.r - x).max())


def test_statespace_power_law_agrees_with_the_frequency_response():
    toml = voice_coil(
        '[fault]\nmodel = "power_law_wear"\ndriver = "i"\nk_per_s = 1e-9\nexponent = 3.0\n'
    )
    out = run_scenario(parse_scenario(tomllib.loads(toml)))
    dc, c = _independent(2)
    life = power_law_life_h(dc, c, REF["frequency_hz"], k_per_s=1e-9, exponent=3.0)
    assert out.prognostics.t_rul_lb_nominal_h == pytest.approx(life, rel=0.03)
    assert out.constraints.ok


def test_cli_json_for_any_plant_has_the_generic_keys(tmp_path):
    path = tmp_path / "vc.toml"
    path.write_text(voice_coil(ARRHENIUS_TOML))
    res = prolong("run", str(path), "--json", "--out", str(tmp_path / "o"))
    assert res.returncode == 0, res.stderr
    rep = json.loads(res.stdout)
    for key in (
        "eta rms_driver_nominal rms_driver_reconfigured max_abs_u max_abs_delta_u "
        "max_abs_delta_u_step constraint_violation t_rul_lb_nominal_h t_rul_ub_nominal_h "
        "t_rul_lb_reconfigured_h t_rul_ub_reconfigured_h rli pui mission_met rho_final"
    ).split():
        assert key in rep, key
    assert rep["pui"] is None and "PUI is undefined" in res.stderr  # eps_RUL = 0: no division
    assert rep["driver"] == "i" and rep["tracked"] == "x" and rep["units"]["setpoint"] == "m"
    assert "rms_current_nominal_A" not in rep  # one key set for every plant (schema 2)
    for name in ("reconfiguration.png", "life_consumed.png"):
        assert (tmp_path / "o" / name).stat().st_size > 10_000
    model = prolong("model", str(path), "--json")
    assert model.returncode == 0, model.stderr
    m = json.loads(model.stdout)
    np.testing.assert_allclose(m["A"], A)
    assert m["tracked"] == "x" and m["faults"][0]["driver"] == "i"


def test_two_fault_modes_report_the_first_to_fail():
    two = ARRHENIUS_TOML.replace("[fault]", "[[fault]]") + (
        '\n[[fault]]\nmodel = "power_law_wear"\nname = "coil_spring"\ndriver = "v"\nk_per_s = 1e-6\n'
    )
    out = run_scenario(parse_scenario(tomllib.loads(voice_coil(two))))
    assert [m.name for m in out.modes] == ["arrhenius_thermal", "coil_spring"]
    assert out.prognostics.t_rul_lb_nominal_h == min(m.t_rul_lb_nominal_h for m in out.modes)


def test_python_factory_plant_and_control_statespace(tmp_path):
    control = pytest.importorskip("control")
    (tmp_path / "myplant.py").write_text(
        textwrap.dedent(
            f"""
            import control
            import numpy as np

            def make(gain=1.0):
                A = np.array({A})
                B = np.hstack([np.array({B_R}) * gain, np.array({B_V})])
                return control.ss(A, B, np.eye(3), np.zeros((3, 2)), states=["x", "v", "i"],
                                  inputs=["r", "F_load"])
            """
        )
    )
    toml = voice_coil(ARRHENIUS_TOML).replace(
        textwrap.dedent(voice_coil("")).split("[reference]")[0].strip(),
        '[plant]\nmodel = "python"\nfactory = "myplant.py:make"\ntracked = "x"\nparameters = { gain = 1.0 }',
    )
    path = tmp_path / "s.toml"
    path.write_text(toml)
    via_factory = run_scenario(load_scenario(path))
    direct = run_scenario(parse_scenario(tomllib.loads(voice_coil(ARRHENIUS_TOML))))
    assert via_factory.metrics.rms_driver_nominal == pytest.approx(
        direct.metrics.rms_driver_nominal, rel=1e-12
    )
    # a python-control StateSpace is accepted wherever a LinearPlant is
    from prolong.simulation import Sine, run_closed_loop
    from prolong.systems import as_plant

    sys_ = control.ss(
        np.array(A), np.hstack([np.array(B_R), np.array(B_V)]), np.eye(3), np.zeros((3, 2))
    )
    res = run_closed_loop(sys_, Sine(amplitude=0.01, frequency_hz=1.5), duration=0.5, Ts=0.005)
    assert res.x.shape[1] == 3 and res.v.shape[1] == 1
    with pytest.raises(ConfigError, match="discrete-time"):
        as_plant(control.ss(0.5, 1.0, 1.0, 0.0, dt=0.1))
    from prolong.systems import discretize

    ours = discretize(sys_, 0.005, "zoh")
    theirs = control.c2d(sys_, 0.005, method="zoh")  # python-control's own discretization
    np.testing.assert_allclose(ours.Ad, theirs.A, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ours.Br0[:, 0], np.asarray(theirs.B)[:, 0], rtol=1e-9, atol=1e-12)


def test_ema_unit_keys_and_generic_keys_are_the_same_scenario():
    legacy = {
        "reference": {"amplitude_deg": 30.0},
        "load": {"torque_inlbf": 5.0},
        "constraints": {"du_max_deg": 4.0, "i_max_A": 18.0},
        "simulation": {"duration_s": 1.0, "steady_from_s": 0.5},
    }
    deg = math.pi / 180.0
    generic = {
        "reference": {"amplitude": 30.0 * deg},
        "load": {"T_load": 5.0},
        "constraints": {"du_max": 4.0 * deg, "state_max": {"i_m": 18.0}},
        "simulation": {"duration_s": 1.0, "steady_from_s": 0.5},
    }
    a, b = (run_scenario(parse_scenario(d)).to_json() for d in (legacy, generic))
    for key in ("eta", "rms_driver_reconfigured", "t_rul_lb_reconfigured_h", "max_abs_delta_u"):
        assert a[key] == b[key]


@pytest.mark.parametrize(
    ("plant", "fault", "message"),
    [
        ("A = [[1.0, 0.0], [0.0, -2.0]]", "", r"\[plant\] A: not Hurwitz \(eigenvalue 1"),
        ("A = [[0.0, 1.0], [0.0, -2.0]]", "", r"\[plant\] A: not Hurwitz \(eigenvalue 0"),
        ("A = [[-1.0, 0.0], [0.0]]", "", r"\[plant\] A = .*expected a 2 x 2 matrix"),
        (
            "A = [[-1.0, 0.0, 0.0], [0.0, -2.0, 0.0]]",
            "",
            r"\[plant\] A = .*got 2 rows|expected a 2 x 2",
        ),
        ('A = [[-1.0, "x"], [0.0, -2.0]]', "", r"\[plant\] A = .*entry \(0, 1\) = 'x'"),
        (
            'A = [[-1.0, 0.0], [0.0, -2.0]]\ntracked = "q"',
            "",
            r"\[plant\] tracked = 'q': not a state",
        ),
        (
            "A = [[-1.0, 0.0], [0.0, -2.0]]\nB_r = [1.0, 2.0, 3.0]",
            "",
            r"\[plant\] B_r = .*expected a 2 x 1",
        ),
        (
            'A = [[-1.0, 0.0], [0.0, -2.0]]\ndisturbances = ["w"]',
            "",
            r"\[plant\] B_v: required when",
        ),
        (
            'A = [[-1.0, 0.0], [0.0, -2.0]]\nunits = { q = "m" }',
            "",
            r"\[plant.units\] q = 'm': 'q' is not a signal",
        ),
        (
            "A = [[-1.0, 0.0], [0.0, -2.0]]",
            'driver = "q"',
            r"\[fault\] driver = 'q': not a state of the plant",
        ),
        (
            "A = [[-1.0, 0.0], [0.0, -2.0]]",
            "hazard = [2.0, 1.0]",
            r"\[fault\] hazard = \[2.0, 1.0\]: needs 0 < H_lb <= H_ub",
        ),
        (
            "A = [[-1.0, 0.0], [0.0, -2.0]]",
            "ambient_K = -1.0",
            r"\[fault\] ambient_K = -1.0: must lie in \(100, 1000\]",
        ),
        (
            "A = [[-1.0, 0.0], [0.0, -2.0]]",
            "colour = 3",
            r"unknown key \[fault\] colour = 3 for model 'arrhenius_thermal'",
        ),
    ],
)
def test_bad_plants_and_faults_are_one_line_errors_naming_the_key(plant, fault, message):
    base = textwrap.dedent(
        f"""
        [plant]
        model = "statespace"
        states = ["a", "b"]
        B_r = [[1.0], [1.0]]
        {"" if "tracked" in plant else 'tracked = "a"'}
        {plant}
        [reference]
        amplitude = 1.0
        [constraints]
        setpoint_max = 2.0
        du_max = 0.1
        rate_max = 0.05
        [fault]
        model = "arrhenius_thermal"
        tau_s = 1.0
        gain_K_per_unit2 = 1.0
        activation_K = 1000.0
        c0_s = 1.0
        {fault if fault.startswith("driver") else 'driver = "a"'}
        {fault if not fault.startswith("driver") else ""}
        """
    )
    if "B_r = [1.0, 2.0, 3.0]" in plant:
        base = base.replace("B_r = [[1.0], [1.0]]\n", "")
    with pytest.raises(ConfigError, match=message) as exc:
        parse_scenario(tomllib.loads(base))
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            {"plant": {"model": "spaceship"}},
            r"\[plant\] model = 'spaceship': unknown; choose one of",
        ),
        (
            {"plant": {"model": "python", "factory": "no_such_module:make", "tracked": "x"}},
            r"\[plant\] factory = 'no_such_module:make': cannot import 'no_such_module'",
        ),
        (
            {"plant": {"model": "python", "factory": "math:nope", "tracked": "x"}},
            r"'math' has no function 'nope'",
        ),
        (
            {
                "plant": {
                    "model": "python",
                    "factory": "math:sqrt",
                    "tracked": "x",
                    "parameters": {"x": -1},
                }
            },
            r"the factory raised TypeError",
        ),
        ({"plant": {"model": "python", "factory": "math:pi"}}, r"has no function 'pi'"),
        (
            {"plant": {"model": "python", "factory": "nocolon"}},
            r"expected 'package.module:function'",
        ),
        (
            {"plant": {"model": "dc_motor", "parameters": {"R": -1.0}}},
            r"\[plant\] parameters: DCMotorParameters.R must be > 0",
        ),
        (
            {"plant": {"model": "dc_motor", "parameters": {"Rq": 1.0}}},
            r"unknown key \[plant.parameters\] Rq",
        ),
        ({"load": {"T_lod": 1.0}}, r"unknown key \[load\] T_lod"),
        (
            {"plant": {"model": "statespace", "states": [], "A": [], "B_r": [], "tracked": "a"}},
            r"\[plant\] states = \[\]: needs at least one name",
        ),
        (
            {
                "plant": {
                    "model": "statespace",
                    "states": ["a"],
                    "A": [[-1.0]],
                    "B_r": [[0.0]],
                    "tracked": "a",
                }
            },
            r"\[plant\] B_r = \[\[0.0\]\]: all zero, the set-point moves nothing",
        ),
        (
            {"plant": {"model": "python", "factory": "sys:exit", "tracked": "x"}},
            r"the factory called sys.exit\(None\)",
        ),
        (
            {"mpc": {"weights": {"i_q": 1.0}}},
            r"\[mpc.weights\] i_q = 1.0: 'i_q' is not one of the plant's states",
        ),
        (
            {"constraints": {"state_max": {"i_m": -1.0}}},
            r"\[constraints.state_max\] i_m = -1.0: must be > 0",
        ),
        (
            {"constraints": {"i_max_A": 10.0, "state_max": {"i_m": 12.0}}},
            r"\[constraints\] i_max_A = 10.0: also given as \[constraints.state_max\] i_m",
        ),
        (
            {"reference": {"amplitude_deg": 10.0, "amplitude": 0.1}},
            r"amplitude_deg = 10.0: also given",
        ),
        (
            {"fault": {"model": "power_law_wear", "driver": "i_m"}},
            r"\[fault\] rated_driver: required",
        ),
        ({"fault": []}, r"\[\[fault\]\]: empty"),
        (
            {
                "fault": {
                    "model": "arrhenius_thermal",
                    "driver": "i_m",
                    "insulation_class": "Z",
                    "tau_s": 1.0,
                    "gain_K_per_unit2": 1.0,
                }
            },
            r"\[fault\] insulation_class = 'Z'",
        ),
        (
            {
                "prognostics": {"preset": "as_printed"},
                "fault": {"model": "power_law_wear", "driver": "i_m", "k_per_s": 1.0},
            },
            r"\[prognostics\] preset: sets the built-in fault",
        ),
        (
            {"prognostics": {"driver_error_bound": 1.5}},
            r"\[prognostics\] driver_error_bound = 1.5: must lie in \[0, 1\)",
        ),
        (
            {
                "plant": {
                    "model": "statespace",
                    "states": ["a"],
                    "A": [[-1.0]],
                    "B_r": [[1.0]],
                    "tracked": "a",
                }
            },
            r"\[reference\] amplitude: required for plant model 'statespace'",
        ),
    ],
)
def test_bad_keys_of_the_new_sections(data, message):
    with pytest.raises(ConfigError, match=message) as exc:
        parse_scenario(data)
    assert "\n" not in str(exc.value)


def test_factory_systems_must_be_stable_and_unreachable_drivers_are_warned(tmp_path):
    (tmp_path / "bad.py").write_text(
        "import numpy as np\n"
        "from prolong.systems import LinearPlant, PlantRoles, System\n"
        "def make(a=1.0):\n"
        "    p = LinearPlant(A=[[a]], B_r=[[1.0]], B_v=np.zeros((1, 0)), C=[[1.0]], D_v=np.zeros((1, 0)), state_names=('x',))\n"
        "    return System(name='mine', plant=p, roles=PlantRoles(tracked='x'))\n"
    )
    base = {
        "reference": {"amplitude": 1.0},
        "constraints": {"setpoint_max": 2.0, "du_max": 0.1, "rate_max": 0.05},
        "fault": {"model": "power_law_wear", "driver": "x", "k_per_s": 1e-6},
    }
    for a, what in ((1.0, "eigenvalue 1"), (0.0, "eigenvalue 0")):
        data = {
            **base,
            "plant": {"model": "python", "factory": "bad.py:make", "parameters": {"a": a}},
        }
        with pytest.raises(
            ConfigError,
            match=rf"\[plant\] factory = 'bad.py:make': the plant is not Hurwitz \({what}",
        ):
            parse_scenario(data, base_dir=tmp_path)
    unreachable = {
        **base,
        "plant": {
            "model": "statespace",
            "states": ["a", "b"],
            "A": [[-1.0, 0.0], [0.0, -2.0]],
            "B_r": [[1.0], [0.0]],
            "tracked": "a",
        },
        "fault": {"model": "power_law_wear", "driver": "b", "k_per_s": 1e-6},
        "simulation": {"duration_s": 1.0, "steady_from_s": 0.5},
    }
    out = run_scenario(parse_scenario(unreachable))
    assert any("cannot move its driver 'b'" in w for w in out.warnings)
    huge = {
        **base,
        "plant": {
            "model": "statespace",
            "states": ["a"],
            "A": [[-1e-300]],
            "B_r": [[1e308]],
            "tracked": "a",
        },
        "fault": {"model": "power_law_wear", "driver": "a", "k_per_s": 1e-6},
        "simulation": {"duration_s": 1.0, "steady_from_s": 0.5},
    }
    with pytest.raises(ConfigError, match=r"\[plant\] A = .*entry \(0, 0\) = -1e-300: its mag"):
        parse_scenario(huge)
    huge["plant"] = {**huge["plant"], "A": [[-1.0]], "B_r": [[1e99]]}  # in range, together not
    huge["reference"] = {**huge.get("reference", {}), "amplitude": 1e99}
    with pytest.raises(ConfigError, match=r"\[reference\]: the command reaches 1e\+99, more"):
        run_scenario(parse_scenario(huge))  # #31: beyond 10x the set-point limit
    huge["constraints"] = {**huge.get("constraints", {}), "setpoint_max": 9e99}  # plausible
    huge["constraints"]["du_max"] = min(huge["constraints"].get("du_max", 1.0), 9e99)
    with pytest.raises(
        ConfigError,
        match=r"the run's .*overflow \(not finite\): check the scale of the plant \(\[plant\]",
    ):
        run_scenario(parse_scenario(huge))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"mpc": {"normalize": {"i_m": 1e-300}}}, r"\[mpc.normalize\] i_m = 1e-300: its magnitude"),
        ({"constraints": {"du_max_deg": 1e-300}}, r"\[constraints\] du_max_deg = 1e-300: its mag"),
        ({"reference": {"amplitude_deg": 1e300}}, r"\[reference\] amplitude_deg = 1e\+300: its"),
    ],
)
def test_extreme_values_are_named_errors_not_tracebacks(change, message):
    data = {"simulation": {"duration_s": 0.5, "steady_from_s": 0.25}, **change}
    with pytest.raises(ConfigError, match=message):
        run_scenario(parse_scenario(data))


def test_clipping_and_a_wrong_sign_are_warned():
    clip = run_scenario(
        parse_scenario(
            {
                "reference": {"amplitude_deg": 80.0},
                "simulation": {"duration_s": 1.0, "steady_from_s": 0.5},
            }
        )
    )
    assert any("beyond the set-point limit" in w and "of [constraints]" in w for w in clip.warnings)
    flipped = voice_coil(ARRHENIUS_TOML).replace(
        f"B_r = {B_R}", f"B_r = {[[0.0], [0.0], [-KP / TAU]]}"
    )
    out = run_scenario(parse_scenario(tomllib.loads(flipped)))
    assert any("settles at -1 times the set-point" in w for w in out.warnings)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"hazard": [0.5, 1e300]}, "hazard = .*bounds must lie in"),
        ({"hazard": [1e-320, 1.0]}, "hazard = .*bounds must lie in"),
        ({"name": ""}, "name = '': must not be empty"),
        ({"exponent": 1e5}, "exponent = 100000.0: must lie in"),
    ],
)
def test_a_fault_table_refuses_what_the_final_review_found(change, message):
    """The last hostile pass: an absurd hazard zone wrote 1.9e307 h into results.json, an
    empty name was replaced, an exponent of 1e5 gave a life of 0 h: each refused by key."""
    from prolong.app.scenario import parse_scenario
    from prolong.errors import ConfigError

    fault = {"model": "power_law_wear", "driver": "i", "k_per_s": 1e-9, **change}
    with pytest.raises(ConfigError, match=message):
        parse_scenario({"plant": {"model": "dc_motor"}, "fault": fault})
