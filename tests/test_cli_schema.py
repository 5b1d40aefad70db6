"""`ergoloc schema`: the JSON schema of a scenario file."""

import dataclasses
import json
import tomllib

import pytest
from typer.testing import CliRunner

from ergoloc.cli import app
from ergoloc.experiments.bundled import bundled_scenarios, resolve_scenario
from ergoloc.localization.filter_settings import FilterSettings

SECTIONS = ("name", "description", "domain", "objects", "robot", "sensor", "explore", "localize",
            "faults", "ergodic")


@pytest.fixture(scope="module")
def schema():
    result = CliRunner().invoke(app, ["schema"])
    assert result.exit_code == 0, result.output
    return json.loads(result.output)


def test_schema_is_json_with_the_top_level_sections(schema):
    assert set(schema["properties"]) == set(SECTIONS)
    assert set(schema["required"]) == {"name", "domain", "objects", "robot", "sensor", "explore"}
    assert schema["additionalProperties"] is False


def test_every_key_has_a_description(schema):
    tables = [d for d in schema["$defs"].values() if "properties" in d]
    tables.append(schema)
    for table in tables:
        for key, prop in table["properties"].items():
            if key != "shape":  # the discriminator, described by the shape's table
                assert prop.get("description"), f"{table['title']}.{key}"


def test_filter_table_lists_the_filter_settings(schema):
    table = schema["$defs"]["LocalizeConfig"]["properties"]["filter"]
    assert set(table["properties"]) == {f.name for f in dataclasses.fields(FilterSettings)}
    assert table["additionalProperties"] is False
    assert all(prop["description"] for prop in table["properties"].values())
    assert table["properties"]["mh_steps"]["default"] == FilterSettings().mh_steps


def test_every_bundled_scenario_satisfies_the_schema(schema):
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    for name, _ in bundled_scenarios():
        data = tomllib.loads(resolve_scenario(name).read_text())
        assert not list(validator.iter_errors(data)), name
        data["localize" if "localize" in data else "explore"]["unknown"] = 1
        assert list(validator.iter_errors(data)), name
