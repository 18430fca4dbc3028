"""Fig. 7.4: RMS motor current for 60 deg sines from 0.1 to 10 Hz."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.analysis.uncertainty import current_frequency_response
from prolong.experiments._common import DEG, PLANT, sine
from prolong.experiments.base import Comparison, ExperimentResult
from prolong.systems.discretize import simulate

ID, TITLE, SECTION = "Figure 7.4", "RMS motor current for sinusoidal references", "7.2.3.2, 7.7.1"


@dataclass(frozen=True)
class Config:
    frequencies_hz: tuple[float, ...]
    check_hz: tuple[float, ...]


FULL = Config(tuple(np.round(np.logspace(-1, 1, 41), 4)), (0.5, 2.0, 8.0))
QUICK = Config(tuple(np.round(np.logspace(-1, 1, 13), 4)), (2.0,))


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    f = np.array(config.frequencies_hz)
    g = current_frequency_response(PLANT.A, PLANT.B_r, f)
    rms = np.abs(g) * 60 * DEG / np.sqrt(2)
    checks = []
    for fc in config.check_hz:  # the frequency response against a time simulation
        t = np.arange(0.0, 3.0 + 3.0 / fc, 2e-5)
        x = simulate(PLANT, t, sine(fc)(t))
        keep = t >= t[-1] - 2.0 / fc
        checks.append(float(np.sqrt(np.mean(x[keep, 0] ** 2))))
    rms_2 = float(np.interp(2.0, f, rms))
    comps = [
        Comparison("RMS current at 2 Hz, 60 deg", 5.0, rms_2, "A", "§7.7.1: 'approximately 5 A'")
    ]
    comps += [
        Comparison(
            f"RMS at {fc:g} Hz: time simulation vs frequency response",
            None,
            c,
            "A",
            "",
            f"frequency response {np.interp(fc, f, rms):.4f} A",
        )
        for fc, c in zip(config.check_hz, checks, strict=True)
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"rms_current": {"frequency_hz": f, "rms_current_A": rms}},
        notes="The current grows with frequency as printed. At 2 Hz Table D.1 gives 5.86 A RMS "
        "rather than 'approximately 5 A'; (7.14) then uses 7.07 A peak (5 A RMS).",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    c = result.tables["rms_current"]
    fig = line_figure(
        [
            Panel(
                [Series(c["frequency_hz"], c["rms_current_A"], "60 deg sine", "o-")],
                "reference frequency [Hz]",
                "RMS motor current [A]",
                xscale="log",
                yscale="log",
            )
        ],
        title=f"{ID}: {TITLE}",
    )
    return save_png_svg(fig, outdir / "figure_7_4")
