"""Paired statistics of a mission study: the same drawn actuators with and without
reconfiguration.

Two arms run on the same actuators, so the question "did reconfiguration help?" is one
about pairs: a mission it *saved* (the nominal twin failed before the mission's end, the
reconfigured one did not) against one it *lost* (the other way round). McNemar's exact
test asks whether saved and lost could be the same chance (a binomial test on the
discordant pairs, scipy); the paired difference of the failure times, with a
distribution-free interval for its median (order statistics of the differences), says by
how much.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from prolong.errors import ConfigError

__all__ = ["PairedOutcome", "median_interval", "paired_outcome"]


@dataclass(frozen=True)
class PairedOutcome:
    """What reconfiguration did to ``pairs`` paired missions of ``t_mission_h`` hours.

    Attributes
    ----------
    pairs : int
    saved, lost : int
        Missions whose nominal twin failed before the end and whose reconfigured one did
        not (saved), and the other way round (lost).
    mcnemar_p : float
        Exact McNemar p-value of saved against lost (1 when both are 0).
    difference_median_h, difference_low_h, difference_high_h : float
        Median of the paired failure-time differences (reconfigured − nominal) [h] and its
        95 % interval (nan with fewer than 6 pairs where both arms failed).
    compared : int
        Pairs whose both arms failed (the differences' sample).
    t_mission_h : float

    Examples
    --------
    See :func:`paired_outcome`.
    """

    pairs: int
    saved: int
    lost: int
    mcnemar_p: float
    difference_median_h: float
    difference_low_h: float
    difference_high_h: float
    compared: int
    t_mission_h: float

    @property
    def verdict(self) -> str:
        """One line saying what the pairs show."""
        s, ls, n = self.saved, self.lost, self.pairs
        sig = "significant" if self.mcnemar_p < 0.05 else "not significant"
        line = (
            f"reconfiguration saved {s} and lost {ls} of {n} missions "
            f"(exact McNemar p = {self.mcnemar_p:.3g}: {sig} at 5 %)"
        )
        if math.isfinite(self.difference_low_h):
            line += (
                f"; it moved the failure time by {self.difference_median_h:+,.0f} h in the median "
                f"(95 % CI {self.difference_low_h:+,.0f} to {self.difference_high_h:+,.0f} h, "
                f"{self.compared} pairs)"
            )
        elif self.compared:
            line += (
                f"; it moved the failure time by {self.difference_median_h:+,.0f} h in the median "
                f"of {self.compared} pairs (too few for an interval)"
            )
        return line


def median_interval(values: ArrayLike, level: float = 0.95) -> tuple[float, float, float]:
    """The median of ``values`` and a distribution-free interval for it: the order
    statistics ``x_(k)``, ``x_(n+1-k)`` with ``k`` the largest such that a Binomial(n, 1/2)
    falls below ``k`` with probability at most ``(1 - level) / 2`` (nan below 6 values,
    where no such ``k`` exists at 95 %).

    Parameters
    ----------
    values : array_like
        The sample (non-finite values are dropped).
    level : float
        The interval's confidence.

    Returns
    -------
    (float, float, float)
        The median, the interval's low and high ends.

    Examples
    --------
    >>> m, lo, hi = median_interval(np.arange(1.0, 21.0))
    >>> m, lo, hi
    (10.5, 6.0, 15.0)
    """
    from scipy.stats import binom

    x = np.sort(np.asarray(values, dtype=float))
    x = x[np.isfinite(x)]
    n = x.size
    if n == 0:
        return math.nan, math.nan, math.nan
    med = float(np.median(x))
    alpha = (1.0 - level) / 2.0
    k = int(binom.ppf(alpha, n, 0.5))  # P(B <= k - 1) <= alpha: x_(k) (1-based)
    while k > 0 and binom.cdf(k - 1, n, 0.5) > alpha:
        k -= 1
    if k < 1:
        return med, math.nan, math.nan
    return med, float(x[k - 1]), float(x[n - k])


def paired_outcome(
    failed_nominal: ArrayLike,
    t_nominal_h: ArrayLike,
    failed_reconfigured: ArrayLike,
    t_reconfigured_h: ArrayLike,
    t_mission_h: float,
) -> PairedOutcome:
    """Saved, lost, McNemar's exact test and the paired failure-time difference.

    A twin that did not fail is censored at its time (it lived at least that long): it
    survived the mission if that time reaches the mission's end.

    Parameters
    ----------
    failed_nominal, failed_reconfigured : array_like of bool
        Whether each twin failed.
    t_nominal_h, t_reconfigured_h : array_like
        Its failure (or censoring) time [h].
    t_mission_h : float
        The mission [h].

    Returns
    -------
    PairedOutcome

    Raises
    ------
    ConfigError
        If the arms differ in length or a censored twin ends before the mission's end.

    Examples
    --------
    >>> out = paired_outcome([True] * 4, [90.0, 95, 120, 80], [True] * 4,
    ...                      [110.0, 105, 130, 85], 100.0)
    >>> out.saved, out.lost, round(out.mcnemar_p, 3)
    (2, 0, 0.5)
    """
    from scipy.stats import binomtest

    fa, fb = np.asarray(failed_nominal, bool), np.asarray(failed_reconfigured, bool)
    ta, tb = np.asarray(t_nominal_h, float), np.asarray(t_reconfigured_h, float)
    if not (fa.shape == fb.shape == ta.shape == tb.shape) or fa.ndim != 1:
        raise ConfigError("the two arms need one entry per pair each")
    for f, t in ((fa, ta), (fb, tb)):
        if np.any(~f & (t < t_mission_h)):
            raise ConfigError("a twin censored before the mission's end: its survival is unknown")
    alive_a = ~(fa & (ta < t_mission_h))
    alive_b = ~(fb & (tb < t_mission_h))
    saved, lost = int(np.sum(~alive_a & alive_b)), int(np.sum(alive_a & ~alive_b))
    p = binomtest(saved, saved + lost, 0.5).pvalue if saved + lost else 1.0
    both = fa & fb
    med, lo, hi = median_interval(tb[both] - ta[both])
    return PairedOutcome(int(fa.size), saved, lost, float(p), med, lo, hi, int(both.sum()),
                         float(t_mission_h))  # fmt: skip
