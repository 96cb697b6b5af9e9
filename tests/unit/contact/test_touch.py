import numpy as np
import pytest

from wovenflow.contact import detect_touch
from wovenflow.contact.touch import skin_face_areas
from wovenflow.testing.meshes import box_tow_mesh

DC = 0.02


def _face_centres(mesh):
    tri, rows = mesh.skin_triangles()
    sums = np.zeros((len(mesh.skin_element), 3))
    np.add.at(sums, rows, mesh.nodes[tri].mean(axis=1))
    return sums / np.bincount(rows)[:, None]


def _crossing(gap, role_b="weft"):
    a = box_tow_mesh((0, 0, 0), (4, 2, 0.5), (8, 4, 2), axis=0, name="a", role="warp")
    b = box_tow_mesh((1.0, -1, 0.5 + gap), (2.5, 3, 1.0 + gap), (3, 8, 2), axis=1, name="b", role=role_b)
    return a, b


def test_half_critical_distance_touches_with_the_expected_patch(params):
    a, b = _crossing(0.5 * DC)
    ta = detect_touch(a, [b], params)
    assert ta.partners == ("b",)
    assert len(ta.skin_partner) == len(a.skin_element)
    centres = _face_centres(a)
    expected = (np.abs(centres[:, 2] - 0.5) < 1e-12) & (centres[:, 0] > 1.0) & (centres[:, 0] < 2.5)
    assert np.array_equal(ta.skin_partner == 0, expected)
    assert expected.sum() == 12
    rep = ta.report["touch"]
    assert rep["partners"]["b"]["area"] == pytest.approx(1.5 * 2.0)
    assert rep["partners"]["b"]["faces"] == 12
    assert rep["matrix_area"] + rep["partners"]["b"]["area"] == pytest.approx(skin_face_areas(a).sum())
    assert rep["skin_area"] == pytest.approx(2 * (4 * 2 + 4 * 0.5 + 2 * 0.5))
    # the weft sees the mirror patch: its bottom faces above the warp
    tb = detect_touch(b, [a], params)
    cb = _face_centres(b)
    expected_b = (np.abs(cb[:, 2] - (0.5 + 0.5 * DC)) < 1e-12) & (cb[:, 1] > 0) & (cb[:, 1] < 2)
    assert np.array_equal(tb.skin_partner == 0, expected_b)
    assert tb.report["touch"]["partners"]["a"]["area"] == pytest.approx(3.0)


def test_twice_critical_distance_does_not_touch(params):
    a, b = _crossing(2 * DC)
    ta = detect_touch(a, [b], params)
    assert ta.partners == ()
    assert np.all(ta.skin_partner == -1)
    assert ta.report["touch"]["matrix_area"] == pytest.approx(skin_face_areas(a).sum())


def test_role_pairs_filter(params):
    a, b = _crossing(0.5 * DC, role_b="binder")
    assert detect_touch(a, [b], params).partners == ()  # warp-binder ignored by default
    params["touching_roles"] = [["warp", "binder"]]
    assert detect_touch(a, [b], params).partners == ("b",)


def test_face_near_two_partners_goes_to_the_nearer_and_order_does_not_matter(params):
    t = 0.005
    a = box_tow_mesh((0, 0, 0), (2, 1, t), (4, 2, 1), axis=0, name="a", role="weft")
    b = box_tow_mesh((0.5, -1, t + 0.004), (1.5, 2, 0.5), (2, 6, 1), axis=1, name="b", role="warp")
    c = box_tow_mesh((0.5, -1, -0.5), (1.5, 2, -0.008), (2, 6, 1), axis=1, name="c", role="binder")
    one = detect_touch(a, [b, c], params)
    two = detect_touch(a, [c, b], params)
    assert one.partners == ("b", "c")
    assert np.array_equal(one.skin_partner, two.skin_partner) and one.report == two.report
    centres = _face_centres(a)
    inside = (centres[:, 0] > 0.5) & (centres[:, 0] < 1.5)
    top = inside & (np.abs(centres[:, 2] - t) < 1e-12)
    bottom = inside & (np.abs(centres[:, 2]) < 1e-12)
    assert top.sum() == 4 and bottom.sum() == 4
    assert np.all(one.skin_partner[top] == 0)
    assert np.all(one.skin_partner[bottom] == 1)
    # every face is in exactly one class by construction: check the classes partition the skin area
    areas = skin_face_areas(a)
    rep = one.report["touch"]
    total = rep["matrix_area"] + sum(p["area"] for p in rep["partners"].values())
    assert total == pytest.approx(areas.sum())
    assert set(np.unique(one.skin_partner)) <= {-1, 0, 1}
