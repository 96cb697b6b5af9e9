"""Plane sections of a closed triangle surface, vectorised (no per-triangle Python loop).

A plane ``(origin, normal)`` splits the vertices by the sign of ``d = (v - origin) . normal`` (``d >= 0``
counts as above, so a vertex exactly on the plane never makes a degenerate crossing). Every mesh edge
whose ends lie on opposite sides gives one section point; every crossed triangle links its two crossed
edges, in a direction fixed by the triangle's winding, so the section points form closed, consistently
oriented loops on a closed surface. The loops are ordered with a vectorised list-ranking (pointer
jumping), then turned counter-clockwise seen from ``+normal``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = ["Loop", "Slicer", "plane_basis", "polygon_area_centroid", "points_in_polygon"]


def plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``(e1, e2)`` with ``(e1, e2, normal)`` right-handed and orthonormal."""
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    e1 = np.cross(helper, n)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)


def polygon_area_centroid(uv: np.ndarray) -> tuple[float, np.ndarray]:
    """Signed area (counter-clockwise positive) and area centroid (2,) of a closed 2D polygon (k, 2)."""
    x, y = uv[:, 0], uv[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    if abs(area) < 1e-300:
        return 0.0, uv.mean(axis=0)
    cx = ((x + xn) * cross).sum() / (6.0 * area)
    cy = ((y + yn) * cross).sum() / (6.0 * area)
    return float(area), np.array([cx, cy])


def points_in_polygon(points: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Even-odd rule: which of ``points`` (q, 2) lie inside the closed polygon ``uv`` (k, 2); (q,) bool."""
    a = uv
    b = np.roll(uv, -1, axis=0)
    px = points[:, None, 0]
    py = points[:, None, 1]
    straddle = (a[None, :, 1] > py) != (b[None, :, 1] > py)
    dy = b[:, 1] - a[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[:, 0] + (py - a[:, 1]) * (b[:, 0] - a[:, 0]) / np.where(dy == 0, 1.0, dy)
    return (np.count_nonzero(straddle & (px < x_cross), axis=1) % 2) == 1


@dataclass(frozen=True)
class Loop:
    """One closed section loop.

    Attributes
    ----------
    points : (k, 3) float64
        Section points, counter-clockwise seen from ``+normal`` (last point not repeated).
    area : float
        Enclosed area (> 0).
    centroid : (3,) float64
        Area centroid, in the plane.
    uv : (k, 2) float64
        ``points`` in the plane basis of :func:`plane_basis` about the plane origin.
    tube_axis : (3,) float64
        Local direction of the surface around the loop: the least-squares direction normal to the face
        normals of the cut triangles, weighted by the section length in each (sign arbitrary). For a
        tube of slowly varying section it is the tube's axis, whatever the cutting plane.
    axis_ratio : float
        Smallest over middle eigenvalue of that fit (small = well defined axis; 1 = undefined).

    """

    points: np.ndarray
    area: float
    centroid: np.ndarray
    uv: np.ndarray
    tube_axis: np.ndarray
    axis_ratio: float


class Slicer:
    """Cached edge topology of one closed triangle surface, for repeated plane sections.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int, consistently wound

    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.faces = np.asarray(faces, dtype=np.int64)
        directed = self.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 3, 2)  # (m, 3, 2): edges a->b, b->c, c->a
        self.directed = directed
        keys = np.sort(directed.reshape(-1, 2), axis=1)
        self.edges, inverse = np.unique(keys, axis=0, return_inverse=True)
        self.face_edges = inverse.reshape(-1, 3)  # (m, 3) undirected edge id of each directed edge

    def section(self, origin: np.ndarray, normal: np.ndarray) -> list[Loop]:
        """All closed loops where the plane ``(origin, normal)`` cuts the surface.

        Open chains (from a surface that is not closed there) are dropped.

        Returns
        -------
        list of Loop
            Counter-clockwise about ``normal``; in no particular order.

        """
        origin = np.asarray(origin, dtype=np.float64)
        normal = np.asarray(normal, dtype=np.float64)
        normal = normal / np.linalg.norm(normal)
        d = (self.vertices - origin) @ normal
        above = d >= 0.0
        side = above[self.faces]
        crossed = np.flatnonzero(side.any(axis=1) & ~side.all(axis=1))
        if len(crossed) == 0:
            return []
        sa = side[crossed]  # (c, 3) side of the first vertex of directed edge k
        sb = np.roll(sa, -1, axis=1)  # side of its second vertex
        up = ~sa & sb  # below -> above
        down = sa & ~sb  # above -> below
        e_up = self.face_edges[crossed, np.argmax(up, axis=1)]
        e_down = self.face_edges[crossed, np.argmax(down, axis=1)]
        # section segment inside a face runs from its "up" crossing to its "down" crossing (or the reverse):
        # the direction only has to be the same for every face, the final orientation is fixed below
        ids, compact = np.unique(np.concatenate([e_up, e_down]), return_inverse=True)
        src = compact[: len(crossed)]
        dst = compact[len(crossed) :]
        k = len(ids)
        succ = np.full(k, -1, dtype=np.int64)
        succ[src] = dst
        indeg = np.bincount(dst, minlength=k)
        ends = self.edges[ids]
        du, dv = d[ends[:, 0]], d[ends[:, 1]]
        t = du / (du - dv)
        pts = self.vertices[ends[:, 0]] + t[:, None] * (self.vertices[ends[:, 1]] - self.vertices[ends[:, 0]])
        graph = coo_matrix((np.ones(len(src)), (src, dst)), shape=(k, k))
        ncomp, label = connected_components(graph, directed=False)
        bad = (succ < 0) | (indeg != 1)
        bad_comp = np.zeros(ncomp, dtype=bool)
        bad_comp[label[bad]] = True
        good = ~bad_comp[label]
        order = _cycle_order(succ, label, good)
        e1, e2 = plane_basis(normal)
        loops: list[Loop] = []
        sorted_labels = label[order]
        splits = np.flatnonzero(np.diff(sorted_labels)) + 1
        tri = self.vertices[self.faces[crossed]]
        fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
        seg_len = np.linalg.norm(pts[dst] - pts[src], axis=1)
        moments = np.einsum("f,fi,fj->fij", seg_len, fn, fn)
        face_label = label[src]
        for chunk in np.split(order, splits):
            if len(chunk) < 3:
                continue
            lam, vec = np.linalg.eigh(moments[face_label == label[chunk[0]]].sum(axis=0))
            axis, ratio = vec[:, 0], float(lam[0] / lam[1]) if lam[1] > 0 else 1.0
            p = pts[chunk]
            uv = np.stack([(p - origin) @ e1, (p - origin) @ e2], axis=1)
            area, cuv = polygon_area_centroid(uv)
            if area < 0:
                p, uv, area = p[::-1], uv[::-1], -area
            if area <= 0:
                continue
            centroid = origin + cuv[0] * e1 + cuv[1] * e2
            loops.append(Loop(np.ascontiguousarray(p), area, centroid, np.ascontiguousarray(uv), axis, ratio))
        return loops


def _cycle_order(succ: np.ndarray, label: np.ndarray, good: np.ndarray) -> np.ndarray:
    """Return the indices of the ``good`` nodes, grouped by cycle and in cycle order (vectorised list ranking)."""
    idx = np.flatnonzero(good)
    if len(idx) == 0:
        return idx
    k = len(succ)
    big = np.iinfo(np.int64).max
    root = np.full(label.max() + 1, big, dtype=np.int64)
    np.minimum.at(root, label[idx], idx)
    # break each cycle just before its root: the predecessor of the root becomes terminal
    nxt = np.arange(k, dtype=np.int64)
    nxt[idx] = succ[idx]
    terminal = idx[nxt[idx] == root[label[idx]]]
    nxt[terminal] = terminal
    dist = (nxt != np.arange(k)).astype(np.int64)
    for _ in range(int(np.ceil(np.log2(max(k, 2)))) + 1):
        dist = dist + dist[nxt]
        nxt = nxt[nxt]
    # root has the largest distance to the terminal; follow the cycle by decreasing distance
    return idx[np.lexsort((-dist[idx], label[idx]))]
