"""The canonical test geometries are closed, outward and have their closed-form volumes."""

import numpy as np
import pytest
import trimesh

from wovenflow.testing import geometries as g


def _closed(tow):
    mesh = trimesh.Trimesh(tow.vertices, tow.faces, process=False)
    return mesh.is_watertight and mesh.is_winding_consistent and tow.volume > 0


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_elliptic_tube_volume_pi_a_b_l(axis):
    tow = g.elliptic_tube(0.9, 0.15, 6.0, axis=axis)
    assert _closed(tow)
    assert tow.volume == pytest.approx(np.pi * 0.9 * 0.15 * 6.0, rel=0.01)
    assert tow.volume == pytest.approx(g.section_area(0.9, 0.15) * 6.0, rel=1e-9)
    want = {"x": 0, "y": 1, "z": 2}[axis]
    assert np.argmax(np.abs(tow.major_axis)) == want
    extent = tow.bounds[1] - tow.bounds[0]
    assert extent[want] == pytest.approx(6.0)


def test_arc_tube_pappus():
    tow = g.arc_tube(0.8, 0.1, radius=12.0, angle=0.8)
    assert _closed(tow)
    assert tow.volume == pytest.approx(np.pi * 0.8 * 0.1 * 12.0 * 0.8, rel=0.01)


def test_helix_tube_volume():
    tow = g.helix_tube(0.3, 0.2, radius=2.0, pitch=3.0, turns=1.0)
    assert _closed(tow)
    length = np.hypot(2 * np.pi * 2.0, 3.0)
    assert tow.volume == pytest.approx(np.pi * 0.3 * 0.2 * length, rel=0.015)


def test_s_binder_turns_through_thickness():
    tow = g.s_binder(width=1.0, thickness=0.2, height=1.6, bend_radius=0.4)
    assert _closed(tow)
    path = g.s_binder_path(1.6, 0.4, 1.0)
    assert tow.volume == pytest.approx(g.section_area(0.5, 0.1, 24, "lenticular") * g.path_length(path), rel=0.01)
    assert tow.bounds[1, 2] - tow.bounds[0, 2] == pytest.approx(1.6 + 0.2, rel=1e-6)
    tangent = np.diff(path, axis=0)
    assert np.min(tangent[:, 2] / np.linalg.norm(tangent, axis=1)) < -0.99  # a vertical stretch


def test_box_domain():
    dom = g.box_domain((0, 0, 0), (2, 3, 0.5))
    assert dom.is_box
    assert dom.volume == pytest.approx(3.0)
