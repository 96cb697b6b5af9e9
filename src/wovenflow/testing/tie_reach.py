"""How far each tie slave lies from its master surface, measured as the solvers measure it (tests only).

The deck writer does not measure this (it cost 5-7 s of an 11 s deck on 1.38 M elements); the tests and
the measurements of ``export/tie_gaps.py`` do. The rule is the solvers' tied-contact search:

* CalculiX manual, ``*TIE`` / ``gentiedmpc``: a slave node is tied to a master face only if its orthogonal
  distance to the face does not exceed POSITION TOLERANCE and its projection lies in the face (or not
  farther outside it than a small in-face tolerance); otherwise "no tied MPC generated".
* Abaqus Keywords Reference, ``*TIE``: slave nodes farther from the master surface than POSITION TOLERANCE
  are not tied (a warning).

Two distances are measured per slave, over the master faces split into their corner triangles (a quad
into two, a C3D10 face into its flat corner triangle):

* ``gap``: the distance to the master surface, i.e. to its closest point (the orthogonal distance to the face
  the node projects into, or to the edge or corner between faces where it projects into none). This is
  the distance Abaqus checks against POSITION TOLERANCE (it projects the slave onto the master surface),
  so the cohesive deck ``model.inp`` is judged by it.
* ``face_reach``: CalculiX's stricter face-only rule, the smallest orthogonal distance to a face the node
  projects into with barycentric margin ``in_face``; ``inf`` when it projects into none within the search
  radius (a node just outside a convex ridge of the master surface).

Functions
---------
master_triangles    (k, 3, 3) corner triangles of a tie's master faces
slave_reach         (n,) face-only orthogonal reach of points over triangles (length unit)
tie_reach           per tie of an assembled model: both distances of every slave
untied_per_tie      per tie: how many slaves lie beyond the position tolerance
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from wovenflow.data.elements import HEX8_FACES, TET4_FACES, WEDGE6_QUAD_FACES, WEDGE6_TRI_FACES
from wovenflow.data.model import AssembledModel
from wovenflow.engines.winding import point_mesh_distances

__all__ = ["TieReach", "master_triangles", "slave_reach", "surface_gaps", "tie_reach", "untied_per_tie"]

#: Default barycentric margin by which a projection may fall outside a master triangle (dimensionless),
#: the order of CalculiX's default in-face tolerance (2.5 % of a typical element).
IN_FACE = 0.025


@dataclass(frozen=True)
class TieReach:
    """One tie: ``(tow, partner)`` as in :meth:`AssembledModel.ties`, its ``slaves`` (n,), their ``gap`` (n,)
    to the master surface and their face-only ``face_reach`` (n,) (module docstring; length unit)."""

    tow: int
    partner: int
    slaves: np.ndarray
    gap: np.ndarray
    face_reach: np.ndarray

    def beyond(self, tolerance: float, faces_only: bool = False) -> np.ndarray:
        """The slave nodes farther than ``tolerance`` (length unit) from the master surface (``faces_only``: by
        the face-only rule)."""
        return self.slaves[(self.face_reach if faces_only else self.gap) > tolerance]


def master_triangles(model: AssembledModel, elements: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(k, 3, 3) corner triangles of the master faces ``(elements, faces)`` (global element ids, local faces)."""
    off = model.block_offsets
    elements = np.asarray(elements, np.int64)
    faces = np.asarray(faces, np.int64)
    tris: list[np.ndarray] = [np.zeros((0, 3), np.int64)]
    tet = elements < off["hexahedra"]
    if np.any(tet):
        tris.append(np.take_along_axis(model.tets[elements[tet], :4], TET4_FACES[faces[tet]], axis=1))
    hexa = (elements >= off["hexahedra"]) & (elements < off["wedges"])
    if np.any(hexa):
        quads = np.take_along_axis(model.hexahedra[elements[hexa] - off["hexahedra"]], HEX8_FACES[faces[hexa]], axis=1)
        tris += [quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]
    wedge = (elements >= off["wedges"]) & (elements < off["coh8"])
    for is_tri in (True, False):
        sel = wedge & ((faces < 2) if is_tri else (faces >= 2))
        if not np.any(sel):
            continue
        conn = model.wedges[elements[sel] - off["wedges"]]
        if is_tri:
            tris.append(np.take_along_axis(conn, WEDGE6_TRI_FACES[faces[sel]], axis=1))
        else:
            quads = np.take_along_axis(conn, WEDGE6_QUAD_FACES[faces[sel] - 2], axis=1)
            tris += [quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]
    if np.any(elements >= off["coh8"]):
        raise ValueError("a tie master face on a cohesive element")
    return model.nodes[np.concatenate(tris)]


def slave_reach(points: np.ndarray, triangles: np.ndarray, radius: float, in_face: float = IN_FACE) -> np.ndarray:
    """(n,) smallest orthogonal distance of ``points`` (n, 3) to a triangle of ``triangles`` (m, 3, 3) they project into.

    Only triangles whose centroid lies within ``radius`` plus their largest circum-distance are tried; a
    point that projects into none of them (barycentric margin ``in_face``) gets ``inf``.
    """
    reach = np.full(len(points), np.inf)
    if not len(points) or not len(triangles):
        return reach
    centroids = triangles.mean(axis=1)
    size = float(np.linalg.norm(triangles - centroids[:, None], axis=2).max())
    lists = cKDTree(centroids).query_ball_point(points, radius + size * (1.0 + 2.0 * in_face))
    counts = np.fromiter(map(len, lists), dtype=np.int64, count=len(lists))
    if not counts.sum():
        return reach
    pid = np.repeat(np.arange(len(points)), counts)
    tid = np.fromiter((t for c in lists for t in c), dtype=np.int64, count=int(counts.sum()))
    a, b, c = triangles[tid, 0], triangles[tid, 1], triangles[tid, 2]
    e1, e2, d = b - a, c - a, points[pid] - a
    normal = np.cross(e1, e2)
    area2 = np.einsum("ij,ij->i", normal, normal)
    ok = area2 > 0
    safe = np.where(ok, area2, 1.0)
    # barycentric coordinates of the projection onto the triangle's plane
    v = np.einsum("ij,ij->i", np.cross(d, e2), normal) / safe
    w = np.einsum("ij,ij->i", np.cross(e1, d), normal) / safe
    inside = ok & (np.minimum(np.minimum(v, w), 1.0 - v - w) >= -in_face)
    distance = np.abs(np.einsum("ij,ij->i", d, normal)) / np.sqrt(safe)
    np.minimum.at(reach, pid[inside], distance[inside])
    return reach


def surface_gaps(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(n,) distance of ``points`` (n, 3) to the surface of ``triangles`` (m, 3, 3): to its closest point."""
    if not len(triangles):
        return np.full(len(points), np.inf)
    faces = np.arange(3 * len(triangles)).reshape(-1, 3)
    return point_mesh_distances(triangles.reshape(-1, 3), faces, points)[0]


def tie_reach(model: AssembledModel, radius: float, ccx: bool = False, in_face: float = IN_FACE) -> list[TieReach]:
    """Both distances of every slave of every tie of ``model`` (``ccx``: the cohesive-free deck's ties).

    ``radius`` (length unit) bounds the face-only search; pass at least the position tolerance.
    """
    out = []
    for tow, partner, slaves, elements, faces in model.ties(ccx=ccx):
        triangles = master_triangles(model, elements, faces)
        points = model.nodes[slaves]
        out.append(TieReach(tow, partner, slaves, surface_gaps(points, triangles),
                            slave_reach(points, triangles, radius, in_face)))
    return out


def untied_per_tie(model: AssembledModel, tolerance: float, ccx: bool = False,
                   faces_only: bool = False) -> list[tuple[int, int, int, int]]:
    """Per tie ``(tow, partner, slaves, slaves beyond tolerance)``: the nodes the solver leaves untied
    (``faces_only``: by CalculiX's face-only rule; else by the distance to the master surface)."""
    return [(r.tow, r.partner, len(r.slaves), len(r.beyond(tolerance, faces_only)))
            for r in tie_reach(model, tolerance, ccx)]
