"""prolong compare on the other plant of the examples (#28): no causal point within the
limits beats the limit front, on a few knob values (the X-38 and the DC motor run in full
in test_compare.py; examples/progpy is the X-38's plant with a ProgPy fault, whose
predictions make a comparison take minutes: the bound does not depend on the fault)."""

from __future__ import annotations

from pathlib import Path

import pytest

from prolong.analysis.comparison import Knobs
from prolong.app.compare import compare_scenario
from prolong.app.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
KNOBS = dict(derate=(1.0, 0.97), rho=(1e2, 1e4), limit_points=3)


@pytest.mark.parametrize("example", ["ball_screw"])
def test_no_causal_point_beats_the_limit(example):
    s = load_scenario(ROOT / "examples" / example / "scenario.toml")
    f = float(s.config.reference.frequency_hz)
    knobs = Knobs(prefilter_hz=(4 * f,), missions_h=(s.config.mission.t_mission_h,), **KNOBS)
    out = compare_scenario(s, knobs=knobs)
    assert out.method("limit").points, out.warnings
    assert out.below_limit == ()
    held = [p for m in out.methods if m.causal for p in m.points if p.limits_held]
    assert len(held) >= 4
