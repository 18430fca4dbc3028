"""prolong compare (#28): each method on the same duty and limits, every point the figure of
a separate ``prolong run`` with the same knob, no causal point beyond the limit front, the
summary ratios and the verdict printed."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from prolong.app.compare import compare_scenario
from prolong.app.records import CompareRecord, schema
from prolong.app.runner import run_scenario
from prolong.app.scenario import default_scenario, load_scenario, parse_scenario
from prolong.errors import ConfigError
from prolong.simulation import run_closed_loop

ROOT = Path(__file__).resolve().parents[2]
CASES = {
    "x38": lambda: default_scenario(),
    "dc_motor": lambda: load_scenario(ROOT / "examples" / "dc_motor" / "scenario.toml"),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    s = CASES[request.param]()
    return request.param, s, compare_scenario(s)


def _variant(s, **sections):
    """The scenario with some keys replaced, read again (what a user would write)."""
    data = copy.deepcopy(s.as_dict())
    for section, keys in sections.items():
        data.setdefault(section, {}).update(keys)
    return parse_scenario(data, source="<variant>", base_dir=s.base_dir)


def _close(a, b, rel=5e-3):
    return math.isclose(a, b, rel_tol=rel)


def test_every_method_gives_enough_points_and_the_record_holds(case):
    name, s, out = case
    names = [m.name for m in out.methods]
    assert names[:4] == ["production", "derate", "prefilter", "fixed_rho"]
    assert "supervised" in names and names[-1] == "limit"
    for m in out.methods:
        if m.name != "production":
            assert len(m.points) >= 5, m.name
    rep = out.to_json()
    CompareRecord.model_validate(json.loads(json.dumps(rep)))
    jsonschema.validate(json.loads(json.dumps(rep)), schema("compare.schema.json"))
    # the summary places every other method against prolong's point, with numbers
    by = {x.name: x for x in out.summary}
    assert by["limit"].life_ratio is not None and by["limit"].tracking_ratio is not None
    assert by["derate"].tracking_ratio is not None
    assert "%" in out.verdict


def test_points_are_the_figures_of_separate_runs(case):
    """fixed_rho at rho, the supervisor at another mission, the derated command at k, the
    pre-filtered one at f_c: each is `prolong run` of the scenario with that key
    ([mpc] rho, [mission] t_mission_h, [reference] scale, [reference] prefilter_hz), within
    0.5 % (the same runs: to rounding)."""
    name, s, out = case
    rho = out.method("fixed_rho").points[5]
    run = run_scenario(_variant(s, supervisor={"law": "off"}, mpc={"rho": rho.knob}))
    p = run.prognostics
    assert _close(rho.t_rul_lb_h, p.t_rul_lb_reconfigured_h)
    assert _close(rho.rms_driver, run.metrics.rms_driver_reconfigured)
    sup = out.method("supervised").points[-1]
    law = s.config.supervisor.law if s.config.supervisor.law != "off" else "rul_tracking"
    run = run_scenario(_variant(s, supervisor={"law": law}, mission={"t_mission_h": sup.knob}))
    assert _close(sup.t_rul_lb_h, run.prognostics.t_rul_lb_reconfigured_h)
    assert _close(sup.rho, run.metrics.rho_final)
    k = out.method("derate").points[3]
    scale = s.config.reference.scale * k.knob
    run = run_scenario(_variant(s, reference={"scale": scale}))
    assert _close(k.t_rul_lb_h, run.prognostics.t_rul_lb_nominal_h)
    assert _close(k.rms_driver, run.metrics.rms_driver_nominal)
    f = out.method("prefilter").points[3]
    run = run_scenario(_variant(s, reference={"prefilter_hz": f.knob}))
    assert _close(f.t_rul_lb_h, run.prognostics.t_rul_lb_nominal_h)
    assert _close(f.rms_driver, run.metrics.rms_driver_nominal)
    prod = out.method("production").points[0]
    assert _close(prod.t_rul_lb_h, run_scenario(s).prognostics.t_rul_lb_nominal_h)


def test_the_mildest_derating_meets_and_a_milder_one_does_not(case):
    """prolong recommends k: a run of the command scaled by k meets the mission, by k + 1e-3
    (milder) it does not."""
    name, s, out = case
    k = out.derate_needed
    assert k is not None and 0 < k < 1
    T = s.config.mission.t_mission_h
    for scale, meets in ((k, True), (min(1.0, k + 1e-3), False)):
        run = run_scenario(_variant(s, reference={"scale": s.config.reference.scale * scale}))
        assert (run.prognostics.t_rul_lb_nominal_h >= T) is meets


def test_no_causal_point_within_the_limits_beats_the_limit(case):
    """Every point of every causal method that holds the limits lies on or above the limit
    front at its driver RMS (within the stated tolerance), and the front's value there is
    itself a simulated figure: its plan, run through the production loop alone from rest
    (the simulator, not the QP), tracks as well with no more driver."""
    from prolong.analysis.limit import limit_front
    from prolong.app import build

    name, s, out = case
    assert out.below_limit == ()
    assert all(p.limits_held for p in out.method("limit").points)
    held = [p for m in out.methods if m.causal for p in m.points if p.limits_held]
    assert len(held) >= 15
    b = build(s)
    c = s.config
    front = limit_front(
        b.system, b.reference, b.limits, driver=b.phm.modes[0].driver, Ts=c.mpc.Ts,
        t_from=b.steady_from_s, t_to=c.simulation.duration_s, hold=b.controller.mpc.hold,
        mode=c.plant.mode, substeps=c.plant.substeps, load=b.load,
        state_limits=dict(c.constraints.state_max),
    )  # fmt: skip
    driver = b.system.index(b.phm.modes[0].driver)
    for p in held:
        lim = front.at_driver_rms(p.rms_driver)
        run = run_closed_loop(
            b.system, front.command(lim, b.reference), duration=c.simulation.duration_s,
            Ts=c.mpc.Ts, mode=c.plant.mode, substeps=c.plant.substeps, load=b.load,
            hold=b.controller.mpc.hold,
        )  # fmt: skip
        track = math.sqrt(
            np.trapezoid((run.state(s.system.roles.tracked) - b.reference(run.t))[
                run.t >= b.steady_from_s - 1e-12] ** 2, run.t[run.t >= b.steady_from_s - 1e-12])
            / (c.simulation.duration_s - b.steady_from_s)
        )  # fmt: skip
        assert math.sqrt(run.mean_square(driver, b.steady_from_s)) <= max(
            p.rms_driver, lim.driver_rms) * (1 + 1e-3)  # fmt: skip
        assert p.tracking_rms >= track * (1 - out.limit_tolerance)


# a voice-coil positioner's closed loop nobody else in the tests uses, its coil insulation an
# Arrhenius fault; a short run on a coarse grid (the CLI's shape is what is tested here)
COIL = """
[plant]
model = "statespace"
states = ["x", "v", "i"]
A = [[0, 1, 0], [0, -5.0, 10.0], [-1.0e6, -5.0e4, -500.0]]
B_r = [[0], [0], [1.0e6]]
B_v = [[0], [-2.0], [0]]
disturbances = ["F_load"]
setpoint = "r"
tracked = "x"
units = { x = "m", v = "m/s", i = "A", r = "m", F_load = "N" }
mode = "continuous"
substeps = 10

[reference]
kind = "sine"
frequency_hz = 4.0
amplitude = 0.02

[load]
F_load = 0.5

[mpc]
Ts = 0.005
horizon = 20
rho = 100.0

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

[constraints.state_max]
i = 2.0

[mission]
t_mission_h = 70.0

[simulation]
duration_s = 2.0
steady_from_s = 1.5
"""


def test_the_cli_prints_the_table_and_the_verdict(tmp_path, capsys):
    """In-process (the subprocess path is every other command's test): the table, the
    verdict, compare.json valid against its schema, front.png."""
    from prolong.cli import app

    path = tmp_path / "coil.toml"
    path.write_text(COIL)
    app(args=["compare", str(path), "--out", str(tmp_path / "c")], standalone_mode=False)
    out = capsys.readouterr().out
    assert "cost [m]" in out and "the mildest derating that meets" in out
    assert "at equal life, prolong tracks with" in out
    assert (tmp_path / "c" / "front.png").stat().st_size > 10_000
    rep = json.loads((tmp_path / "c" / "compare.json").read_text())
    jsonschema.validate(rep, schema("compare.schema.json"))
    assert rep["prolong"]["method"] == "fixed_rho" and rep["below_limit"] == []


def test_a_scenario_of_several_loops_is_refused():
    s = load_scenario(ROOT / "examples" / "two_rudders" / "reconfiguration.toml")
    with pytest.raises(ConfigError, match="compare runs one loop"):
        compare_scenario(s)


def _flat(path: Path) -> str:
    return " ".join(path.read_text(encoding="utf-8").split())


def test_the_docs_and_the_readme_quote_todays_figures(case):
    """docs/compare.md's verdict lines are those of today's code, and every figure its prose
    and the README's paragraph give is recomputed here, to the digits they print."""
    name, s, out = case
    docs, readme = _flat(ROOT / "docs" / "compare.md"), _flat(ROOT / "README.md")
    assert out.verdict in docs
    by = {x.name: x for x in out.summary}
    P = out.prolong
    if name == "x38":
        cost = f"{by['derate'].tracking_at_mission:.3f}"
        assert cost == f"{by['fixed_rho'].tracking_at_mission:.3f}"  # "either way"
        lim = by["limit"].tracking_at_mission
        share = round(100 * lim / by["derate"].tracking_at_mission)
        k = f"{out.derate_needed:.3f}"
        for text in (docs, readme):
            assert f"k = {k}" in text
        assert f"{P.t_rul_lb_h:,.0f} h at a loss of {P.tracking_rms:.3f} rad" in docs
        assert f"costs {lim:.3f} rad, {share} % of what" in docs
        assert f"costs {cost} rad of tracking loss either way" in readme
        assert f"settles past it at {P.tracking_rms:.3f} rad" in readme
        assert f"shows that {lim:.3f} rad would do" in readme
    else:
        assert out.prolong_method == "fixed_rho" and P.knob == 1e4
        assert f"buys {P.t_rul_lb_h:,.0f} h for a {out.t_mission_h:,.0f} h mission" in docs
        assert f"costs {by['fixed_rho'].tracking_at_mission:.2f} rad/s, the limit " \
               f"{by['limit'].tracking_at_mission:.2f}" in docs  # fmt: skip
        tracks = f"{1 / by['derate'].tracking_ratio:.0%}".replace("%", " %")
        reach = f"{1 / by['limit'].life_ratio:.0%}".replace("%", " %")
        assert f"prolong tracks with {tracks} of derating's loss and reaches {reach} of the " \
               "life the limit allows" in readme  # fmt: skip


def test_survival_is_counted_over_the_same_drawn_actuators():
    """--missions: each causal point's policy through whole missions of the same actuators.
    The production loop's count equals `prolong mission`'s nominal arm with the same seed
    (the same draws, another code path), derating at k = 1 is the production loop again,
    and the limit (a plan, not a policy) has none."""
    from prolong.analysis.comparison import Knobs
    from prolong.app.missions import run_mission_study

    s = default_scenario()
    T = s.config.mission.t_mission_h
    knobs = Knobs(derate=(1.0,), prefilter_hz=(8.0,), rho=(1e3,), missions_h=(T,),
                  limit_points=2)  # fmt: skip
    out = compare_scenario(s, knobs=knobs, missions=1, seed=5)
    assert out.missions == 1
    by = {m.name: m for m in out.methods}
    for name in ("production", "derate", "prefilter", "fixed_rho", "supervised_rul_tracking"):
        assert all(p.survival is not None and 0 <= p.survival <= 1 for p in by[name].points)
    assert all(p.survival is None for p in by["limit"].points + by["supervised"].points)
    prod = by["production"].points[0].survival
    assert [p.survival for p in by["derate"].points if p.knob == 1.0] == [prod]
    study = run_mission_study(s, 1, 5)
    assert prod == pytest.approx(study.to_json()["survival_nominal"])
    assert "counted over 1 drawn actuator, alive" in out.verdict
    CompareRecord.model_validate(json.loads(json.dumps(out.to_json())))


def test_the_mildest_derating_is_found_when_life_does_not_grow_steadily_with_k():
    """A spring and an aiding load make the driver least inside (0, 1): the bisection starts
    from the k tried, and what it recommends meets while k + 1e-3 misses."""
    from prolong.analysis.comparison import Knobs

    s = load_scenario(ROOT / "tests" / "data" / "compare_spring.toml")
    knobs = Knobs(derate=(1.0, 0.98, 0.96, 0.94, 0.9), prefilter_hz=(), rho=(1e3,),
                  missions_h=(s.config.mission.t_mission_h,), limit_points=2)  # fmt: skip
    out = compare_scenario(s, knobs=knobs)
    k = out.derate_needed
    assert k is not None and 0.9 < k < 1
    T = s.config.mission.t_mission_h
    for scale, meets in ((k, True), (k + 1e-3, False)):
        run = run_scenario(_variant(s, reference={"scale": scale}))
        assert (run.prognostics.t_rul_lb_nominal_h >= T) is meets


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: compare_scenario("file.toml"), "takes a Scenario"),
        (lambda: compare_scenario(default_scenario(), missions=1.5), "missions must be"),
    ],
)
def test_what_compare_is_given_is_checked(call, message):
    with pytest.raises(ConfigError, match=message):
        call()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(derate=()), "needs at least one value"),
        (dict(derate=0.5), "must be a sequence"),
        (dict(derate="abc"), "must be a sequence"),
        (dict(derate=(True,)), "must hold numbers"),
        (dict(rho=(-1.0,)), "out of range"),
        (dict(limit_points=1), "limit_points"),
    ],
)
def test_bad_knobs_are_refused(kwargs, message):
    from prolong.analysis.comparison import Knobs

    base = dict(derate=(1.0,), prefilter_hz=(), rho=(1.0,))
    with pytest.raises(ConfigError, match=message):
        Knobs(**{**base, **kwargs})


def test_bad_run_conditions_are_refused():
    """compare_methods checks what compare_reconfiguration checks, and prolong's own rho."""
    from prolong.analysis.comparison import compare_methods
    from prolong.app import build
    from prolong.app.compare import SupervisorFactory

    b = build(default_scenario())
    sup = {"supervised": SupervisorFactory(b, "rul_tracking")}
    args = (b.system, b.reference, b.controller, b.phm)
    ok = dict(t_mission_h=4700.0, duration_s=2.0, steady_from_s=1.0, supervisors=sup)
    for bad, message in (
        (dict(rho=float("nan")), "rho"),
        (dict(rho=-1.0), "rho"),
        (dict(load=(1.0, 2.0)), "load has 2"),
        (dict(hold="xoh"), "hold"),
        (dict(initial_damage=2.0), "initial_damage"),
        (dict(steady_from_s=5.0), "steady_from_s"),
        (dict(supervisors={"other": sup["supervised"]}), "'supervised'"),
    ):
        with pytest.raises(ConfigError, match=message):
            compare_methods(*args, **{**ok, **bad})
