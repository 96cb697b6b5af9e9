"""Inside / outside from the nearest triangle agrees with the winding number; undecided points fall back."""

import numpy as np
import pytest

from wovenflow.contact.checks import closed_skin
from wovenflow.contact.inside import inside_from_nearest, signed_distance_and_nearest
from wovenflow.engines.winding import point_mesh_distances, winding_numbers
from wovenflow.testing.geometries import arc_tube, s_binder
from wovenflow.testing.meshes import box_tow_mesh, cylinder_tow_mesh


def _skins():
    binder = s_binder()
    crimp = arc_tube(0.9, 0.12, 3.0, 0.8)
    return [
        ("cylinder", closed_skin(cylinder_tow_mesh(0.5, 0.3, 2.0, n_along=8))),
        ("box", closed_skin(box_tow_mesh((0, 0, 0), (1, 0.5, 0.2), (4, 3, 2)))),
        ("s-binder", (binder.vertices, binder.faces)),  # concave bends
        ("crimp", (crimp.vertices, crimp.faces)),  # thin, curved
    ]


@pytest.mark.parametrize(("name", "skin"), _skins(), ids=lambda x: x if isinstance(x, str) else "")
def test_decided_points_agree_with_the_winding_number(name, skin):
    vertices, triangles = skin
    rng = np.random.default_rng(3)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    pad = 0.3 * (hi - lo)
    # points all over the box and points close to the surface (the case that matters for contact)
    near_surface = vertices[rng.integers(0, len(vertices), 3000)] + rng.normal(scale=0.02, size=(3000, 3))
    points = np.vstack([rng.uniform(lo - pad, hi + pad, (3000, 3)), near_surface])
    distance, triangle, closest = point_mesh_distances(vertices, triangles, points)
    state = inside_from_nearest(points, vertices, triangles, triangle, closest)
    reference = winding_numbers(vertices, triangles, points) > 0.5
    decided = state >= 0
    assert np.array_equal(state[decided] == 1, reference[decided]), name
    assert decided.mean() > 0.5, name  # the fast path does most of the work
    assert reference[decided].any() and (~reference[decided]).any()
    sd, tri = signed_distance_and_nearest(points, vertices, triangles)
    assert np.array_equal(tri, triangle)
    assert np.allclose(np.abs(sd), distance)
    clear = distance > 1e-9
    assert np.array_equal((sd < 0)[clear], reference[clear])


def test_points_on_the_surface_or_nearest_to_an_edge_are_undecided():
    vertices, triangles = closed_skin(box_tow_mesh((0, 0, 0), (1, 1, 1), (2, 2, 2)))
    points = np.array([
        [0.3, 0.3, 1.0],   # on the top face
        [1.5, 0.3, 1.5],   # nearest to the edge x = 1, z = 1
        [1.5, 1.5, 1.5],   # nearest to the corner
        [0.3, 0.1, 1.5],   # above the top face, over a triangle's interior (off the diagonals)
        [0.3, 0.1, 0.9],   # just inside under the top face
    ])
    _, triangle, closest = point_mesh_distances(vertices, triangles, points)
    state = inside_from_nearest(points, vertices, triangles, triangle, closest)
    assert state[:3].tolist() == [-1, -1, -1]
    assert state[3:].tolist() == [0, 1]
    assert len(inside_from_nearest(np.zeros((0, 3)), vertices, triangles, np.zeros(0, dtype=np.int64),
                                   np.zeros((0, 3)))) == 0
