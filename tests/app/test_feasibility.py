"""`prolong feasibility` (Fig. 7.1): its verdicts against what the supervised runs then do."""

import json
from pathlib import Path

import numpy as np
import pytest

from prolong.app import default_scenario, load_scenario, parse_scenario, run_scenario
from prolong.app.feasibility import feasibility
from tests._cli import prolong

EXAMPLES = Path(__file__).parents[2] / "examples"


def test_x38_default_is_feasible_and_the_supervised_run_meets_the_mission():
    s = default_scenario()
    rep = feasibility(s)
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


def test_more_authority_is_found_when_it_helps():
    """With du_max = 1 deg the default mission is missed; the search finds the authority
    that meets it, and that authority does meet it."""
    s = parse_scenario({"constraints": {"du_max_deg": 1.0}})
    rep = feasibility(s)
    assert not rep.feasible and rep.du_max_needed is not None
    assert np.deg2rad(1.0) < rep.du_max_needed < np.deg2rad(5.0)
    more = parse_scenario(
        {"constraints": {"du_max_deg": float(np.rad2deg(rep.du_max_needed)) * 1.02}}
    )
    assert feasibility(more).feasible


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
