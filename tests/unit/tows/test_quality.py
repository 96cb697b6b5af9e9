"""Quality record, invariants in strict mode, element frames, and errors for unmeshable input."""

from __future__ import annotations

import numpy as np
import pytest

from wovenflow.data.profiles import TowProfiles
from wovenflow.data.towmesh import TowMesh
from wovenflow.errors import GeometryError, MeshQualityError
from wovenflow.testing.geometries import elliptic_tube
from wovenflow.tows.profiles import tow_profiles
from wovenflow.tows.quality import check_invariants, interpolate_frames, tow_mesh_quality, wedge_corner_jacobians
from wovenflow.tows.sweep import sweep_tow

from .conftest import PARAMS

WEDGE = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1]], dtype=float)


def test_wedge_corner_jacobians_reference_and_inverted():
    jac = wedge_corner_jacobians(WEDGE, np.arange(6)[None])
    assert jac.shape == (1, 6)
    assert np.allclose(jac[0], [1, np.sqrt(0.5), np.sqrt(0.5), 1, np.sqrt(0.5), np.sqrt(0.5)])
    flipped = wedge_corner_jacobians(WEDGE, np.array([[3, 4, 5, 0, 1, 2]]))
    assert (flipped < 0).all()


def straight_mesh() -> tuple[TowMesh, object]:
    tow = elliptic_tube(0.5, 0.1, 1.0, n_around=64, n_along=5)
    return sweep_tow(tow, tow_profiles(tow, PARAMS), PARAMS), tow


def test_strict_mode_catches_an_inverted_element_and_bad_frames():
    mesh, _ = straight_mesh()
    check_invariants(mesh)  # the real mesh is fine
    hexa = mesh.hexahedra.copy()
    hexa[3] = hexa[3][[4, 5, 6, 7, 0, 1, 2, 3]]
    bad = TowMesh(mesh.name, mesh.role, mesh.nodes, hexa, mesh.wedges, mesh.orientations, mesh.skin_element,
                  mesh.skin_face, mesh.profile_centroids, mesh.profile_axes, mesh.profile_seeds)
    with pytest.raises(MeshQualityError, match="hexahedron 3"):
        check_invariants(bad)
    o = mesh.orientations.copy()
    o[0, 1] *= 1.01
    skew = TowMesh(mesh.name, mesh.role, mesh.nodes, mesh.hexahedra, mesh.wedges, o, mesh.skin_element,
                   mesh.skin_face, mesh.profile_centroids, mesh.profile_axes, mesh.profile_seeds)
    with pytest.raises(MeshQualityError, match="orthonormal"):
        check_invariants(skew)


def test_quality_record_measures_a_known_skin_offset():
    mesh, tow = straight_mesh()
    q0 = tow_mesh_quality(mesh, tow)
    # grow the mesh by 1 % about the tow axis: the skin moves out by ~1 % of the semi-axes
    scaled = mesh.nodes * np.array([1.0, 1.01, 1.01])
    q1 = tow_mesh_quality(mesh.with_nodes(scaled), tow)
    assert 0.9 * 0.005 <= q1["skin_distance_max"] <= 0.005 + q0["skin_distance_max"]
    assert q1["volume_error"] == pytest.approx((1 + q0["volume_error"]) * 1.0201 - 1, rel=1e-6)
    assert q0["tow_width"] == pytest.approx(1.0, rel=0.01)
    assert q0["axis1_tangent_angle_max_deg"] < 1e-6
    assert q0["aspect_ratio_max"] >= 1.0


def test_frames_interpolate_between_profiles():
    c = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    rot = np.array([[np.cos(0.2), np.sin(0.2), 0], [-np.sin(0.2), np.cos(0.2), 0], [0, 0, 1]])
    axes = np.stack([np.eye(3), rot])
    out = interpolate_frames(c, axes, np.array([0, 0, 0]), np.array([[0.0, 0, 0], [1.0, 0, 0], [0.5, 0.3, 0]]))
    assert np.allclose(out[0], np.eye(3))
    assert np.allclose(out[1], rot, atol=1e-2)  # the plane of profile 1 is tilted: the weight is near 1
    mid = out[2, 0]
    assert np.degrees(np.arccos(mid @ [1, 0, 0])) == pytest.approx(np.degrees(0.1), abs=0.6)
    assert np.allclose(np.einsum("mij,mkj->mik", out, out), np.eye(3))


def test_crossing_profile_planes_raise_a_geometry_error_naming_the_profile():
    tow = elliptic_tube(0.5, 0.1, 1.0, n_around=64, n_along=5)
    pr = tow_profiles(tow, PARAMS)
    k = 2
    angle = np.radians(85.0)  # tilt profile 2 about axis 3 (in the width plane): it cuts its neighbours
    rot = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    loops = [pr.loop(i) for i in range(len(pr.centroids))]
    loops[k] = (loops[k] - pr.centroids[k]) @ rot.T + pr.centroids[k]
    axes = pr.axes.copy()
    axes[k] = axes[k] @ rot.T
    flat = np.concatenate(loops)
    bad = TowProfiles(pr.name, pr.role, pr.centroids, axes, flat, pr.loop_offsets, pr.report)
    with pytest.raises(GeometryError) as err:
        sweep_tow(tow, bad, PARAMS)
    assert err.value.tow == tow.name
    assert err.value.where in (f"profile {k - 1}", f"profile {k}")
