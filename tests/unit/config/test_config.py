from pathlib import Path

import pytest
from pydantic import ValidationError

from wovenflow.config.loading import apply_overrides, load_workflow_file, parse_override
from wovenflow.config.models import Workflow
from wovenflow.config.schema import render_schemas, stale_schemas
from wovenflow.errors import InputError

ROOT = Path(__file__).resolve().parents[3]
MINIMAL = "name: t\ngeometry:\n  source: generator\n  generator: {kind: plain_weave}\n"


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "wf.yaml"
    path.write_text(text)
    return path


def test_committed_schemas_are_current() -> None:
    assert stale_schemas(ROOT / "data_schemas") == [], "run `make schemas`"


def test_schema_describes_the_models() -> None:
    schema = render_schemas()["workflow.schema.json"]
    assert "fiber_element_size" in schema and "critical_distance" in schema


def test_minimal_workflow_gets_the_paper_defaults(tmp_path: Path) -> None:
    wf, base, _ = load_workflow_file(_write(tmp_path, MINIMAL))
    assert base == tmp_path.resolve()
    assert wf.tows.fiber_element_size == 0.2 and wf.tows.perimeter_seeds == 40
    assert wf.materials.tow.E1 == 108590.0 and wf.materials.matrix.E == 2890.0
    with pytest.raises(ValidationError):  # frozen
        wf.tows.perimeter_seeds = 10  # type: ignore[misc]


@pytest.mark.parametrize(
    ("text", "field", "bad"),
    [
        (MINIMAL + "tows: {fiber_element_size: -0.2}\n", "tows.fiber_element_size", "-0.2"),
        (MINIMAL + "tows: {perimeter_seeds: 42}\n", "tows.perimeter_seeds", "42"),
        (MINIMAL + "tows: {through_thickness: 3}\n", "tows.through_thickness", "3"),
        (MINIMAL + "matrix: {edge_lenght: 0.2}\n", "matrix.edge_lenght", "0.2"),
        (MINIMAL + "contact: {critical_distance: abc}\n", "contact.critical_distance", "abc"),
    ],
)
def test_errors_name_file_field_and_value(tmp_path: Path, text: str, field: str, bad: str) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_workflow_file(path)
    message = str(info.value)
    assert str(path) in message and field in message and bad in message


def test_missing_and_broken_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not found"):
        load_workflow_file(tmp_path / "nope.yaml")
    with pytest.raises(InputError, match="YAML"):
        load_workflow_file(_write(tmp_path, "name: [unclosed\n"))
    with pytest.raises(InputError, match="mapping"):
        load_workflow_file(_write(tmp_path, "- a\n- b\n"))
    with pytest.raises(InputError, match=r"geometry\.tows"):
        load_workflow_file(_write(tmp_path, "name: t\ngeometry: {source: surfaces, domain: d.stl}\n"))


def test_overrides_are_parsed_as_yaml(tmp_path: Path) -> None:
    wf, _, _raw = load_workflow_file(_write(tmp_path, MINIMAL), ["tows.fiber_element_size=0.3", "geometry.generator.tessellate=[2, 1]"])
    assert wf.tows.fiber_element_size == 0.3 and wf.geometry.generator.tessellate == [2, 1]
    assert parse_override("a.b=true") == ("a.b", True)
    with pytest.raises(InputError):
        parse_override("novalue")
    with pytest.raises(InputError, match="not a section"):
        apply_overrides({"name": "x"}, ["name.sub=1"])


def test_every_workflow_in_workflows_validates() -> None:
    files = sorted((ROOT / "workflows").glob("*.yaml"))
    assert files, "workflows/ must hold the bundled workflows"
    for path in files:
        wf, _, _ = load_workflow_file(path)
        assert isinstance(wf, Workflow)
