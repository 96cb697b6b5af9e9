"""No matrix region may go missing: the pockets that fTetWild's own filter threw away, and the check that finds them.

fTetWild's filter keeps a tet by the winding number of its *tracked* surface; where tow skins lie on each
other (closed touch gaps) that surface is not closed, and matrix next to a stack of touching tows was lost
(the paper cell: 1 mm pockets above the weft/warp stacks, face z+ 94.6 % covered). The embed route now keeps
fTetWild's whole background mesh and the tets whose centroid is inside the domain
(:func:`wovenflow.matrix.routes.inside_domain`); :func:`wovenflow.matrix.build.off_domain_faces` reports any
matrix face with nothing across it that lies off the domain.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from wovenflow.config.models import MatrixConfig
from wovenflow.data.elements import TET4_FACES, tet_volumes
from wovenflow.data.surfaces import DomainSurface
from wovenflow.matrix.build import _Owners, matrix_mesh_of_skins, matrix_warnings, off_domain_faces
from wovenflow.matrix.faces import box_sides_by_position, face_geometry, face_owners_by_neighbour
from wovenflow.matrix.routes import inside_domain

PARAMS = {
    **MatrixConfig().model_dump(mode="json"),
    "close_gaps": False,
    "edge_length": 0.15,
    "epsilon": 1e-3,
    "engine": "wildmesh",
    "tet_tows": False,
    "max_threads": 1,
}


def _box_skin(lo, hi):
    """A closed outward box surface, each side in 16 triangles (the coincident faces of two boxes match)."""
    box = trimesh.creation.box(bounds=[lo, hi]).subdivide()
    return np.asarray(box.vertices, dtype=np.float64), np.asarray(box.faces, dtype=np.int64)


@pytest.mark.heavy
def test_matrix_above_a_stack_of_touching_tows_is_kept(tmp_path):
    """Three tows stacked face on face under a 0.1 thin matrix layer: the matrix fills box minus tows.

    Measured with fTetWild's own filter (the old route): matrix 3.2-3.4 % short, the lost tets next to
    the stack; now the balance closes to fTetWild's envelope and the top face is wholly matrix.
    """
    domain = DomainSurface.from_box(np.zeros(3), np.array([1.0, 1.0, 0.5]))
    z = [0.1, 0.2, 0.3, 0.4]  # tow k spans z[k]..z[k+1]; 0.1 of matrix above, none between
    skins = [_box_skin([0.15, 0.15, z[k]], [0.85, 0.85, z[k + 1]]) for k in range(3)]
    mesh = matrix_mesh_of_skins(["a", "b", "c"], skins, domain, PARAMS, tmp_path)
    expected = domain.volume - 3 * 0.7 * 0.7 * 0.1
    volume = float(tet_volumes(mesh.nodes, mesh.tets).sum())
    assert volume == pytest.approx(expected, rel=5e-3)
    assert abs(mesh.report["volume_balance"]) < 5e-3
    element, face = mesh.boundary("z+")
    corners = mesh.nodes[np.take_along_axis(mesh.tets[element, :4], TET4_FACES[face], axis=1)]
    top = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1).sum()
    assert top == pytest.approx(1.0, rel=1e-6)  # no tow reaches z+: the matrix covers it whole
    assert np.allclose(corners[..., 2], 0.5)
    assert mesh.report["off_domain_faces"] == 0
    assert mesh.report["warnings"] == []


def _cube_tets(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The unit cube in ``n**3`` cells of 6 positive tets each (Kuhn split): ``points (p, 3)``, ``tets (6 n^3, 4)``."""
    g = np.arange(n + 1)
    points = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3) / n

    def node(i, j, k):
        return (i * (n + 1) + j) * (n + 1) + k

    paths = [(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)]
    tets = []
    for i in range(n):
        for j in range(n):
            for k in range(n):
                for path in paths:
                    at = [i, j, k]
                    row = [node(*at)]
                    for axis in path:
                        at[axis] += 1
                        row.append(node(*at))
                    tets.append(row)
    tets = np.array(tets, dtype=np.int64)
    p = points[tets]
    negative = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0]) < 0
    tets[negative] = tets[negative][:, [0, 2, 1, 3]]
    return points, tets


def _owners(points: np.ndarray, tets: np.ndarray, domain: DomainSurface) -> _Owners:
    labels = np.full(len(tets), -1, dtype=np.int64)  # all matrix: every boundary face is filed as a domain face
    element, face, owner = face_owners_by_neighbour(tets, labels)
    centroids, normals, areas = face_geometry(points, tets, element, face)
    side = box_sides_by_position(centroids, normals, domain.box)
    return _Owners(element, face, owner, np.ones(len(owner)), 0, side, areas)


@pytest.mark.parametrize("pocket", [0, 1, 2])
def test_off_domain_faces_measure_a_missing_pocket(pocket):
    """A pocket of ``pocket**3`` cells cut out of a meshed cube: its walls are the off-domain faces, and warned of."""
    n = 4
    domain = DomainSurface.from_box(np.zeros(3), np.ones(3))
    points, tets = _cube_tets(n)
    c = points[tets].mean(axis=1)
    lo, hi = 1 / n, (1 + pocket) / n  # an interior pocket, away from the cube's sides
    gone = np.all((c > lo) & (c < hi), axis=1)
    kept = tets[~gone]
    assert inside_domain(points, kept, domain).all()
    found = off_domain_faces(points, kept, _owners(points, kept, domain), domain, limit=0.01)
    assert found["off_domain_faces"] == 12 * pocket**2  # 2 triangles per cell face, 6 sides
    assert found["off_domain_area"] == pytest.approx(6 * (pocket / n) ** 2)
    report = {**found, "domain_area": 6.0, "volume_balance": -float(gone.sum()) / (6 * n**3)}
    warnings = matrix_warnings(report, "block 3: ")
    assert len(warnings) == (1 if pocket else 0)
    assert all(w.startswith("block 3: matrix missing inside the domain") for w in warnings)


def test_inside_domain_keeps_the_tets_of_the_domain_only():
    """fTetWild's background mesh reaches past the domain: only the tets with their centroid inside are kept."""
    points, tets = _cube_tets(4)
    half = DomainSurface.from_box(np.zeros(3), np.array([1.0, 1.0, 0.5]))
    inside = inside_domain(points, tets, half)
    assert inside.sum() == len(tets) // 2
    assert np.all(points[tets[inside]].mean(axis=1)[:, 2] < 0.5)
    mesh = trimesh.creation.box(bounds=[[0, 0, 0], [1, 1, 0.5]])  # the same domain as a general surface
    general = DomainSurface(np.asarray(mesh.vertices), np.asarray(mesh.faces), source="box as a surface")
    assert np.array_equal(inside_domain(points, tets, general), inside)


def test_matrix_warnings_reach_the_run_summary():
    """A matrix report's warnings are listed among the report's warnings (kind ``matrix``)."""
    from wovenflow.report.summary import report_warnings

    message = "block 12: matrix missing inside the domain: 858 matrix faces ..."
    report = {
        "tows": [], "contact": {}, "volume_fractions": {"tow_volume": 1.0}, "assembly": {"warnings": []},
        "matrix": {"mean_ratio": {"below_threshold": 0}, "warnings": [message]},
    }
    assert report_warnings(report, [], 0.01) == [{"kind": "matrix", "tow": None, "message": message}]
