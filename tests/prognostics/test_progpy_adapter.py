"""The ProgPy adapter: a ProgPy model of the winding gives prolong's own life (another
integrator: ProgPy's Euler steps and cycle jumping against the exact periodic orbit)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("progpy")

from prolong.errors import ConfigError
from prolong.prognostics import HazardZone, arrhenius_preset
from prolong.prognostics.progpy_adapter import ProgPyFault

EXAMPLE = Path(__file__).parents[2] / "examples" / "progpy"


def _module():
    spec = importlib.util.spec_from_file_location("winding_progpy", EXAMPLE / "winding_progpy.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("L0", [0.0, 0.4])
def test_progpy_winding_lives_as_long_as_the_arrhenius_preset(L0):
    mod = _module()
    fault = ProgPyFault(mod.make(), driver="i_m", input="i")
    dt = 0.5 / 200
    d = 8.3 * np.sin(2 * np.pi * 2.0 * np.arange(200) * dt)
    ours = arrhenius_preset("dissertation_table_7_3", driver="i_m").life(d, dt, L0)
    theirs = fault.life(d, dt, L0)
    assert theirs.time_to(1.0) == pytest.approx(ours.time_to(1.0), rel=1e-4)
    assert theirs.at([1000.0])[0] == pytest.approx(ours.at([1000.0])[0], rel=1e-3)


def test_progpy_adapter_names_what_is_wrong():
    mod = _module()
    with pytest.raises(ConfigError, match="has no input 'current'; its inputs: i"):
        ProgPyFault(mod.make(), driver="i_m", input="current")
    with pytest.raises(ConfigError, match="has no event 'wear'"):
        ProgPyFault(mod.make(), driver="i_m", input="i", event="wear")
    with pytest.raises(ConfigError, match="hazard zone must too"):
        ProgPyFault(mod.make(), driver="i_m", input="i", zone=HazardZone(1.0, 1.2))
    with pytest.raises(ConfigError, match="is it a PrognosticsModel"):
        ProgPyFault(object(), driver="i_m", input="i")


def test_progpy_fault_through_the_scenario_file():
    from prolong.app import load_scenario, run_scenario

    out = run_scenario(load_scenario(EXAMPLE / "scenario.toml"))
    assert out.modes[0].name == "WindingInsulation"
    text = (EXAMPLE / "scenario.toml").read_text()
    ref = text.replace(
        'model = "python"',
        'model = "arrhenius_thermal"\npreset = "dissertation_table_7_3"\nhazard = [1.0, 1.0]',
    )
    ref = "\n".join(
        ln for ln in ref.splitlines() if not ln.startswith(("factory", "input", "event"))
    )
    import tomllib

    from prolong.app import parse_scenario

    native = run_scenario(parse_scenario(tomllib.loads(ref)))
    assert out.prognostics.t_rul_lb_nominal_h == pytest.approx(
        native.prognostics.t_rul_lb_nominal_h, rel=1e-4
    )
    assert out.prognostics.t_rul_lb_reconfigured_h == pytest.approx(
        native.prognostics.t_rul_lb_reconfigured_h, rel=5e-3
    )


def test_a_progpy_model_with_other_inputs_needs_each_of_them():
    """A centrifugal pump (five inputs): the driver feeds one; the others were fed 0
    silently, and a pump without its supply never wore (t_RUL inf, "mission met")."""
    from progpy.models import CentrifugalPumpWithWear

    pump = CentrifugalPumpWithWear()
    with pytest.raises(ConfigError, match="'Tamb', 'V', 'pdisch', 'psuc' get no value"):
        ProgPyFault(pump, driver="w", input="wsync")
    given = {"Tamb": 290.0, "V": 471.2389, "pdisch": 928654.0, "psuc": 239179.0}
    fault = ProgPyFault(pump, driver="w", input="wsync", other_inputs=given)
    assert fault.other_inputs == given


def test_a_fault_that_never_progresses_is_warned_of():
    import tomllib

    from prolong.app import parse_scenario, run_scenario

    text = (EXAMPLE / "scenario.toml").read_text()
    data = tomllib.loads(text)
    data["fault"] = {"model": "power_law_wear", "driver": "i_m", "k_per_s": 1e-6}
    data["reference"]["amplitude_deg"] = 0.0  # the motor at rest: |i|^3 = 0, no wear
    out = run_scenario(parse_scenario(data, base_dir=EXAMPLE))
    assert any("never progresses" in w for w in out.warnings)
