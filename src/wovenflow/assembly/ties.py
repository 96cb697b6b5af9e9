"""Tie constraints: one per patch, explicit slave node sets, element-face master surfaces.

Two variants are built:

* cohesive deck (Abaqus/CompDam): slave = the outer cohesive nodes of a patch; master = the matrix cavity
  faces (tow/matrix) or the partner tow's continuum skin (tow/tow). Every tow has
  its own layer, so a touching pair gives two ties. The patches are those of the skins after
  :func:`wovenflow.assembly.rims.rim_skins` (rim faces that face the partner, not the cavity, join the touch patch).
* cohesive-free deck (CalculiX): the tow skin is tied directly to the cavity or to the partner's skin,
  one tie per touching pair, the side with the finer node spacing as slave (half the edge for the
  quadratic matrix faces, whose midside nodes must follow the tow face too); a node already slave in an
  earlier tie is dropped from later ones so that no node is slave twice.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from wovenflow.assembly.skins import TowSkin
from wovenflow.data import MatrixMesh
from wovenflow.data.elements import TET4_FACES, TET10_EDGES

__all__ = ["Tie", "block_ties", "ccx_ties", "cohesive_master", "mean_edge", "points_over_triangles"]

#: (tow, partner, slave nodes, master elements, master faces, slave_is_tow)
Tie = tuple[int, int, np.ndarray, np.ndarray, np.ndarray, int]

#: Midside nodes (columns 4-9) on each C3D10 face, in the order of TET4_FACES.
TET10_FACE_MIDS = np.array(
    [[4 + e for e, pair in enumerate(TET10_EDGES.tolist()) if set(pair) <= set(face)] for face in TET4_FACES.tolist()],
    dtype=np.int64,
)


def mean_edge(points: np.ndarray, polygons: Sequence[np.ndarray]) -> float:
    """Mean edge length of polygons given as (m, k) node-id arrays over ``points`` (n, 3)."""
    total, count = 0.0, 0
    for poly in polygons:
        if not len(poly):
            continue
        p = points[poly]
        lengths = np.linalg.norm(np.roll(p, -1, axis=1) - p, axis=2)
        total += float(lengths.sum())
        count += lengths.size
    return total / count if count else 0.0


def _cavity_polys(matrix: MatrixMesh, node_offset: int, tow: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Cavity of ``tow``: ``(elements, faces, corner triangles (k, 3), all 6 face nodes (k, 6))`` in global ids."""
    elements, faces = matrix.cavity(tow)
    tets = matrix.tets[elements] + node_offset
    corners = np.take_along_axis(tets, TET4_FACES[faces], axis=1)
    mids = np.take_along_axis(tets, TET10_FACE_MIDS[faces], axis=1)
    return elements, faces, corners, np.concatenate([corners, mids], axis=1)


def cohesive_master(skins: Sequence[TowSkin], tow: int, partner: int, matrix: MatrixMesh,
                    names: Sequence[str]) -> tuple[np.ndarray, np.ndarray, bool]:
    """Master surface ``(elements, faces, exact)`` of the patch of ``tow`` facing ``partner``.

    Tow/matrix: the matrix cavity of ``tow``. Tow/tow: the partner's whole continuum skin (not on the
    domain boundary), so that the rim of a touch patch, which may reach past the partner's own patch, is
    still tied (the solver ties each slave to its nearest master face). ``exact`` is False when the
    partner does not list ``tow`` among its touching tows.
    """
    if partner < 0:
        elements, faces = matrix.cavity(names[tow])
        return elements.astype(np.int64), faces.astype(np.int64), True
    other = skins[partner]
    exact = len(other.rows_facing(tow)) > 0
    rows = np.flatnonzero(~other.on_boundary)
    return other.element[rows], other.face[rows], exact


def block_ties(matrix: MatrixMesh, *, in_face_tolerance: float = 1e-3) -> list[Tie]:
    """Ties between the blocks of a matrix meshed block by block (tow and partner -1: matrix / matrix).

    Slave: the nodes (corners and midsides) of the faces of the interface side of the higher block that
    lie over a face of the other side; master: the faces of the other side. A slave-side node on the rim
    where the plane meets a tow cavity can lie over the other block's cavity hole instead (each block meshes
    the cavity on its own); such a node has no master face, so it is left out here and its cavity tie
    takes it. ``in_face_tolerance`` is the barycentric margin (dimensionless) by which a node may lie
    outside a master triangle and still count as over it. Matrix nodes and tets come first in the model's
    numbering, so the ids need no offset.
    """
    ties: list[Tie] = []
    for slave_side, master_side in matrix.interfaces():
        elements, faces = matrix.boundary(slave_side)
        tets = matrix.tets[elements]
        nodes = np.unique(np.concatenate([np.take_along_axis(tets, TET4_FACES[faces], axis=1),
                                          np.take_along_axis(tets, TET10_FACE_MIDS[faces], axis=1)], axis=1))
        m_elements, m_faces = matrix.boundary(master_side)
        m_triangles = matrix.nodes[np.take_along_axis(matrix.tets[m_elements], TET4_FACES[m_faces], axis=1)]
        covered = points_over_triangles(matrix.nodes[nodes], m_triangles, in_face_tolerance)
        ties.append((-1, -1, nodes[covered], m_elements.astype(np.int64), m_faces.astype(np.int64), 0))
    return ties


def points_over_triangles(points: np.ndarray, triangles: np.ndarray, tolerance: float) -> np.ndarray:
    """Which ``points`` (n, 3) project into one of the near-coplanar ``triangles`` (m, 3, 3), as (n,) bool.

    The triangles lie in one plane normal to a coordinate axis (a block interface); both are projected onto
    that plane. A point counts as inside when its smallest barycentric coordinate is at least ``-tolerance``.
    """
    if not len(points) or not len(triangles):
        return np.zeros(len(points), dtype=bool)
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    axis = int(np.argmax(np.abs(normals).sum(axis=0)))
    keep = [a for a in range(3) if a != axis]
    tri2, pts2 = triangles[:, :, keep], points[:, keep]
    centroids = tri2.mean(axis=1)
    reach = float(np.linalg.norm(tri2 - centroids[:, None, :], axis=2).max()) * (1.0 + 2.0 * tolerance) + 1e-12
    lists = cKDTree(centroids).query_ball_point(pts2, reach)
    counts = np.fromiter(map(len, lists), dtype=np.int64, count=len(lists))
    point_ids = np.repeat(np.arange(len(points)), counts)
    t = tri2[np.fromiter((c for candidates in lists for c in candidates), dtype=np.int64, count=int(counts.sum()))]
    e1, e2, d = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0], pts2[point_ids] - t[:, 0]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    ok = np.abs(det) > 0
    safe = np.where(ok, det, 1.0)
    u = np.where(ok, (d[:, 0] * e2[:, 1] - d[:, 1] * e2[:, 0]) / safe, -np.inf)
    v = np.where(ok, (e1[:, 0] * d[:, 1] - e1[:, 1] * d[:, 0]) / safe, -np.inf)
    hit = np.minimum(np.minimum(u, v), 1.0 - u - v) >= -tolerance
    inside = np.zeros(len(points), dtype=bool)
    inside[point_ids[hit]] = True
    return inside


def ccx_ties(skins: Sequence[TowSkin], matrix: MatrixMesh, names: Sequence[str], points: np.ndarray) -> list[Tie]:
    """Ties of the cohesive-free deck (matrix blocks, tow/tow pairs, then tow/matrix), each node slave once."""
    raw: list[Tie] = list(block_ties(matrix))
    for skin in skins:
        for partner in sorted({int(p) for p in skin.partner[~skin.on_boundary] if p > skin.tow}):
            other = skins[partner]
            rows_a = skin.rows_facing(partner)
            rows_b = other.rows_facing(skin.tow)
            qa, ta, _, _ = skin.polygons(rows_a)
            qb, tb, _, _ = other.polygons(rows_b if len(rows_b) else np.flatnonzero(~other.on_boundary))
            # slave: one side's touch patch; master: the other tow's whole skin (the solver picks the
            # near faces, so patch borders that reach past the partner's patch are still tied)
            if mean_edge(points, [qa, ta]) <= mean_edge(points, [qb, tb]):
                whole = np.flatnonzero(~other.on_boundary)
                raw.append((skin.tow, partner, skin.face_nodes(rows_a), other.element[whole], other.face[whole], 1))
            else:
                whole = np.flatnonzero(~skin.on_boundary)
                raw.append((skin.tow, partner, other.face_nodes(rows_b), skin.element[whole], skin.face[whole], 0))
    for skin in skins:
        rows = skin.rows_facing(-1)
        if not len(rows):
            continue
        q, t, _, _ = skin.polygons(rows)
        elements, faces, corners, all_nodes = _cavity_polys(matrix, 0, names[skin.tow])
        if not len(elements):
            continue
        # a C3D10 face carries midside nodes: its node spacing is half its edge length
        if mean_edge(points, [q, t]) < 0.5 * mean_edge(points, [corners]):
            raw.append((skin.tow, -1, skin.face_nodes(rows), elements, faces, 1))
        else:
            # the cavity may also wrap the tow's touch patches (a matrix sliver between touching tows):
            # tie its nodes to the tow's whole skin
            whole = np.flatnonzero(~skin.on_boundary)
            raw.append((skin.tow, -1, np.unique(all_nodes), skin.element[whole], skin.face[whole], 0))
    used: set[int] = set()
    ties: list[Tie] = []
    for tow, partner, slaves, elements, faces, slave_is_tow in raw:
        fresh = slaves[~np.isin(slaves, np.fromiter(used, dtype=np.int64, count=len(used)))]
        used.update(fresh.tolist())
        if len(fresh):
            ties.append((tow, partner, fresh, elements, faces, slave_is_tow))
    return ties
