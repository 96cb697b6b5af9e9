"""Plane sections of a closed triangle surface, vectorised (no per-triangle Python loop).

A plane ``(origin, normal)`` splits the vertices by the sign of ``d = (v - origin) . normal`` (``d >= 0``
counts as above, so a vertex exactly on the plane never makes a degenerate crossing). Every mesh edge
whose ends lie on opposite sides gives one section point; every crossed triangle links its two crossed
edges, in a direction fixed by the triangle's winding, so the section points form closed, consistently
oriented loops on a closed surface. The loops are ordered with a vectorised list-ranking (pointer
jumping), then turned counter-clockwise seen from ``+normal``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Loop", "Slicer", "plane_basis", "polygon_area_centroid", "points_in_polygon"]


def plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``(e1, e2)`` with ``(e1, e2, normal)`` right-handed and orthonormal."""
    # scalar arithmetic: this runs for every section, where numpy's per-call overhead dominates
    x, y, z = (float(c) for c in np.asarray(normal, dtype=np.float64).reshape(3))
    length = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / length, y / length, z / length
    ax, ay, az = abs(x), abs(y), abs(z)
    if ax <= ay and ax <= az:  # helper = e_x: e1 = e_x x n
        a, b, c = 0.0, -z, y
    elif ay <= az:  # helper = e_y
        a, b, c = z, 0.0, -x
    else:  # helper = e_z
        a, b, c = -y, x, 0.0
    length = math.sqrt(a * a + b * b + c * c)
    a, b, c = a / length, b / length, c / length
    return np.array([a, b, c]), np.array([y * c - z * b, z * a - x * c, x * b - y * a])


def polygon_area_centroid(uv: np.ndarray) -> tuple[float, np.ndarray]:
    """Signed area (counter-clockwise positive) and area centroid (2,) of a closed 2D polygon (k, 2)."""
    x, y = uv[:, 0], uv[:, 1]
    xn, yn = np.concatenate((x[1:], x[:1])), np.concatenate((y[1:], y[:1]))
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

    Holds a scratch buffer: one instance must not be used by several threads at once.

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
        self._lookup = np.zeros(len(self.edges), dtype=np.int64)  # scratch: edge id -> compact id
        tri = self.vertices[self.faces]
        fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        self.face_normals = fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)  # (m, 3) unit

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
        normal = normal / math.sqrt(float(normal @ normal))
        d = (self.vertices - origin) @ normal
        above = d >= 0.0
        a, b, c = above[self.faces[:, 0]], above[self.faces[:, 1]], above[self.faces[:, 2]]
        crossed = np.flatnonzero((a != b) | (b != c))
        if len(crossed) == 0:
            return []
        sa = above[self.faces[crossed]]  # (c, 3) side of the first vertex of directed edge k
        sb = sa[:, [1, 2, 0]]  # side of its second vertex
        up = ~sa & sb  # below -> above
        down = sa & ~sb  # above -> below
        e_up = self.face_edges[crossed, np.argmax(up, axis=1)]
        e_down = self.face_edges[crossed, np.argmax(down, axis=1)]
        # section segment inside a face runs from its "up" crossing to its "down" crossing (or the reverse):
        # the direction only has to be the same for every face, the final orientation is fixed below
        # compact ids of the crossed edges, ascending (like np.unique, without its sort of a small array)
        both = np.concatenate([e_up, e_down])
        present = np.zeros(len(self.edges), dtype=bool)
        present[both] = True
        ids = np.flatnonzero(present)
        k = len(ids)
        self._lookup[ids] = np.arange(k)
        compact = self._lookup[both]
        src = compact[: len(crossed)]
        dst = compact[len(crossed) :]
        succ = np.full(k, -1, dtype=np.int64)
        succ[src] = dst
        indeg = np.bincount(dst, minlength=k)
        ends = self.edges[ids]
        du, dv = d[ends[:, 0]], d[ends[:, 1]]
        t = du / (du - dv)
        pts = self.vertices[ends[:, 0]] + t[:, None] * (self.vertices[ends[:, 1]] - self.vertices[ends[:, 0]])
        label, good = _components(succ, indeg, np.bincount(src, minlength=k))
        order = _cycle_order(succ, label, good)
        e1, e2 = plane_basis(normal)
        loops: list[Loop] = []
        sorted_labels = label[order]
        splits = np.flatnonzero(np.diff(sorted_labels)) + 1
        fn = self.face_normals[crossed]
        seg = pts[dst] - pts[src]
        seg_len = np.sqrt(np.einsum("ij,ij->i", seg, seg))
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


def _components(succ: np.ndarray, indeg: np.ndarray, outdeg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weak components of the section graph (each node has at most one successor), by pointer jumping.

    Returns ``label`` (k,) (the smallest node index of a node's cycle, for nodes on a closed loop) and
    ``good`` (k,) bool: the node's component is one closed cycle (no open end, no node entered or left
    twice; ``indeg`` / ``outdeg`` count the section segments into / out of each node).
    In a graph where every node has at most one successor, every node of a weak component reaches the
    component's sink or cycle, so a component is spoiled exactly when a spoiled node is reachable.
    """
    k = len(succ)
    nodes = np.arange(k, dtype=np.int64)
    nxt = np.where(succ >= 0, succ, nodes)
    bad = (succ < 0) | (indeg != 1) | (outdeg != 1)
    low = nodes.copy()
    for _ in range(int(np.ceil(np.log2(max(k, 2)))) + 1):
        bad = bad | bad[nxt]
        low = np.minimum(low, low[nxt])
        nxt = nxt[nxt]
    return low, ~bad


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
