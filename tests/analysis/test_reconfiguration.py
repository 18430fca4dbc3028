"""The comparison as a core function (#25, item 3): objects in, a typed result out."""

from __future__ import annotations

import math

import numpy as np
import pytest

from prolong.analysis.efficiency import efficiency
from prolong.analysis.reconfiguration import compare_reconfiguration, predict_rul
from prolong.control import SetpointLimits
from prolong.control.builder import setpoint_mpc
from prolong.control.guard import GuardedController
from prolong.errors import ConfigError
from prolong.plants import ema_plant
from prolong.prognostics import ArrheniusThermal, FaultPHM, PowerLawWear, insulation_class
from prolong.simulation import Sine, run_closed_loop
from prolong.systems import PlantRoles, System
from tests._plants import pd_motor

_motor = pd_motor


def _winding() -> ArrheniusThermal:
    act, c0 = insulation_class("B")
    return ArrheniusThermal(
        driver="i", tau_s=60.0, gain_K_per_unit2=60.0, activation_K=act, c0_s=c0, ambient_K=385.0
    )


def _setup(rho_weight: float = 1.0):
    system = _motor()
    limits = SetpointLimits.symmetric(1.0, 0.05, 0.0125)
    mpc = setpoint_mpc(
        system, Ts=0.01, horizon=20, hold="foh", limits=limits, weights={"i": rho_weight},
        state_max={"i": 2.0},
    )  # fmt: skip
    phm = FaultPHM(modes=(_winding(),), state_names=system.plant.state_names, error=0.1)
    return system, mpc, phm, Sine(amplitude=0.3, frequency_hz=0.5)


def test_it_equals_the_pieces_run_by_hand():
    """The comparison is the two runs, η of (7.4) and predict_rul on each: done by hand with
    the lower-level API, the figures agree to rounding."""
    system, mpc, phm, ref = _setup()
    out = compare_reconfiguration(
        system, ref, mpc, phm, t_mission_h=15_000.0, duration_s=3.0, steady_from_s=1.0, rho=1e3
    )
    nominal = run_closed_loop(system, ref, duration=3.0, Ts=0.01, hold="foh")
    reconf = run_closed_loop(system, ref, duration=3.0, Ts=0.01, controller=mpc, rho=1e3)
    j = system.index("i")
    eta = efficiency(nominal, reconf, state=j, t_from=1.0)
    before = predict_rul(phm, system.plant, nominal, 1.0, [0.0])
    after = predict_rul(phm, system.plant, reconf, 1.0, [0.0])
    np.testing.assert_allclose(out.metrics.eta, eta, rtol=1e-12)
    np.testing.assert_allclose(out.prognostics.t_rul_lb_nominal_h, before.t_lb_h, rtol=1e-12)
    np.testing.assert_allclose(out.prognostics.t_rul_lb_reconfigured_h, after.t_lb_h, rtol=1e-12)
    rms = math.sqrt(reconf.mean_square(j, 1.0))
    np.testing.assert_allclose(out.metrics.rms_driver_reconfigured, rms, rtol=1e-12)
    assert out.level == "reconfiguration" and out.constraints.violation == 0.0


def test_a_guarded_or_a_bare_controller_and_no_authority_change_nothing():
    """With no authority (|du| <= 1e-9) the reconfigured loop is the nominal one: η and
    Δt_RUL vanish; the guarded controller gives the bare one's figures on clean data."""
    system, _, phm, ref = _setup()
    tiny = SetpointLimits.symmetric(1.0, 1e-9, 1e-9)
    mpc = setpoint_mpc(
        system, Ts=0.01, horizon=10, hold="foh", limits=tiny, weights={"i": 1.0},
        state_max={"i": 2.0},
    )  # fmt: skip
    kw = dict(t_mission_h=1.0, duration_s=4.0, steady_from_s=2.0, rho=1e3)
    bare = compare_reconfiguration(system, ref, mpc, phm, **kw)
    guarded = compare_reconfiguration(system, ref, GuardedController(mpc), phm, **kw)
    assert abs(bare.metrics.eta) < 1e-6
    assert abs(bare.prognostics.delta_t_rul_h) < 1e-6 * bare.prognostics.t_rul_lb_nominal_h
    np.testing.assert_allclose(guarded.metrics.eta, bare.metrics.eta, atol=1e-9)
    assert bare.level == "none"


def test_the_json_has_the_same_keys_for_every_plant():
    system, mpc, phm, ref = _setup()
    a = compare_reconfiguration(
        system, ref, mpc, phm, t_mission_h=15_000.0, duration_s=3.0, steady_from_s=1.0
    ).to_json()
    ema = System(name="x38", plant=ema_plant(), roles=PlantRoles(tracked="theta_l"))
    wear = PowerLawWear(driver="i_m", k_per_s=1e-9, exponent=2.0)
    lim = SetpointLimits.symmetric(60 * np.pi / 180, 5 * np.pi / 180, 2.5 * np.pi / 180)
    mpc2 = setpoint_mpc(
        ema, Ts=0.02, horizon=10, hold="foh", limits=lim, weights={"i_m": 1.0},
        state_max={"i_m": 20.0},
    )  # fmt: skip
    phm2 = FaultPHM(modes=(wear,), state_names=ema.plant.state_names)
    b = compare_reconfiguration(
        ema, Sine(amplitude=1.0, frequency_hz=2.0), mpc2, phm2, t_mission_h=10.0,
        duration_s=2.0, steady_from_s=1.0, load=[0.0],
    ).to_json()  # fmt: skip
    assert list(a) == list(b)
    assert a["fault_modes"][0]["driver"] == "i" and b["fault_modes"][0]["driver"] == "i_m"


def test_a_load_of_the_wrong_length_is_refused():
    system, mpc, phm, ref = _setup()
    with pytest.raises(ValueError, match="load"):
        compare_reconfiguration(
            system, ref, mpc, phm, t_mission_h=1.0, duration_s=1.0, load=[0.0, 1.0]
        )


def _bad(**changes):
    system, mpc, phm, ref = _setup()
    kw = dict(t_mission_h=15_000.0, duration_s=1.0, steady_from_s=0.5, rho=1e3)
    kw.update(changes.pop("kw", {}))
    args = {**dict(system=system, reference=ref, controller=mpc, phm=phm), **changes}
    return lambda: compare_reconfiguration(
        args["system"], args["reference"], args["controller"], args["phm"], **kw
    )


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"kw": {"rho": -1.0}}, "rho must be a finite number >= 0"),
        ({"kw": {"rho": float("nan")}}, "rho must be a finite number >= 0"),
        ({"kw": {"initial_damage": float("nan")}}, "initial_damage"),
        ({"kw": {"initial_damage": -1.0}}, "initial_damage"),
        ({"kw": {"initial_damage": True}}, "initial_damage must be a number"),
        ({"kw": {"record_from_s": 0.9}}, "record_from_s must lie in"),
        ({"kw": {"record_from_s": float("nan")}}, "record_from_s must lie in"),
        ({"kw": {"state_limits": {"i": -1.0}}}, r"state_limits\['i'\]"),
        ({"kw": {"state_limits": {"i": "x"}}}, r"state_limits\['i'\] must be a number"),
        ({"kw": {"hold": "bogus"}}, "hold must be 'zoh' or 'foh'"),
        ({"kw": {"substeps": float("nan")}}, "substeps must be a whole number"),
        ({"kw": {"load": "x"}}, "load"),
        ({"kw": {"duration_s": "1"}}, "duration_s must be a number"),
        ({"controller": "x"}, "controller must be a SetpointMPC"),
    ],
)
def test_bad_input_is_refused_by_name(change, message):
    """Found by a hostile review: each was accepted (a silently wrong number) or raised
    numpy's or enum's error."""
    with pytest.raises(ConfigError, match=message):
        _bad(**change)()


def test_objects_that_do_not_belong_together_are_refused():
    """A PHM with the plant's states in another order read the wrong column (a 77,145 h life
    instead of 27,112 h); a supervisor used twice carried its rho and records over; one with
    another mission never engaged."""
    from prolong.supervision.adaptation import RULTracking
    from prolong.supervision.supervisor import LowLevelSupervisor

    system, mpc, phm, ref = _setup()
    shuffled = FaultPHM(modes=(_winding(),), state_names=("i", "omega", "theta"), error=0.1)
    kw = dict(t_mission_h=15_000.0, duration_s=1.0, steady_from_s=0.5)
    with pytest.raises(ConfigError, match="not the plant's, in its order"):
        compare_reconfiguration(system, ref, mpc, shuffled, **kw)

    def supervisor(t_mission_h: float) -> LowLevelSupervisor:
        return LowLevelSupervisor(
            law=RULTracking(), phm=phm, t_mission_h=t_mission_h, period=25,
            rng=np.random.default_rng(0),
        )  # fmt: skip

    with pytest.raises(ConfigError, match="mission"):
        compare_reconfiguration(system, ref, mpc, phm, supervisor=supervisor(100.0), **kw)
    s = supervisor(15_000.0)
    compare_reconfiguration(system, ref, mpc, phm, supervisor=s, **kw)
    with pytest.raises(ConfigError, match="has run before"):
        compare_reconfiguration(system, ref, mpc, phm, supervisor=s, **kw)


def test_the_result_leaves_as_a_dataset_a_table_and_a_figure():
    """#25 item 3: to_xarray() holds both runs along ``loop`` (the same numbers as each
    run's own Dataset), to_pandas() both side by side, plot() Fig. 7.5's panels."""
    system, mpc, phm, ref = _setup()
    out = compare_reconfiguration(
        system, ref, mpc, phm, t_mission_h=15_000.0, duration_s=3.0, steady_from_s=1.0, rho=1e3
    )
    ds = out.to_xarray()
    assert list(ds["loop"].values) == ["nominal", "reconfigured"]
    np.testing.assert_array_equal(
        ds["i"].sel(loop="reconfigured").values, out.reconfigured.state("i")
    )
    np.testing.assert_array_equal(ds["i"].sel(loop="nominal").values, out.nominal.state("i"))
    assert ds["i"].attrs["units"] == out.reconfigured.to_xarray()["i"].attrs["units"]
    df = out.to_pandas()
    np.testing.assert_array_equal(df[("reconfigured", "i")].to_numpy(), out.reconfigured.state("i"))
    assert df.index[-1] == pytest.approx(3.0)
    fig = out.plot()
    assert len(fig.axes) >= 3
