"""Gathering the report inputs by node label, and finding a finished run's artifacts again."""

import json

import pytest

from wovenflow.report import gather_inputs, locate_artifacts, report_switches


def test_gather_reads_every_tow_and_keeps_arrays_of_the_pictured_ones_only(case):
    tows, touches, matrix, _domain, model = case
    artifacts = {"assembly": model, "matrix": matrix}
    for mesh, touch in zip(tows, touches, strict=True):
        artifacts[f"mesh_depenetrate[{mesh.name}]"] = mesh
        artifacts[f"touch[{mesh.name}]"] = touch
    loaded = []

    def load(label):
        loaded.append(label)
        return artifacts[label]

    inputs, skins = gather_inputs(artifacts, load, lambda label: {}, [{"node": "x", "tow": "t"}])
    assert inputs.model is model and set(skins) == set(model.tow_names)
    assert sorted(loaded) == sorted(artifacts)  # each artifact read once
    assert inputs.touch_tow is not None and inputs.touch_tow[0].name in model.tow_names
    assert inputs.profile_tow is None  # no tow_profiles node given
    assert inputs.failures == [{"node": "x", "tow": "t"}]
    for name, (points, faces) in skins.items():
        assert faces.shape[1] == 4 and faces.max() < len(points) and name in model.tow_names
    with pytest.raises(KeyError):
        gather_inputs({"matrix": matrix}, load, lambda label: {})


def test_switches_come_from_the_export_node():
    assert report_switches({}, lambda label: {}) == {"report": True, "pictures": True}
    off = report_switches({"export": ("export", "k")}, lambda label: {"export": {"pictures": False, "vtu": True}})
    assert off == {"report": True, "pictures": False}


def test_locate_prefers_the_previous_report_then_the_run_log_then_the_refs():
    events = [
        {"node": "assembly", "stage": "assembly", "key": "a1", "event": "planned"},
        {"node": "assembly", "stage": "assembly", "key": "a2", "event": "computed"},
        {"node": "touch[t]", "stage": "touch", "key": "", "event": "skipped"},
    ]
    refs = {"assembly": ("assembly", "r")}
    previous = json.dumps({"source": {"artifacts": {"assembly": ["assembly", "p"]}}})

    def broken():
        raise OSError("no log")

    assert locate_artifacts(previous, lambda: events, lambda: refs) == {"assembly": ("assembly", "p")}
    assert locate_artifacts("{not json", lambda: events, lambda: refs) == {"assembly": ("assembly", "a2")}
    assert locate_artifacts(None, broken, lambda: refs) == refs
    assert locate_artifacts(None, lambda: [], dict) == {}
