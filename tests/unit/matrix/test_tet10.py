"""Quadratic tets and shape measures on hand-made tets."""

import numpy as np
import pytest

from wovenflow.data.elements import TET10_EDGES, tet_volumes
from wovenflow.matrix.faces import boundary_faces, box_sides, face_geometry
from wovenflow.matrix.quality import dihedral_angles, quality_report, radius_ratios
from wovenflow.matrix.tet10 import quadratic_tets, tet10_volumes

REGULAR = np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])


def _two_tets():
    points = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1]])
    tets = np.array([[0, 1, 2, 3], [0, 2, 1, 4]])
    assert np.all(tet_volumes(points, tets) > 0)
    return points, tets


def test_quadratic_tets_share_midside_nodes():
    points, tets = _two_tets()
    nodes, tets10 = quadratic_tets(points, tets)
    assert nodes.shape == (5 + 9, 3)  # 9 unique edges (3 shared on the common face)
    assert len(np.unique(tets10[:, 4:])) == 9
    for k, (a, b) in enumerate(TET10_EDGES):
        np.testing.assert_allclose(nodes[tets10[:, 4 + k]], 0.5 * (nodes[tets10[:, a]] + nodes[tets10[:, b]]))
    np.testing.assert_array_equal(tets10[:, :4], tets)


def test_boundary_faces_and_outward_normals():
    points, tets = _two_tets()
    element, face = boundary_faces(tets)
    assert len(element) == 6  # 8 faces, one shared
    centroids, normals, areas = face_geometry(points, tets, element, face)
    tet_centroid = points[tets].mean(axis=1)[element]
    assert np.all(np.einsum("ij,ij->i", centroids - tet_centroid, normals) > 0)
    assert areas.sum() == pytest.approx(4 * 0.5 + 2 * np.sqrt(3) / 2)


def test_box_sides_from_normals():
    normals = np.array([[-1.0, 0.1, 0], [0.9, 0, 0.2], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0.1, 0, 1]])
    np.testing.assert_array_equal(box_sides(normals), np.arange(6))


def test_regular_tet_quality():
    tets = np.array([[0, 1, 2, 3]])
    if tet_volumes(REGULAR, tets)[0] < 0:
        tets = tets[:, [0, 2, 1, 3]]
    np.testing.assert_allclose(dihedral_angles(REGULAR, tets), np.degrees(np.arccos(1 / 3)))
    assert radius_ratios(REGULAR, tets)[0] == pytest.approx(1.0)


def test_flat_tet_has_zero_radius_ratio_and_report():
    points = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, 1e-9]])
    tets = np.array([[0, 1, 2, 3]])
    assert radius_ratios(points, tets)[0] < 1e-6
    report = quality_report(points, tets)
    assert report["tets"] == 1
    assert report["min_dihedral_deg"] < 1e-3
    assert sum(report["radius_ratio_histogram"]["counts"]) == 1


def test_tet10_volume_straight_and_curved():
    points = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    nodes, tets10 = quadratic_tets(points, np.array([[0, 1, 2, 3]]))
    volume, detj = tet10_volumes(nodes, tets10)
    assert volume[0] == pytest.approx(1 / 6)
    assert detj[0] == pytest.approx(1.0)
    # midside node 4 (edge 0-1, on the faces z=0 and y=0) pushed out of face z=0 by d: the bulge adds
    # d * integral of N4 over that face = d / 6 (det J is affine in one node's position)
    for d in (0.05, 0.1):
        bent = nodes.copy()
        bent[tets10[0, 4], 2] -= d
        volume, detj = tet10_volumes(bent, tets10)
        assert volume[0] == pytest.approx((1 + d) / 6)
        assert detj[0] > 0
