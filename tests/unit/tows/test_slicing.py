"""Plane sections of closed surfaces: loops, areas, orientation, degenerate planes, loop choice."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from wovenflow.data.surfaces import DomainSurface
from wovenflow.tows.centerline import pick_loop
from wovenflow.tows.slicing import Slicer, points_in_polygon, polygon_area_centroid


def cube() -> Slicer:
    box = DomainSurface.from_box(np.zeros(3), np.ones(3))
    return Slicer(box.vertices, box.faces)


def signed_area_about(points: np.ndarray, normal: np.ndarray) -> float:
    c = points.mean(axis=0)
    return 0.5 * float(np.cross(points - c, np.roll(points, -1, axis=0) - c).sum(axis=0) @ normal)


@pytest.mark.parametrize("normal", [[0, 0, 1], [0, 0, -1], [0.2, -0.1, 1.0]])
def test_cube_section_area_centroid_and_orientation(normal):
    n = np.asarray(normal, dtype=float)
    n /= np.linalg.norm(n)
    origin = np.array([0.5, 0.5, 0.4])
    loops = cube().section(origin, n)
    assert len(loops) == 1
    loop = loops[0]
    assert loop.area == pytest.approx(1.0 / abs(n[2]), rel=1e-12)
    assert np.allclose((loop.points - origin) @ n, 0.0, atol=1e-12)
    assert np.allclose(loop.centroid, origin, atol=1e-12)
    assert signed_area_about(loop.points, n) == pytest.approx(loop.area)  # counter-clockwise about +n


def test_plane_through_vertices_and_on_a_face():
    s = cube()
    # plane through four vertices (the top face): vertices on the plane count as above, the loop is the rim
    top = s.section(np.array([0.3, 0.3, 1.0]), np.array([0, 0, 1.0]))
    assert len(top) == 1
    assert top[0].area == pytest.approx(1.0)
    # diagonal plane through two opposite edges
    diag = s.section(np.array([0.5, 0.5, 0.5]), np.array([1.0, -1.0, 0.0]))
    assert diag[0].area == pytest.approx(np.sqrt(2.0))
    assert s.section(np.array([0, 0, 2.0]), np.array([0, 0, 1.0])) == []


def test_two_tubes_give_two_loops_and_the_predicted_one_is_picked():
    a = trimesh.creation.cylinder(radius=0.3, height=2.0, sections=48)
    b = a.copy()
    b.apply_translation([1.5, 0, 0])
    c = trimesh.util.concatenate([a, b])
    s = Slicer(c.vertices, c.faces)
    origin, normal = np.zeros(3), np.array([0, 0, 1.0])
    loops = s.section(origin, normal)
    assert len(loops) == 2
    exact = 48 / 2 * 0.09 * np.sin(2 * np.pi / 48)
    assert sorted(lp.area for lp in loops) == pytest.approx([exact, exact])
    right = pick_loop(loops, origin, normal, np.array([1.45, 0.1, 0.0]))
    assert right.centroid[0] == pytest.approx(1.5)
    # a prediction outside both falls back to the nearest centroid
    near = pick_loop(loops, origin, normal, np.array([-2.0, 0.0, 0.0]))
    assert near.centroid[0] == pytest.approx(0.0, abs=1e-12)
    # the tube axis of a cylinder cut obliquely is still the cylinder axis
    tilted = s.section(origin, np.array([0.3, 0.0, 1.0]))
    for lp in tilted:
        assert abs(lp.tube_axis[2]) == pytest.approx(1.0, abs=1e-9)
        assert lp.axis_ratio < 1e-9


def test_open_chains_are_dropped():
    box = trimesh.creation.box()
    keep = np.ones(len(box.faces), dtype=bool)
    keep[np.flatnonzero(box.face_normals[:, 0] > 0.5)] = False  # remove the +x side: the section is open
    s = Slicer(box.vertices, box.faces[keep])
    assert s.section(np.zeros(3), np.array([0, 0, 1.0])) == []


def test_polygon_helpers():
    square = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], dtype=float)
    area, centroid = polygon_area_centroid(square)
    assert area == pytest.approx(2.0)
    assert np.allclose(centroid, [1.0, 0.5])
    assert polygon_area_centroid(square[::-1])[0] == pytest.approx(-2.0)
    inside = points_in_polygon(np.array([[1.0, 0.5], [3.0, 0.5], [1.0, -0.1]]), square)
    assert inside.tolist() == [True, False, False]


def test_section_is_vectorised_enough():
    # a 20k-triangle sphere: one section well under 20 ms (no per-triangle Python loop)
    import time

    sphere = trimesh.creation.icosphere(subdivisions=5)
    s = Slicer(sphere.vertices, sphere.faces)
    start = time.perf_counter()
    for _ in range(5):
        loops = s.section(np.array([0, 0, 0.3]), np.array([0.1, 0.2, 1.0]))
    per_call = (time.perf_counter() - start) / 5
    assert len(loops) == 1
    assert per_call < 0.02


def test_an_open_chain_does_not_spoil_a_closed_loop_cut_by_the_same_plane():
    closed = trimesh.creation.box()
    holed = trimesh.creation.box()
    holed.apply_translation([3.0, 0.0, 0.0])
    keep = holed.face_normals[:, 0] < 0.5  # the +x side removed: its section is an open chain
    vertices = np.vstack([closed.vertices, holed.vertices])
    faces = np.vstack([closed.faces, holed.faces[keep] + len(closed.vertices)])
    loops = Slicer(vertices, faces).section(np.zeros(3), np.array([0, 0, 1.0]))
    assert len(loops) == 1
    assert loops[0].area == pytest.approx(1.0)
    assert np.allclose(loops[0].centroid, [0.0, 0.0, 0.0])


@pytest.mark.parametrize("seed", range(4))
def test_plane_basis_is_right_handed_and_orthonormal(seed):
    from wovenflow.tows.slicing import plane_basis

    rng = np.random.default_rng(seed)
    normals = [rng.normal(size=3), np.array([0.0, 0.0, -2.0]), np.array([1e-9, 1.0, 0.0]), np.array([1.0, 1.0, 1.0])]
    for n in normals:
        e1, e2 = plane_basis(n)
        frame = np.stack([e1, e2, n / np.linalg.norm(n)])
        assert np.allclose(frame @ frame.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(frame) == pytest.approx(1.0)
