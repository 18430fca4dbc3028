"""`prolong reproduce --quick` end to end, and the comparisons that must hold."""

import subprocess
import sys

import pytest

from prolong.experiments.registry import EXPERIMENTS, experiment


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    proc = subprocess.run(
        [sys.executable, "-m", "prolong", "reproduce", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_every_item_has_its_figure_data_and_report_section(quick_report):
    out, proc = quick_report
    md = (out / "report.md").read_text()
    html = (out / "report.html").read_text()
    for ident in EXPERIMENTS:
        assert f"## {ident}:" in md and ident in html
    assert "data:image/png;base64," in html  # self-contained
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert len(pngs) >= 15 and len(list(out.glob("*.svg"))) == len(pngs)
    assert len(list(out.glob("*.csv"))) >= len(EXPERIMENTS)
    assert "report.md" in proc.stdout


def test_item_lookup_by_any_spelling():
    assert experiment("Figure 7.6").ID == "Figure 7.6"
    assert experiment("fig_7_6").ID == "Figure 7.6"
    assert experiment("table 7.3").ID == "Table 7.3"


def test_key_comparisons_against_the_dissertation():
    """A few numbers that must stay close to the printed ones (quick settings)."""
    import numpy as np

    rng = np.random.default_rng(0)
    t73 = experiment("Table 7.3")
    res = t73.run(t73.QUICK, rng)
    t_rul = {c.quantity: c for c in res.comparisons if c.quantity.startswith("t_RUL")}
    for c in t_rul.values():
        assert abs(c.relative_difference) < 0.01, c
    f711 = experiment("Figure 7.11")
    comp = {c.quantity: c for c in f711.run(f711.QUICK, rng).comparisons}
    assert abs(comp["RLI (printed inputs)"].relative_difference) < 0.02
    assert abs(comp["ε*_RUL (printed inputs)"].relative_difference) < 0.01
    f75 = experiment("Figure 7.5")
    eta = {c.quantity: c.ours for c in f75.run(f75.QUICK, rng).comparisons}
    assert eta["η_high, matched discrete plant (ZOH)"] == pytest.approx(0.19, abs=0.01)
    assert eta["η_high, continuous plant, ZOH as printed"] < 0
    # §7.2.3.2's target on the continuous plant, reached only by the FOH design
    assert eta["η_high, continuous plant, FOH (prolong's design)"] >= 0.15


def test_fig_7_7_does_not_climb_with_the_printed_q_of_7_8():
    """(7.8)'s Q = 1.778e-4 (75 A): η gains less than ε_η per step of ρ and (7.10) stalls;
    with the current normalized by 20 A it climbs (the report shows both)."""
    from prolong.experiments._adaptation import supervised

    _, _, printed_q = supervised(20.0, 0, 75.0)
    _, _, ours = supervised(20.0, 0)
    assert printed_q[-1].rho < 5.0 and abs(printed_q[-1].eta) < 1e-3
    assert ours[-1].rho > 15.0 and ours[-1].eta > 0.05
