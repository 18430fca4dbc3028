"""Reconfiguration efficiency η (7.4) and the figures of merit of a closed-loop run."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from prolong.control.constraints import SetpointLimits
from prolong.control.cost import efficiency as sampled_efficiency
from prolong.simulation.closed_loop import ClosedLoopResult

__all__ = ["ETA_RESOLUTION", "ConstraintReport", "check_constraints", "efficiency", "eta_undefined"]

# η is a ratio to the nominal cost: below this fraction of the driver's scale (its limit, or
# its peak over both runs) the nominal loop hardly drives the fault, and a relative
# reduction of almost nothing is no figure of merit (issue 15)
ETA_RESOLUTION = 1e-3


def efficiency(
    nominal: ClosedLoopResult, reconfigured: ClosedLoopResult, *, state: int, t_from: float
) -> float:
    """η of (7.4): the relative reduction of the state cost, nominal vs reconfigured, over
    the MPC's samples at ``t >= t_from`` (the steady part of the run; the last grid point
    included): :func:`prolong.control.cost.efficiency`, the supervisor's definition.

    With ``Q`` selecting one state (the motor current for the EMA), ``ρ`` cancels in
    (7.4). ``η > 0`` means less fault-driving cost, hence more life.

    Parameters
    ----------
    nominal : ClosedLoopResult
        The run without reconfiguration.
    reconfigured : ClosedLoopResult
        The run with the MPC, on the same grid.
    state : int
        Column of the fault-driving state in ``x``.
    t_from : float
        Start of the steady part of the run [s].

    Returns
    -------
    float
        η [-]: ``1 - Σ x_rec² / Σ x_nom²`` over the samples.

    Examples
    --------
    >>> from prolong.control import SetpointLimits, SetpointMPC
    >>> from prolong.simulation import Sine, run_closed_loop
    >>> from prolong.systems import LinearPlant, discretize
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> limits = SetpointLimits.symmetric(2.0, 0.1, 0.05)
    >>> mpc = SetpointMPC(discretize(plant, 0.1), 5, [[1.0]], 1.0, limits)
    >>> run = dict(duration=4.0, Ts=0.1, mode="discrete")
    >>> nominal = run_closed_loop(plant, Sine(1.0, 0.5), **run)
    >>> reconfigured = run_closed_loop(plant, Sine(1.0, 0.5), controller=mpc, rho=10.0, **run)
    >>> round(efficiency(nominal, reconfigured, state=0, t_from=2.0), 4)
    0.1745
    """
    a, b = _samples(nominal, state, t_from), _samples(reconfigured, state, t_from)
    return sampled_efficiency(b, a)


def _samples(r: ClosedLoopResult, state: int, t_from: float) -> np.ndarray:
    """The state at the MPC's samples (and the last grid point) from ``t_from`` on."""
    step = r.points_per_sample
    t, x = r.t[::step], r.x[::step, state]
    return np.asarray(x[t >= t_from - 1e-12])


def eta_undefined(
    nominal: ClosedLoopResult,
    reconfigured: ClosedLoopResult,
    *,
    state: int,
    t_from: float,
    scale: float | None = None,
    unit: str = "",
) -> str:
    """Why η of (7.4) is undefined for this pair of runs, or "" when it is defined.

    Undefined when the nominal RMS of the driver over ``t >= t_from`` is at most
    :data:`ETA_RESOLUTION` times its ``scale`` (the driver's limit; by default its peak
    over both runs, transients included): the quotient of (7.4) then divides by almost
    nothing (η of -18 or -5e16 was printed for a loop at rest).
    """
    rms = float(np.sqrt(nominal.mean_square(state, t_from)))
    peak = max(r.max_abs(state) for r in (nominal, reconfigured))
    ref, what = (scale, "its limit") if scale else (peak, "its peak over both runs")
    if rms > ETA_RESOLUTION * ref and rms > 0.0:
        return ""
    u = f" {unit}" if unit else ""
    return (
        f"the nominal loop hardly drives the fault: RMS {rms:.3g}{u} over the steady part, "
        f"at most {ETA_RESOLUTION:g} of {what} ({ref:.3g}{u}), so (7.4) divides by almost nothing"
    )


@dataclass(frozen=True)
class ConstraintReport:
    """Largest use of each limit over a run (every grid point), and the worst violation.

    Angles in the plant's units; ``violation`` is the largest excess over any limit
    (0 when every limit holds, up to ``tol``).

    Attributes
    ----------
    max_abs_u : float
        Largest ``|u|`` of the set-point ``u = r + Δu`` [plant units; rad for the EMA].
    max_abs_delta_u : float
        Largest ``|Δu|`` [plant units].
    max_abs_delta_u_step : float
        Largest change of ``Δu`` between samples [plant units per sample].
    max_abs_state : float
        Largest ``|x_state|`` of the checked state (0 when none) [its unit].
    violation : float
        Largest excess over any limit (0 when every limit holds), in that limit's unit.
    worst_limit : str
        Which limit is exceeded most (``"u_max"``, ``"rate_min"``, ``"|x0|"``, ...; ""
        when none is).

    Examples
    --------
    >>> report = ConstraintReport(1.0, 0.1, 0.05, 0.4, 0.0)
    >>> report.ok, report.worst_limit
    (True, '')
    """

    max_abs_u: float
    max_abs_delta_u: float
    max_abs_delta_u_step: float
    max_abs_state: float
    violation: float
    worst_limit: str = ""  # which limit is exceeded most ("" when none is)

    @property
    def ok(self) -> bool:
        """True when no limit is exceeded."""
        return self.violation == 0.0


def check_constraints(
    result: ClosedLoopResult,
    limits: SetpointLimits,
    *,
    state: int | None = None,
    state_limit: float = np.inf,
    state_limits: Mapping[int, float] | None = None,
    tol: float = 1e-9,
) -> ConstraintReport:
    """Check Table 7.1's limits at every grid point of ``result``.

    ``u = r + Δu`` in ``[u_min, u_max]``, ``Δu`` in ``[du_min, du_max]``, the change of
    ``Δu`` between samples in ``[delta_min, delta_max]`` and, if ``state`` is given,
    ``|x_state| <= state_limit`` (the motor current), and ``|x_j| <= lim`` for every
    ``j: lim`` of ``state_limits``. ``max_abs_state`` reports ``state``. Excesses up to
    ``tol`` (rounding) are not counted.

    Parameters
    ----------
    result : ClosedLoopResult
        The run to check.
    limits : SetpointLimits
        Table 7.1's set-point limits [plant units; rad for the EMA].
    state : int, optional
        Column of a state whose magnitude is limited by ``state_limit``.
    state_limit : float
        Limit of ``|x_state|``, in that state's unit (the motor current [A]).
    state_limits : mapping of int to float, optional
        Further magnitude limits, per state column, in the states' units.
    tol : float
        Excess that counts as rounding, not as a violation.

    Returns
    -------
    ConstraintReport
        The largest use of each limit and the worst violation.

    Examples
    --------
    >>> from prolong.control import SetpointLimits, SetpointMPC
    >>> from prolong.simulation import Sine, run_closed_loop
    >>> from prolong.systems import LinearPlant, discretize
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> limits = SetpointLimits.symmetric(2.0, 0.1, 0.05)
    >>> mpc = SetpointMPC(discretize(plant, 0.1), 5, [[1.0]], 1.0, limits)
    >>> run = dict(duration=4.0, Ts=0.1, mode="discrete")
    >>> nominal = run_closed_loop(plant, Sine(1.0, 0.5), **run)
    >>> reconfigured = run_closed_loop(plant, Sine(1.0, 0.5), controller=mpc, rho=10.0, **run)
    >>> report = check_constraints(reconfigured, limits, state=0, state_limit=1.0)
    >>> report.ok, report.max_abs_delta_u, report.max_abs_delta_u_step
    (True, 0.1, 0.05)
    """
    steps = np.diff(np.concatenate([[0.0], result.delta_u_k]))
    early = result.unrecorded  # a long run's start, kept as its extremes
    u_hi, u_lo = float(result.u.max()), float(result.u.min())
    du_hi, du_lo = float(result.delta_u.max()), float(result.delta_u.min())
    if early is not None:
        u_hi, u_lo = max(u_hi, early.u_max), min(u_lo, early.u_min)
        du_hi, du_lo = max(du_hi, early.delta_u_max), min(du_lo, early.delta_u_min)
    excess = {
        "u_max": u_hi - limits.u_max,
        "u_min": limits.u_min - u_lo,
        "du_max": du_hi - limits.du_max,
        "du_min": limits.du_min - du_lo,
        "rate_max": steps.max() - limits.delta_max,
        "rate_min": limits.delta_min - steps.min(),
    }
    names = result.state_names or tuple(f"x{i}" for i in range(result.x.shape[1]))
    max_state = result.max_abs(state) if state is not None else 0.0
    if state is not None:
        excess[f"|{names[state]}|"] = max_state - state_limit
    for j, lim in (state_limits or {}).items():
        excess[f"|{names[j]}|"] = max(excess.get(f"|{names[j]}|", -np.inf), result.max_abs(j) - lim)
    which = max(excess, key=lambda k: excess[k])
    worst = excess[which]
    return ConstraintReport(
        max_abs_u=max(abs(u_hi), abs(u_lo)),
        max_abs_delta_u=max(abs(du_hi), abs(du_lo)),
        max_abs_delta_u_step=float(np.abs(steps).max()),
        max_abs_state=max_state,
        violation=float(worst) if worst > tol else 0.0,
        worst_limit=which if worst > tol else "",
    )
