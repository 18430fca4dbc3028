"""prolong mission (issue 13): drawn actuators run to failure by two time scales; the
plant drifts with temperature and damage; the PHM estimates from noisy sensors; survival
is counted and the predictions scored against the true failure times."""

import json
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from prolong.app.builder import sensors_of
from prolong.app.missions import mission_setup, run_mission_study
from prolong.app.scenario import default_scenario, parse_scenario
from prolong.plants.ema import KT_LOSS
from prolong.simulation.missions import MissionWindows
from prolong.simulation.sensors import LoopSensor


def run_missions(s, n, rng_seed, workers=1):
    return run_mission_study(s, n, rng_seed, workers=workers)


@pytest.fixture(scope="module")
def report():
    return run_missions(default_scenario(), 2, 3)


def test_missions_are_paired_and_counted(report):
    T = report.t_mission_h
    for a, b in zip(report.nominal, report.reconfigured, strict=True):
        assert a.threshold == b.threshold  # the same actuator, with and without
        assert a.failed and b.failed  # run beyond the mission until they fail
    j = report.to_json()
    for name, traces in (("nominal", report.nominal), ("reconfigured", report.reconfigured)):
        alive = np.mean([tr.t_failure_h > T for tr in traces])
        assert j[f"survival_{name}"] == pytest.approx(alive)
        lo, hi = j[f"survival_ci_{name}"]
        assert lo <= alive <= hi
    json.dumps(j)  # JSON-ready
    for key in ("failure_time_quantiles_nominal_h", "failure_time_quantiles_reconfigured_h"):
        q = [v for v in j[key] if v is not None]
        assert q == sorted(q)
    assert 0.0 <= j["rul_coverage"] <= 1.0 and 0.0 <= j["alpha_lambda"] <= 1.0
    assert j["metrics_missions"] == 4 and j["estimator"] == "particle_filter"
    assert 0.0 <= j["two_scale_error"] < 0.01  # the step-halving estimate (issue: <= 1 %)
    assert j["lost_samples"] == 0 and j["guard_fallbacks"] == 0
    import jsonschema

    schema = json.loads(
        resources.files("prolong").joinpath("schemas/mission.schema.json").read_text()
    )
    jsonschema.validate(j, schema)  # every key, its type, nothing undocumented
    from prolong.app.records import MissionRecord

    MissionRecord.model_validate(j)
    docs = (Path(__file__).parents[2] / "docs" / "missions.md").read_text()
    assert all(f"`{k}`" in docs for k in schema["required"])


def _variant(**sections):
    text = resources.files("prolong").joinpath("scenarios/default.toml").read_text("utf-8")
    data = tomllib.loads(text)
    for name, keys in sections.items():
        data.setdefault(name, {}).update(keys)
    return parse_scenario(data)


def test_the_report_does_not_depend_on_the_workers():
    """Here, and on a Dask cluster of one worker process (the setup pickled to it, the
    controller's solver restarting cold there): the same pairs, to the last digit."""
    from distributed import Client, LocalCluster

    from prolong.simulation.missions import run_missions as core_missions

    setup = mission_setup(default_scenario())
    here = core_missions(setup, 1, np.random.default_rng(7))
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:  # fmt: skip
        there = core_missions(setup, 1, np.random.default_rng(7), client=client)
    for a, b in zip(here, there, strict=True):
        assert a.drawn == b.drawn
        np.testing.assert_equal(a.scheme_error, b.scheme_error)
        for arm in ("nominal", "reconfigured"):
            np.testing.assert_array_equal(getattr(a, arm).t_rul_lb_h, getattr(b, arm).t_rul_lb_h)
            assert getattr(a, arm).t_failure_h == getattr(b, arm).t_failure_h


def test_lost_and_nan_samples_are_survived_and_counted():
    """A loop sensor that loses 20 % of its samples and reads NaN in 10 % more: the guard
    holds or predicts (its rules), the filter skips what was lost; both are counted."""
    s = _variant(sensors={"dropout_probability": 0.2, "nan_probability": 0.1,
                          "state_noise": {"i_m": 0.05}})  # fmt: skip
    rep = run_missions(s, 1, 2)
    j = rep.to_json()
    assert j["lost_samples"] > 0.2 * 50 * j["windows_per_mission"]
    assert all(tr.lost_samples.sum() > 0 for tr in (*rep.nominal, *rep.reconfigured))
    assert 0.0 <= j["survival_reconfigured"] <= 1.0 and j["rul_coverage"] is not None
    # the indicator compares the kept samples with the model's at the same instants: the
    # losses cost samples, not calibration (with the model on the MPC's samples and its
    # hold's error, a fifth lost put the truth within 2 sigma in 68 % of 6 missions' windows)
    assert j["damage_within_2sigma"] > 0.9 and j["rul_coverage"] > 0.85


def test_the_model_based_predictor_remains_the_alternative():
    s = _variant(prognostics={"estimator": "model"})
    j = run_missions(s, 1, 3).to_json()
    assert j["estimator"] == "model" and j["damage_within_2sigma"] is None
    assert 0.0 <= j["rul_coverage"] <= 1.0


@pytest.mark.parametrize(
    ("sections", "match"),
    [
        ({"sensors": {"dropout_probability": 1.0}}, "dropout_probability"),
        ({"sensors": {"state_noise": {"no_such_state": 0.1}}}, "no_such_state"),
        ({"sensors": {"current_noise": -0.1}}, "current_noise"),
        ({"prognostics": {"estimator": "kalman"}}, "estimator"),
        ({"prognostics": {"particles": 5}}, "particles"),
        ({"prognostics": {"initial_damage": 1.1}}, "initial_damage = 1.1: must lie in \\[0, 1\\)"),
        ({"sensors": {"measured": ["theta_l"]}}, "driver"),
        ({"sensors": {"measured": ["i_m", "i_m"]}}, "distinct"),
    ],
)
def test_bad_sensor_and_estimator_keys_are_refused(sections, match):
    from prolong.errors import ConfigError

    with pytest.raises(ConfigError, match=match):
        run_missions(_variant(**sections), 1, 0)


def test_a_worn_winding_draws_more_current_for_the_same_duty():
    """k_t falls by KT_LOSS at L = 1: the same torque needs 1 / (1 - KT_LOSS) the current,
    so the damage rate of the same duty is higher (a physical check of the drift)."""
    s = default_scenario()
    setup = mission_setup(s)
    truth = setup.population.draw(np.random.default_rng(0))
    m = MissionWindows(setup, truth, False, np.random.default_rng(0))
    new, worn = m(0.0, 0.0), m(0.0, 1.0)
    assert worn.rate_per_h > 1.1 * new.rate_per_h  # i² +38 %: ~1.6 K hotter, Arrhenius +17 %
    from prolong.simulation.closed_loop import run_closed_loop

    def rms(L):
        res = run_closed_loop(truth.system(L, 0.0), setup.reference, duration=1.0, Ts=0.02,
                              substeps=20)  # fmt: skip
        keep = res.t >= 0.5
        return float(np.sqrt(np.mean(res.x[keep, 0] ** 2)))

    assert rms(1.0) / rms(0.0) == pytest.approx(1.0 / (1.0 - KT_LOSS), rel=0.03)


def test_hierarchical_scenarios_and_several_fault_modes_are_refused():
    from pathlib import Path

    from prolong.app.scenario import load_scenario
    from prolong.errors import ConfigError

    root = Path(__file__).resolve().parents[2]
    s = load_scenario(root / "examples/two_rudders/redistribution.toml")
    with pytest.raises(ConfigError, match="channels"):
        run_missions(s, 1, 0)


def test_the_model_predictor_starts_from_the_initial_damage():
    s = _variant(prognostics={"estimator": "model", "initial_damage": 0.5})
    rep = run_missions(s, 1, 3)
    tr = rep.reconfigured[0]
    assert tr.damage[0] == 0.5 and tr.damage_estimate[0] == pytest.approx(0.5)
    # dead reckoning on the nominal constants drifts from the drawn truth; the filter,
    # which reads the current, does not
    pf = run_missions(_variant(prognostics={"initial_damage": 0.5}), 1, 3)
    assert pf.to_json()["damage_error_rms"] < 0.5 * rep.to_json()["damage_error_rms"]


def test_partial_measurement_runs_the_observer_and_checks_theorem_5_2():
    """Only the load angle and the current measured: the observer (5.12) estimates the
    rest; its error stays under Theorem 5.2's bound (the one that holds) in every window."""
    s = _variant(sensors={"measured": ["theta_l", "i_m"],
                          "state_noise": {"theta_l": 1e-4, "i_m": 0.05}})  # fmt: skip
    j = run_missions(s, 1, 4).to_json()
    t52 = j["theorem_5_2"]
    assert t52["windows"] > 10 and t52["corrected_held"] == 1.0
    assert 0.0 <= j["survival_reconfigured"] <= 1.0


def test_reconfiguration_carries_the_short_lives_of_a_narrow_population():
    """examples/missions/narrow_population.toml: where the mission ends just past the
    shortest lives, the reconfigured twin of every drawn actuator lives at least as long,
    and the ones the mission would lose live percent longer (docs/missions.md counts 100)."""
    from pathlib import Path

    from prolong.app.scenario import load_scenario

    root = Path(__file__).resolve().parents[2]
    s = load_scenario(root / "examples/missions/narrow_population.toml")
    rep = run_missions(s, 3, 0)
    for a, b in zip(rep.nominal, rep.reconfigured, strict=True):
        assert b.t_failure_h >= a.t_failure_h * (1 - 1e-3)
        if a.t_failure_h < 1.05 * rep.t_mission_h:  # at risk: the supervisor engages
            assert np.nanmax(b.rho) > 1.0 and b.t_failure_h > 1.01 * a.t_failure_h


def test_the_phm_loses_the_current_readings_the_loop_sensor_lost():
    """The PHM reads the current from the loop's sensor: a sample is missing for it exactly
    when the reading was lost or its current read NaN (checked on the readings)."""
    s = _variant(sensors={"dropout_probability": 0.3, "nan_probability": 0.4})
    sensor = LoopSensor(sensors_of(s), np.random.default_rng(1), s.system.index("i_m"))
    seen = {True: 0, False: 0}
    for k in range(400):
        y = sensor(k, np.ones(5))
        gone = y is None or bool(np.isnan(y[s.system.index("i_m")]))
        assert (k in sensor.driver_lost) is gone
        seen[gone] += 1
    assert min(seen.values()) > 50 and sensor.lost >= seen[True]


def test_the_report_plots_itself_and_is_a_table(report):
    """#25 item 3: a result holds its figures (plot()) and its series (to_pandas())."""
    from prolong.errors import ConfigError

    df = report.to_pandas()
    assert len(df) == report.missions
    for kind in ("survival", "rul_cone", "health"):
        assert report.plot(kind).axes
    with pytest.raises(ConfigError, match="survival"):
        report.plot("nope")
