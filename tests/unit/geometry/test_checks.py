"""Checks: overlap volumes and depths against closed forms, watertightness, volume fraction."""

import numpy as np
import pytest

from wovenflow.geometry.checks import tow_table, watertight
from wovenflow.geometry.neighbours import neighbour_graph
from wovenflow.testing.geometries import box_domain, elliptic_tube


def test_crossing_cylinders_overlap_by_the_steinmetz_volume():
    r = 0.5
    a = elliptic_tube(r, r, 4.0, n_around=96, axis="x", name="a")
    b = elliptic_tube(r, r, 4.0, n_around=96, axis="y", name="b")
    c = elliptic_tube(r, r, 4.0, n_around=32, axis="x", name="c", centre=(0.0, 0.0, 3.0))
    domain = box_domain((-2, -2, -2), (2, 2, 4))
    tows = [a, b, c]
    table = tow_table(tows, domain, neighbour_graph(tows, 0.05))
    rows = {row["name"]: row for row in table}
    assert [o["partner"] for o in rows["a"]["overlaps"]] == ["b"]
    overlap = rows["a"]["overlaps"][0]
    assert overlap["volume"] == pytest.approx(16 * r**3 / 3, rel=0.01)
    assert overlap["depth"] == pytest.approx(2 * r, rel=0.01)
    assert rows["c"]["overlaps"] == []
    summary = rows["domain"]
    total = a.volume + b.volume + c.volume - overlap["volume"]
    assert summary["tow_volume_fraction"] == pytest.approx(total / domain.volume)
    assert summary["overlapping_pairs"] == 1
    assert all(rows[n]["watertight"] for n in "abc")
    assert rows["a"]["triangles"] == len(a.faces)
    assert np.allclose(rows["b"]["major_axis"], [0, 1, 0])


def test_touching_tows_have_no_overlap():
    a = elliptic_tube(0.5, 0.1, 4.0, name="a")
    b = elliptic_tube(0.5, 0.1, 4.0, name="b", centre=(0.0, 0.0, 0.2))  # touch along a line
    table = tow_table([a, b], box_domain((-2, -1, -1), (2, 1, 1)), neighbour_graph([a, b], 0.01))
    assert table[0]["neighbours"] == 1
    assert table[0]["overlaps"] == []


def test_watertight_detects_a_hole():
    a = elliptic_tube(0.5, 0.1, 4.0)
    assert watertight(a)
    from wovenflow.data.surfaces import TowSurface

    holed = TowSurface("h", "tow", a.vertices, a.faces[1:], a.major_axis)
    assert not watertight(holed)
