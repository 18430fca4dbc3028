"""The three tiers of §4.2 on the two-rudder case (issue 12): escalation, what backs each
figure, the allocation's arithmetic, and bad input."""

import json
import math
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from prolong.app import parse_scenario, run_scenario
from prolong.app.hierarchy import LEVELS, run_hierarchy
from prolong.errors import ConfigError

EXAMPLE = Path(__file__).parents[2] / "examples" / "two_rudders" / "redistribution.toml"
DATA = tomllib.loads(EXAMPLE.read_text())
SCHEMA = json.loads(
    resources.files("prolong").joinpath("schemas/hierarchy.schema.json").read_text()
)


def _with(damage=None, **sections):
    d = json.loads(json.dumps(DATA))
    if damage is not None:
        d["channels"][1]["initial_damage"] = damage
    for k, v in sections.items():
        d[k] = v
    return d


@pytest.fixture(scope="module")
def sweep():
    """The right rudder's damage grows; the left stays healthy."""
    return {d: run_hierarchy(parse_scenario(_with(d))) for d in (0.0, 0.25, 0.35, 0.45, 0.5)}


def test_the_tier_escalates_in_order_as_the_damage_grows(sweep):
    levels = [sweep[d].level for d in sorted(sweep)]
    assert levels == list(LEVELS)  # none, reconfiguration, redistribution, mission, infeasible
    assert [LEVELS.index(x) for x in levels] == sorted(LEVELS.index(x) for x in levels)


def test_every_mission_met_is_backed_by_every_channel(sweep):
    for o in sweep.values():
        T = o.t_mission_h
        assert o.mission_met == all(c.t_rul_lb_h >= T for c in o.channels)
        for c in o.channels:
            assert c.mission_met == (c.t_rul_lb_h >= T)
        assert o.mission_met == (o.level != "infeasible")
        assert (o.infeasible_by_h > 0) == (not o.mission_met)


def test_the_degraded_rudder_carries_less_and_the_effect_is_the_command(sweep):
    for o in sweep.values():
        left, right = o.channels
        assert math.isclose(left.share + right.share, 1.0, abs_tol=1e-12)
        if o.level in ("redistribution", "mission_adaptation", "infeasible"):
            assert right.share < left.share
        assert o.constraint_violation == 0.0  # Table 7.1 at every grid point, every run
        assert o.effect_error_max < 1e-9  # Σ e_i r_i = σ_p r_p wherever nothing saturates
        # what they apply: each |Δu_i| <= Table 7.1's 5° and Σ e_i = 1, nothing saturates
        assert o.effect_setpoint_error_max <= math.radians(5.0) * (1 + 1e-9)
        for row in o.runs:
            for run in row:
                assert run.constraints.violation == 0.0


def test_mission_adaptation_scales_only_the_lowest_priority_and_only_when_needed(sweep):
    o = sweep[0.45]
    cruise, training = o.scales
    assert cruise == 1.0 and 0.5 <= training < 1.0
    tiers = [(d.tier, d.action) for d in o.decisions]
    assert ("redistribution", "exhausted") in tiers  # the tier below was tried first
    assert tiers.index(("redistribution", "exhausted")) < tiers.index(
        ("mission_adaptation", "scales")
    )
    # independent: with the training phase held at scale 1 the same case misses
    held = _with(0.45)
    held["mission"]["phases"][1]["min_scale"] = 1.0
    assert run_hierarchy(parse_scenario(held)).level == "infeasible"


def test_the_training_scale_is_the_least_that_meets_the_mission(sweep):
    """#27, the audit's case: the scale the tiers adopt (~0.77, where the forecast of the
    first stage's windows asked for 0.635 and the audit found 0.757 enough) meets the
    mission on single runs of each phase at the plan, and 1 % less adaptation misses
    whatever the shares."""
    o = sweep[0.45]
    training = o.scales[1]
    lives = [_single_phase_life(o, i, d) for i, d in ((0, 0.0), (1, 0.45))]
    assert min(lives) >= o.t_mission_h and min(lives) / o.t_mission_h - 1 < 0.005
    held = _with(0.45)
    held["mission"]["phases"][1]["min_scale"] = 1.01 * training
    assert run_hierarchy(parse_scenario(held)).level == "infeasible"


def _single_phase_life(o, i, damage):
    """Channel ``i``'s t_RUL(lb) over the mission recomputed from single-loop runs of each
    phase with its damage (the runner's own prediction, no forecast): each phase's damage
    rate is (H_lb - L0) / t_p, so over the mission t_RUL(lb) = 1 / Σ_p (f_p / t_p)."""
    ch = o.channels[i]
    rates = []
    for k, p in enumerate(o.phases):
        one = _with(0.0)
        del one["channels"]
        one["mission"] = {"t_mission_h": o.t_mission_h}
        one["prognostics"] = {"initial_damage": damage}
        share = ch.share / ch.effectiveness * o.scales[k]
        one["reference"] = {**one["reference"], **p.reference, "scale": share}
        res = run_scenario(parse_scenario(one))
        rates.append(p.phase.fraction / res.prognostics.t_rul_lb_reconfigured_h)
    return 1.0 / sum(rates)


def test_a_channels_mission_life_is_the_weighted_damage_rate_of_its_phases(sweep):
    o = sweep[0.35]
    assert o.channels[1].t_rul_lb_h == pytest.approx(_single_phase_life(o, 1, 0.35), rel=1e-6)


def test_the_json_validates_and_names_every_field(sweep):
    jsonschema = pytest.importorskip("jsonschema")
    docs = (Path(__file__).parents[2] / "docs" / "hierarchy.md").read_text()
    from prolong.app.records import HierarchyRecord

    for o in sweep.values():
        jsonschema.validate(o.to_json(), SCHEMA)
        HierarchyRecord.model_validate(o.to_json())
    for key in SCHEMA["properties"]:
        assert f"`{key}`" in docs, key


def _row(o):
    """One line of docs/hierarchy.md's table, as the docs print it."""
    left, right = o.channels
    level = o.level
    if level == "infeasible":
        level += f" ({o.infeasible_by_h:,.0f} h short)"
    shares = " / ".join(f"{c.share:.3f}".rstrip("0").rstrip(".") for c in o.channels)
    scale = f"{o.scales[1]:.3f}".rstrip("0").rstrip(".")
    lives = " / ".join(f"{c.t_rul_lb_h:,.0f}" for c in o.channels)
    return [f"{right.initial_damage:g}", level, shares, scale, lives]


def test_the_outcome_plots_itself(sweep):
    o = sweep[0.45]
    assert o.plot("channels").axes
    bars = [r.get_height() for ax in o.plot("allocation").axes for c in ax.containers for r in c]
    assert any(
        np.allclose(bars[i : i + len(o.scales)], o.scales) for i in range(len(bars))
    )  # the phases' scales the tiers ended with, not another figure's
    with pytest.raises(ConfigError, match="channels"):
        o.plot("nope")


def test_the_docs_table_is_what_the_tiers_give(sweep):
    """Every figure of docs/hierarchy.md's two-rudder table comes from this sweep."""
    docs = (Path(__file__).parents[2] / "docs" / "hierarchy.md").read_text()
    rows = [
        [c.strip().strip("`") for c in line.strip("|").split("|")]
        for line in docs.splitlines()
        if line.startswith("| ") and ("toml" in line or "healthy" in line)
    ]
    assert len(rows) == len(sweep)
    for row, d in zip(rows, sorted(sweep), strict=True):
        assert row[1:] == _row(sweep[d]), row[0]


@pytest.mark.parametrize(
    "change, key",
    [
        (lambda d: d["channels"].append({"name": "left"}), "duplicate name"),
        (lambda d: d["mission"]["phases"][0].update(fraction=0.6), "sum to 1"),
        (lambda d: d["mission"]["phases"][1].update(min_scale=0.0), "min_scale"),
        (lambda d: d["mission"]["phases"][1].update(min_scale=1.5), "min_scale"),
        (lambda d: [c.update(share=0.6) for c in d["channels"]], "share"),
        (lambda d: d["channels"][0].update(share=0.5), "share: give it for every channel"),
        (lambda d: d["channels"][0].update(colour="red"), "colour"),
        (lambda d: d["mission"]["phases"][0].update(speed=3), "speed"),
        (lambda d: d["mission"]["phases"][1].update(amplitude_deg="x"), "amplitude"),
        (lambda d: d["channels"][1].update(initial_damage=-0.1), "initial_damage"),
        (lambda d: d["channels"][1].update(ambient_K=0.0), "ambient_K"),
        (lambda d: d["mission"]["phases"][0].update(priority=0), "priority"),
        (lambda d: d["mission"]["phases"][0].pop("fraction"), "fraction"),
        (lambda d: d.update(channels=[]), "channels"),
        (lambda d: d["mission"].update(phases="cruise"), "phases"),
    ],
)
def test_bad_input_is_one_line_naming_the_key(change, key):
    d = _with()
    change(d)
    with pytest.raises(ConfigError) as exc:
        parse_scenario(d)
    msg = str(exc.value)
    assert key in msg and "\n" not in msg, msg


def test_channels_of_different_plants_and_limits_keep_their_own():
    """The right rudder is heavier (Table D.1's J_l +20 %) and limited to 50°: its share
    stays inside its own limit in every phase, and its own limits hold at every point."""
    d = _with(0.0)
    d["channels"][0]["initial_damage"] = 0.4  # the left one is now the weak one
    d["channels"][1].update(plant={"parameters": {"J_l": 0.024}}, constraints={"u_max_deg": 50.0})
    o = run_hierarchy(parse_scenario(d))
    right = o.channels[1]
    peak = max(a * amp for a, amp in zip(o.scales, (40.0, 45.0), strict=True))
    assert right.share / right.effectiveness * peak <= 50.0 + 1e-9
    assert right.share > o.channels[0].share  # the healthy one carries more
    for run in o.runs[1]:
        assert run.scenario.config.constraints.setpoint_max == pytest.approx(math.radians(50.0))
        assert run.scenario.system.plant is not o.runs[0][0].scenario.system.plant
        assert run.constraints.violation == 0.0


def test_a_reviewers_cases_are_handled():
    """[prognostics] initial_damage is the channels' default; [reference] scale multiplies
    in; a nominal split beyond a channel's limit starts within it; limits that cannot carry
    the command, a per-channel mode, sweeps and feasibility are refused; the shortfall is
    the simulated one."""
    from prolong.app.feasibility import feasibility

    base = {"reference": {"kind": "sine", "frequency_hz": 2.0, "amplitude_deg": 40.0},
            "mission": {"t_mission_h": 5000.0}, "supervisor": {"law": "off"},
            "simulation": {"duration_s": 2.0, "steady_from_s": 1.0},
            "channels": [{"name": "a"}, {"name": "b"}]}  # fmt: skip
    d = json.loads(json.dumps(base))
    d["prognostics"] = {"initial_damage": 0.4}
    assert [c.initial_damage for c in parse_scenario(d).hierarchy.channels] == [0.4, 0.4]
    d = json.loads(json.dumps(base))
    d["channels"][1]["constraints"] = {"u_max_deg": 30.0}
    o = run_hierarchy(parse_scenario(d))
    b = o.channels[1]
    assert b.share / b.effectiveness * 40.0 <= 30.0 + 1e-9  # started within its limit
    assert o.decisions[0].tier == "redistribution"
    d["channels"][0]["constraints"] = {"u_max_deg": 30.0}
    with pytest.raises(
        ConfigError, match=r"\[\[channels\]\] constraints: .*cannot carry the command"
    ):
        run_hierarchy(parse_scenario(d))
    d = json.loads(json.dumps(base))
    d["channels"][1]["plant"] = {"mode": "discrete"}
    with pytest.raises(ConfigError, match="mode"):
        parse_scenario(d)
    with pytest.raises(ConfigError, match="single loops|one loop"):
        feasibility(parse_scenario(json.loads(json.dumps(base))))
    o = run_hierarchy(parse_scenario(_with(0.5)))  # infeasible: the right rudder is short
    weakest = _single_phase_life(o, 1, 0.5)
    assert o.infeasible_by_h == pytest.approx(o.t_mission_h - weakest, rel=1e-6)


def test_names_that_look_like_markup_are_printed_as_they_are(tmp_path):
    from tests._cli import prolong

    f = tmp_path / "m.toml"
    f.write_text(
        '[simulation]\nduration_s = 2.0\nsteady_from_s = 1.0\n[supervisor]\nlaw = "off"\n'
        '[[channels]]\nname = "[/bold]"\n[[channels]]\nname = "[red]b"\n'
    )
    p = prolong("run", str(f), "--no-plots", "--out", str(tmp_path / "out"))
    assert p.returncode == 0, p.stderr
    assert "[/bold]" in p.stdout and "[red]b" in p.stdout


def test_a_scenario_changed_in_python_is_refused_by_the_tiers_not_ignored():
    """The hostile review: the tiers built each channel from the file's tables, so a
    configuration replaced in Python was silently ignored; now it is refused by name."""
    import dataclasses

    from prolong.app import load_scenario
    from prolong.errors import ConfigError

    s = load_scenario(Path(__file__).parents[2] / "examples/two_rudders/redistribution.toml")
    s2 = dataclasses.replace(s, config=s.config.replace(reference={"amplitude": 0.1}))
    with pytest.raises(ConfigError, match="changed after it was read"):
        run_hierarchy(s2)


def test_a_supervisor_that_engages_at_a_higher_share_is_found_by_the_probe():
    """The audit's three DC motors (#27): the healthy motors' cruise supervisors engage
    only once their share rises, which forecasts from lower shares cannot see; a split
    meets the mission at full training demand within the search's tolerance (without the
    probe the tiers cut training by 0.9 %)."""
    data = tomllib.loads(
        (Path(__file__).parents[2] / "examples/dc_motor/scenario.toml").read_text()
    )
    data["constraints"].update(setpoint_max=800.0, du_max=30.0, rate_max=4.0)
    data["mission"] = {
        "t_mission_h": 9000.0,
        "phases": [
            {"name": "cruise", "fraction": 0.7, "priority": 1},
            {"name": "training", "fraction": 0.3, "priority": 2, "amplitude": 105.0,
             "min_scale": 0.4},
        ],
    }  # fmt: skip
    data["supervisor"] = {"law": "rul_tracking"}
    data["channels"] = [
        {"name": "left"},
        {"name": "mid", "initial_damage": 0.15},
        {"name": "right", "initial_damage": 0.45},
    ]
    o = run_hierarchy(parse_scenario(data))
    assert o.mission_met and o.scales[0] == 1.0 and o.scales[1] > 0.995, o.decisions


def test_each_channel_in_each_phase_is_built_once_from_typed_objects(monkeypatch):
    """#25 item 2: the tiers compose objects (a channel's plant, limits and fault with a
    phase's command), built when the scenario is read; running them reads no TOML."""
    import prolong.app.loop as scenario_module

    d = _with(0.1, supervisor={"law": "off"}, simulation={"duration_s": 2.0, "steady_from_s": 1.0})
    d["channels"][1].update(
        plant={"parameters": {"J_l": 0.024}},
        constraints={"u_max_deg": 50.0, "state_max": {"omega_m": 900.0}},
        ambient_K=320.0,
    )
    s = parse_scenario(d)
    h = s.hierarchy
    assert len(h.loops) == 2 and all(len(row) == 2 for row in h.loops)
    right_training = h.loops[1][1]
    # the channel's own plant and limits; the scenario's current limit kept beside its own
    assert right_training.system.plant is not h.loops[0][1].system.plant
    lim = right_training.config.constraints
    assert lim.setpoint_max == pytest.approx(math.radians(50.0))
    assert set(lim.state_max) == set(s.config.constraints.state_max) | {"omega_m"}
    assert right_training.faults[0].ambient_K == 320.0
    assert h.loops[0][1].faults[0].ambient_K == s.faults[0].ambient_K
    assert right_training.config.prognostics.initial_damage == 0.1
    # the phase's command (amplitude_deg = 45 in training), the cruise's the scenario's
    assert right_training.config.reference.amplitude == pytest.approx(math.radians(45.0))
    assert h.loops[1][0].config.reference == s.config.reference

    def refuse(*_a, **_k):
        raise AssertionError("the tiers parsed a scenario")

    import prolong.app.scenario as reader

    monkeypatch.setattr(reader, "parse_scenario", refuse)
    monkeypatch.setattr(scenario_module, "read_loop", refuse)
    monkeypatch.setattr(scenario_module, "_read_plant", refuse)
    o = run_hierarchy(s)
    assert o.runs[1][1].scenario is right_training


def test_a_channel_key_wins_over_the_scenario_s_in_either_name():
    d = _with(constraints={"u_max_deg": 60.0})
    d["channels"][1]["constraints"] = {"setpoint_max": 0.8}
    right = parse_scenario(d).hierarchy.loops[1][0]
    assert right.config.constraints.setpoint_max == 0.8


def test_an_ambient_temperature_for_a_fault_that_has_none_is_refused():
    data = tomllib.loads(
        (Path(__file__).parents[2] / "examples/ball_screw/scenario.toml").read_text()
    )
    data["channels"] = [{"name": "a"}, {"name": "b", "ambient_K": 320.0}]
    with pytest.raises(
        ConfigError, match=r"\[\[channels\]\] 'b'.*no ambient temperature|ambient_K"
    ):
        parse_scenario(data)


def test_the_hostile_review_of_the_composed_loops():
    """#25's hostile review: a channel may not track another state or rename its units; the
    API refuses what the file reader refuses; a phase's table is read when the file is."""
    from prolong.app import build
    from prolong.app.hierarchy import tiers_of
    from prolong.app.scenario import derive

    screw = tomllib.loads(
        (Path(__file__).parents[2] / "examples/ball_screw/scenario.toml").read_text()
    )
    for change in ({"tracked": "v_l"}, {"units": {"x_l": "mm"}}):
        d = json.loads(json.dumps(screw))
        d["channels"] = [{"name": "a"}, {"name": "b", "plant": change}]
        with pytest.raises(ConfigError, match=r"\[\[channels\]\] 'b'.*plant (tracked|units)"):
            parse_scenario(d)
    d = json.loads(json.dumps(screw))
    d["channels"] = [{"name": "a"}, {"initial_damage": 0.1}]
    with pytest.raises(ConfigError) as exc:
        parse_scenario(d)
    assert str(exc.value) == "[[channels]] 2: scenario key [channels] name: required"
    single = parse_scenario(
        {k: v for k, v in _with().items() if k != "channels"} | {"mission": {"t_mission_h": 1.0}}
    )
    for bad in (True, "300", 1e6, 50.0):
        with pytest.raises(ConfigError, match="ambient_K"):
            derive(single, ambient_K=bad)
    h = parse_scenario(_with(0.2))
    for call in (lambda: build(h), lambda: derive(h), lambda: build(None), lambda: tiers_of(None)):
        with pytest.raises(ConfigError):
            call()
    d = _with()
    d["mission"]["phases"][1].update(kind="csv", path="nope.csv")
    with pytest.raises(ConfigError, match=r"\[\[mission.phases\]\] 'training'.*nope.csv"):
        parse_scenario(d)
