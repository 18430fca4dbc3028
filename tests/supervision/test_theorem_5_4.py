"""The prognostic input (4.16) whole: the supervisor's measured state against the model's
prediction x_nominal + Δx̂ of Theorem 5.4 (5.27), matched and unmatched (§5.4.2)."""

import numpy as np
import pytest

from prolong.control import SetpointMPC
from prolong.plants.ema import EMAParameters, ema_phm, ema_plant
from prolong.prognostics import WindingInsulationModel, prognostic_preset
from prolong.simulation import Sine, run_closed_loop
from prolong.supervision import InflectionSearch, LowLevelSupervisor
from prolong.systems import discretize

DEG = np.pi / 180


@pytest.fixture(scope="module")
def phm():
    p = prognostic_preset("dissertation_table_7_3")
    return ema_phm(WindingInsulationModel(p.params), p.zone, 300.0)


def _run(truth, model, weights, limits, phm, phm_input="measured"):
    Q, R = weights
    mpc = SetpointMPC(discretize(model, 0.02, "foh"), 5, Q, R, limits)
    sup = LowLevelSupervisor(
        law=InflectionSearch(), phm=phm, t_mission_h=1e5, period=25,
        rng=np.random.default_rng(0), phm_input=phm_input,
    )  # fmt: skip
    windows = []
    evaluate = sup.evaluate
    sup.evaluate = lambda w: (windows.append(w), evaluate(w))[1]  # type: ignore[method-assign]
    run_closed_loop(truth, Sine(60 * DEG, 2.0), duration=10.0, Ts=0.02, controller=mpc,
                    supervisor=sup)  # fmt: skip
    return sup, windows


def test_matched_the_measured_state_is_theorem_5_4s_prediction(weights, limits, phm):
    """Matched model: measured x = x_nominal + Δx̂ at every sample of every window (the
    model's response to Δu alone is the whole difference, by linearity), and the RUL the
    supervisor decides on is the same either way."""
    plant = ema_plant()
    sup, windows = _run(plant, plant, weights, limits, phm)
    for w in windows[1:]:
        scale = np.abs(w.x).max(axis=0) + 1e-30
        np.testing.assert_allclose(w.x / scale, w.x_predicted / scale, rtol=0, atol=1e-9)
    other, _ = _run(plant, plant, weights, limits, phm, "theorem_5_4")
    a = np.array([h.t_rul_lb_h for h in sup.history])
    b = np.array([h.t_rul_lb_h for h in other.history])
    np.testing.assert_allclose(a, b, rtol=1e-9)


def test_unmatched_the_two_part_and_the_measured_one_sees_the_plant(weights, limits, phm):
    """A hot winding (R_tt +20 %, k_t -5 %) under the nominal model: the measured current
    differs from the model's prediction, and so do the RUL figures."""
    hot = ema_plant(EMAParameters(R_tt=1.2 * 3.78e-1, k_t=0.95 * 8.27e-1))
    model = ema_plant()
    sup, windows = _run(hot, model, weights, limits, phm)
    w = windows[-1]
    rel = np.abs(w.x[:, 0] - w.x_predicted[:, 0]).max() / np.abs(w.x[:, 0]).max()
    assert rel > 0.01
    other, _ = _run(hot, model, weights, limits, phm, "theorem_5_4")
    assert abs(sup.history[-1].t_rul_lb_h / other.history[-1].t_rul_lb_h - 1.0) > 0.005
