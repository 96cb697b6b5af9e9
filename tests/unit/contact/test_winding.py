import numpy as np
import pytest

from wovenflow.contact.checks import closed_skin
from wovenflow.engines.winding import point_mesh_distances, winding_numbers
from wovenflow.errors import EngineError
from wovenflow.testing.meshes import box_tow_mesh, cylinder_tow_mesh


def test_winding_inside_outside_and_batches():
    v, f = closed_skin(cylinder_tow_mesh(0.5, 0.5, 2.0, n_along=4))
    rng = np.random.default_rng(1)
    q = rng.uniform(-1.2, 1.2, (500, 3))
    r = np.hypot(q[:, 1], q[:, 2])
    inside = (r < 0.45) & (np.abs(q[:, 0]) < 0.95)
    outside = (r > 0.55) | (np.abs(q[:, 0]) > 1.05)
    w = winding_numbers(v, f, q)
    assert w.dtype == np.float64 and w.shape == (500,)
    assert np.all(np.abs(w[inside] - 1.0) < 1e-2)
    assert np.all(np.abs(w[outside]) < 1e-2)
    assert np.allclose(winding_numbers(v, f, q, batch=7), w, atol=1e-12)


def test_winding_tolerates_a_small_hole():
    v, f = closed_skin(cylinder_tow_mesh(0.5, 0.5, 2.0, n_along=8))
    holed = np.delete(f, [0, 1], axis=0)
    w = winding_numbers(v, holed, np.array([[0.0, 0.0, 0.0], [0.0, 2.0, 0.0]]))
    assert w[0] > 0.9 and abs(w[1]) < 0.05


def test_distances_to_a_box():
    v, f = closed_skin(box_tow_mesh((0, 0, 0), (1, 1, 1), (2, 2, 2)))
    d, tri, c = point_mesh_distances(v, f, np.array([[0.5, 0.5, 1.25], [0.5, 0.5, 0.4], [2.0, 2.0, 2.0]]))
    assert np.allclose(d, [0.25, 0.4, np.sqrt(3.0)])
    assert np.allclose(c[2], [1, 1, 1])
    assert tri.dtype == np.int64


def test_bad_shapes_raise_engine_error():
    with pytest.raises(EngineError):
        winding_numbers(np.zeros((3, 2)), np.zeros((1, 3), dtype=int), np.zeros((1, 3)))
