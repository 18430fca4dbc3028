"""Closed-loop results out of the program: pandas tables and CF-style xarray datasets.

pandas and xarray are imported only here, when a result is exported. The NetCDF files
prolong writes use xarray's ``scipy`` engine (NetCDF3, no compiled HDF5 library needed) and
CF attributes: ``units`` and ``long_name`` on every variable, the step statuses as integer
codes with ``flag_values`` / ``flag_meanings``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from prolong.control.mpc import StepStatus

if TYPE_CHECKING:
    from prolong.simulation.closed_loop import ClosedLoopResult

__all__ = ["STATUS_CODES", "loops_to_xarray", "on_samples", "to_pandas", "to_xarray"]

STATUS_CODES: dict[str, int] = {s.value: i for i, s in enumerate(StepStatus)}


def _grid_signals(r: ClosedLoopResult) -> dict[str, tuple[np.ndarray, str, str]]:
    """Every signal on the simulation grid: name -> (values, unit, long name)."""
    units, names = dict(r.units), dict(r.long_names)
    states = r.state_names or tuple(f"x{i}" for i in range(r.x.shape[1]))
    dists = r.disturbance_names or tuple(f"v{i}" for i in range(r.v.shape[1]))
    sp_unit = units.get(r.tracked or "", "")
    out: dict[str, tuple[np.ndarray, str, str]] = {}
    for j, n in enumerate(states):
        out[n] = (r.x[:, j], units.get(n, ""), names.get(n, n))
    out["r"] = (
        r.r,
        sp_unit,
        "reference (set-point of the production loop without reconfiguration)",
    )
    out["delta_u"] = (r.delta_u, sp_unit, "set-point adjustment (5.4)")
    out["u"] = (r.u, sp_unit, "commanded set-point u = r + delta_u")
    for j, n in enumerate(dists):
        out[n] = (r.v[:, j], units.get(n, ""), names.get(n, n))
    return out


def on_samples(r: ClosedLoopResult) -> ClosedLoopResult:
    """The result at the MPC samples only (and the last grid point): every ``substeps``-th
    point of the fine grid; a discrete-mode result is returned as it is."""
    from dataclasses import replace

    step = r.points_per_sample
    if step == 1:
        return r
    keep = np.arange(0, r.t.size, step)
    return replace(
        r, t=r.t[keep], x=r.x[keep], r=r.r[keep], delta_u=r.delta_u[keep], u=r.u[keep], v=r.v[keep]
    )


def to_pandas(r: ClosedLoopResult) -> Any:
    """The grid signals as a ``pandas.DataFrame`` indexed by time [s]; ``df.attrs["units"]``
    maps each column to its unit."""
    import pandas as pd

    sig = _grid_signals(r)
    df = pd.DataFrame({k: v[0] for k, v in sig.items()}, index=pd.Index(r.t, name="t"))
    df.attrs["units"] = {k: v[1] for k, v in sig.items()}
    df.attrs["long_names"] = {k: v[2] for k, v in sig.items()}
    return df


def to_xarray(r: ClosedLoopResult) -> Any:
    """A CF-style ``xarray.Dataset``: the grid signals on ``t`` [s], the per-sample data
    (adjustment, ρ, step status, set-point clipped) on ``t_k`` [s]."""
    import xarray as xr

    data: dict[str, Any] = {
        k: ("t", v, {"units": u, "long_name": ln}) for k, (v, u, ln) in _grid_signals(r).items()
    }
    sp_unit = dict(r.units).get(r.tracked or "", "")
    codes = np.array([STATUS_CODES[s.value] for s in r.status], dtype=np.int32)
    data.update(
        delta_u_k=(
            "t_k",
            r.delta_u_k,
            {"units": sp_unit, "long_name": "adjustment of each MPC step"},
        ),
        rho_k=("t_k", r.rho_k, {"units": "1", "long_name": "adaptation parameter rho (C.7)"}),
        status=(
            "t_k",
            codes,
            {
                "long_name": "status of each guarded MPC step",
                "flag_values": np.array(list(STATUS_CODES.values()), dtype=np.int32),
                "flag_meanings": " ".join(STATUS_CODES),
            },
        ),
        setpoint_clipped=(
            "t_k",
            r.clipped.astype(np.int8),
            {"long_name": "set-point saturated (1)"},
        ),
    )
    ds = xr.Dataset(
        data,
        coords={
            "t": ("t", r.t, {"units": "s", "long_name": "time"}),
            "t_k": ("t_k", r.t_k, {"units": "s", "long_name": "MPC sample time"}),
        },
        attrs={
            "Conventions": "CF-1.8",
            "plant_mode": r.mode.value,
            "hold": r.hold.value,
            "Ts": r.Ts,
            "tracked": r.tracked or "",
        },
    )
    return ds


def loops_to_xarray(loops: Mapping[str, ClosedLoopResult], attrs: Mapping[str, Any]) -> Any:
    """Several runs on the same grid side by side, along a ``loop`` dimension."""
    import xarray as xr

    names = list(loops)
    ds = xr.concat([to_xarray(loops[n]) for n in names], dim="loop", data_vars="all")
    ds = ds.assign_coords(loop=("loop", names))
    ds.attrs.update({k: v for k, v in attrs.items() if isinstance(v, str | int | float)})
    return ds
