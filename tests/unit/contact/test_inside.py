"""Inside / outside from the nearest triangle (and its ring) agrees with the winding number; undecided points fall back."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wovenflow.contact.checks import closed_skin
from wovenflow.contact.crop import crop_triangles
from wovenflow.contact.inside import inside_from_nearest, inside_from_ring, signed_distance_and_nearest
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


def _queries(vertices: np.ndarray, seed: int) -> np.ndarray:
    """(6000, 3): points all over the grown box and points close to the surface (what matters for contact)."""
    rng = np.random.default_rng(seed)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    pad = 0.3 * (hi - lo)
    near_surface = vertices[rng.integers(0, len(vertices), 3000)] + rng.normal(scale=0.02, size=(3000, 3))
    return np.vstack([rng.uniform(lo - pad, hi + pad, (3000, 3)), near_surface])


@pytest.mark.parametrize(("name", "skin"), _skins(), ids=lambda x: x if isinstance(x, str) else "")
def test_decided_points_agree_with_the_winding_number(name, skin):
    vertices, triangles = skin
    points = _queries(vertices, 3)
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


@pytest.mark.parametrize(("name", "skin"), _skins(), ids=lambda x: x if isinstance(x, str) else "")
def test_the_ring_decides_points_nearest_to_an_edge_or_a_vertex_as_the_winding_number(name, skin):
    vertices, triangles = skin
    points = _queries(vertices, 5)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    _, triangle, closest = point_mesh_distances(vertices, triangles, points)
    undecided = inside_from_nearest(points, vertices, triangles, triangle, closest) < 0
    points, triangle, closest = points[undecided], triangle[undecided], closest[undecided]
    state = inside_from_ring(points, vertices, triangles, triangle, closest, 1e-9 * float((hi - lo).max()))
    reference = winding_numbers(vertices, triangles, points) > 0.5
    decided = state >= 0
    assert np.array_equal(state[decided] == 1, reference[decided]), name
    # nearly all of what the face normal leaves is decided by the pseudo-normals, inside and outside
    assert decided.mean() > 0.95, (name, decided.mean())
    assert (~reference[decided]).any(), name
    if name in ("s-binder", "crimp"):  # concave: inside points nearest to an edge too
        assert reference[decided].any(), name


def test_the_ring_decides_edges_corners_and_knife_edges_and_leaves_the_skin_itself():
    vertices, triangles = closed_skin(box_tow_mesh((0, 0, 0), (1, 1, 1), (2, 2, 2)))
    points = np.array([
        [0.5, 0.5, 1.0],   # on the top face, at a vertex: undecided
        [1.5, 0.3, 1.5],   # nearest to the edge x = 1, z = 1: outside
        [1.5, 1.5, 1.5],   # nearest to the corner: outside
        [0.5, 0.5, 0.9],   # under the top face's middle vertex: inside
        [0.9, 0.5, 0.9],   # nearest to the edge between two triangles of the top face: inside
    ])
    _, triangle, closest = point_mesh_distances(vertices, triangles, points)
    assert inside_from_ring(points, vertices, triangles, triangle, closest, 1e-9).tolist() == [-1, 0, 0, 1, 1]
    # a knife edge, where the two triangles' normals are nearly opposite: their sum still points out
    knife = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1.0, 1e-3], [0.5, 1.0, -1e-3]])
    folded = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    assert np.all(winding_numbers(knife, folded, np.array([[0.5, 0.3, 0.0]])) > 0.5)  # outward
    query = np.array([[0.5, 1.5, 0.0], [0.5, 0.9, 0.0]])
    _, t, c = point_mesh_distances(knife, folded, query)
    assert inside_from_ring(query, knife, folded, t, c, 1e-9).tolist() == [0, 1]
    assert len(inside_from_ring(np.zeros((0, 3)), vertices, triangles, np.zeros(0, dtype=np.int64),
                                np.zeros((0, 3)), 1e-9)) == 0


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), margin=st.floats(0.05, 0.6))
def test_the_ring_decides_on_a_crop_as_on_the_whole_skin(seed, margin):
    """A crop holding every triangle that touches the nearest point gives the whole skin's answer."""
    binder = s_binder()
    vertices, triangles = binder.vertices, binder.faces
    rng = np.random.default_rng(seed)
    centre = vertices[rng.integers(len(vertices))]
    lo, hi = centre - margin, centre + margin
    points = centre + rng.uniform(-0.5, 0.5, (200, 3)) * margin
    distance, _, _ = point_mesh_distances(vertices, triangles, points)
    room = np.minimum(points - lo, hi - points).min(axis=1)
    keep = distance < room - 2e-9  # the ball to the nearest point and 1e-9 past it is in the crop's box
    cropped = crop_triangles(vertices, triangles, lo, hi)
    crop_points, crop = vertices[cropped.point_ids], cropped.triangles
    _, crop_triangle, crop_closest = point_mesh_distances(crop_points, crop, points[keep])
    on_crop = inside_from_ring(points[keep], crop_points, crop, crop_triangle, crop_closest, 1e-9)
    reference = winding_numbers(vertices, triangles, points[keep]) > 0.5
    decided = on_crop >= 0
    assert np.array_equal(on_crop[decided] == 1, reference[decided])
