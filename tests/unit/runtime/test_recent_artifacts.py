"""A worker process keeps the artifacts it read or committed lately in one run, and hands out copies."""

from __future__ import annotations

import numpy as np

from wovenflow.runtime import execute
from wovenflow.runtime.execute import _RecentArtifacts
from wovenflow.runtime.store import ArtifactStore


def test_a_hit_hands_out_copies_that_a_stage_may_change() -> None:
    recent = _RecentArtifacts()
    nodes = np.arange(12.0).reshape(4, 3)
    recent.put("run", ("store", "tow_mesh", "k"), {"nodes": nodes}, {"name": "warp", "tags": [1, 2]})
    nodes[0, 0] = -1.0  # the committer's array, changed after the put
    arrays, attrs = recent.get("run", ("store", "tow_mesh", "k"))
    arrays["nodes"][1, 1] = -2.0  # a stage that moves its input nodes in place
    attrs["tags"].append(3)
    again, again_attrs = recent.get("run", ("store", "tow_mesh", "k"))
    np.testing.assert_array_equal(again["nodes"], np.arange(12.0).reshape(4, 3))
    assert again_attrs == {"name": "warp", "tags": [1, 2]}


def test_a_new_run_starts_empty_and_the_byte_limit_drops_the_least_recent() -> None:
    recent = _RecentArtifacts(limit=4000)
    block = {"a": np.zeros(100)}  # 800 bytes
    for name in "abcde":
        recent.put("run1", ("s", "stage", name), block, {})
    assert recent.get("run1", ("s", "stage", "a")) is not None  # a is now the most recent
    recent.put("run1", ("s", "stage", "f"), block, {})  # 6 x 800 > 4000: b goes
    assert recent.get("run1", ("s", "stage", "b")) is None
    assert all(recent.get("run1", ("s", "stage", n)) is not None for n in "acdef")
    recent.put("run1", ("s", "stage", "big"), {"a": np.zeros(200)}, {})  # over a quarter of the limit
    assert recent.get("run1", ("s", "stage", "big")) is None
    assert recent.get("run2", ("s", "stage", "a")) is None  # another run: nothing carried over
    assert recent.get("run1", ("s", "stage", "c")) is None


def test_inputs_are_read_from_the_store_once_per_run(tmp_path, monkeypatch) -> None:
    store = ArtifactStore(tmp_path / "store")
    store.commit("tow_mesh", "k" * 64, {"nodes": np.ones((5, 3))}, {"name": "warp"}, {})
    reads = []
    real_read = ArtifactStore.read

    def counted(self, stage, key, verify=True):
        reads.append((stage, key))
        return real_read(self, stage, key, verify)

    monkeypatch.setattr(ArtifactStore, "read", counted)
    monkeypatch.setattr(execute, "_RECENT", _RecentArtifacts())
    for _ in range(3):
        arrays, attrs = execute._read_input(store, "run1", "tow_mesh", "k" * 64)
        np.testing.assert_array_equal(arrays["nodes"], np.ones((5, 3)))
        assert attrs == {"name": "warp"}
    assert len(reads) == 1
    execute._read_input(store, "run2", "tow_mesh", "k" * 64)
    assert len(reads) == 2
