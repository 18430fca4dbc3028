"""prolong mission for any plant and fault (issue 26): what is drawn and how the true plant
drifts are data, the missions run on Dask and resume, every mission's record is kept, and
the pairs are compared as pairs."""

import json
import math
import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from prolong.analysis.paired import median_interval, paired_outcome
from prolong.analysis.survival import kaplan_meier, survival_at
from prolong.app import missions as app_missions
from prolong.app.missions import mission_setup, mission_study, run_mission_study, write_records
from prolong.app.scenario import default_scenario, load_scenario, parse_scenario
from prolong.errors import ConfigError
from prolong.simulation.continuous import compressed, scheme_against_continuous

ROOT = Path(__file__).resolve().parents[2]

# a voice-coil positioner's closed loop, its coil insulation an Arrhenius fault; its force
# constant known within 5 %, lost 30 % at L = 1
COIL = textwrap.dedent("""
    [plant]
    model = "statespace"
    states = ["x", "v", "i"]
    A = [[0, 1, 0], [0, -5.0, 10.0], [-1.0e6, -5.0e4, -500.0]]
    B_r = [[0], [0], [1.0e6]]
    B_v = [[0], [-2.0], [0]]
    disturbances = ["F_load"]
    setpoint = "r"
    tracked = "x"

    [reference]
    kind = "sine"
    frequency_hz = 3.0
    amplitude = 0.02

    [load]
    F_load = 0.5

    [mpc]
    Ts = 0.005
    horizon = 20

    [mpc.weights]
    i = 1.0

    [constraints]
    setpoint_max = 0.05
    du_max = 0.002
    rate_max = 0.0004

    [fault]
    model = "arrhenius_thermal"
    driver = "i"
    tau_s = 30.0
    gain_K_per_unit2 = 40.0
    activation_K = 11000.0
    c0_s = 2e-9
    ambient_K = 330.0

    [mission]
    t_mission_h = 40.0

    [population]
    plant_bands = { "A[v,i]" = 0.05 }

    [[population.drift]]
    parameter = "A[v,i]"
    per_damage = -0.3
""")


def coil(**sections):
    data = tomllib.loads(COIL)
    for name, keys in sections.items():
        data.setdefault(name, {}).update(keys)
    return parse_scenario(data)


def test_a_state_space_plant_draws_and_drifts_by_signal_name():
    setup = mission_setup(coil())
    pop = setup.population
    assert set(pop.plant_bands) == {"A[v,i]"} and pop.nominal["A[v,i]"] == 10.0
    truth = pop.draw(np.random.default_rng(4))
    k = truth.parameters["A[v,i]"]
    assert abs(k / 10.0 - 1.0) <= 0.05
    worn = truth.system(1.0, 0.0).plant.A
    assert worn[1, 2] == pytest.approx(0.7 * k) and worn[0, 1] == 1.0
    assert setup.phm.name == "model"  # nothing measured tells the damage: not the filter


def test_missions_of_a_state_space_plant_agree_with_its_continuous_truth():
    """The coil's drawn actuator through the scheme and continuously, from cold: 0.5 %
    (the issue's bound for a plant nobody tuned the scheme on)."""
    setup = mission_setup(coil())
    truth = setup.population.draw(np.random.default_rng(1))
    check = scheme_against_continuous(setup, compressed(truth, 300.0), t_end_h=2.0)
    assert abs(check.error) <= 5e-3
    report = run_mission_study(coil(), 1, 0)
    j = report.to_json()
    assert j["missions"] == 1 and j["estimator"] == "model"
    assert all(tr.failed for tr in (*report.nominal, *report.reconfigured))


def test_the_ball_screw_example_runs_as_missions():
    s = load_scenario(ROOT / "examples/ball_screw/scenario.toml")
    report = run_mission_study(s, 1, 0)
    j = report.to_json()
    assert j["missions"] == 1 and math.isfinite(report.nominal[0].t_failure_h)
    assert j["estimator"] == "model"  # a wear fault: the model-based predictor
    assert j["theorem_5_3"]["printed_held"] == 1.0  # no drift: nothing to bound, nothing broken


def test_the_dc_motor_runs_and_agrees_with_its_continuous_truth():
    """The DC motor example (its winding an Arrhenius fault of 900 s time constant, a load
    torque): its drawn actuator through the scheme and continuously, compressed to a life
    of seven time constants, from cold."""
    import dataclasses

    setup = mission_setup(load_scenario(ROOT / "examples/dc_motor/scenario.toml"))
    assert setup.phm.name == "model"  # the filter would have nothing to weigh
    setup = dataclasses.replace(setup, substeps=5)  # both on a coarser fine grid: cheaper
    truth = setup.population.draw(np.random.default_rng(1))
    check = scheme_against_continuous(setup, compressed(truth, 2e4), t_end_h=4.0)
    assert abs(check.error) <= 5e-3


def test_a_filter_with_nothing_to_weigh_is_warned_of():
    s = load_scenario(ROOT / "examples/dc_motor/scenario.toml")
    data = {**s.given, "prognostics": {**s.given.get("prognostics", {}),
                                       "estimator": "particle_filter"}}  # fmt: skip
    setup, warnings = mission_study(parse_scenario(data, base_dir=s.base_dir))
    assert setup.phm.name == "particle_filter"
    assert len(warnings) == 1 and "not calibrated" in warnings[0]


@pytest.mark.parametrize(
    ("sections", "match"),
    [
        ({"population": {"plant_bands": {"A[v,q]": 0.1}}}, "A\\[v,q\\]"),
        ({"population": {"plant_bands": "table_d1"}}, "Table D.1 is the X-38's"),
        ({"population": {"fault_bands": {"no_field": 0.1}}}, "no_field"),
        ({"population": {"drift": [{"parameter": "B_r[z]"}]}}, "B_r\\[z\\]"),
        (
            {
                "population": {
                    "drift": [{"parameter": "A[v,i]", "per_damage": -0.9, "damage_cap": 2.0}]
                }
            },
            "zero or below",
        ),
        (
            {
                "population": {
                    "drift": [{"parameter": "A[i,v]", "per_damage": -0.99, "damage_cap": 1.0}]
                }
            },
            "not stable",
        ),
        ({"prognostics": {"estimator": "particle_filter", "particles": 10}}, "particles"),
        (
            {"population": {"plant_bands": {"A[v,i]": -0.05}}},
            "plant_bands = .*A\\[v,i\\] = -0.05: a relative band in \\[0, 1\\)",
        ),
        (
            {"population": {"drift": [{"parameter": "A[v,i]", "per_damag": -0.1}]}},
            "unknown key \\[population.drift #1\\] per_damag",
        ),
        (
            {"population": {"drift": [{"parameter": "A[v,i]", "per_damage": 1e300}]}},
            "\\[population.drift #1\\] per_damage = 1e\\+300: must lie in \\[-10, 10\\]",
        ),
        (
            {"population": {"drift": [{"per_damage": -0.1}]}},
            "\\[population.drift #1\\] parameter: required",
        ),
    ],
)
def test_bad_population_keys_are_refused_naming_the_key(sections, match):
    with pytest.raises(ConfigError, match=match):
        mission_setup(coil(**sections))


def test_arrhenius_keys_are_refused_for_a_wear_fault():
    s = load_scenario(ROOT / "examples/ball_screw/scenario.toml")
    for key in ("gain_band", "self_heating_per_K"):
        data = {**s.given, "population": {key: 0.1}}
        with pytest.raises(ConfigError, match=f"{key}: an Arrhenius-thermal fault's key"):
            mission_setup(parse_scenario(data, base_dir=s.base_dir))
    setup, warnings = mission_study(s)  # its model-based predictor with no error bound
    assert any("interval of no width" in w for w in warnings)
    data = {**s.given, "prognostics": {"estimator": "particle_filter"}}
    with pytest.raises(ConfigError, match="estimator = 'model'"):
        mission_setup(parse_scenario(data, base_dir=s.base_dir))


def test_the_record_recomputes_the_report(tmp_path):
    """missions.nc's failure times give the printed survival and Kaplan-Meier quantiles
    exactly; every drawn parameter is there, by name, with the windows of both arms."""
    report = run_mission_study(default_scenario(), 3, 2)
    j = report.to_json()
    path = write_records(report, tmp_path / "missions.nc")
    with xr.open_dataset(path) as ds:
        assert ds.sizes["mission"] == 3
        for arm in ("nominal", "reconfigured"):
            t = ds[f"failure_time_{arm}_h"].values
            failed = ds[f"censored_{arm}"].values == 0
            assert survival_at(j["t_mission_h"], failed, t).fraction == j[f"survival_{arm}"]
            km = kaplan_meier(failed, t)
            q = [km.quantile(p) for p in (0.05, 0.5, 0.95)]
            assert [None if math.isnan(v) else v for v in q] == j[f"failure_time_quantiles_{arm}_h"]
        drawn = ds["drawn_fault_activation_K"]  # CF-style names, the parameter's in attributes
        assert drawn.attrs["parameter"] == "fault.activation_K" and drawn.sizes["mission"] == 3
        assert ds.damage_nominal.dims == ("mission", "window")
        assert ds.t_rul_lb_h_reconfigured.attrs["units"] == "h"
    json.dumps(j)


def test_a_study_resumes_without_running_a_finished_mission(tmp_path, monkeypatch):
    out = tmp_path / "prolong-mission"
    first = run_mission_study(default_scenario(), 2, 5, out=out)
    cache = app_missions._cache(out, default_scenario(), 5)
    assert not cache.exists()  # the study completed: nothing left beside the folder
    # an interrupted study: one of two finished (kept as a killed one leaves it)
    ran = []
    real = app_missions.run_missions

    def interrupted(setup, missions, rng, *, client=None, done=None, arrived=None):
        def stop_after_two(pair):
            arrived(pair)
            ran.append(pair.index)
            if len(ran) == 1:
                raise KeyboardInterrupt

        return real(setup, missions, rng, client=client, done=done, arrived=stop_after_two)

    monkeypatch.setattr(app_missions, "run_missions", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_mission_study(default_scenario(), 2, 5, out=out)
    assert len(list(cache.glob("*.npz"))) == 1
    ran.clear()
    monkeypatch.setattr(app_missions, "run_missions", real)
    counted = []
    monkeypatch.setattr(app_missions, "_save", lambda path, pair: counted.append(pair.index))
    again = run_mission_study(default_scenario(), 2, 5, out=out)
    assert counted == [1]  # only the second ran
    assert again.to_json() == first.to_json()


def test_the_pairs_are_compared_as_pairs():
    """McNemar's exact test is the binomial test on the discordant pairs: 6 saved, 0 lost
    gives 2 / 2^6; the median difference's interval comes from order statistics."""
    T = 100.0
    fa = [True] * 10
    ta = [50.0, 60, 70, 80, 90, 95, 120, 130, 140, 150]
    tb = [t + 10.0 * (k + 1) for k, t in enumerate(ta)]
    tb[0] = 55.0  # still fails before T
    out = paired_outcome(fa, ta, fa, tb, T)
    assert (out.saved, out.lost) == (4, 0)  # 70+30 (reaches T), 80+40, 90+50, 95+60
    assert out.mcnemar_p == pytest.approx(2 * 0.5**4)
    assert out.compared == 10 and out.difference_median_h == pytest.approx(55.0)
    assert "saved 4 and lost 0 of 10" in out.verdict and "not significant" in out.verdict
    few = paired_outcome([True] * 3, [90.0, 95, 99], [True] * 3, [91.0, 99, 104], T)
    assert "nan" not in few.verdict and "of 3 pairs (too few for an interval)" in few.verdict
    med, lo, hi = median_interval(np.arange(1.0, 21.0))
    assert (med, lo, hi) == (10.5, 6.0, 15.0)
    assert math.isnan(median_interval([1.0, 2.0, 3.0])[1])
    with pytest.raises(ConfigError, match="censored before"):
        paired_outcome([False], [50.0], [True], [60.0], T)


def test_more_workers_than_cpus_are_refused():
    import os

    from tests._cli import prolong

    n = (os.cpu_count() or 1) + 1
    r = prolong("mission", "--workers", str(n), "--missions", "1", timeout=120)
    assert r.returncode == 2 and "--workers" in r.stderr and "Traceback" not in r.stderr


def test_what_fails_after_ctrl_c_is_the_interrupt(monkeypatch, capsys):
    """numba swallows a Ctrl-C that lands while it compiles; the half-built library then
    raises a RuntimeError of its own. Once the interrupt arrived, that is one line."""
    from prolong import cli

    def cut(*args, **kwargs):
        with pytest.raises(KeyboardInterrupt):
            cli.on_interrupt(2, None)
        raise RuntimeError("no compiled object yet for <Library 'stack_theta'>")

    import sys

    monkeypatch.setattr(sys, "unraisablehook", sys.unraisablehook)  # on_interrupt sets it
    monkeypatch.setattr(cli, "app", cut)
    monkeypatch.setattr(cli, "_INTERRUPTED", [])
    with pytest.raises(SystemExit) as stop:
        cli.main([])
    assert stop.value.code == 130
    assert capsys.readouterr().err.strip() == "prolong: interrupted"


def test_drawn_names_become_cf_style_variables():
    """A state-space entry's name holds brackets and a comma: the record's variable name
    does not, its ``parameter`` attribute keeps it."""
    from prolong.analysis.missions import MissionReport
    from prolong.simulation.missions import MissionPair

    report = run_mission_study(default_scenario(), 1, 0)
    p = report.pairs[0]
    odd = MissionPair(0, {"plant.A[v,i]": 1.5, "threshold": 1.0}, p.nominal, p.reconfigured)
    ds = MissionReport.of([odd], t_mission_h=4700.0, beta=0.025, estimator="x").to_xarray()
    assert ds["drawn_plant_A_v_i"].attrs["parameter"] == "plant.A[v,i]"


def _trace(t, lb, ub, t_fail, failed=True):
    from prolong.simulation.two_scale import MissionTrace

    t = np.asarray(t, float)
    n = t.size
    nan = np.full(n, np.nan)
    return MissionTrace(
        t, nan, nan, np.asarray(lb, float), np.asarray(ub, float), nan, nan, nan,
        np.zeros((n, 0)), nan, np.zeros(n, int), np.zeros(n, int), np.full((n, 3), np.nan),
        np.full((n, 3), np.nan), failed, float(t_fail), 1.0, 200.0,
    )  # fmt: skip


def test_the_calibration_table_weighs_each_prediction_by_the_time_it_stands_for():
    """Worked by hand: windows at 0, 50, 90, 99 h of a life of 100 h stand for 50, 40, 9 and
    1 h; the lower bound is above the truth at 50 h (60 > 50) and at 99 h (5 > 1)."""
    from prolong.analysis.missions import calibration_table

    failed = _trace([0, 50, 90, 99], [90, 60, 5, 5], [120, 80, 20, 20], 100.0)
    censored = _trace([0, 50], [500, 500], [600, 600], 200.0, failed=False)  # truth unknown
    rows = calibration_table([failed, censored], beta=0.025)
    assert [r["predictions"] for r in rows] == [1, 0, 0, 0, 0, 1, 0, 0, 0, 2]
    first, middle, last = rows[0], rows[5], rows[9]
    assert (first["miss_below_lb"], first["hours"], first["median_width_h"]) == (0.0, 50.0, 30.0)
    assert middle["miss_below_lb"] == 1.0 and middle["calibrated"] is False
    assert last["hours"] == 10.0 and last["miss_below_lb"] == pytest.approx(0.1)  # not 1/2
    n_eff = 10.0**2 / (9.0**2 + 1.0**2)
    assert last["margin"] == pytest.approx(1.645 * math.sqrt(0.025 * 0.975 / n_eff))
    assert last["miss_above_ub"] == 0.0 and last["median_width_h"] == 15.0
    assert rows[1]["miss_below_lb"] is None and rows[1]["calibrated"] is None
