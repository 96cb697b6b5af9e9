"""Section layouts: counts, disc topology, seeds on the boundary, valid cells, exact tiling."""

from __future__ import annotations

import numpy as np
import pytest

from wovenflow.tows.section import cell_corner_areas, section_nodes, section_topology
from wovenflow.tows.seeding import area_preserving_offset, seed_profile


def ellipse_seeds(a: float, b: float, seeds: int = 40, n: int = 400) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n
    loop = np.stack([np.zeros(n), a * np.cos(t), b * np.sin(t)], axis=1)
    axes = np.eye(3)  # axis 1 = x, axis 2 = y, axis 3 = z
    pts = seed_profile(loop, np.zeros(3), axes, seeds, "t", "profile 0")
    return pts[:, 1:]


def cell_area(nodes: np.ndarray, cells: np.ndarray) -> float:
    p = nodes[cells]
    x, y = p[..., 0], p[..., 1]
    return float((0.5 * (x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1)).sum())


LAYOUTS = [(40, 2, "quad"), (40, 4, "quad"), (40, 6, "quad"), (24, 2, "quad"), (40, 2, "block"),
           (40, 4, "block"), (40, 2, "mixed"), (40, 4, "mixed")]


@pytest.mark.parametrize(("seeds", "t", "mode"), LAYOUTS)
def test_topology_is_a_disc_bounded_by_the_seeds(seeds, t, mode):
    topo = section_topology(seeds, t, mode)
    cells = [topo.quads, topo.tris]
    edges = np.sort(np.concatenate([np.stack([c, np.roll(c, -1, axis=1)], -1).reshape(-1, 2) for c in cells if len(c)]), axis=1)
    uniq, counts = np.unique(edges, axis=0, return_counts=True)
    assert counts.max() == 2
    boundary = uniq[counts == 1]
    # the boundary is exactly the seed polygon
    assert len(boundary) == seeds
    expected = {tuple(sorted((k, (k + 1) % seeds))) for k in range(seeds)}
    assert {tuple(e) for e in boundary.tolist()} == expected
    used = np.unique(np.concatenate([c.ravel() for c in cells if len(c)]))
    assert len(used) == topo.node_count
    faces = len(topo.quads) + len(topo.tris)
    assert topo.node_count - len(uniq) + faces == 1  # Euler characteristic of a disc
    flagged = int(topo.quad_boundary.sum() + topo.tri_boundary.sum())
    assert flagged == seeds


@pytest.mark.parametrize(("seeds", "t", "mode"), LAYOUTS)
@pytest.mark.parametrize("aspect", [1.0, 3.0, 15.0])
def test_cells_are_valid_and_tile_the_seed_polygon(seeds, t, mode, aspect):
    uv = ellipse_seeds(1.0, 1.0 / aspect, seeds)
    topo = section_topology(seeds, t, mode)
    nodes, _ = section_nodes(uv[None], topo)
    for cells in (topo.quads, topo.tris):
        if len(cells):
            assert cell_corner_areas(nodes, cells).min() > 0
    total = cell_area(nodes[0], topo.quads) + (cell_area(nodes[0], topo.tris) if len(topo.tris) else 0.0)
    x, y = uv[:, 0], uv[:, 1]
    polygon = 0.5 * float((x * np.roll(y, -1) - np.roll(x, -1) * y).sum())
    assert total == pytest.approx(polygon, rel=1e-12)
    assert np.array_equal(nodes[0, :seeds], uv)


def test_quad_layout_beats_the_single_block_on_a_lens():
    # lens-like profile: the single block puts logical corners on a nearly straight boundary
    n = 400
    t = 2 * np.pi * np.arange(n) / n
    r = (0.25 + 0.01) / 0.2
    u = 0.5 * np.cos(t)
    v = np.sign(np.sin(t)) * (np.sqrt(r * r - u * u) - (r - 0.1))
    loop = np.stack([np.zeros(n), u, v], axis=1)
    uv = seed_profile(loop, np.zeros(3), np.eye(3), 40, "t", "p")[:, 1:]
    worst = {}
    for mode in ("quad", "block"):
        topo = section_topology(40, 2, mode)
        nodes, _ = section_nodes(uv[None], topo)
        worst[mode] = cell_corner_areas(nodes, topo.quads).min()
    assert worst["block"] > 0
    assert worst["quad"] > 5 * worst["block"]


def test_area_preserving_offset_hits_the_target():
    uv = ellipse_seeds(1.25, 0.1)
    x, y = uv[:, 0], uv[:, 1]
    before = 0.5 * float((x * np.roll(y, -1) - np.roll(x, -1) * y).sum())
    target = np.pi * 1.25 * 0.1
    assert before < 0.995 * target  # chords lose area
    moved, delta = area_preserving_offset(uv[None], np.array([target]))
    x, y = moved[0, :, 0], moved[0, :, 1]
    after = 0.5 * float((x * np.roll(y, -1) - np.roll(x, -1) * y).sum())
    assert after == pytest.approx(target, rel=1e-12)
    assert 0 < delta[0] < 0.01 * 2.5


@pytest.mark.parametrize(("seeds", "t"), [(42, 2), (40, 3), (8, 4), (40, 0)])
def test_impossible_layouts_raise(seeds, t):
    with pytest.raises(ValueError, match=r"perimeter_seeds|through_thickness"):
        section_topology(seeds, t)
