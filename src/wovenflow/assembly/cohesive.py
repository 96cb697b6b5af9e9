"""Zero-thickness cohesive layers on tow skins: outer nodes per patch, COH3D8 / COH3D6 connectivity.

A *patch* is the part of one tow's skin that faces one partner (the matrix or one touching tow; the rim
faces of a touch patch that face the partner rather than the cavity count as touching, ``assembly/rims.py``). Each patch
gets its own outer nodes, so a node on the boundary between two patches is duplicated and every outer node
belongs to exactly one patch (and so to exactly one tie). Within a patch the outer nodes are shared between
neighbouring cohesive elements, so the layer is continuous.

Cohesive node order (the hexahedron / wedge order of :mod:`wovenflow.data.elements`)::

    COH3D8: 0-3 skin quad (outward, right-hand normal points away from the tow), 4-7 outer copies of 0-3
    COH3D6: 0-2 skin triangle (outward),                                         3-5 outer copies of 0-2

so the thickness direction 0->4 (0->3) is the skin's outward normal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CohesivePatch", "cohesive_patch", "vertex_normals"]


@dataclass(frozen=True)
class CohesivePatch:
    """The cohesive layer of one patch, in global node ids.

    Attributes
    ----------
    outer_nodes : (k,) int64
        Global ids of the new outer nodes (``first_id .. first_id + k - 1``).
    outer_points : (k, 3) float64
        Their coordinates.
    coh8 : (q, 8) int64, coh6 : (t, 6) int64
        Cohesive connectivity (order in the module docstring).
    quad_rows, tri_rows : int64
        Skin-face rows (indices into the tow's ``skin_element``) of each cohesive element.

    """

    outer_nodes: np.ndarray
    outer_points: np.ndarray
    coh8: np.ndarray
    coh6: np.ndarray
    quad_rows: np.ndarray
    tri_rows: np.ndarray


def vertex_normals(points: np.ndarray, quads: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (n, 3) of a mixed quad/triangle skin over ``points`` (n, 3)."""
    normals = np.zeros_like(points)
    for poly in (quads, tris):
        if not len(poly):
            continue
        p = points[poly]
        # Newell-style polygon normal (twice the vector area)
        area = np.cross(p, np.roll(p, -1, axis=1)).sum(axis=1)
        for c in range(poly.shape[1]):
            np.add.at(normals, poly[:, c], area)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(length > 0, length, 1.0)


def cohesive_patch(
    points: np.ndarray,
    quads: np.ndarray,
    tris: np.ndarray,
    quad_rows: np.ndarray,
    tri_rows: np.ndarray,
    first_id: int,
    thickness: float = 0.0,
) -> CohesivePatch:
    """Extrude one patch of skin faces into cohesive elements with new outer nodes.

    Parameters
    ----------
    points : (n, 3) float64
        Global node coordinates (only the skin nodes are read).
    quads : (q, 4) int64, tris : (t, 3) int64
        Global node ids of the patch's skin faces in outward order.
    quad_rows, tri_rows : int64
        Their rows in the tow's skin arrays (carried through).
    first_id : int
        Global id of the first outer node.
    thickness : float
        Geometric layer thickness (length unit); 0 keeps the outer nodes on the skin nodes.

    """
    skin_nodes, inverse = np.unique(np.concatenate([quads.ravel(), tris.ravel()]), return_inverse=True)
    outer = first_id + np.arange(len(skin_nodes), dtype=np.int64)
    outer_points = points[skin_nodes].copy()
    if thickness > 0.0:
        local = np.arange(len(skin_nodes))
        lq = inverse[: quads.size].reshape(quads.shape)
        lt = inverse[quads.size :].reshape(tris.shape)
        outer_points += thickness * vertex_normals(points[skin_nodes], lq, lt)[local]
    q_outer = outer[inverse[: quads.size]].reshape(quads.shape)
    t_outer = outer[inverse[quads.size :]].reshape(tris.shape)
    coh8 = np.concatenate([quads, q_outer], axis=1).astype(np.int64)
    coh6 = np.concatenate([tris, t_outer], axis=1).astype(np.int64)
    return CohesivePatch(outer, outer_points, coh8, coh6, np.asarray(quad_rows, np.int64), np.asarray(tri_rows, np.int64))
