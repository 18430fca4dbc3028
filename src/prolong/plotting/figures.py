"""Generic line figures for the reproduction report: panels of labelled series.

Experiments describe *what* to draw (:class:`Series`, :class:`Panel`); this module is
the only one that turns that into matplotlib figures, saved as PNG and SVG.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from prolong._io import atomic_write

__all__ = ["Band", "Panel", "Series", "line_figure", "save_png_svg"]


@dataclass(frozen=True)
class Series:
    """One line (or markers): x, y, label and matplotlib style keywords."""

    x: np.ndarray
    y: np.ndarray
    label: str = ""
    style: str = "-"
    color: str | None = None
    width: float = 1.4


@dataclass(frozen=True)
class Band:
    """A shaded region between ``lower`` and ``upper`` over ``x`` (or a horizontal band)."""

    x: np.ndarray | None
    lower: np.ndarray | float
    upper: np.ndarray | float
    label: str = ""
    color: str = "C3"
    alpha: float = 0.15


@dataclass(frozen=True)
class Panel:
    """Axes content: series, bands, labels with units, scales, reference lines."""

    series: Sequence[Series]
    xlabel: str
    ylabel: str
    title: str = ""
    xscale: str = "linear"
    yscale: str = "linear"
    bands: Sequence[Band] = field(default_factory=tuple)
    hlines: Sequence[tuple[float, str]] = field(default_factory=tuple)
    vlines: Sequence[tuple[float, str]] = field(default_factory=tuple)
    xlim: tuple[float, float] | None = None
    ylim: tuple[float, float] | None = None
    legend: str = "best"


def _draw(ax: plt.Axes, p: Panel) -> None:
    for b in p.bands:
        if b.x is None:
            ax.axhspan(
                float(b.lower),
                float(b.upper),
                color=b.color,
                alpha=b.alpha,
                label=b.label or None,
            )
        else:
            ax.fill_between(
                b.x, b.lower, b.upper, color=b.color, alpha=b.alpha, label=b.label or None, lw=0
            )
    for s in p.series:
        ax.plot(s.x, s.y, s.style, color=s.color, lw=s.width, label=s.label or None, ms=4)
    for y, label in p.hlines:
        ax.axhline(y, color="k", lw=0.8, ls="-.", label=label or None)
    for x, label in p.vlines:
        ax.axvline(x, color="k", lw=0.8, ls="--", label=label or None)
    ax.set_xscale(p.xscale)
    ax.set_yscale(p.yscale)
    ax.set_xlabel(p.xlabel)
    ax.set_ylabel(p.ylabel)
    if p.xlim:
        ax.set_xlim(*p.xlim)
    if p.ylim:
        ax.set_ylim(*p.ylim)
    if p.title:
        ax.set_title(p.title, loc="left", fontsize=10)
    ax.grid(True, which="both" if "log" in (p.xscale, p.yscale) else "major", lw=0.4, alpha=0.5)
    if any(s.label for s in p.series) or p.bands or p.hlines or p.vlines:
        ax.legend(loc=p.legend, fontsize=8)  # type: ignore[call-overload]


def line_figure(
    panels: Sequence[Panel],
    *,
    title: str = "",
    width: float = 9.0,
    panel_height: float = 3.2,
    sharex: bool = False,
) -> Figure:
    """Stack ``panels`` vertically in one figure."""
    fig, axes = plt.subplots(
        len(panels),
        1,
        figsize=(width, panel_height * len(panels) + 0.6),
        sharex=sharex,
        squeeze=False,
    )
    for ax, p in zip(axes[:, 0], panels, strict=True):
        _draw(ax, p)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig


def save_png_svg(fig: Figure, base: str | Path, *, dpi: int = 110) -> list[Path]:
    """Save ``fig`` as ``base.png`` and ``base.svg`` (atomically) and close it."""
    base = Path(base)
    out = []
    try:
        for ext in ("png", "svg"):
            target = base.with_suffix(f".{ext}")

            def write(p: Path, e: str = ext) -> None:
                fig.savefig(p, dpi=dpi, format=e)

            out.append(atomic_write(target, write))
    finally:
        plt.close(fig)
    return out
