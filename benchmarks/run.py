"""Run prolong's benchmarks and write benchmarks/results.json (see README.md here)."""

import json
import sys
from pathlib import Path

from prolong.bench import run_bench

if __name__ == "__main__":
    rep = run_bench(quick="--quick" in sys.argv)
    out = Path(__file__).with_name("results.json")
    out.write_text(json.dumps(rep, indent=2) + "\n")
    print(json.dumps(rep, indent=2))
