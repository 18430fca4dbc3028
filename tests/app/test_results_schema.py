"""results.json has a JSON Schema shipped with the package, and a docs page for every field."""

import json
import tomllib
from importlib import resources
from pathlib import Path

import pytest

from prolong.app import parse_scenario, run_scenario

jsonschema = pytest.importorskip("jsonschema")
SCHEMA = json.loads(resources.files("prolong").joinpath("schemas/results.schema.json").read_text())
DOCS = (Path(__file__).parents[2] / "docs" / "results.md").read_text()


def _check(results):
    from prolong.app.records import RunRecord

    jsonschema.validate(results, SCHEMA)  # additionalProperties: false - no undocumented key
    RunRecord.model_validate(results)  # and the model the schema is generated from


def test_the_shipped_schemas_are_generated_from_the_records():
    from prolong.app import records

    for name in records.FILES:
        shipped = resources.files("prolong").joinpath(f"schemas/{name}").read_text()
        assert shipped == records.text(name), (
            f"prolong/schemas/{name} is stale: python -m prolong.app.records --write"
        )


def test_the_x38_default_and_another_plant_validate():
    _check(
        run_scenario(
            parse_scenario(
                {
                    "supervisor": {"law": "rul_tracking"},
                    "simulation": {"duration_s": 2.0, "steady_from_s": 1.5},
                }
            )
        ).to_json()
    )
    from tests.app.test_framework import ARRHENIUS_TOML, voice_coil

    _check(run_scenario(parse_scenario(tomllib.loads(voice_coil(ARRHENIUS_TOML)))).to_json())


def test_an_undocumented_key_fails_and_every_field_has_its_docs_row():
    results = run_scenario(
        parse_scenario({"simulation": {"duration_s": 1.0, "steady_from_s": 0.5}})
    ).to_json()
    with pytest.raises(jsonschema.ValidationError):
        _check({**results, "surprise": 1})
    for key, spec in SCHEMA["properties"].items():
        assert f"| `{key}` |" in DOCS, key
        assert spec.get("description"), key


def test_the_records_are_as_strict_as_the_schemas():
    """The hostile review: a text for a number, a NaN or an integer for a bool passed the
    model though the schema refuses them."""
    from prolong.app.records import RunRecord

    good = run_scenario(
        parse_scenario({"simulation": {"duration_s": 1.0, "steady_from_s": 0.5}})
    ).to_json()
    RunRecord.model_validate(good)
    for key, bad in (("eta", "0.5"), ("mission_met", "yes"), ("mission_met", 1),
                     ("eta", float("nan")), ("schema_version", 1)):  # fmt: skip
        with pytest.raises(ValueError):
            RunRecord.model_validate({**good, key: bad})
