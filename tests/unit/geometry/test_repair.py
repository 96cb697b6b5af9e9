"""Repair: merge, clean, orient and fill, each checked on a damaged copy of a known closed tube."""

import numpy as np
import pytest
import trimesh

from wovenflow.geometry.finish import close_surface
from wovenflow.geometry.repair import boundary_loops, clean_surface, merge_vertices, orient_consistently
from wovenflow.testing.geometries import elliptic_tube


@pytest.fixture
def tube():
    return elliptic_tube(0.6, 0.15, 3.0, n_around=24)


def _closed(v, f):
    m = trimesh.Trimesh(v, f, process=False)
    return m.is_watertight and m.is_winding_consistent


def test_merge_vertices_of_a_triangle_soup(tube):
    soup_v = tube.vertices[tube.faces].reshape(-1, 3)
    soup_f = np.arange(len(soup_v)).reshape(-1, 3)
    v, f, merged = merge_vertices(soup_v + 1e-10, soup_f, 1e-7)
    assert len(v) == len(tube.vertices)
    assert merged == len(soup_v) - len(tube.vertices)
    assert _closed(v, f)


def test_clean_removes_degenerate_and_duplicate_triangles(tube):
    faces = np.concatenate([tube.faces, tube.faces[:3], [[0, 0, 1]]])
    report = {}
    _, f = clean_surface(tube.vertices, faces, report)
    assert len(f) == len(tube.faces)
    assert report == {"degenerate_triangles_removed": 1, "duplicate_triangles_removed": 3}


def test_orient_consistently_unflips_scattered_triangles(tube):
    rng = np.random.default_rng(0)
    faces = tube.faces.copy()
    bad = rng.choice(len(faces), 7, replace=False)
    faces[bad] = faces[bad][:, ::-1]
    report = {}
    fixed = orient_consistently(faces, report)
    assert report["triangles_flipped"] == 7
    assert _closed(tube.vertices, fixed)


def test_fill_a_small_hole_keeps_the_volume(tube):
    faces = np.delete(tube.faces, [100], axis=0)
    assert len(boundary_loops(faces)) == 1
    report = {}
    v, f = close_surface(tube.vertices, faces, None, True, report)
    assert report["holes_filled"] == 1
    assert _closed(v, f)
    assert trimesh.Trimesh(v, f, process=False).volume == pytest.approx(tube.volume, rel=1e-3)


def test_inverted_surface_is_turned_outward(tube):
    report = {}
    v, f = close_surface(tube.vertices, tube.faces[:, ::-1], None, True, report)
    assert report["components_inverted"] == 1
    assert trimesh.Trimesh(v, f, process=False).volume == pytest.approx(tube.volume)


def test_non_manifold_edge_is_rejected(tube):
    extra = np.array([[tube.faces[0, 0], tube.faces[0, 1], len(tube.vertices)]])
    vertices = np.vstack([tube.vertices, [[9.0, 9.0, 9.0]]])
    with pytest.raises(ValueError, match="non-manifold"):
        close_surface(vertices, np.vstack([tube.faces, extra]), None, True, {})
