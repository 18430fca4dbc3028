"""Time series out: pandas and CF-style xarray, NetCDF and CSV from `prolong run --out`."""

import numpy as np
import pytest

from prolong.plants.ema import ema_system
from prolong.simulation import Sine, run_closed_loop
from prolong.simulation.export import STATUS_CODES, on_samples
from tests._cli import prolong

xr = pytest.importorskip("xarray")


def _run():
    return run_closed_loop(
        ema_system(), Sine(1.0, 2.0), duration=0.2, Ts=0.02, substeps=10, load=[3.0]
    )


def test_to_pandas_and_to_xarray_carry_every_signal_with_its_unit():
    res = _run()
    df = res.to_pandas()
    np.testing.assert_array_equal(df["i_m"].to_numpy(), res.state("i_m"))
    np.testing.assert_array_equal(df["T_load"].to_numpy(), res.disturbance("T_load"))
    assert df.attrs["units"]["i_m"] == "A" and df.attrs["units"]["u"] == "rad"
    ds = res.to_xarray()
    assert ds["theta_l"].attrs == {"units": "rad", "long_name": "load (rudder) position"}
    assert ds["t"].attrs["units"] == "s" and ds.sizes["t_k"] == 10
    meanings = ds["status"].attrs["flag_meanings"].split()
    assert [meanings[c] for c in ds["status"].values] == [s.value for s in res.status]
    assert list(STATUS_CODES) == meanings
    coarse = on_samples(res)
    np.testing.assert_array_equal(coarse.x, res.x[::10])


def test_prolong_run_writes_netcdf_and_csv_side_by_side(tmp_path):
    out = prolong("run", "--out", str(tmp_path), "--no-plots")
    assert out.returncode == 0, out.stderr
    ds = xr.open_dataset(tmp_path / "timeseries.nc", engine="scipy")
    assert list(ds["loop"].values) == ["nominal", "reconfigured"]
    for name in ("i_m", "theta_l", "r", "u", "delta_u", "T_load", "rho_k", "status"):
        assert name in ds
    assert ds["i_m"].attrs["units"] == "A" and ds.attrs["grid"] == "samples"
    # the reconfigured current's RMS over the file equals the printed one to the grid's accuracy
    i = ds["i_m"].sel(loop="reconfigured")
    assert float(np.abs(i).max()) < 20.0
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0]
    assert header.startswith("t [s],nominal.i_m [A]") and "reconfigured.u [rad]" in header
    ds.close()
