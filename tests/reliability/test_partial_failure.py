"""Partial failure with the real pipeline: one tow (a C-shaped section, whose centroid lies outside it)
cannot be meshed. It fails its own chain with a clear error, the other tows' artifacts are committed,
``--keep-going`` finishes everything that does not depend on it, and after fixing the tow the next run
computes only what is missing."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh

from wovenflow.cli.main import main as cli_main
from wovenflow.geometry.tube import tube_mesh
from wovenflow.runtime.store import ArtifactStore
from wovenflow.testing.geometries import elliptic_tube

WORKFLOW = """name: partial
geometry:
  source: surfaces
  tows: "tows/*.stl"
  domain: {box: [[-1.4, -2.0, -0.5], [1.4, 2.0, 0.5]]}
tows: {fiber_element_size: 0.4, perimeter_seeds: 16}
matrix: {edge_length: 0.8, epsilon: 0.005}
"""
CHAIN = ("surface_depenetrate", "tow_profiles", "tow_mesh", "mesh_depenetrate", "touch")


def _tube(path: Path, y: float) -> None:
    tube = elliptic_tube(0.3, 0.1, 3.0, n_around=16, centre=(0.0, y, 0.0))
    trimesh.Trimesh(tube.vertices, tube.faces, process=False).export(str(path))


def _crescent(path: Path, y: float) -> None:
    angles = np.linspace(np.radians(40), np.radians(320), 24)
    ring = np.concatenate([0.35 * np.stack([np.cos(angles), np.sin(angles)], 1),
                           0.22 * np.stack([np.cos(angles[::-1]), np.sin(angles[::-1])], 1)])
    stack = np.stack([np.column_stack([np.full(len(ring), x), y + ring[:, 0], 0.9 * ring[:, 1]])
                      for x in np.linspace(-1.2, 1.2, 9)])
    trimesh.Trimesh(*tube_mesh(stack), process=False).export(str(path))


def _run(folder: Path, store: Path, capsys, *extra: str) -> tuple[int, dict, str]:
    code = cli_main(["--quiet", "run", str(folder / "wf.yaml"), "--store", str(store), "--out", str(folder / "out"),
                     "--scheduler", "sync", "--json", *extra])
    captured = capsys.readouterr()
    lines = captured.out.strip().splitlines()
    return code, (json.loads(lines[-1]) if lines else {}), captured.err.strip()


def _computed(record: dict) -> dict[str, int]:
    return {stage: c["computed"] for stage, c in record["stages"].items() if c["computed"]}


def test_one_unmeshable_tow_fails_alone_and_the_fix_recomputes_only_what_is_missing(tmp_path: Path, capsys) -> None:
    (tmp_path / "tows").mkdir()
    (tmp_path / "wf.yaml").write_text(WORKFLOW)
    _tube(tmp_path / "tows" / "tow0.stl", -1.0)
    _tube(tmp_path / "tows" / "tow1.stl", 0.0)
    _crescent(tmp_path / "tows" / "tow2.stl", 1.3)
    store_dir = tmp_path / "store"

    code, _record, err = _run(tmp_path, tmp_path / "other-store", capsys)
    assert code == 1
    assert err == ("wovenflow: error: node tow_mesh[tow2] failed: tow tow2, at profile 0: "
                   "a local axis misses the profile (centroid outside it?)")

    code, record, err = _run(tmp_path, store_dir, capsys, "--keep-going")
    assert code == 1 and record["status"] == "partial" and record["outputs"] == []
    assert [(f["node"], f["tow"]) for f in record["failures"]] == [("tow_mesh[tow2]", "tow2")]
    assert "centroid outside" in record["failures"][0]["error"]
    store = ArtifactStore(store_dir)
    committed = {(stage, store.read(stage, key)[1].get("name")) for stage, key in store.entries()}
    for tow in ("tow0", "tow1"):
        assert {(stage, tow) for stage in CHAIN} <= committed, f"{tow}'s chain is committed"
    assert ("tow_mesh", "tow2") not in committed
    stages = {stage for stage, _ in committed}
    assert not stages & {"matrix", "assembly", "export"}, "a partial model is never assembled"
    assert all(store.verify(s, k) == [] for s, k in store.entries())

    _tube(tmp_path / "tows" / "tow2.stl", 1.3)  # fixed
    code, record, err = _run(tmp_path, store_dir, capsys)
    assert code == 0, err
    assert record["status"] == "ok" and record["failures"] == [] and record["outputs"]
    computed = _computed(record)
    assert computed.pop("neighbours", 0) <= 1  # rekeyed from the new tow surface
    assert computed == {"tow_surface": 1, **dict.fromkeys(CHAIN, 1), "matrix": 1, "assembly": 1, "export": 1}
    assert record["stages"]["touch"]["cached"] == 2 and record["stages"]["tow_mesh"]["cached"] == 2
