"""Counted survival of paired missions, and how well the PHM predicted (docs/missions.md).

:class:`MissionReport` gathers the pairs of :func:`prolong.simulation.missions.run_missions`:
survival at the mission's end with its Clopper-Pearson interval, failure-time quantiles off
the Kaplan-Meier curve, the predictions scored against the true failure times (coverage,
ProgPy's α-λ, relative accuracy and prognostic horizon), the damage estimate against the
truth, and how Theorems 5.2 and 5.3's bounds fared against the simulated errors.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from prolong._validation import FloatArray
from prolong.analysis.survival import (
    alpha_lambda,
    kaplan_meier,
    prognostic_horizon,
    relative_accuracy,
    survival_at,
)
from prolong.simulation.missions import MissionPair
from prolong.simulation.two_scale import MissionTrace

__all__ = ["MissionReport"]


@dataclass(frozen=True)
class MissionReport:
    """Counted survival of ``missions`` paired missions, nominal and reconfigured, and
    the two-time-scale scheme's error measured on the first (``scheme_error``)."""

    missions: int
    t_mission_h: float
    beta: float
    estimator: str
    nominal: tuple[MissionTrace, ...]
    reconfigured: tuple[MissionTrace, ...]
    scheme_error: float = math.nan
    pairs: tuple[MissionPair, ...] = ()

    @classmethod
    def of(cls, pairs: Sequence[MissionPair], *, t_mission_h: float, beta: float,
           estimator: str) -> MissionReport:  # fmt: skip
        """The report of ``pairs`` (by index; the first's scheme error is the study's).

        Examples
        --------
        See docs/missions.md.
        """
        ps = tuple(pairs)
        return cls(len(ps), float(t_mission_h), float(beta), estimator,
                   tuple(p.nominal for p in ps), tuple(p.reconfigured for p in ps),
                   ps[0].scheme_error if ps else math.nan, ps)  # fmt: skip

    def to_json(self) -> dict[str, Any]:
        """The keys of ``prolong mission --json`` (docs/missions.md)."""
        T = self.t_mission_h
        out: dict[str, Any] = {
            "missions": self.missions, "t_mission_h": T, "beta": self.beta,
            "estimator": self.estimator,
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
        return out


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
