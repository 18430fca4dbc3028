"""`prolong feasibility` (Fig. 7.1): its verdicts against what the supervised runs then do."""

import functools
import json
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from prolong.analysis.feasibility import RHO_HIGH, round_up
from prolong.app import default_scenario, load_scenario, parse_scenario, run_scenario
from prolong.app.feasibility import feasibility
from tests._cli import prolong

EXAMPLES = Path(__file__).parents[2] / "examples"


@functools.cache
def _case(name):
    """The scenarios of docs/feasibility.md's table, and their reports."""
    d0 = default_scenario()
    s = {
        "X-38 default (4,700 h)": lambda: d0,
        "X-38, `t_mission_h = 9000`": lambda: replace(
            d0, config=d0.config.replace(mission={"t_mission_h": 9000.0})
        ),
        "X-38, `du_max_deg = 1`": lambda: replace(
            d0, config=d0.config.replace(constraints={"du_max": np.deg2rad(1.0)})
        ),
        "DC motor example": lambda: load_scenario(EXAMPLES / "dc_motor" / "scenario.toml"),
        "ball-screw example": lambda: load_scenario(EXAMPLES / "ball_screw" / "scenario.toml"),
    }[name]()
    return s, feasibility(s)


def test_the_docs_table_is_what_feasibility_gives():
    """Every figure of docs/feasibility.md's table, and of its (a) and (b), from the runs."""
    docs = (Path(__file__).parents[2] / "docs" / "feasibility.md").read_text()
    rows = [
        [c.strip() for c in line.strip().strip("|").split("|")]
        for line in docs.splitlines()
        if line.startswith("| X-38") or line.startswith("| DC") or line.startswith("| ball")
    ]
    assert len(rows) == 5
    for name, law, eta, lives, needed, t_law, verdict in rows:
        s, r = _case(name)
        deg = s.system.name == "x38_ema"
        assert law == r.law and eta == f"{r.eta_high:.3f}", name
        assert lives == f"{r.t_rul_lb_nominal_h:,.0f} → {r.t_rul_lb_high_h:,.0f} h", name
        assert needed == f"{r.required_delta_t_rul_h:,.0f} h", name
        assert t_law == f"{r.t_rul_lb_law_h:,.0f} h", name
        assert verdict.startswith("feasible" if r.feasible else "not feasible"), name
        if r.du_max_needed is not None:
            figure = round_up(np.rad2deg(r.du_max_needed) if deg else r.du_max_needed)
            assert f"= {figure:.4g}°" in verdict, name
        elif not r.feasible:
            top = s.config.constraints.setpoint_max
            assert "no `du_max`" in r.reason.replace("no du_max", "no `du_max`")
            assert f"up to {np.rad2deg(top):.0f}°" in verdict, name
    _, r = _case("X-38 default (4,700 h)")
    assert f"{r.reach[0].gain:.2f} A per rad" in docs
    assert f"({r.reach[0].driver_change:.2f} A)" in docs
    assert f"({100 * r.du_authority:.1f} % for the EMA" in docs
    assert f"({100 * r.rate_authority:.1f} %:" in docs


def test_x38_default_is_feasible_and_the_supervised_run_meets_the_mission():
    s, rep = _case("X-38 default (4,700 h)")
    assert rep.rul_controllable and rep.rul_observable and rep.rul_stabilizable
    assert rep.feasible and rep.du_max_needed is None
    # eta at rho high is the README's fixed-rho figure (0.174), independent of the short run
    assert rep.eta_high == pytest.approx(0.174, abs=0.003)
    assert rep.delta_t_rul_max_h > rep.required_delta_t_rul_h > 0
    # the gain from the set-point to the current: scipy's frequency response of the plant
    from scipy.signal import StateSpace, freqresp

    p = s.system.plant
    _, G = freqresp(StateSpace(p.A, p.B_r, np.eye(5)[:1], np.zeros((1, 1))), w=[2 * np.pi * 2.0])
    assert rep.reach[0].gain == pytest.approx(abs(G[0]), rel=1e-9)
    assert run_scenario(s).prognostics.mission_met


def test_a_mission_out_of_reach_is_not_feasible_and_says_why():
    data = {"mission": {"t_mission_h": 9000.0}}
    rep = feasibility(parse_scenario(data))
    assert not rep.feasible
    assert rep.du_max_needed is None or rep.du_max_needed > np.deg2rad(5.0)
    assert "no du_max" in rep.reason or "would suffice" in rep.reason
    supervised = run_scenario(
        parse_scenario(
            {
                **data,
                "supervisor": {"law": "rul_tracking"},
                "simulation": {"duration_s": 20.0, "steady_from_s": 19.0},
            }
        )
    )
    assert not supervised.prognostics.mission_met


def _at(s, du_max, *, rho_high=False):
    """``prolong run`` on ``s`` with ``du_max`` (and fixed rho high when asked): t_RUL(lb)."""
    config = s.config.replace(mpc={"rho": RHO_HIGH}) if rho_high else s.config
    run = replace(s, config=config.replace(constraints={"du_max": float(du_max)}))
    return run_scenario(run).prognostics.t_rul_lb_reconfigured_h


def _meets_at_it_and_not_below(s, rep, *, rho_high=False, display=1.0):
    """#27: a run at du_max_needed (and at the figure the CLI prints, rounded up in its
    unit) meets the mission under the scenario's law; at 0.97 of it a run misses."""
    T = s.config.mission.t_mission_h
    needed = rep.du_max_needed
    assert _at(s, needed, rho_high=rho_high) >= T
    assert _at(s, round_up(needed * display) / display, rho_high=rho_high) >= T
    assert _at(s, 0.97 * needed, rho_high=rho_high) < T


def test_the_authority_found_meets_the_mission_under_the_scenarios_law():
    """The X-38 (its inflection law, the run's own grid) with du_max = 1 deg misses the
    default mission; at rho high 2.2 deg would do, but the law the scenario runs needs
    more: the figure is the law's, and a run at it meets."""
    d0 = default_scenario()
    s = replace(d0, config=d0.config.replace(constraints={"du_max": np.deg2rad(1.0)}))
    rep = feasibility(s)
    assert not rep.feasible and rep.law == "inflection" and rep.du_max_needed is not None
    assert rep.t_rul_lb_law_h < s.config.mission.t_mission_h
    assert np.deg2rad(1.0) < rep.du_max_needed < s.config.constraints.setpoint_max
    assert "under the inflection law" in rep.reason
    _meets_at_it_and_not_below(s, rep, display=180 / np.pi)
    # [supervisor] law = "off": the verdict is at fixed rho high, on prolong run's grid
    off = replace(s, config=s.config.replace(supervisor={"law": "off"}))
    rep_off = feasibility(off)
    assert rep_off.law == "rho high" and rep_off.du_max_needed < rep.du_max_needed
    _meets_at_it_and_not_below(off, rep_off, rho_high=True, display=180 / np.pi)
    docs = (Path(__file__).parents[2] / "docs" / "feasibility.md").read_text()
    docs = " ".join(docs.split())
    assert f"needs {np.rad2deg(rep_off.du_max_needed):.1f}° at ρ high" in docs
    assert f"inflection law it needs {np.rad2deg(rep.du_max_needed):.1f}°" in docs


def test_the_authority_found_on_a_plant_not_tuned_for_it():
    """The DC motor example under rul_tracking with a tighter |du| and a longer mission."""
    data = tomllib.loads((EXAMPLES / "dc_motor" / "scenario.toml").read_text())
    data["supervisor"] = {"law": "rul_tracking"}
    data["constraints"]["du_max"] = 2.0
    data["mission"] = {"t_mission_h": 12_900.0}
    data["simulation"] = {"duration_s": 16.0, "steady_from_s": 15.0}
    s = parse_scenario(data)
    rep = feasibility(s)
    assert not rep.feasible and rep.law == "rul_tracking" and rep.du_max_needed > 2.0
    _meets_at_it_and_not_below(s, rep)


def test_a_driver_the_set_point_cannot_reach_is_not_rul_controllable():
    data = {
        "plant": {
            "model": "statespace",
            "states": ["a", "b"],
            "A": [[-1.0, 0.0], [0.0, -2.0]],
            "B_r": [[1.0], [0.0]],
            "B_v": [[0.0], [1.0]],
            "disturbances": ["w"],
            "tracked": "a",
        },
        "reference": {"amplitude": 1.0, "frequency_hz": 0.5},
        "load": {"w": 1.0},
        "constraints": {"setpoint_max": 2.0, "du_max": 0.1, "rate_max": 0.05},
        "fault": {"model": "power_law_wear", "driver": "b", "k_per_s": 1e-6},
        "mission": {"t_mission_h": 1e6},
    }
    rep = feasibility(parse_scenario(data))
    assert not rep.rul_controllable and not rep.rul_stabilizable and not rep.feasible
    assert "cannot move b" in rep.reason
    assert any(
        "cannot move its driver 'b'" in w for w in run_scenario(parse_scenario(data)).warnings
    )


@pytest.mark.parametrize("example", ["dc_motor", "ball_screw"])
def test_shipped_examples_feasible_and_the_supervisor_meets_them(tmp_path, example):
    path = EXAMPLES / example / "scenario.toml"
    rep = feasibility(load_scenario(path))
    assert rep.feasible
    text = (
        path.read_text()
        .replace("duration_s = 5.0", "duration_s = 16.0")
        .replace("steady_from_s = 3.0", "steady_from_s = 15.0")
    )
    sup = tmp_path / "s.toml"
    sup.write_text(text + '\n[supervisor]\nlaw = "rul_tracking"\n')
    assert run_scenario(load_scenario(sup)).prognostics.mission_met


def test_cli_feasibility_json_and_map(tmp_path):
    res = prolong("feasibility", "--json", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    rep = json.loads(res.stdout)
    for key in (
        "rul_controllable",
        "rul_observable",
        "rul_stabilizable",
        "eta_high",
        "delta_t_rul_max_h",
        "required_delta_t_rul_h",
        "feasible",
        "reason",
        "du_max_needed",
    ):
        assert key in rep
    rows = (tmp_path / "feasibility_map.csv").read_text().splitlines()
    assert rows[0].startswith("frequency_hz,amplitude,eta_high") and len(rows) == 17
    assert (tmp_path / "feasibility_map.png").stat().st_size > 10_000


def test_a_driver_with_no_dc_gain_is_controllable_over_the_band_and_non_sines_use_their_run():
    """d follows the ramp's derivative only (zero DC gain from the set-point): the band's
    gain, not one frequency, decides; a ramp's short run is the scenario's own run."""
    data = {
        "plant": {
            "model": "statespace",
            "states": ["x", "d"],
            "A": [[-5.0, 0.0], [-5.0, -50.0]],
            "B_r": [[5.0], [5.0]],
            "tracked": "x",
        },
        "reference": {"kind": "ramp", "slope": 0.1},
        "constraints": {"setpoint_max": 100.0, "du_max": 0.5, "rate_max": 0.05},
        "fault": {"model": "power_law_wear", "driver": "d", "k_per_s": 1e-6, "exponent": 2.0},
        "mission": {"t_mission_h": 1e9},
    }
    s = parse_scenario(data)
    rep = feasibility(s)
    assert rep.rul_controllable and rep.reach[0].gain > 0.01
    fixed = run_scenario(parse_scenario({**data, "mpc": {"rho": 1e5}}))
    assert rep.feasible == fixed.prognostics.mission_met
    assert rep.t_rul_lb_high_h == pytest.approx(fixed.prognostics.t_rul_lb_reconfigured_h, rel=0.02)


def test_a_driver_neither_measured_nor_observable_makes_the_rul_unobservable():
    """#27 (Definition 4.2): d is not measured and no measured state depends on it."""
    data = {
        "plant": {
            "model": "statespace",
            "states": ["x", "d", "w"],
            "A": [[-1.0, 0.0, 1.0], [0.0, -2.0, 0.0], [0.0, 0.0, -3.0]],
            "B_r": [[1.0], [1.0], [1.0]],
            "tracked": "x",
        },
        "reference": {"amplitude": 1.0, "frequency_hz": 0.5},
        "constraints": {"setpoint_max": 2.0, "du_max": 0.1, "rate_max": 0.05},
        "fault": {"model": "power_law_wear", "driver": "d", "k_per_s": 1e-6},
        "sensors": {"measured": ["x", "w"]},
        "mission": {"t_mission_h": 4e4},
    }
    rep = feasibility(parse_scenario(data))
    assert not rep.rul_observable and not rep.rul_stabilizable and not rep.feasible
    assert rep.reach[0].controllable and not rep.reach[0].measured
    assert "neither measured nor observable from x, w" in rep.observability
    assert rep.reason.startswith("not RUL observable")
    assert rep.to_json()["rul_observable"] is False
    assert any("not RUL observable" in w for w in run_scenario(parse_scenario(data)).warnings)
    # w measured instead of d's neighbour: still not; d measured: observable
    data["sensors"]["measured"] = ["x", "d"]
    rep = feasibility(parse_scenario(data))
    assert rep.rul_observable and "d is measured" in rep.observability
    # a driver seen through the state it drives: observable without being measured
    data["plant"]["A"] = [[-1.0, 1.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, -3.0]]
    data["sensors"]["measured"] = ["x", "w"]
    rep = feasibility(parse_scenario(data))
    assert rep.rul_observable and "observable from x, w" in rep.observability


def test_a_figure_from_a_supervisor_that_had_not_settled_says_so():
    """The hostile review: a 5 s DC-motor run under rul_tracking from a tiny du_max; the
    law is still adapting in the run at the figure, and life is not monotone in du_max
    there, so the verdict says the figure depends on the run's length."""
    data = tomllib.loads((EXAMPLES / "dc_motor" / "scenario.toml").read_text())
    data["supervisor"] = {"law": "rul_tracking"}
    data["constraints"]["du_max"] = 1e-6
    data["mission"] = {"t_mission_h": 16_000.0}
    s = parse_scenario(data)
    rep = feasibility(s)
    assert rep.du_max_needed is not None
    assert any("rho still changing" in n and "run's length" in n for n in rep.notes)
    # the docs' example of a life that does not grow with du_max
    assert _at(s, 42.92) >= 16_000.0 > _at(s, 60.0)
    docs = " ".join((Path(__file__).parents[2] / "docs" / "feasibility.md").read_text().split())
    assert "42.9 rad/s meets a mission that 60 rad/s misses" in docs
