"""#31's reproducers that the reader now refuses by name (one line, before anything runs):
physical plausibility, a plant's own names in the message, CSV numbers by the TOML rules,
bounded work for the tiers."""

import json
import tomllib
from pathlib import Path

import pytest

from prolong.app import parse_scenario
from prolong.errors import ConfigError

ROOT = Path(__file__).parents[2]


def _one_line(data, match, tmp_path=None):
    with pytest.raises(ConfigError, match=match) as exc:
        parse_scenario(data, base_dir=tmp_path)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("kelvin", [1.0, 1e-99, 7.0, 100.0, 1001.0])
def test_an_ambient_temperature_outside_a_plausible_range_is_refused(kelvin):
    """ambient_K = 1.0 made prolong mission's filter fail (LinAlgError) and prolong run
    report an infinite life; 7 K gave t_RUL = 2.65e258 h. (100, 1000] K everywhere."""
    _one_line({"prognostics": {"ambient_K": kelvin}}, r"\[prognostics\] ambient_K .*\(100, 1000\]")
    fault = {"model": "arrhenius_thermal", "driver": "i_m", "preset": "dissertation_table_7_3"}
    _one_line({"fault": fault | {"ambient_K": kelvin}}, r"ambient_K .*\(100, 1000\]")


def test_a_key_read_under_its_generic_name_is_named_as_given():
    """current_sigma = 7 was reported as [prognostics] driver_sigma = 7.0 only."""
    _one_line(
        {"prognostics": {"current_sigma": 7.0}},
        r"driver_sigma = 7.0: .*\(given as \[prognostics\] current_sigma = 7.0\)$",
    )


def test_damage_at_the_hazard_zone_is_refused():
    fault = {"model": "arrhenius_thermal", "driver": "i_m", "preset": "dissertation_table_7_3",
             "hazard": [0.9, 1.0]}  # fmt: skip
    _one_line({"prognostics": {"initial_damage": 0.95}, "fault": fault}, "H_lb = 0.9")
    parse_scenario({"prognostics": {"initial_damage": 0.85}, "fault": fault})  # below: fine


def test_csv_numbers_follow_the_toml_rules(tmp_path):
    """A CSV reference of 5e-324 was accepted where the same number in TOML is refused."""
    from prolong.app import build

    (tmp_path / "tiny.csv").write_text("t,v\n0,5e-324\n1,1\n")
    s = parse_scenario({"reference": {"kind": "csv", "path": "tiny.csv"}}, base_dir=tmp_path)
    with pytest.raises(ConfigError, match="tiny.csv' line 2: a magnitude below"):
        build(s)


def test_the_tiers_work_is_bounded_before_it_starts():
    """1,000 channels were accepted (300 took 118 s); channels x phases are capped."""
    from prolong.app.hierarchy import MAX_LOOPS

    data = tomllib.loads((ROOT / "examples/two_rudders/redistribution.toml").read_text())
    many = json.loads(json.dumps(data))
    many["channels"] = [{"name": f"c{i}"} for i in range(1000)]
    _one_line(many, f"1000 channels; at most {MAX_LOOPS}")
    wide = json.loads(json.dumps(data))
    wide["channels"] = [{"name": f"c{i}"} for i in range(MAX_LOOPS // 2 + 1)]
    _one_line(wide, r"\[\[channels\]\] x \[\[mission.phases\]\]: .* loops")


def test_a_command_no_actuator_follows_is_refused_before_anything_runs():
    """offset_deg = 9e99 made prolong mission's particle filter fail ('Probabilities contain
    NaN') and prolong run report a 1e100 A nominal current."""
    from prolong.app import build
    from prolong.app.builder import PLAUSIBLE_EXCESS

    for ref in ({"offset_deg": 9e99}, {"amplitude_deg": 60.0 * PLAUSIBLE_EXCESS * 1.01}):
        s = parse_scenario({"reference": ref})
        with pytest.raises(ConfigError, match=r"\[reference\]: the command reaches .* 60 deg"):
            build(s)
    build(parse_scenario({"reference": {"amplitude_deg": 60.0 * PLAUSIBLE_EXCESS * 0.99}}))


def test_a_sensor_noisier_than_its_state_s_range_is_refused_by_the_name_given():
    from prolong.app import build

    s = parse_scenario({"sensors": {"current_noise": 9e99}})  # refused by every command
    with pytest.raises(ConfigError, match=r"driver_noise = 9e\+99: .*as \[sensors\] current_"):
        build(s)
    s = parse_scenario({"sensors": {"state_noise": {"theta_l": 11.0}}})
    with pytest.raises(ConfigError, match=r"state_noise.theta_l = 11.0: .*\[-5, 5\]"):
        build(s)


@pytest.mark.parametrize("f", [9.9e99, 9223372036854775807.0])
def test_a_sine_whose_phase_has_lost_its_digits_is_refused_by_its_key(f):
    """feasibility spoke of steady_from_s, mission of the duration, for these frequencies."""
    from prolong.app import build

    s = parse_scenario({"reference": {"frequency_hz": f}})
    with pytest.raises(ConfigError, match=r"\[reference\] frequency_hz = .* loses its digits"):
        build(s)
