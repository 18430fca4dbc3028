"""Fault models as data, against analytic lives (no prolong numerics in the oracles)."""

import math

import numpy as np
import pytest

from prolong.errors import ConfigError, ShapeError
from prolong.plants.ema import ema_phm
from prolong.prognostics import (
    IEC_60085_CLASSES,
    ArrheniusThermal,
    FaultPHM,
    HazardZone,
    LifeCurve,
    PowerLawWear,
    PrognosticInput,
    WindingInsulationModel,
    arrhenius_preset,
    insulation_class,
    life_from_rate,
    periodic_damage_rate,
    prognostic_preset,
)
from tests._independent import arrhenius_life_h

HOUR = 3600.0


def _sine(dc, amp, f, points=400):
    dt = 1.0 / f / points
    t = np.arange(points) * dt
    return dc + amp * np.sin(2 * np.pi * f * t), dt


@pytest.mark.parametrize(
    ("dc", "amp", "f", "tau"), [(0.0, 8.3, 2.0, 7.5), (3.7, 3.1, 1.0, 900.0), (1.0, 2.0, 0.05, 5.0)]
)
def test_arrhenius_life_equals_the_closed_form_periodic_orbit(dc, amp, f, tau):
    fault = ArrheniusThermal(
        driver="i", tau_s=tau, gain_K_per_unit2=6.0, activation_K=9000.0, c0_s=1e-6, ambient_K=320.0
    )
    d, dt = _sine(dc, amp, f)
    ours = fault.life(d, dt, 0.0).time_to(1.0)
    # the sine sin(wt) is Im(amp e^{jwt}): c = amp
    ref = arrhenius_life_h(
        dc, complex(amp), f, tau_s=tau, gain=6.0, activation_K=9000.0, c0_s=1e-6, ambient_K=320.0
    )
    assert ours == pytest.approx(ref, rel=2e-4)


def test_winding_preset_is_appendix_e_with_the_same_numbers():
    """The winding insulation of App. E is a preset of the thermal Arrhenius fault: tau =
    R_wa C_wa, gain = R_wa R_0, T_act = E_a / k_B (Table E.1), bit for bit."""
    p = prognostic_preset("dissertation_table_7_3")
    fault = arrhenius_preset("dissertation_table_7_3", driver="i_m")
    assert fault.tau_s == 0.75 * 10.0 and fault.gain_K_per_unit2 == 0.75 * 0.16
    assert fault.activation_K == 0.8 / 8.62e-5 and fault.zone == p.zone
    d, dt = _sine(0.0, 8.3, 2.0)
    model = WindingInsulationModel(p.params)
    expected = periodic_damage_rate(model, d**2, dt, 300.0)
    assert fault.mean_rate(d, dt, np.array([0.0]))[0] == expected


def test_insulation_classes_of_iec_60085():
    assert IEC_60085_CLASSES["F"] == 155.0 and IEC_60085_CLASSES["H"] == 180.0
    for name, T_c in IEC_60085_CLASSES.items():
        act, c0 = insulation_class(name)

        def life(T, act=act, c0=c0):
            return c0 * math.exp(act / T) / HOUR

        assert life(T_c + 273.15) == pytest.approx(20_000.0, rel=1e-12)
        assert life(T_c + 283.15) == pytest.approx(10_000.0, rel=1e-12)  # the 10 K rule
    with pytest.raises(ConfigError, match="unknown IEC 60085 insulation class 'Q'"):
        insulation_class("Q")


def test_power_law_wear_life_is_analytic():
    """mean |a sin|^3 = 4 a^3 / (3 pi): life = 3 pi / (4 k a^3)."""
    fault = PowerLawWear(driver="F", k_per_s=1e-12, exponent=3.0)
    d, dt = _sine(0.0, 1000.0, 2.0, points=4000)
    life_s = fault.life(d, dt, 0.0).time_to(1.0) * HOUR
    assert life_s == pytest.approx(3 * math.pi / (4 * 1e-12 * 1000.0**3), rel=1e-6)
    rated = PowerLawWear.from_rating(driver="F", rated_driver=800.0, rated_life_h=5000.0)
    assert rated.life(np.full(10, 800.0), 0.1, 0.0).time_to(1.0) == pytest.approx(5000.0)
    assert rated.life(np.full(10, 1600.0), 0.1, 0.0).time_to(1.0) == pytest.approx(5000.0 / 8)


class _CrackGrowth:
    """dL/dt = c (L + a)^q: a rate that grows with the damage (Paris-like)."""

    name, driver, zone = "crack", "F", HazardZone(1.0, 1.0)
    damage_dependent = True

    def __init__(self, c=1e-6, a=0.05, q=1.5):
        self.c, self.a, self.q = c, a, q

    def mean_rate(self, driver, dt, L):
        return self.c * np.mean(np.abs(driver)) * (np.asarray(L) + self.a) ** self.q

    def life(self, driver, dt, L0):
        return life_from_rate(self, driver, dt, L0, self.zone.upper)


def test_damage_dependent_rate_follows_the_analytic_integral():
    m = _CrackGrowth()
    d = np.full(8, 2.0)
    curve = m.life(d, 0.01, 0.1)
    k = m.c * 2.0 * HOUR  # per hour
    exact = lambda L: ((0.1 + m.a) ** (1 - m.q) - (L + m.a) ** (1 - m.q)) / (k * (m.q - 1))  # noqa: E731
    for level in (0.3, 0.6, 1.0):
        assert curve.time_to(level) == pytest.approx(exact(level), rel=2e-4)
    h = np.array([exact(0.5)])
    assert curve.at(h)[0] == pytest.approx(0.5, rel=1e-3)


def test_life_curve_constant_and_tabulated_agree():
    line = LifeCurve.constant(0.2, 0.01)
    table = LifeCurve(L0=0.2, t_h=np.array([0.0, 50.0]), L=np.array([0.2, 0.7]))
    for level in (0.2, 0.45, 0.7, 1.3):
        assert table.time_to(level) == pytest.approx(line.time_to(level))
    np.testing.assert_allclose(table.at([0, 10, 100]), line.at([0, 10, 100]))
    assert LifeCurve.constant(0.0, 0.0).time_to(1.0) == math.inf


def test_fault_phm_two_modes_first_to_fail_and_each_reported():
    """T = min(T_1, T_2) with T_i in [lb_i, ub_i] gives [min lb, min ub]."""
    heat = ArrheniusThermal(
        driver="i", tau_s=5.0, gain_K_per_unit2=0.5, activation_K=8000.0, c0_s=2e-7, zone=(1.0, 1.3)
    )
    wear = PowerLawWear(driver="F", k_per_s=1e-13, exponent=3.0, zone=(1.0, 1.1))
    phm = FaultPHM(modes=(heat, wear), state_names=("i", "F"), error=0.1)
    t = np.arange(400) * 0.0025
    x = np.column_stack([10 * np.sin(4 * np.pi * t), 400 * np.sin(4 * np.pi * t)])
    pred = phm.predict(PrognosticInput(dt=0.0025, r=np.zeros(400), delta_u=np.zeros(400), x_m=x))
    each = [
        FaultPHM(modes=(m,), state_names=("i", "F"), error=0.1).predict(
            PrognosticInput(dt=0.0025, r=np.zeros(400), delta_u=np.zeros(400), x_m=x)
        )
        for m in (heat, wear)
    ]
    assert pred.t_lb_h == min(e.t_lb_h for e in each)
    assert pred.t_ub_h == min(e.t_ub_h for e in each)
    assert [m.name for m in pred.modes] == ["arrhenius_thermal", "power_law_wear"]
    assert pred.first.name == (
        "arrhenius_thermal" if each[0].t_lb_h < each[1].t_lb_h else "power_law_wear"
    )
    # worst case uses (1 + e) on the driver: for the power law exactly (1.1)^3 faster
    w = pred.modes[1]
    assert w.expected.time_to(1.0) / w.estimate.t_lb == pytest.approx(1.1**3, rel=1e-12)


def test_fault_phm_checks_its_modes():
    wear = PowerLawWear(driver="F", k_per_s=1e-13)
    with pytest.raises(ConfigError, match="driver 'F' is not a state of the plant"):
        FaultPHM(modes=(wear,), state_names=("i",))
    with pytest.raises(ConfigError, match="two fault modes are named"):
        FaultPHM(modes=(wear, wear), state_names=("F",))
    with pytest.raises(ConfigError, match="error bound must lie in"):
        FaultPHM(modes=(wear,), state_names=("F",), error=1.5)
    phm = FaultPHM(modes=(wear,), state_names=("F",))
    with pytest.raises(ShapeError, match=r"x_m has shape \(4, 2\); expected \(N, 1\)"):
        phm.predict(
            PrognosticInput(dt=0.1, r=np.zeros(4), delta_u=np.zeros(4), x_m=np.ones((4, 2)))
        )


def test_winding_phm_is_a_fault_phm_with_the_winding_preset():
    p = prognostic_preset("dissertation_table_7_3")
    old = ema_phm(WindingInsulationModel(p.params), p.zone, 300.0, error=0.395)
    new = FaultPHM(
        modes=(arrhenius_preset("dissertation_table_7_3", driver="x0"),),
        state_names=tuple(f"x{i}" for i in range(5)),
        error=0.395,
    )
    u = PrognosticInput.from_driver(_sine(0.0, 8.3, 2.0)[0], 0.5 / 400, n_x=5)
    assert old.predict(u).estimate == new.predict(u).estimate


def test_gain_rule_worst_case_is_the_faster_scaling_even_against_the_offset():
    """A reference part opposing a larger steady offset: (1 - e) is then the worse gain; the
    interval must not invert (t_lb <= t_expected <= t_ub)."""
    wear = PowerLawWear(driver="F", k_per_s=1e-6)
    phm = FaultPHM(modes=(wear,), state_names=("F",), error=0.3)
    t = np.arange(200) * 0.005
    x = (3.0 + 0.5 * np.sin(2 * np.pi * t))[:, None]
    u = PrognosticInput(
        dt=0.005, r=np.zeros(200), delta_u=np.zeros(200), x_m=x, steady_offset=np.array([5.0])
    )
    pred = phm.predict(u)
    assert pred.t_lb_h <= pred.t_expected_h <= pred.t_ub_h
    lives = [
        FaultPHM(modes=(wear,), state_names=("F",))
        .predict(
            PrognosticInput(
                dt=0.005, r=np.zeros(200), delta_u=np.zeros(200), x_m=5.0 + g * (x - 5.0)
            )
        )
        .t_lb_h
        for g in (0.7, 1.3)
    ]
    assert pred.t_lb_h == pytest.approx(min(lives)) and pred.t_ub_h == pytest.approx(max(lives))
