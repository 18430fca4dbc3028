"""The 100-mission figures docs/missions.md prints, recomputed (a campaign: two minutes on
two workers, run with ``--full-campaigns``; ``make test`` skips it)."""

from pathlib import Path

import pytest

from prolong.app.missions import run_mission_study
from prolong.app.scenario import default_scenario, load_scenario

ROOT = Path(__file__).resolve().parents[2]

DOCUMENTED = {  # docs/missions.md, "The default mission, counted"
    "default": {"survival_nominal": 0.77, "survival_reconfigured": 0.80, "missions_saved": 3,
                "missions_lost": 0, "median": 54.0, "worst_miss": 0.021, "calibrated": True},
    "narrow": {"survival_nominal": 0.88, "survival_reconfigured": 0.97, "missions_saved": 9,
               "missions_lost": 0, "median": 150.0, "worst_miss": 0.041, "calibrated": False},
}  # fmt: skip


@pytest.mark.campaign
@pytest.mark.parametrize("case", ["default", "narrow"])
def test_the_documented_hundred_missions(case, full_campaigns):
    if not full_campaigns:
        pytest.skip("a campaign: run with --full-campaigns")
    s = (default_scenario() if case == "default"
         else load_scenario(ROOT / "examples/missions/narrow_population.toml"))  # fmt: skip
    j = run_mission_study(s, 100, 0, workers=2).to_json()
    want = DOCUMENTED[case]
    for key in ("survival_nominal", "survival_reconfigured", "missions_saved", "missions_lost"):
        assert j[key] == pytest.approx(want[key]), key
    assert j["failure_time_difference_h"]["median"] == pytest.approx(want["median"], abs=0.5)
    bins = [b for b in j["calibration"] if b["miss_below_lb"] is not None]
    assert max(b["miss_below_lb"] for b in bins) == pytest.approx(want["worst_miss"], abs=5e-4)
    assert all(b["calibrated"] for b in bins) is want["calibrated"]
