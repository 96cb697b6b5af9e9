"""The committed JSON Schema of section files accepts what the reader accepts and rejects the rest."""

import json
from pathlib import Path

import jsonschema
import pytest

ROOT = Path(__file__).resolve().parents[3]
SCHEMA = json.loads((ROOT / "data_schemas" / "tow_sections.schema.json").read_text())


def test_schema_is_valid_and_accepts_the_committed_examples():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    files = sorted((ROOT / "workflows" / "data" / "sections" / "tows").glob("*.json"))
    assert files
    for path in files:
        jsonschema.validate(json.loads(path.read_text()), SCHEMA)


@pytest.mark.parametrize("doc", [
    {"sections": [[[0, 0, 0], [1, 0, 0], [0, 1, 0]]]},
    {"sections": [[[0, 0, 0], [1, 0, 0]], [[0, 0, 1], [1, 0, 1], [0, 1, 1]]]},
    {"sections": [[[0, 0], [1, 0], [0, 1]], [[0, 0], [1, 0], [0, 1]]]},
    {"units": 1, "sections": [[[0, 0, 0], [1, 0, 0], [0, 1, 0]]] * 2},
    {"section": []},
])
def test_schema_rejects_what_the_reader_rejects(doc, tmp_path):
    from wovenflow.errors import InputError
    from wovenflow.geometry.sections import read_sections_file

    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, SCHEMA)
    path = tmp_path / "t.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError):
        read_sections_file(path, "mm", tow="t")
