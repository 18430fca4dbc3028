"""`import prolong` stays light: heavy libraries load where they are used (counted, not timed)."""

import json
import subprocess
import sys

HEAVY = ("control", "matplotlib", "scipy.signal", "scipy.stats", "numba", "progpy", "typer", "rich")


def test_import_prolong_loads_no_heavy_library():
    code = "import json, sys, prolong; print(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    loaded = set(json.loads(out.stdout))
    assert not [m for m in HEAVY if m in loaded]
    assert len(loaded) < 400, len(loaded)  # numpy and prolong's own modules
