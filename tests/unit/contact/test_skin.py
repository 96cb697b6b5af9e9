import numpy as np
import pytest

from wovenflow.contact.skin import inward_normals, local_thickness, mesh_skin, node_sections, unique_edges
from wovenflow.testing.meshes import box_tow_mesh, cylinder_tow_mesh


def test_node_sections_of_a_swept_mesh():
    m = cylinder_tow_mesh(0.5, 0.2, 2.0, axis=(1, 1, 0), n_along=7)
    per_section = len(m.nodes) // 8
    assert np.array_equal(node_sections(m, m.nodes), np.arange(len(m.nodes)) // per_section)


def test_inward_normals_and_thickness_of_a_box():
    m = box_tow_mesh((0, 0, 0), (4, 2, 0.5), (8, 4, 2))
    skin = mesh_skin(m, 0.5, "normal")
    top = np.flatnonzero((np.abs(skin.points[:, 2] - 0.5) < 1e-12) & (skin.points[:, 0] > 0) & (skin.points[:, 0] < 4)
                         & (skin.points[:, 1] > 0) & (skin.points[:, 1] < 2))
    assert np.allclose(skin.direction[top], [0, 0, -1])
    thickness = local_thickness(skin.points, skin.triangles, skin.direction[top], start=skin.points[top])
    assert np.allclose(thickness, 0.5, rtol=0.02)
    assert np.allclose(skin.limits(top), 0.25, rtol=0.02)


def test_thickness_of_a_flat_ellipse_never_exceeds_its_minor_axis():
    m = cylinder_tow_mesh(1.0, 0.1, 4.0, n_around=32, n_along=8)
    skin = mesh_skin(m, 1.0, "normal")
    middle = np.flatnonzero(np.abs(skin.points[:, 0]) < 1.0)
    t = local_thickness(skin.points, skin.triangles, skin.direction[middle], start=skin.points[middle])
    assert t.max() < 0.2 * 1.01
    p = skin.points[middle]
    crown = (np.abs(p[:, 1]) < 1e-9) & (np.abs(np.abs(p[:, 2]) - 0.1) < 1e-9)  # chord through the centre
    tip = np.abs(np.abs(p[:, 1]) - 1.0) < 1e-9  # chord along the width, ball at the centre
    assert crown.any() and tip.any()
    assert np.allclose(t[crown], 0.2, rtol=0.02) and np.allclose(t[tip], 0.2, rtol=0.02)


def test_unique_edges_and_normals_of_a_tetrahedron():
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    tris = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]])
    assert len(unique_edges(tris)) == 6
    n = inward_normals(pts, tris)
    assert n[0] @ (pts[1:].mean(axis=0) - pts[0]) > 0
    assert np.linalg.norm(n, axis=1) == pytest.approx(np.ones(4))
