"""A supervised run's end is warned when its figures are not those of a settled loop
(issue 16, item 1, the warnings): ρ still moving, at its bound, chattering, mission missed."""

from prolong.app.runner import _supervisor_warnings
from prolong.supervision.supervisor import SupervisorRecord


def _history(rhos, active=True):
    return tuple(
        SupervisorRecord(t=0.5 * i, rho=r, t_rul_lb_h=5000.0, t_rul_ub_h=6000.0, eta=0.1,
                         active=active)
        for i, r in enumerate(rhos)
    )  # fmt: skip


CFG = {"law": "rul_tracking", "rho_max": 1e5, "variance": 1e-2, "gain": 1.0,
       "threshold": 1e-3}  # fmt: skip
INFLECTION = {**CFG, "law": "inflection"}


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
    from prolong.app.runner import _whole_periods

    assert _whole_periods(100 / 3, 0.02) == "use 100 samples (window_s = 2, 3 period(s))"
    assert _whole_periods(25.0, 0.02) == "use 25 samples (window_s = 0.5, 1 period(s))"
