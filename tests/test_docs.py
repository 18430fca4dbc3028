"""Examples in the docs run (STYLE rule 15): every ```python block of docs/*.md."""

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).parents[1] / "docs"
BLOCKS = [
    (path, i, code)
    for path in sorted(DOCS.rglob("*.md"))
    for i, code in enumerate(re.findall(r"```python\n(.*?)```", path.read_text(), re.S))
]


@pytest.mark.parametrize(
    ("path", "index", "code"), BLOCKS, ids=[f"{p.name}-{i}" for p, i, _ in BLOCKS]
)
def test_docs_python_blocks_run(path, index, code, monkeypatch):
    monkeypatch.chdir(DOCS.parent)  # the examples' paths are relative to the repository
    exec(compile(code, f"{path.name}[{index}]", "exec"), {"__name__": "__docs__"})


def test_there_are_python_examples_in_the_docs():
    assert any(p.name == "api.md" for p, _, _ in BLOCKS)


def test_the_framework_page_scenario_loads_and_runs():
    """docs/framework.md's plant, sections and first fault make one valid scenario."""
    import tomllib

    from prolong.app import parse_scenario, run_scenario

    blocks = re.findall(r"```toml\n(.*?)```", (DOCS / "framework.md").read_text(), re.S)
    sections = "\n".join(ln for ln in blocks[1].splitlines() if not ln.startswith("path"))
    text = blocks[0] + sections + "\n[[fault]]" + blocks[2].split("[[fault]]")[1]
    out = run_scenario(parse_scenario(tomllib.loads(text)))
    assert out.constraints.ok and out.scenario.faults[0].name == "coil_insulation"
