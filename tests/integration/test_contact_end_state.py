"""The contact end state on the bundled weaves, through the real pipeline (``run(..., until="touch")``).

Independent checks of what the per-tow de-penetration and touch nodes produced: pairwise overlap volumes
by a manifold3d intersection of the final skins, nodes inside a neighbour, inverted elements, the
volume change each tow reports, and which pairs touch against a geometric criterion computed here from
the generator's layout (not from the touch code).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

import wovenflow
from wovenflow.contact import max_penetration, overlap_volume
from wovenflow.contact.meshes import inverted_elements
from wovenflow.data import decode
from wovenflow.runtime.store import ArtifactStore

from .conftest import FAST, PLAIN, ROOT

ORTHOGONAL = ROOT / "workflows" / "orthogonal_3d.yaml"
COARSE = ["tows.fiber_element_size=0.4", "tows.perimeter_seeds=16"]
#: Two tows pushed 0.03 mm into the layer below: real overlaps for the de-penetration to remove.
PUSHED = "geometry.generator.moves={warp_0_0: [0, 0, -0.03], weft_1_2: [0, 0, -0.03]}"


def _contact_state(workflow: Path, store: Path, overrides: list[str]) -> dict:
    record = wovenflow.run(workflow, store=store, out=store / "out", scheduler="sync", overrides=overrides, until="touch")
    assert record["status"] == "ok" and record["outputs"] == []
    assert "matrix" not in record["stages"]
    artifacts = ArtifactStore(store)
    refs = {label: (stage, key) for stage, key, label in artifacts.refs()[record["workflow"]]}
    graph = decode(*artifacts.read(*refs["neighbours"]))

    def load(prefix: str) -> dict:
        return {n: decode(*artifacts.read(*refs[f"{prefix}[{n}]"])) for n in graph.names}

    return {"graph": graph, "surfaces": load("tow_surface"), "meshes": load("mesh_depenetrate"), "touches": load("touch"),
            "params": wovenflow.load_workflow(workflow, overrides).contact}


@pytest.fixture(scope="module")
def plain(session_store: Path) -> dict:
    return _contact_state(PLAIN, session_store, FAST)


@pytest.fixture(scope="module")
def pushed(tmp_path_factory: pytest.TempPathFactory) -> dict:
    return _contact_state(ORTHOGONAL, tmp_path_factory.mktemp("pushed"), [*COARSE, PUSHED])


def _check_end_state(state: dict) -> dict[str, float]:
    graph, meshes, tol = state["graph"], state["meshes"], state["params"].penetration_tolerance
    overlaps = {}
    for name, mesh in meshes.items():
        near = [meshes[n] for n in graph.neighbours_of(name)]
        assert inverted_elements(mesh.nodes, mesh) == 0, name
        if near:
            assert max_penetration(mesh, near) <= tol + 1e-12, name
        report = mesh.report["depenetration"]
        assert report["converged"], name
        change = report["volume_change_percent"]
        assert (abs(change) > 2.0) == any("volume" in w for w in report["warnings"]), (name, change, report["warnings"])
        for other in graph.neighbours_of(name):
            if name < other:
                overlaps[f"{name}|{other}"] = overlap_volume(mesh, meshes[other])
    smallest = min(float(np.abs(m.report["quality"]["volume"])) for m in meshes.values())
    assert max(overlaps.values()) <= 1e-4 * smallest, max(overlaps.items(), key=lambda kv: kv[1])
    return overlaps


def test_plain_weave_every_warp_weft_crossover_touches_and_nothing_overlaps(plain: dict) -> None:
    _check_end_state(plain)
    names = plain["graph"].names
    roles = {n: plain["meshes"][n].role for n in names}
    for name in names:
        partners = set(plain["touches"][name].partners)
        crossing = {o for o in names if {roles[o], roles[name]} == {"warp", "weft"}}
        assert partners == crossing, (name, partners, crossing)


def _z_range(mesh) -> tuple[float, float]:
    z = mesh.nodes[:, 2]
    return float(z.min()), float(z.max())


def test_pushed_orthogonal_weave_overlaps_before_and_not_after(pushed: dict) -> None:
    surfaces, graph = pushed["surfaces"], pushed["graph"]
    before = {
        (a, b): overlap_volume(surfaces[a], surfaces[b])
        for a in ("warp_0_0", "weft_1_2") for b in graph.neighbours_of(a)
    }
    assert sum(v > 1e-4 for v in before.values()) >= 4  # the pushed tows really overlap several neighbours
    after = _check_end_state(pushed)
    for (a, b), volume in before.items():
        assert after["|".join(sorted((a, b)))] <= 1e-3 * volume
    # the per-tow records of the global overlap (each pair counted once) agree with the independent check
    before_total = sum(sum(m.report["depenetration"]["overlap_before"].values()) for m in pushed["meshes"].values())
    after_total = sum(sum(t.report["touch"]["overlap_after"].values()) for t in pushed["touches"].values())
    assert before_total > 1e-3 and after_total == pytest.approx(sum(after.values()), abs=1e-12)
    assert after_total <= 1e-3 * before_total
    moved = {n: m.report["depenetration"]["nodes_moved"] for n, m in pushed["meshes"].items()}
    assert moved["warp_0_0"] > 0 and moved["weft_1_2"] > 0
    # each side moves about half of the 0.03 mm overlap (the other side moves the rest)
    for name in ("warp_0_0", "weft_1_2"):
        assert 0.005 < pushed["meshes"][name].report["depenetration"]["max_displacement"] < 0.05


def test_orthogonal_touch_pairs_are_the_warp_weft_crossovers_of_adjacent_layers(pushed: dict) -> None:
    meshes, touches, graph = pushed["meshes"], pushed["touches"], pushed["graph"]
    dc = pushed["params"].critical_distance
    roles = {n: m.role for n, m in meshes.items()}
    for a, b in itertools.combinations(graph.names, 2):
        touching = b in touches[a].partners
        if {roles[a], roles[b]} == {"warp", "binder"}:
            assert not touching and a not in touches[b].partners, (a, b)  # the paper ignores warp-binder contact
        if {roles[a], roles[b]} == {"warp", "weft"}:
            assert touching == (a in touches[b].partners), (a, b)  # both sides agree
            (lo_a, hi_a), (lo_b, hi_b) = _z_range(meshes[a]), _z_range(meshes[b])
            slab_gap = max(lo_a - hi_b, lo_b - hi_a)  # straight warps cross every weft in plan view
            assert touching == (slab_gap < dc), (a, b, slab_gap)
    for name in graph.names:
        if roles[name] == "binder":  # (a weft face spans more than a binder's width: it may not see the binder)
            assert {roles[p] for p in touches[name].partners} == {"weft"}, name
        report = touches[name].report["touch"]
        total = report["matrix_area"] + sum(p["area"] for p in report["partners"].values())
        assert np.isclose(total, report["skin_area"]), name
