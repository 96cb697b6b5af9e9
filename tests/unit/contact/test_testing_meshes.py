import numpy as np
import pytest
import trimesh

from wovenflow.data.elements import hex_corner_jacobians
from wovenflow.testing.meshes import box_tow_mesh, cylinder_tow_mesh, section_frame


def _skin_mesh(m):
    tri, _ = m.skin_triangles()
    return trimesh.Trimesh(m.nodes, tri, process=False)


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0.6, 0.8), (1, 1, 1)])
def test_cylinder_is_valid_and_has_the_elliptic_volume(axis):
    n_around, n_radial, n_along = 32, 3, 8
    m = cylinder_tow_mesh(0.8, 0.3, 2.0, axis=axis, center=(1, 2, 3), n_around=n_around, n_radial=n_radial, n_along=n_along)
    k = n_around // 4
    assert len(m.hexahedra) == n_along * (k * k + n_radial * n_around)
    assert len(m.skin_element) == n_along * n_around + 2 * (k * k + n_radial * n_around)
    assert hex_corner_jacobians(m.nodes, m.hexahedra).min() > 0.0
    skin = _skin_mesh(m)
    assert skin.is_watertight and skin.is_winding_consistent
    # the section is an inscribed polygon: below pi a b, above the 32-gon bound with vertex angles as used
    exact = np.pi * 0.8 * 0.3 * 2.0
    assert 0.97 * exact < skin.volume < exact
    # material axes: orthonormal rows, axis 1 along the tow
    r = m.orientations
    assert np.allclose(np.einsum("mij,mkj->mik", r, r), np.eye(3), atol=1e-12)
    assert np.allclose(r[:, 0], np.asarray(axis) / np.linalg.norm(axis))
    assert np.allclose(np.linalg.det(r), 1.0)


def test_box_volume_exact_and_skin_outward():
    m = box_tow_mesh((0, 0, 0), (1.0, 2.0, 0.5), (3, 4, 2), axis=1)
    assert len(m.hexahedra) == 24
    assert len(m.skin_element) == 2 * (3 * 4 + 4 * 2 + 3 * 2)
    assert hex_corner_jacobians(m.nodes, m.hexahedra).min() == pytest.approx(1.0)
    skin = _skin_mesh(m)
    assert skin.is_watertight
    assert skin.volume == pytest.approx(1.0)
    assert np.allclose(m.orientations[:, 0], [0, 1, 0])


def test_section_frame_right_handed():
    f = section_frame((0, 1, 0))
    assert np.allclose(f, [[0, 1, 0], [-1, 0, 0], [0, 0, 1]])
    assert np.linalg.det(section_frame((0.3, -0.2, 0.9))) == pytest.approx(1.0)
