import pytest

from wovenflow.contact import max_penetration, overlap_volume
from wovenflow.testing.meshes import box_tow_mesh
from wovenflow.testing.meshes import skin_surface as surface_of


def test_overlap_volume_of_boxes_is_the_closed_form():
    a = box_tow_mesh((0, 0, 0), (1, 1, 1), (2, 2, 2), name="a")
    b = box_tow_mesh((0.8, -1, 0.25), (2, 2, 2), (3, 3, 3), name="b")
    assert overlap_volume(a, b) == pytest.approx(0.2 * 1.0 * 0.75, rel=1e-9)
    assert overlap_volume(surface_of(a), b) == pytest.approx(0.15, rel=1e-9)
    c = box_tow_mesh((1.0, 0, 0), (2, 1, 1), (2, 2, 2), name="c")  # only touches a
    assert overlap_volume(a, c) == 0.0


def test_max_penetration_is_the_depth_of_the_deepest_node():
    a = box_tow_mesh((0, 0, 0), (1, 1, 1), (4, 4, 4), name="a")
    b = box_tow_mesh((0.8, -1, -1), (2, 2, 2), (2, 2, 2), name="b")
    assert max_penetration(a, [b]) == pytest.approx(0.2)
    far = box_tow_mesh((5, 5, 5), (6, 6, 6), (1, 1, 1), name="far")
    assert max_penetration(a, [far]) == 0.0
    assert max_penetration(a, []) == 0.0


def test_overlap_table_lists_meeting_pairs():
    from wovenflow.contact.checks import overlap_table

    a = box_tow_mesh((0, 0, 0), (1, 1, 1), (2, 2, 2), name="a")
    b = box_tow_mesh((0.8, -1, 0.25), (2, 2, 2), (3, 3, 3), name="b")
    far = box_tow_mesh((5, 5, 5), (6, 6, 6), (1, 1, 1), name="far")
    table = overlap_table([b, far, a])
    assert list(table) == ["a|b"]
    assert table["a|b"] == pytest.approx(0.15, rel=1e-9)
