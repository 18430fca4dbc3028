"""The application layer: scenario files in, systems, fault modes and runs out.

``prolong.app.scenario`` reads and checks a TOML scenario against the plant it names,
``prolong.app.systems`` holds the systems a scenario can name, ``prolong.app.faults`` the
fault models of ``[fault]``, ``prolong.app.builder`` turns a scenario into its objects (the
one builder every command uses), and ``prolong.app.runner`` runs the nominal and the
reconfigured loop side by side.
"""

from prolong.app.builder import Built, build
from prolong.app.runner import ScenarioOutcome, run_scenario
from prolong.app.scenario import Scenario, default_scenario, load_scenario, parse_scenario

__all__ = [
    "Built",
    "Scenario",
    "ScenarioOutcome",
    "build",
    "default_scenario",
    "load_scenario",
    "parse_scenario",
    "run_scenario",
]
