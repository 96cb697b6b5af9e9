"""Rim faces of a touch patch: skin faces classified as facing the matrix that face the partner tow instead.

Touch detection classifies a skin face of tow A as touching tow B when three or more of its nodes lie within
the critical distance of B (the paper's touch rule); every other face is taken to face the matrix. Where the
touch gaps are closed (``matrix.close_gaps``) the matrix is kept out of the gap and of the thin wedge where
the two tows part, so a matrix-facing face at the rim of a touch patch can have nodes that lie farther than
the tie's position tolerance from A's matrix cavity while lying a few hundredths of a millimetre from B.
Tied to the cavity, the outer cohesive nodes of such a face are left untied by the solver (a free face of
the cohesive layer inside the model).

Rule (cohesive deck only): a matrix-facing skin face of A moves to the touch patch of a touching tow B when
at least one of its nodes lies farther than the position tolerance from A's cavity and every one of its
nodes lies within the tolerance of B's skin (the nearest such B when several). Its cohesive element is then
a tow/tow element (half strength and toughness, like the duplicated layer of every touch face, the paper's
rule: both tows carry a layer there) whose outer nodes are slaves of the A -> B tie, whose master is B's
whole continuum skin. Each patch has its own outer nodes, so no node is a slave twice (CalculiX: a node is
the dependent node of one MPC only; Abaqus warns on a slave in two ties), and the periodic equations, which
skip every tie slave, still skip them. A moved face never ties across matrix: matrix between a node and
B's skin would put A's cavity nearer to the node than B, so within the tolerance.

The distance is the one Abaqus checks for ``model.inp``: Abaqus Keywords Reference ``*TIE``, slave nodes
farther from the master surface than POSITION TOLERANCE are not tied; with node-based slave surfaces it uses
the node-to-surface formulation, each slave following the closest point of the master surface (Analysis
User's Guide, "Mesh tie constraints"). So node distances here are to the closest point of the faceted
surfaces (libigl). The CalculiX deck has no cohesive layer and keeps the touch classification as it is.

Only the nodes of matrix-facing faces within the tolerance plus one skin edge of a partner's skin nodes are
measured, so the cost stays with the rim, not the whole skin.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from wovenflow.assembly.skins import TowSkin
from wovenflow.data import MatrixMesh
from wovenflow.data.elements import TET4_FACES, hex_volumes
from wovenflow.engines.winding import point_mesh_distances

__all__ = ["TIE_TOLERANCE", "rim_skins", "tie_tolerance"]

#: Position tolerance of every tie, as a fraction of the element size (dimensionless); see export/tie_gaps.py.
TIE_TOLERANCE = 0.5


def tie_tolerance(points: np.ndarray, hexahedra: np.ndarray) -> float:
    """The ties' position tolerance (length unit): TIE_TOLERANCE x the cube root of the median hexahedron volume.

    ``hexahedra`` (h, 8) are the tow elements over ``points`` (n, 3); without any, the element size is 1.
    This is the tolerance the decks write (``export.explicit.tow_thickness`` gives the same element size).
    """
    if not len(hexahedra):
        return TIE_TOLERANCE
    return TIE_TOLERANCE * float(np.cbrt(np.median(hex_volumes(points, hexahedra))))


@dataclass(frozen=True)
class _Surface:
    """Triangles (m, 3) of global node ids with a tree over their centroids, for distances up to a bound."""

    triangles: np.ndarray
    tree: cKDTree
    reach: float  # largest centroid-to-corner distance (length unit)

    @classmethod
    def of(cls, points: np.ndarray, triangles: np.ndarray) -> _Surface:
        corners = points[triangles]
        centroids = corners.mean(axis=1)
        reach = float(np.linalg.norm(corners - centroids[:, None], axis=2).max()) if len(triangles) else 0.0
        return cls(triangles, cKDTree(centroids.reshape(-1, 3)), reach)

    def near(self, xyz: np.ndarray, bound: float) -> np.ndarray:
        """(k,) bool: the points ``xyz`` (k, 3) may lie within ``bound`` of the surface."""
        if not len(self.triangles) or not len(xyz):
            return np.zeros(len(xyz), dtype=bool)
        return np.isfinite(self.tree.query(xyz, distance_upper_bound=bound + self.reach)[0])

    def distances(self, points: np.ndarray, xyz: np.ndarray, bound: float) -> np.ndarray:
        """(k,) distance of ``xyz`` to the surface, exact up to ``bound``; larger than ``bound`` (or inf) beyond it.

        Only the triangles whose centroid lies in the points' bounding box grown by ``bound`` plus their
        reach are measured: every triangle within ``bound`` of a point is among them.
        """
        out = np.full(len(xyz), np.inf)
        if not len(self.triangles) or not len(xyz):
            return out
        grow = bound + self.reach
        centroids = self.tree.data
        inside = np.all((centroids >= xyz.min(axis=0) - grow) & (centroids <= xyz.max(axis=0) + grow), axis=1)
        if not inside.any():
            return out
        used, local = np.unique(self.triangles[inside], return_inverse=True)
        return point_mesh_distances(points[used], local.reshape(-1, 3), xyz)[0]


def _skin_triangles(skin: TowSkin, rows: np.ndarray) -> np.ndarray:
    """(m, 3) global node ids: the skin faces ``rows`` split into triangles."""
    q, t, _, _ = skin.polygons(rows)
    return np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]], t]).astype(np.int64)


def _face_nodes(skin: TowSkin, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodes of the skin faces ``rows``: ``(unique nodes, flat row of each face node, flat local node index)``."""
    q, t, qr, tr = skin.polygons(rows)
    flat_nodes = np.concatenate([q.ravel(), t.ravel()])
    flat_rows = np.concatenate([np.repeat(qr, 4), np.repeat(tr, 3)])
    nodes, local = np.unique(flat_nodes, return_inverse=True)
    return nodes, flat_rows, local


def _rim_partner(skin: TowSkin, surfaces: dict[int, _Surface], points: np.ndarray, cavity: _Surface,
                 tolerance: float) -> np.ndarray:
    """(f,) partner of every skin face of ``skin`` after moving its rim faces (see the module docstring).

    ``surfaces`` maps each touching tow to its continuum skin (not on the domain boundary), the tie's master.
    """
    partner = skin.partner.copy()
    rows = skin.rows_facing(-1)
    touching = sorted({int(p) for p in skin.partner[~skin.on_boundary] if p >= 0})
    if not len(rows) or not touching:
        return partner
    nodes, flat_rows, local = _face_nodes(skin, rows)
    xyz = points[nodes]
    f = len(skin.partner)
    best = np.full(f, np.inf)  # largest node distance to the chosen partner, per face row
    choice = np.full(f, -1, dtype=np.int64)
    measured: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
    for other_id in touching:
        surface = surfaces[other_id]
        # faces whose every node may lie within the tolerance of this partner
        all_near = np.ones(f, dtype=bool)
        np.logical_and.at(all_near, flat_rows, surface.near(xyz, tolerance)[local])
        candidates = np.intersect1d(rows, np.flatnonzero(all_near))
        if not len(candidates):
            continue
        measure = np.isin(flat_rows, candidates)
        ids = np.unique(local[measure])
        d_other = np.full(len(nodes), np.inf)
        d_other[ids] = surface.distances(points, xyz[ids], tolerance)
        worst_other = np.zeros(f)
        np.maximum.at(worst_other, flat_rows[measure], d_other[local[measure]])
        measured.append((other_id, candidates, measure, worst_other))
    if not measured:
        return partner
    # the cavity distance of every node measured above, in one pass
    union = np.unique(np.concatenate([local[m] for _, _, m, _ in measured]))
    to_cavity = np.zeros(len(nodes))
    to_cavity[union] = cavity.distances(points, xyz[union], tolerance)
    for other_id, candidates, measure, worst_other in measured:
        worst_cavity = np.zeros(f)
        np.maximum.at(worst_cavity, flat_rows[measure], to_cavity[local[measure]])
        move = candidates[(worst_cavity[candidates] > tolerance) & (worst_other[candidates] <= tolerance)
                          & (worst_other[candidates] < best[candidates])]
        best[move] = worst_other[move]
        choice[move] = other_id
    moved = choice >= 0
    partner[moved] = choice[moved]
    return partner


def rim_skins(skins: Sequence[TowSkin], points: np.ndarray, matrix: MatrixMesh, names: Sequence[str],
              tolerance: float) -> tuple[list[TowSkin], dict[str, int]]:
    """The skins with their rim faces moved to the touch patch they face, and the number moved per tow.

    ``points`` are the global node coordinates (matrix nodes first, so cavity node ids need no offset);
    ``tolerance`` the ties' position tolerance (length unit). Skins without a rim face are returned as given.
    """
    out: list[TowSkin] = []
    moved: dict[str, int] = {}
    surfaces: dict[int, _Surface] = {}
    for skin in skins:
        touching = sorted({int(p) for p in skin.partner[~skin.on_boundary] if p >= 0})
        if not touching or not len(skin.rows_facing(-1)):
            out.append(skin)
            continue
        for t in touching:
            if t not in surfaces:
                other = skins[t]
                surfaces[t] = _Surface.of(points, _skin_triangles(other, np.flatnonzero(~other.on_boundary)))
        name = names[skin.tow]
        cavity = np.zeros((0, 3), np.int64)
        if name in matrix.cavity_tows:
            elements, faces = matrix.cavity(name)
            cavity = np.take_along_axis(matrix.tets[elements], TET4_FACES[faces], axis=1).astype(np.int64)
        partner = _rim_partner(skin, surfaces, points, _Surface.of(points, cavity), tolerance)
        count = int(np.count_nonzero(partner != skin.partner))
        if count:
            moved[name] = count
            out.append(replace(skin, partner=partner))
        else:
            out.append(skin)
    return out, moved
