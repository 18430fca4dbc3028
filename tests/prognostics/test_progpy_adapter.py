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
