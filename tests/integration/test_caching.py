"""Caching decides what reruns: exact node counts from run records."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema

import wovenflow
from wovenflow.data import decode
from wovenflow.runtime.store import ArtifactStore

from .conftest import FAST, PLAIN, ROOT


def _computed(record: dict) -> dict[str, int]:
    return {stage: c["computed"] for stage, c in record["stages"].items() if c["computed"]}


def test_baseline_runs_every_stage_and_writes_outputs(baseline: dict) -> None:
    assert baseline["status"] == "ok"
    schema = json.loads((ROOT / "data_schemas" / "run.schema.json").read_text())
    jsonschema.validate(baseline, schema)
    names = {Path(p).name for p in baseline["outputs"]}
    assert {"model.inp", "model_ccx.inp", "model.vtu"} <= names
    for stage in ("tow_surface", "tow_mesh", "matrix", "assembly", "export"):
        assert baseline["stages"][stage]["computed"] >= 1


def test_second_run_computes_nothing(baseline: dict, session_store: Path, tmp_path: Path) -> None:
    again = wovenflow.run(PLAIN, store=session_store, out=tmp_path, scheduler="sync", overrides=FAST)
    assert again["status"] == "ok"
    assert _computed(again) == {}
    total = sum(c["computed"] for c in baseline["stages"].values())
    assert sum(c["cached"] for c in again["stages"].values()) == total
    assert sorted(Path(p).name for p in again["outputs"]) == sorted(Path(p).name for p in baseline["outputs"])
    deck = tmp_path / "model.inp"
    original = deck.read_bytes()
    assert original == (Path(baseline["out_dir"]) / "model.inp").read_bytes()
    deck.write_bytes(original[:-10])  # an edited output file is noticed and rewritten from the store
    wovenflow.run(PLAIN, store=session_store, out=tmp_path, scheduler="sync", overrides=FAST)
    assert deck.read_bytes() == original


def test_manifests_validate_against_schema(baseline: dict, session_store: Path) -> None:
    store = ArtifactStore(session_store)
    schema = json.loads((ROOT / "data_schemas" / "manifest.schema.json").read_text())
    entries = list(store.entries())
    assert entries
    for stage, key in entries[:20]:
        jsonschema.validate(store.manifest(stage, key), schema)


def test_matrix_edge_length_reruns_only_matrix_assembly_export(baseline: dict, session_store: Path, tmp_path: Path) -> None:
    record = wovenflow.run(PLAIN, store=session_store, out=tmp_path, scheduler="sync", overrides=[*FAST, "matrix.edge_length=0.45"])
    assert _computed(record) == {"matrix": 1, "assembly": 1, "export": 1}


def test_perimeter_seeds_reruns_tow_meshes_but_not_geometry(baseline: dict, session_store: Path, tmp_path: Path) -> None:
    record = wovenflow.run(PLAIN, store=session_store, out=tmp_path, scheduler="sync", overrides=[*FAST, "tows.perimeter_seeds=20"])
    n = baseline["stages"]["tow_surface"]["computed"]
    computed = _computed(record)
    assert "tow_surface" not in computed and "tow_profiles" not in computed and "domain" not in computed
    assert computed["tow_mesh"] == n and computed["mesh_depenetrate"] == n and computed["touch"] == n
    assert computed["matrix"] == computed["assembly"] == computed["export"] == 1


def test_moving_one_tow_reruns_its_chain_and_its_neighbours_only(baseline: dict, session_store: Path, tmp_path: Path) -> None:
    store = ArtifactStore(session_store)
    wovenflow.run(PLAIN, store=session_store, out=tmp_path / "again", scheduler="sync", overrides=FAST)  # refs = baseline
    by_label = {e[2]: (e[0], e[1]) for e in store.refs()["plain_weave"]}
    neighbours = decode(*store.read(*by_label["neighbours"]))
    moved = neighbours.names[0]
    record = wovenflow.run(
        PLAIN, store=session_store, out=tmp_path, scheduler="sync",
        overrides=[*FAST, f"geometry.generator.moves={{{moved}: [0.0, 0.0, 0.01]}}"],
    )
    graph = decode(*store.read(*{e[2]: (e[0], e[1]) for e in store.refs()["plain_weave"]}["neighbours"]))
    near = {moved, *graph.neighbours_of(moved)}
    ran: dict[str, set[str]] = {}
    for event in store.run_log(record["run_id"]):
        if event["event"] == "computed":
            ran.setdefault(event["stage"], set()).add(event["tow"] or event["node"])
    computed = _computed(record)
    assert ran["tow_surface"] == {moved}
    # every per-tow contact node that ran belongs to the moved tow or a neighbour of it (early cutoff stops
    # the wave where an upstream recomputed to the same content), and the moved tow's own chain ran whole
    assert ran["surface_depenetrate"] == near  # each neighbour de-penetrates against the moved tow
    for stage in ("tow_profiles", "tow_mesh", "mesh_depenetrate"):
        assert moved in ran[stage] and ran[stage] <= near, (stage, ran[stage], near)
    # a touch node reruns exactly when its tow's final mesh or a neighbour's changed content (early cutoff)
    after = {e[2]: (e[0], e[1]) for e in store.refs()["plain_weave"]}
    changed = {
        name for name in graph.names
        if store.content_digest(*after[f"mesh_depenetrate[{name}]"]) != store.content_digest(*by_label[f"mesh_depenetrate[{name}]"])
    }
    assert moved in changed and changed <= near
    assert ran["touch"] == {n for n in graph.names if n in changed or changed & set(graph.neighbours_of(n))}
    assert len(near) < len(graph.names)  # the test means something: some tows were left alone
    assert computed["neighbours"] == computed["matrix"] == computed["assembly"] == computed["export"] == 1


def test_a_corrupt_input_is_quarantined_and_the_run_heals_itself(baseline: dict, session_store: Path, tmp_path: Path) -> None:
    """A node reading a damaged artifact fails; the run retries once and recomputes what was quarantined."""
    store = ArtifactStore(session_store)
    wovenflow.run(PLAIN, store=session_store, out=tmp_path / "again", scheduler="sync", overrides=FAST)  # refs = baseline
    by_label = {e[2]: (e[0], e[1]) for e in store.refs()["plain_weave"]}
    stage, key = by_label["mesh_depenetrate[" + decode(*store.read(*by_label["neighbours"])).names[0] + "]"]
    chunks = [p for p in Path(store.entry_path(stage, key)).rglob("*") if p.is_file() and p.name != "zarr.json"]
    target = max(chunks, key=lambda p: p.stat().st_size)
    data = bytearray(target.read_bytes())
    data[len(data) // 2] ^= 0xFF
    target.write_bytes(bytes(data))
    # a matrix no other test builds, so it reads every final tow mesh, the damaged one too
    record = wovenflow.run(PLAIN, store=session_store, out=tmp_path, scheduler="sync", overrides=[*FAST, "matrix.edge_length=0.47"])
    assert record["status"] == "ok"
    assert len(record["healed"]) == 1 and "quarantine" in record["healed"][0]
    assert record["stages"]["mesh_depenetrate"]["computed"] == 1  # only the damaged artifact was rebuilt
    assert store.has(stage, key) and store.verify(stage, key) == []  # same content, so the same key again
