"""Counted survival of paired missions, and how well the PHM predicted (docs/missions.md).

:class:`MissionReport` gathers the pairs of :func:`prolong.simulation.missions.run_missions`:
survival at the mission's end with its Clopper-Pearson interval, failure-time quantiles off
the Kaplan-Meier curve, the predictions scored against the true failure times (coverage,
ProgPy's α-λ, relative accuracy and prognostic horizon), the damage estimate against the
truth, and how Theorems 5.2 and 5.3's bounds fared against the simulated errors.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong._validation import FloatArray
from prolong.analysis.paired import PairedOutcome, paired_outcome
from prolong.analysis.survival import (
    alpha_lambda,
    kaplan_meier,
    prognostic_horizon,
    relative_accuracy,
    survival_at,
)
from prolong.errors import ConfigError
from prolong.simulation.missions import MissionPair
from prolong.simulation.two_scale import MissionTrace

__all__ = ["MissionReport", "calibration_table"]

_WINDOW_VARS = (
    ("t_h", "h", "mission time of the window"),
    ("damage", "1", "true damage L"),
    ("damage_estimate", "1", "the PHM's damage estimate"),
    ("damage_estimate_std", "1", "its standard deviation"),
    ("t_rul_lb_h", "h", "t_RUL(lb)"),
    ("t_rul_ub_h", "h", "t_RUL(ub)"),
    ("t_rul_median_h", "h", "median RUL prediction"),
    ("true_rul_h", "h", "true remaining life (NaN where the twin did not fail)"),
    ("rho", "1", "the MPC's weight rho"),
)


@dataclass(frozen=True)
class MissionReport:
    """Counted survival of ``missions`` paired missions, nominal and reconfigured.

    Attributes
    ----------
    missions : int
    t_mission_h, beta : float
        The mission [h] and the RUL bounds' tail probability.
    estimator : str
        The PHM's name.
    nominal, reconfigured : tuple of MissionTrace
        The arms, by mission.
    scheme_error : float
        The two-time-scale scheme's error estimate, on the first mission.
    pairs : tuple of MissionPair
        The pairs themselves (what was drawn).
    warnings : tuple of str
        What makes the study doubtful.

    Examples
    --------
    docs/missions.md counts two X-38 pairs; :meth:`to_json` is ``mission.json``,
    :meth:`to_xarray` ``missions.nc``.
    """

    missions: int
    t_mission_h: float
    beta: float
    estimator: str
    nominal: tuple[MissionTrace, ...]
    reconfigured: tuple[MissionTrace, ...]
    scheme_error: float = math.nan
    pairs: tuple[MissionPair, ...] = ()
    warnings: tuple[str, ...] = ()

    @classmethod
    def of(cls, pairs: Sequence[MissionPair], *, t_mission_h: float, beta: float,
           estimator: str, warnings: Sequence[str] = ()) -> MissionReport:  # fmt: skip
        """The report of ``pairs`` (by index; the first's scheme error is the study's).

        Examples
        --------
        See docs/missions.md.
        """
        ps = tuple(pairs)
        return cls(len(ps), float(t_mission_h), float(beta), estimator,
                   tuple(p.nominal for p in ps), tuple(p.reconfigured for p in ps),
                   ps[0].scheme_error if ps else math.nan, ps, tuple(warnings))  # fmt: skip

    @property
    def paired(self) -> PairedOutcome:
        """Saved, lost, McNemar and the paired failure-time difference
        (:func:`~prolong.analysis.paired.paired_outcome`)."""
        a, b = self.nominal, self.reconfigured
        return paired_outcome([t.failed for t in a], [t.t_failure_h for t in a],
                              [t.failed for t in b], [t.t_failure_h for t in b],
                              self.t_mission_h)  # fmt: skip

    @property
    def calibration(self) -> list[dict[str, Any]]:
        """The nominal arm's predictions by tenth of the life (:func:`calibration_table`)."""
        return calibration_table(self.nominal, self.beta)

    def to_json(self) -> dict[str, Any]:
        """The keys of ``prolong mission --json`` (docs/missions.md)."""
        T = self.t_mission_h
        from prolong._version import SCHEMA_VERSION

        out: dict[str, Any] = {
            "schema_version": SCHEMA_VERSION, "missions": self.missions, "t_mission_h": T,
            "beta": self.beta, "estimator": self.estimator,
        }  # fmt: skip
        both = {"nominal": self.nominal, "reconfigured": self.reconfigured}
        for name, traces in both.items():
            failed = [tr.failed for tr in traces]
            times = [tr.t_failure_h for tr in traces]
            c = survival_at(T, failed, times)
            km = kaplan_meier(failed, times)
            out[f"survival_{name}"] = c.fraction
            out[f"survival_ci_{name}"] = list(c.ci)
            out[f"failure_time_quantiles_{name}_h"] = [
                _num(km.quantile(q)) for q in (0.05, 0.5, 0.95)
            ]
        every = (*self.nominal, *self.reconfigured)
        for name, traces in (*both.items(), ("", every)):
            out["rul_coverage" + (f"_{name}" if name else "")] = _coverage(traces)
        out.update(_metrics(every))
        est = [(tr.damage_estimate - tr.damage, tr.damage_estimate_std) for tr in every]
        err = np.concatenate([e for e, _ in est]) if est else np.zeros(0)
        sd = np.concatenate([s for _, s in est]) if est else np.zeros(0)
        ok = np.isfinite(err)
        out["damage_error_rms"] = _num(float(np.sqrt(np.mean(err[ok] ** 2)))) if ok.any() else None
        within = np.abs(err[ok]) <= 2.0 * sd[ok]
        out["damage_within_2sigma"] = float(np.mean(within)) if ok.any() and sd[ok].any() else None
        out["windows_per_mission"] = float(np.mean([tr.windows for tr in every]))
        out["lost_samples"] = int(sum(int(tr.lost_samples.sum()) for tr in every))
        out["guard_fallbacks"] = int(sum(int(tr.fallbacks.sum()) for tr in every))
        out["two_scale_error"] = _num(self.scheme_error)
        out["theorem_5_3"] = _bounds(every, "prediction_error")
        out["theorem_5_2"] = _bounds(every, "observer_error")
        pr = self.paired
        out["missions_saved"], out["missions_lost"] = pr.saved, pr.lost
        out["mcnemar_p"] = pr.mcnemar_p
        out["failure_time_difference_h"] = {
            "median": _num(pr.difference_median_h), "low": _num(pr.difference_low_h),
            "high": _num(pr.difference_high_h), "pairs": pr.compared,
        }  # fmt: skip
        out["calibration"] = self.calibration
        out["verdict"] = pr.verdict
        out["warnings"] = list(self.warnings)
        return out

    def plot(self, kind: str = "survival", ax: Any = None) -> Any:
        """One of the study's figures: ``"survival"`` (Kaplan-Meier of both arms),
        ``"rul_cone"`` (one mission's predicted remaining life against the truth) or
        ``"health"`` (its damage estimate against the true damage); returns the figure."""
        from prolong.plotting import missions as plots

        draw = {"survival": plots.plot_survival, "rul_cone": plots.plot_rul_cone,
                "health": plots.plot_health}  # fmt: skip
        if kind not in draw:
            raise ConfigError(f"plot(kind={kind!r}): one of {', '.join(draw)}")
        return draw[kind](self, ax)

    def to_pandas(self) -> Any:
        """One row per mission (what was drawn, both arms' failure times and censoring, the
        largest ρ): the per-mission part of :meth:`to_xarray` as a ``pandas.DataFrame``."""
        ds = self.to_xarray()
        return ds[[n for n, v in ds.data_vars.items() if v.dims == ("mission",)]].to_dataframe()

    def to_xarray(self) -> Any:
        """Every mission's record as an ``xarray.Dataset`` (``missions.nc``): along
        ``mission`` what was drawn, both arms' failure times and censoring, the largest ρ
        the reconfigured arm reached; along ``mission`` × ``window`` each arm's windows
        (time, true damage, the estimate and its σ, the bounds, the true remaining life,
        ρ), NaN beyond a mission's last window. Units in the attributes."""
        import xarray as xr

        n = self.missions
        width = max((tr.windows for tr in (*self.nominal, *self.reconfigured)), default=0)
        data: dict[str, Any] = {}

        def per_mission(name: str, values: Any, units: str, long: str) -> None:
            data[name] = (("mission",), np.asarray(values), {"units": units, "long_name": long})

        for arm, traces in (("nominal", self.nominal), ("reconfigured", self.reconfigured)):
            per_mission(
                f"failure_time_{arm}_h",
                [t.t_failure_h for t in traces],
                "h",
                f"failure time, {arm} (the simulation's end where censored)",
            )
            per_mission(
                f"censored_{arm}",
                np.array([not t.failed for t in traces], np.int8),
                "1",
                f"the {arm} twin had not failed when the simulation ended",
            )
            for f, units, long in _WINDOW_VARS:
                arr = np.full((n, width), np.nan)
                for i, t in enumerate(traces):
                    v = t.true_rul_h if f == "true_rul_h" else getattr(t, f)
                    arr[i, : t.windows] = v
                data[f"{f}_{arm}"] = (
                    ("mission", "window"),
                    arr,
                    {"units": units, "long_name": f"{long}, {arm}"},
                )
        per_mission(
            "threshold",
            [t.threshold for t in self.nominal],
            "1",
            "failure threshold of the damage (drawn)",
        )
        per_mission(
            "rho_max_reconfigured",
            [float(np.nanmax(t.rho)) if t.windows else math.nan for t in self.reconfigured],
            "1",
            "largest rho the supervisor reached (0: never engaged)",
        )
        names = sorted({k for p in self.pairs for k in p.drawn} - {"threshold"})
        for k in names:  # a CF-style variable name; the parameter's own name in the attributes
            var = "drawn_" + re.sub(r"_+", "_", re.sub(r"[^0-9A-Za-z_]", "_", k)).strip("_")
            per_mission(var, [float(p.drawn.get(k, math.nan)) for p in self.pairs],
                        "(the plant's or the fault's unit)", f"drawn {k}")  # fmt: skip
            data[var][2]["parameter"] = k
        ds = xr.Dataset(data, coords={"mission": np.arange(n), "window": np.arange(width)})
        ds.attrs.update(
            {
                "t_mission_h": self.t_mission_h,
                "beta": self.beta,
                "estimator": self.estimator,
                "missions": n,
            }
        )
        return ds


def _bounds(traces: tuple[MissionTrace, ...], name: str) -> dict[str, Any] | None:
    """How a theorem's bounds fared against the simulated errors (``name``: a trace's
    (windows, 3) array of simulated, printed, corrected): the share of windows where each
    held, and the largest simulated error over each bound (None where none was computed)."""
    e = np.concatenate([getattr(tr, name) for tr in traces]) if traces else np.zeros((0, 3))
    e = e[np.all(np.isfinite(e), axis=1)]
    if not e.size:
        return None
    tiny = 1e-8 * max(float(np.max(e[:, 0])), 1e-300)  # rounding: a drift-free window holds

    def ratio(b: FloatArray) -> float | None:
        ok = b > tiny
        return float(np.max(e[ok, 0] / b[ok])) if ok.any() else None

    return {
        "windows": int(e.shape[0]),
        "printed_held": float(np.mean(e[:, 0] <= e[:, 1] + tiny)),
        "corrected_held": float(np.mean(e[:, 0] <= e[:, 2] + tiny)),
        "simulated_over_printed_max": ratio(e[:, 1]),
        "simulated_over_corrected_max": ratio(e[:, 2]),
    }


def _coverage(traces: tuple[MissionTrace, ...]) -> float | None:
    """The fraction of predictions, in missions whose failure was seen, whose
    ``[t_RUL(lb), t_RUL(ub)]`` holds the true remaining life."""
    covered = [
        (lb <= true <= ub)
        for tr in traces
        for lb, ub, true in zip(tr.t_rul_lb_h, tr.t_rul_ub_h, tr.true_rul_h, strict=True)
        if math.isfinite(true) and math.isfinite(lb)
    ]
    return float(np.mean(covered)) if covered else None


def _metrics(traces: tuple[MissionTrace, ...], lam: float = 0.5) -> dict[str, Any]:
    """ProgPy's prediction metrics over the missions whose failure was seen: the α-λ pass
    fraction (α = 0.2, λ = 0.5 of the life), the mean relative accuracy at λ, the median
    prognostic horizon (α = 0.2, β = 0.5) [h] and the fraction of missions that have one."""
    passed, ra, ph = [], [], []
    for tr in traces:
        if not tr.failed or tr.windows < 2:
            continue
        toe = [tr.t_h[j] + row[np.isfinite(row)] for j, row in enumerate(tr.rul_samples_h)]
        if not all(len(x) for x in toe) or tr.t_h[-1] < lam * tr.t_failure_h:
            continue
        t_lam = lam * tr.t_failure_h
        passed.append(alpha_lambda(tr.t_h, toe, tr.t_failure_h, lambda_time=t_lam))
        ra.append(relative_accuracy(tr.t_h, toe, tr.t_failure_h, lambda_time=t_lam))
        ph.append(prognostic_horizon(tr.t_h, toe, tr.t_failure_h))
    have = [p for p in ph if math.isfinite(p)]
    return {
        "metrics_missions": len(passed),
        "alpha_lambda": float(np.mean(passed)) if passed else None,
        "relative_accuracy": float(np.mean(ra)) if ra else None,
        "prognostic_horizon_h": float(np.median(have)) if have else None,
        "prognostic_horizon_found": float(len(have) / len(ph)) if ph else None,
    }


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def calibration_table(traces: Sequence[MissionTrace], beta: float,
                      bins: int = 10) -> list[dict[str, Any]]:  # fmt: skip
    """The predictions of the missions whose failure was seen, by fraction of the life at
    which they were made (``bins`` equal bins of ``t / t_failure``).

    Parameters
    ----------
    traces : sequence of MissionTrace
        The missions (meant: the nominal arm).
    beta : float
        The bounds' tail probability.
    bins : int
        Bins of the life fraction.

    Returns
    -------
    list of dict
        One row per bin (the keys below).

    Each prediction stands for the time until the next window (or the failure): the
    scheme crowds its windows where the true life left is short, so a plain count would
    over-weigh the last moments (46 % of the predictions in the last tenth of the life);
    weighted by time, a bin's miss rate is what a PHM queried at regular times would show.
    Per bin: the predictions and the hours they cover, the time-weighted share whose true
    remaining life fell below ``t_RUL(lb)`` and above ``t_RUL(ub)`` (each should be at most
    ``beta``), the one-sided binomial 95 % margin on ``beta`` at the bin's effective sample
    size (Kish's ``(Σw)² / Σw²``), whether the lower bound keeps ``beta`` within it
    (``calibrated``), and the median width ``ub - lb`` [h]. Meant for the nominal arm, whose
    duty does not change after a prediction (the reconfigured arm's supervisor acts on it).

    Examples
    --------
    See docs/missions.md.
    """
    frac, below, above, width, weight = [], [], [], [], []
    for tr in traces:
        if not tr.failed or tr.t_failure_h <= 0.0:
            continue
        true = tr.true_rul_h
        w = np.diff(np.append(tr.t_h, tr.t_failure_h))
        ok = np.isfinite(tr.t_rul_lb_h) & np.isfinite(true) & (w > 0)
        frac.append(tr.t_h[ok] / tr.t_failure_h)
        below.append(true[ok] < tr.t_rul_lb_h[ok])
        above.append(true[ok] > tr.t_rul_ub_h[ok])
        width.append(tr.t_rul_ub_h[ok] - tr.t_rul_lb_h[ok])
        weight.append(w[ok])
    f, w, wd = (np.concatenate(x) if x else np.zeros(0) for x in (frac, weight, width))
    b, a = (np.concatenate(x) if x else np.zeros(0, bool) for x in (below, above))
    edges = np.linspace(0.0, 1.0, bins + 1)
    idx = np.clip(np.searchsorted(edges, f, side="right") - 1, 0, bins - 1)
    rows = []
    for k in range(bins):
        m = idx == k
        count, wk = int(m.sum()), w[m]
        total = float(wk.sum())
        row: dict[str, Any] = {
            "life_fraction_low": float(edges[k]), "life_fraction_high": float(edges[k + 1]),
            "predictions": count, "hours": total, "miss_below_lb": None,
            "miss_above_ub": None, "margin": None, "calibrated": None, "median_width_h": None,
        }  # fmt: skip
        if count and total > 0:
            n_eff = total**2 / float(np.sum(wk**2))
            miss = float(np.sum(wk * b[m]) / total)
            margin = 1.645 * math.sqrt(beta * (1.0 - beta) / n_eff)
            width_k = wd[m][np.isfinite(wd[m])]
            row.update({
                "miss_below_lb": miss, "miss_above_ub": float(np.sum(wk * a[m]) / total),
                "margin": margin, "calibrated": bool(miss <= beta + margin),
                "median_width_h": float(np.median(width_k)) if width_k.size else None,
            })  # fmt: skip
        rows.append(row)
    return rows
