"""RUL before and after reconfiguration from closed-loop runs (§7.6-7.7), shared by figures."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.app.runner import predict_rul
from prolong.experiments._common import PLANT, Pair, phm
from prolong.prognostics.calibration import section_7_7_1_current
from prolong.prognostics.hazard import pui, rli
from prolong.prognostics.phm import PrognosticInput, RULPrediction
from prolong.simulation.closed_loop import ClosedLoopResult


@dataclass(frozen=True, eq=False)
class RULPair:
    before: RULPrediction
    after: RULPrediction

    @property
    def delta_h(self) -> float:
        return self.after.t_lb_h - self.before.t_lb_h

    @property
    def rli(self) -> float:
        return rli(self.before.estimate, self.after.estimate)

    @property
    def pui(self) -> float:
        return pui(self.before.estimate, self.after.estimate)


def printed_inputs(load: float = 0.0, eta: float = 0.19) -> RULPair:
    """RUL before/after from the dissertation's own inputs (§7.7.1, Table 7.3).

    î = 7.07 sin(2π 2 t) (7.14) plus the known load current 0.151 A per in*lbf (7.19),
    the 95% band 0.395 (7.12), and the reconfigured current cut by (1 - η) in i² (7.17).
    """
    i, dt = section_7_7_1_current()
    off = 0.151 * load
    m = phm()

    def pred(c: np.ndarray) -> RULPrediction:
        return m.predict(PrognosticInput.from_driver(c + off, dt, n_x=5, offset=off))

    return RULPair(pred(i), pred(np.sqrt(1 - eta) * i))


def predict(
    result: ClosedLoopResult, t_from: float, torque: float = 0.0, error: float = 0.395
) -> RULPrediction:
    """RUL if the steady part of ``result`` repeats (load current known, (7.19))."""
    return predict_rul(phm(error), PLANT, result, t_from, torque)


def rul_pair(p: Pair, torque: float = 0.0, error: float = 0.395) -> RULPair:
    return RULPair(
        predict(p.nominal, p.t_from, torque, error),
        predict(p.reconfigured, p.t_from, torque, error),
    )


def life_table(rp: RULPair, t_mission_h: float | None = None) -> dict[str, np.ndarray]:
    """Life consumed vs horizon (Fig. 7.11 / 7.13) for the plot and the CSV."""
    h = np.linspace(0.0, 1.15 * max(rp.before.t_ub_h, rp.after.t_ub_h), 300)
    bw, bx, bb = rp.before.life_consumed(h)
    aw, ax, ab = rp.after.life_consumed(h)
    return {
        "horizon_h": h,
        "nominal_worst": bw,
        "nominal_expected": bx,
        "nominal_best": bb,
        "reconfigured_worst": aw,
        "reconfigured_expected": ax,
        "reconfigured_best": ab,
    }


def _zone_label(zone: tuple[float, float]) -> str:
    return f"hazard zone [{zone[0]:g}, {zone[1]:.3g}]"


def life_panels(table: Mapping[str, np.ndarray], zone: tuple[float, float], title: str):  # type: ignore[no-untyped-def]
    from prolong.plotting.figures import Band, Panel, Series

    h = table["horizon_h"]
    s = [
        Series(h, table["nominal_worst"], "nominal: worst case", "-", "C0"),
        Series(h, table["nominal_best"], "nominal: best case", "--", "C0"),
        Series(h, table["reconfigured_worst"], "reconfigured: worst case", "-", "C1"),
        Series(h, table["reconfigured_best"], "reconfigured: best case", "--", "C1"),
    ]
    band = Band(None, zone[0], max(zone[1], zone[0] * 1.003), _zone_label(zone))
    return [
        Panel(
            s,
            "prognostic horizon [h]",
            "life consumed L [-]",
            title,
            bands=[band],
            ylim=(0, 1.3 * zone[1]),
            xlim=(0, float(h[-1])),
            legend="upper left",
        )
    ]


def render_life(
    table: Mapping[str, np.ndarray], target: Path, title: str, subtitle: str
) -> list[Path]:
    """Fig. 7.11 / 7.13: life consumed vs horizon with the hazard zone, as PNG and SVG."""
    from prolong.plotting.figures import line_figure, save_png_svg

    zone = phm().modes[0].zone
    fig = line_figure(
        life_panels(table, (zone.lower, zone.upper), subtitle), title=title, panel_height=4.5
    )
    return save_png_svg(fig, target)
