"""A supervised run's end is warned when its figures are not those of a settled loop
(issue 16, item 1, the warnings): ρ still moving, at its bound, chattering, mission missed."""

import pytest

from prolong.app.config import SupervisorSettings
from prolong.app.runner import _supervisor_warnings
from prolong.supervision.supervisor import SupervisorRecord


def _history(rhos, active=True):
    return tuple(
        SupervisorRecord(t=0.5 * i, rho=r, t_rul_lb_h=5000.0, t_rul_ub_h=6000.0, eta=0.1,
                         active=active)
        for i, r in enumerate(rhos)
    )  # fmt: skip


CFG = SupervisorSettings(law="rul_tracking", rho_max=1e5, variance=1e-2, gain=1.0,
                         threshold=1e-3)  # fmt: skip
INFLECTION = CFG.model_copy(update={"law": "inflection"})


def test_a_settled_run_that_meets_the_mission_is_not_warned():
    # the random step of (7.10) (sigma_w = 0.1) dithers rho: not adaptation, at 86 or at 1
    assert _supervisor_warnings(_history([1.0, 5.0, 20.0, 85.4, 85.5, 85.45]), (), INFLECTION,
                                True, 5000.0, 4700.0) == []  # fmt: skip
    assert _supervisor_warnings(_history([1.0, 1.2, 0.95, 1.1, 1.0, 1.25, 1.05]), (), INFLECTION,
                                True, 5000.0, 4700.0) == []  # fmt: skip


def test_each_unsettled_end_is_named():
    w = _supervisor_warnings(_history([1.0, 2.0, 4.0]), (), CFG, True, 5000.0, 4700.0)
    assert len(w) == 1 and "still changing" in w[0] and "2 -> 4" in w[0]
    w = _supervisor_warnings(_history([1.0, 1e5, 1e5]), (), CFG, True, 5000.0, 4700.0)
    assert len(w) == 1 and "rho_max" in w[0]
    w = _supervisor_warnings(_history([57.7, 86.5] * 5), (), CFG, True, 5000.0, 4700.0)
    assert any("changed direction 8 times" in x for x in w), w
    w = _supervisor_warnings(_history([1.0, 1.0]), (), CFG, False, 3732.0, 4700.0)
    assert w == ["the mission is missed with the supervisor: t_RUL(lb) = 3,732 h < 4,700 h at "
                 "rho = 1"]  # fmt: skip
    w = _supervisor_warnings(_history([1.0, 1.2, 1.1, 1.3]), (), INFLECTION, False, 3732.0, 4700.0)
    assert any("never climbed" in x and "threshold" in x for x in w), w


def test_the_loaded_x38_case_warns_that_its_mission_is_missed():
    """§7.8's 30 in*lbf on the default supervised case: rho wanders near 47 and the mission
    is missed; the run says so instead of warnings: []."""
    import tomllib
    from importlib import resources

    from prolong.app.runner import run_scenario
    from prolong.app.scenario import parse_scenario

    data = tomllib.loads(
        resources.files("prolong").joinpath("scenarios/default.toml").read_text("utf-8")
    )
    data["load"] = {"torque_inlbf": 30.0}
    data["simulation"] = {"duration_s": 20.0, "steady_from_s": 18.0}
    out = run_scenario(parse_scenario(data))
    assert not out.prognostics.mission_met
    assert any("mission is missed with the supervisor" in w for w in out.warnings)


def test_the_window_in_seconds():
    """[supervisor] window_s: whole samples or refused by name; whole periods or warned;
    the evaluations come every window_s."""
    import pytest

    from prolong.app.runner import run_scenario
    from prolong.app.scenario import parse_scenario
    from prolong.errors import ConfigError

    base = {"supervisor": {"law": "inflection"}, "simulation": {"duration_s": 3.0,
                                                                "steady_from_s": 2.0}}  # fmt: skip
    with pytest.raises(ConfigError, match=r"\[supervisor\] window_s = 0.55: must be a whole"):
        parse_scenario({**base, "supervisor": {"law": "inflection", "window_s": 0.55}})
    with pytest.raises(ConfigError, match="window_s .* or period .*, not both"):
        parse_scenario({**base, "supervisor": {"law": "inflection", "window_s": 0.5,
                                               "period": 25}})  # fmt: skip
    out = run_scenario(parse_scenario({**base, "supervisor": {"law": "inflection",
                                                              "window_s": 0.6}}))  # fmt: skip
    assert [h.t for h in out.supervisor_history][:3] == pytest.approx([0.6, 1.2, 1.8])
    assert any("window_s = 0.6 (30 samples) is 1.2 periods" in w for w in out.warnings)
    ramp = {**base, "reference": {"kind": "ramp", "slope_deg_s": 5.0}}
    out = run_scenario(parse_scenario(ramp))
    assert out.supervisor_history[0].t == pytest.approx(0.5)  # the 0.5 s default, in seconds


def test_the_window_advice_is_a_whole_number():
    from prolong.app.builder import _whole_periods

    assert _whole_periods(100 / 3, 0.02) == "use 100 samples (window_s = 2, 3 period(s))"
    assert _whole_periods(25.0, 0.02) == "use 25 samples (window_s = 0.5, 1 period(s))"


def _default(**sections):
    import tomllib
    from importlib import resources

    from prolong.app.scenario import parse_scenario

    data = tomllib.loads(
        resources.files("prolong").joinpath("scenarios/default.toml").read_text("utf-8")
    )
    for k, v in sections.items():
        data[k] = {**data.get(k, {}), **v} if k != "reference" else v
    return parse_scenario(data)


def _turns(history, dither):
    import numpy as np

    rhos = np.array([h.rho for h in history])
    moves = np.diff(rhos)
    moves[np.abs(moves) <= np.maximum(0.01 * np.abs(rhos[1:]), dither)] = 0.0
    steps = np.sign(moves[moves != 0])
    return int(np.count_nonzero(np.diff(steps)))


@pytest.mark.parametrize("law", ["inflection", "rul_tracking"])
@pytest.mark.parametrize(
    "case",
    [
        {"reference": {"kind": "sine", "frequency_hz": 1.5, "amplitude_deg": 60.0},
         "mission": {"t_mission_h": 6500.0}, "supervisor": {"period": 25}},
        {"load": {"torque_inlbf": 30.0}},
        {"reference": {"kind": "aperiodic", "amplitude_deg": 60.0},
         "mission": {"t_mission_h": 8000.0}},
        {"reference": {"kind": "aperiodic", "amplitude_deg": 60.0},
         "mission": {"t_mission_h": 9200.0}},
    ],
    ids=["1.5Hz-window-0.75-periods", "30inlbf", "aperiodic-met", "aperiodic-hard"],
)  # fmt: skip
def test_the_supervised_default_meets_the_mission_or_says_why(law, case):
    """Issue 16's cases, both laws: a run either meets its mission or warns why, and
    once the mission is met ρ turns (beyond the random step) a bounded number of times."""
    from prolong.app.runner import run_scenario

    case = {**case, "supervisor": {"law": law, **case.get("supervisor", {})}}
    out = run_scenario(_default(**case))
    if not out.prognostics.mission_met:
        assert any("mission is missed" in w for w in out.warnings), out.warnings
    met_from = next(
        (i for i, h in enumerate(out.supervisor_history) if h.t_rul_lb_h >= 0 and h.active
         and h.t_rul_lb_h >= out.prognostics.t_mission_h), None,
    )  # fmt: skip
    if out.prognostics.mission_met and met_from is not None:
        turns = _turns(out.supervisor_history[met_from:], 0.3 if law == "inflection" else 0.0)
        chatter = any("changed direction" in w for w in out.warnings)
        assert turns <= 3 or chatter, turns  # bounded, or said


@pytest.mark.parametrize("law", ["inflection", "rul_tracking"])
def test_over_five_minutes_the_default_settles_and_stays(law):
    """A 300 s supervised run of the default case: after the mission is met, ρ changes
    direction (beyond dither) at most three times, and the run is not warned."""
    from prolong.app.runner import run_scenario

    out = run_scenario(
        _default(supervisor={"law": law}, simulation={"duration_s": 300.0, "steady_from_s": 298.0})
    )
    hist = out.supervisor_history
    met_from = next(i for i, h in enumerate(hist) if h.t_rul_lb_h >= 4700.0)
    assert _turns(hist[met_from:], 0.3 if law == "inflection" else 0.0) <= 3
    assert out.prognostics.mission_met and out.warnings == ()


def test_the_hostile_cases_are_said(tmp_path):
    """A supervisor that never evaluates, a sample-grid disagreement on a table at the
    sample rate, rho0 outside its bounds, rul_tracking without a band: said or refused."""
    import numpy as np

    from prolong.app.runner import run_scenario
    from prolong.errors import ConfigError

    short = run_scenario(_default(supervisor={"law": "rul_tracking", "horizon_s": 10.0},
                                  simulation={"duration_s": 2.0, "steady_from_s": 1.5}))  # fmt: skip
    assert any("never evaluated" in w for w in short.warnings)
    t = np.arange(0.0, 20.0001, 0.02)
    table = tmp_path / "sine54.csv"
    table.write_text("t,value\n" + "".join(f"{a:.2f},{54 * np.sin(4 * np.pi * a):.9f}\n"
                                           for a in t))  # fmt: skip
    out = run_scenario(_default(reference={"kind": "csv", "path": str(table)},
                                mission={"t_mission_h": 5200.0},
                                supervisor={"law": "rul_tracking"},
                                simulation={"duration_s": 20.0, "steady_from_s": 18.0}))  # fmt: skip
    assert any("from the samples" in w and "fine grid" in w for w in out.warnings)
    assert not any("aliasing" in w for w in out.warnings)
    for bad, key in (({"rho0": 1e6}, "rho0"), ({"law": "rul_tracking", "margin": 0.0}, "margin"),
                     ({"du_growth": 1.0000001}, "du_growth")):  # fmt: skip
        with pytest.raises(ConfigError, match=key):
            _default(supervisor=bad)


def test_supervisor_keys_under_law_off_are_said_to_be_unused():
    from prolong.app.runner import run_scenario

    out = run_scenario(_default(supervisor={"law": "off", "du_start": 0.1},
                                simulation={"duration_s": 1.0, "steady_from_s": 0.5}))  # fmt: skip
    assert any("law = 'off'" in w and "du_start" in w and "period" in w for w in out.warnings)
