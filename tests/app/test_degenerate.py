"""Degenerate references (issue 15, item 4): warned, and a constant one is not a frozen
sensor."""

import pytest

from prolong.app.runner import run_scenario
from prolong.app.scenario import parse_scenario

SHORT = {"simulation": {"duration_s": 2.0, "steady_from_s": 1.0}, "supervisor": {"law": "off"}}


@pytest.mark.parametrize(
    ("reference", "warning"),
    [
        ({"amplitude_deg": 0.0}, "reference is constant"),
        ({"kind": "ramp", "slope_deg_s": 0.0, "offset_deg": 5.0}, "reference is constant"),
        ({"phase_deg": 1e300}, "loses its digits"),
    ],
)
def test_a_degenerate_reference_is_warned_and_runs_without_fallbacks(reference, warning):
    out = run_scenario(parse_scenario({**SHORT, "reference": reference})).to_json()
    assert any(warning in w for w in out["warnings"]), out["warnings"]
    assert set(out["status_counts"]) <= {"ok", "nominal"}, out["status_counts"]


def test_an_ordinary_sine_gets_no_such_warning():
    out = run_scenario(parse_scenario(SHORT)).to_json()
    assert not any("constant" in w or "digits" in w for w in out["warnings"])
