"""Fig. 7.9: percent change of the motor current under Table D.1's uncertainty (§7.5)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.experiments.base import Comparison, ExperimentResult
from prolong.plants.ema_studies import current_uncertainty

ID, TITLE, SECTION = "Figure 7.9", "Motor-current change under model uncertainty", "7.5"


@dataclass(frozen=True)
class Config:
    samples: int
    frequencies: int


FULL, QUICK = Config(5000, 41), Config(500, 11)


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    u = current_uncertainty(
        rng, samples=config.samples, frequency_hz=np.logspace(-1, 1, config.frequencies)
    )
    hist, edges = np.histogram(u.relative_change.ravel(), bins=40)
    comps = [
        Comparison(
            "σ of the relative current change (max over f)",
            0.2014,
            float(u.sigma.max()),
            "",
            "§7.5",
        ),
        Comparison("95% bound of |e_m| / î_m", 0.395, u.bound(0.95), "", "(7.12)"),
        Comparison(
            "largest relative change over the draws",
            None,
            float(u.max_relative_change.max()),
            "",
            "Fig. 7.9a",
            "close to the printed 0.2014",
        ),
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={
            "vs_frequency": {
                "frequency_hz": u.frequency_hz,
                "max_change": u.max_relative_change,
                "sigma": u.sigma,
                "q95": np.quantile(u.relative_change, 0.95, axis=1),
            },
            "histogram": {"bin_low": edges[:-1], "bin_high": edges[1:], "count": hist},
        },
        notes="Table D.1's 95% bands (Gaussian, band = 1.96 σ) give a 95% bound of ~0.14, a "
        "third of (7.12)'s 0.395. The printed 0.2014 matches the largest change over the "
        "draws, not a standard deviation; 1.96 × 0.2014 over-states the band.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    f = result.tables["vs_frequency"]
    h = result.tables["histogram"]
    mid = 0.5 * (h["bin_low"] + h["bin_high"])
    fig = line_figure(
        [
            Panel(
                [
                    Series(f["frequency_hz"], 100 * f["max_change"], "largest", "o-"),
                    Series(f["frequency_hz"], 100 * f["q95"], "95th percentile", "s-"),
                    Series(f["frequency_hz"], 100 * f["sigma"], "standard deviation", "^-"),
                ],
                "reference frequency [Hz]",
                "change of motor current [%]",
                "(a) change vs frequency",
                xscale="log",
                legend="upper left",
            ),
            Panel(
                [Series(100 * mid, h["count"], "all draws and frequencies", "-", "C0")],
                "change of motor current [%]",
                "count [-]",
                "(b) histogram",
            ),
        ],
        title=f"{ID}: Monte Carlo over Table D.1",
    )
    return save_png_svg(fig, outdir / "figure_7_9")
