"""Examples in the docs run (STYLE rule 15): every ```python block of docs/*.md."""

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]
BLOCKS = [
    (path, i, code)
    for path in PAGES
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


def test_the_readme_is_a_front_page():
    """At most 200 lines (#25, item 6): what prolong is, the two commands, three CLI
    examples, the Python example, a map of the docs."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    assert text.index("make run") < text.index("make test") < 600
    assert any(p.name == "README.md" for p, _, _ in BLOCKS)


@pytest.mark.parametrize(
    "page",
    [ROOT / "README.md", ROOT / "benchmarks" / "README.md", *sorted(DOCS.glob("*.md"))],
    ids=lambda p: str(p.relative_to(ROOT)),
)
def test_every_link_to_a_file_of_the_repository_resolves(page):
    text = page.read_text(encoding="utf-8")
    missing = []
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if "://" in target:
            continue
        if not (page.parent / target).exists():
            missing.append(target)
    assert missing == []


def test_the_scenario_json_schema_is_generated_and_accepts_every_shipped_scenario():
    """docs/scenario.schema.json is what the models generate today (#25 item 1), and every
    scenario the package and the examples ship validates against it."""
    import tomllib

    import jsonschema

    from prolong.app.scenario_doc import schema_text

    text = (DOCS / "scenario.schema.json").read_text(encoding="utf-8")
    assert text == schema_text(), (
        "docs/scenario.schema.json is stale: python -m prolong.app.scenario_doc --write "
        "docs/scenario.md"
    )
    schema = json.loads(text)
    jsonschema.Draft202012Validator.check_schema(schema)
    root = DOCS.parent
    files = [*root.glob("src/prolong/scenarios/*.toml"), *root.glob("examples/**/*.toml")]
    assert len(files) >= 5
    for path in files:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        if "sweep" in data or "grid" in data:  # a sweep file, not a scenario
            continue
        jsonschema.validate(data, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"mpc": {"horizon": 0}}, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"plant": {"model": "dc_motor", "nosuch": 1}}, schema)


def test_the_scenario_reference_is_current():
    """docs/scenario.md's key reference is what the schema generates today."""
    from prolong.app.scenario_doc import BEGIN, END, reference

    text = (DOCS / "scenario.md").read_text(encoding="utf-8")
    start = text.index(BEGIN)
    end = text.index(END, start) + len(END) + 1
    assert text[start:end] == reference(), (
        "docs/scenario.md is stale: python -m prolong.app.scenario_doc --write docs/scenario.md"
    )
