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
        ({"phase_deg": 1e90}, "loses its digits"),
    ],
)
def test_a_degenerate_reference_is_warned_and_runs_without_fallbacks(reference, warning):
    out = run_scenario(parse_scenario({**SHORT, "reference": reference})).to_json()
    assert any(warning in w for w in out["warnings"]), out["warnings"]
    assert set(out["status_counts"]) <= {"ok", "nominal"}, out["status_counts"]


def test_an_ordinary_sine_gets_no_such_warning():
    out = run_scenario(parse_scenario(SHORT)).to_json()
    assert not any("constant" in w or "digits" in w for w in out["warnings"])


def _rms(x):
    import numpy as np

    return float(np.sqrt(np.mean(np.square(x))))


def test_eta_is_undefined_with_a_reason_when_the_nominal_loop_is_at_rest():
    """A constant reference without load: the nominal current settles to ~0, and η of (7.4)
    would divide by it (it printed -18 or -5e16 before)."""
    sc = parse_scenario({**SHORT, "reference": {"kind": "ramp", "slope_deg_s": 0.0}})
    out = run_scenario(sc)
    js = out.to_json()
    assert js["eta"] is None and out.metrics.eta is None
    assert "divides by almost nothing" in js["undefined"]["eta"]
    assert any(w.startswith("eta is undefined") for w in js["warnings"])
    # independent: the nominal RMS of i_m over the steady part, from the grid, is below 0.1 %
    # of the 20 A limit (Table 7.1)
    keep = out.nominal.t >= 1.0
    assert _rms(out.nominal.x[keep, sc.system.index("i_m")]) <= 1e-3 * 20.0


def test_eta_stays_defined_on_the_default_case_and_the_small_linear_one():
    """η is scale-free on the linear plant without load (the same 0.985 at 5 and 0.5 deg):
    small but real currents keep it defined."""
    etas = []
    for amp in (5.0, 0.5):
        js = run_scenario(
            parse_scenario({**SHORT, "reference": {"amplitude_deg": amp}, "mpc": {"rho": 1e5}})
        ).to_json()
        assert js["undefined"] == {} and js["saturated"] is False and js["saturation"] == ""
        etas.append(js["eta"])
    assert etas[0] == pytest.approx(etas[1], rel=1e-9)


def test_a_saturating_reconfigured_loop_is_flagged():
    """A 70 deg sine against the 60 deg set-point limit: the guard clips u, and η counts the
    clipping."""
    out = run_scenario(parse_scenario({**SHORT, "reference": {"amplitude_deg": 70.0}}))
    js = out.to_json()
    assert js["saturated"] is True and "clipped" in js["saturation"]
    clipped = int(out.reconfigured.clipped[out.reconfigured.t_k >= 1.0].sum())
    assert f"in {clipped} of" in js["saturation"] and clipped > 0
    assert any("saturates" in w and "cut off" in w for w in js["warnings"])


def test_a_streamed_run_says_where_its_fine_grid_starts(monkeypatch):
    import prolong.simulation.closed_loop as cl

    monkeypatch.setattr(cl._Recorder, "BLOCK_POINTS", 1000)  # blocks of 10 samples
    out = run_scenario(parse_scenario({**SHORT, "simulation": {"duration_s": 2.0,
                                                               "steady_from_s": 1.5}}))  # fmt: skip
    w = [x for x in out.warnings if "streamed" in x]
    assert len(w) == 1 and "starts at t = 1.4 s" in w[0], out.warnings
    assert out.reconfigured.t[0] == pytest.approx(1.4)
