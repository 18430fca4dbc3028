"""Scenario files: the default, and a corpus of bad inputs with the messages they must give."""

import numpy as np
import pytest

from prolong.app.builder import build_reference
from prolong.app.runner import run_scenario
from prolong.app.scenario import default_scenario, load_scenario, parse_scenario
from prolong.errors import ConfigError
from prolong.simulation import Sine


def test_default_scenario_is_section_7_2_3_2():
    s = default_scenario()
    assert s.model == "x38_ema" and s.system.roles.tracked == "theta_l" and s.driver == "i_m"
    assert s.config.reference.kind == "sine" and s.config.reference.frequency_hz == 2.0
    assert s.config.reference.amplitude == pytest.approx(np.deg2rad(60.0), rel=1e-15)
    assert s.config.mpc.horizon == 5 and s.config.mpc.Ts == 0.02
    assert s.config.plant.mode == "continuous" and s.hold == "foh"
    c = s.config.constraints
    np.testing.assert_allclose(
        np.rad2deg([c.setpoint_max, c.du_max, c.rate_max]), [60, 5, 2.5], rtol=1e-14
    )
    assert c.state_max == {"i_m": 20.0}
    assert s.as_dict()["constraints"]["u_max_deg"] == 60.0  # the file's own vocabulary
    ref = build_reference(s)
    assert isinstance(ref, Sine)
    assert ref(np.array([0.125]))[0] == pytest.approx(np.deg2rad(60.0))


def test_hold_defaults_follow_the_plant_mode():
    assert parse_scenario({"plant": {"mode": "discrete"}}).hold == "zoh"
    assert parse_scenario({"plant": {"mode": "continuous"}}).hold == "foh"
    assert parse_scenario({"plant": {"mode": "discrete"}, "mpc": {"hold": "foh"}}).hold == "foh"


BAD = [
    ("[mpc]\nhorizon = -1\n", r"\[mpc\] horizon = -1: must lie in \(0, 500\]"),
    ("[mpc]\nhorizon = 0\n", r"\[mpc\] horizon = 0"),
    ("[mpc]\nhorizon = 2.5\n", r"\[mpc\] horizon = 2.5: expected an integer"),
    ("[mpc]\nTs = 0.0\n", r"\[mpc\] Ts = 0.0: must lie in"),
    ("[mpc]\nTs = nan\n", r"\[mpc\] Ts = nan: must be finite"),
    ("[mpc]\nrho = -3.0\n", r"\[mpc\] rho = -3.0: must be >= 0"),
    ("[mpc]\nrho = inf\n", r"\[mpc\] rho = inf: must be finite"),
    ('[mpc]\nhold = "cubic"\n', r"\[mpc\] hold = 'cubic': must be one of 'zoh', 'foh'"),
    ('[mpc]\nhorizon = "five"\n', r"\[mpc\] horizon = 'five': expected an integer"),
    ("[mpc]\nrho = true\n", r"\[mpc\] rho = True: expected a number"),
    ("[mpc]\nhorizn = 5\n", r"unknown key \[mpc\] horizn = 5"),
    ("[mcp]\nhorizon = 5\n", r"unknown section \[mcp\]"),
    ('[reference]\nkind = "square"\n', r"\[reference\] kind = 'square': must be one of"),
    ('[reference]\nkind = "csv"\n', r"\[reference\] path: required when kind = 'csv'"),
    ("[reference]\nfrequency_hz = -2.0\n", r"\[reference\] frequency_hz = -2.0: must be > 0"),
    ('[plant]\nmode = "analog"\n', r"\[plant\] mode = 'analog': must be one of"),
    ("[plant]\nsubsteps = 0\n", r"\[plant\] substeps = 0"),
    ("[simulation]\nduration_s = 1e9\n", r"\[simulation\] duration_s = 1000000000.0: must lie in"),
    ("[simulation]\nduration_s = -1.0\n", r"\[simulation\] duration_s = -1.0"),
    (
        "[simulation]\nduration_s = 0.5\nsteady_from_s = 1.0\n",
        r"steady_from_s = 1.0: must be shorter than duration_s = 0.5",
    ),
    ("[simulation]\nduration_s = 0.001\nsteady_from_s = 0.0\n", r"shorter than one sample"),
    ("[constraints]\ndu_max_deg = 0.0\n", r"\[constraints\] du_max_deg = 0.0: must be > 0"),
    ("mpc = 3\n", r"mpc = 3: expected a \[section\]"),
    ("[mpc\nhorizon = 5\n", r"is not valid TOML"),
]


@pytest.mark.parametrize("text,message", BAD, ids=[b[1][:40] for b in BAD])
def test_bad_scenarios_name_the_key_and_value(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_scenario(path)


def test_missing_files(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_scenario(tmp_path / "nope.toml")
    path = tmp_path / "csv.toml"
    path.write_text('[reference]\nkind = "csv"\npath = "missing.csv"\n')
    with pytest.raises(ConfigError, match="missing.csv' does not exist"):
        run_scenario(load_scenario(path))


def test_csv_reference_relative_to_the_scenario(tmp_path):
    (tmp_path / "profile.csv").write_text("t_s,theta_deg\n0,0\n0.5,20\n1.0,-10\n")
    path = tmp_path / "s.toml"
    path.write_text(
        '[reference]\nkind = "csv"\npath = "profile.csv"\n'
        "[simulation]\nduration_s = 1.5\nsteady_from_s = 0.2\n"
    )
    out = run_scenario(load_scenario(path))
    assert any("table ends at 1 s" in w for w in out.warnings)
    assert out.constraints.ok


def test_nyquist_warning():
    s = parse_scenario(
        {
            "reference": {"frequency_hz": 8.0},
            "mpc": {"Ts": 0.1},
            "simulation": {"duration_s": 2.0, "steady_from_s": 0.5},
        }
    )
    out = run_scenario(s)
    assert any("f_ub = 1/(2 Ts) = 5 Hz" in w for w in out.warnings)


def test_prognostics_uncertainty_choices():
    """[prognostics] uncertainty: the dissertation's σ = 0.2014 (|e_m| <= 0.395 î) or Table D.1's
    Monte Carlo (about a third of it); current_sigma overrides both."""
    from prolong.app.builder import build_phm

    base = {"prognostics": {"beta": 0.025}}
    assert build_phm(parse_scenario(base)).error == pytest.approx(0.395, abs=1e-3)
    table = build_phm(parse_scenario({"prognostics": {"uncertainty": "table_d1"}}))
    assert 0.10 < table.error < 0.16
    explicit = build_phm(parse_scenario({"prognostics": {"current_sigma": 0.1, "beta": 0.05}}))
    assert explicit.error == pytest.approx(1.645 * 0.1, rel=1e-3)
    with pytest.raises(ConfigError, match=r"\[prognostics\] beta = 0.6: must lie in \(0, 0.5\)"):
        parse_scenario({"prognostics": {"beta": 0.6}})
    with pytest.raises(ConfigError, match=r"\[supervisor\] law = 'pid': must be one of"):
        parse_scenario({"supervisor": {"law": "pid"}})


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from prolong.app.scenario import SCHEMA  # noqa: E402
from prolong.app.systems import EMA_ALIASES  # noqa: E402

_values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.integers(), max_size=3),
)
_keys = st.one_of(
    st.sampled_from([k for sec in SCHEMA.values() for k in sec] + [a.key for a in EMA_ALIASES]),
    st.text(max_size=6),
)
_sections = st.one_of(st.sampled_from(list(SCHEMA)), st.text(max_size=6))


@settings(max_examples=400, deadline=None)
@given(
    st.dictionaries(
        _sections, st.one_of(st.dictionaries(_keys, _values, max_size=4), _values), max_size=4
    )
)
def test_loader_accepts_or_names_the_problem(data):
    """Any TOML-shaped input either loads or raises ConfigError; never another exception."""
    try:
        s = parse_scenario(data)
    except ConfigError as exc:
        assert str(exc)
    else:
        for section, keys in SCHEMA.items():
            if section != "load":  # every generic key, in the plant's units
                assert set(keys) <= set(type(getattr(s.config, section)).model_fields)
        assert set(s.config.load) == {"T_load"}


def test_old_names_are_refused_with_the_new_ones():
    """#25 item 5: the drawn population of `prolong mission` is [population]; the
    mission-phase code is prolong.supervision.phases."""
    import importlib

    import pytest

    from prolong.app.scenario import parse_scenario
    from prolong.errors import ConfigError

    with pytest.raises(ConfigError, match=r"\[missions\] is now \[population\]"):
        parse_scenario({"missions": {"gain_band": 0.1}})
    assert parse_scenario({"population": {"gain_band": 0.2}}).config.population.gain_band == 0.2
    with pytest.raises(ImportError, match="now prolong.supervision.phases"):
        importlib.import_module("prolong.supervision.mission")


def test_config_replace_checks_like_the_reader_and_runs():
    """#25: ScenarioConfig.replace checks each key, the sub-tables' names against the
    plant, the cross-checks; [plant] and [mission] phases are refused; the copy runs."""
    import dataclasses
    import math

    from prolong.app.runner import run_scenario

    s = default_scenario()
    c = s.config
    bad = [
        ({"load": {"T_load": math.nan}}, "finite"),
        ({"load": {"zz": 1.0}}, "unknown key"),
        ({"mpc": {"weights": {"zz": 1.0}}}, "not one of the plant's states"),
        ({"simulation": {"steady_from_s": 100.0}}, "shorter than duration_s"),
        ({"supervisor": {"rho0": 1e9}}, "rho0"),
        ({"plant": {"substeps": 5}}, "cannot change"),
        ({"mission": {"phases": []}}, "cannot change"),
        ({"bogus": {}}, "no section"),
        ({"mpc": 3}, "mapping"),
    ]
    for changes, words in bad:
        with pytest.raises(ConfigError, match=words):
            c.replace(**changes)
    short = c.replace(simulation={"duration_s": 3.0, "steady_from_s": 1.0}, mpc={"rho": 1e3})
    assert (short.mpc.rho, c.mpc.rho) == (1e3, 1e4)  # a copy; the original unchanged
    s2 = dataclasses.replace(s, config=short.replace(supervisor={"law": "off"}))
    out = run_scenario(s2)
    assert out.reconfigured.t[-1] == pytest.approx(3.0)
