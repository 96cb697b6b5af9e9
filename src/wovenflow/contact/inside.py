"""Inside / outside of a closed skin from the nearest triangle, with winding numbers only where unsure.

When the point of a closed, outward, non-self-intersecting surface nearest to ``q`` lies strictly inside
a triangle, ``q - closest`` is along that triangle's normal and the segment from ``q`` to ``closest``
crosses no other part of the surface (a crossing would be nearer), so ``q`` is outside exactly when
``(q - closest) . n > 0``. Points whose nearest point is on an edge or a vertex (where the face normal
does not decide), or that lie on the surface, fall back to the generalized winding number (libigl),
which also covers skins with small holes. The nearest-point query is needed anyway for the distance,
so the winding number (a tree build plus a traversal per point) runs only for the undecided few.
"""

from __future__ import annotations

import numpy as np

from wovenflow.engines.winding import point_mesh_distances, winding_numbers

__all__ = ["inside_from_nearest", "inside_from_ring", "signed_distance_and_nearest"]

#: Barycentric margin (relative) below which the nearest point counts as on an edge or vertex.
_INTERIOR = 1e-6


def inside_from_nearest(
    points: np.ndarray, vertices: np.ndarray, triangles: np.ndarray, triangle: np.ndarray, closest: np.ndarray
) -> np.ndarray:
    """(k,) int8: 1 inside, 0 outside, -1 undecided (nearest point on an edge / vertex, or on the surface).

    Parameters
    ----------
    points : (k, 3) float
        Query points.
    vertices, triangles : (n, 3) float, (m, 3) int
        Closed, outward skin.
    triangle : (k,) int
        Index of the triangle nearest to each point (from :func:`point_mesh_distances`).
    closest : (k, 3) float
        The nearest point on that triangle.

    """
    state = np.full(len(points), -1, dtype=np.int8)
    if len(points) == 0:
        return state
    corners = vertices[triangles[triangle]]  # (k, 3, 3)
    e1 = corners[:, 1] - corners[:, 0]
    e2 = corners[:, 2] - corners[:, 0]
    normal = np.cross(e1, e2)
    w = closest - corners[:, 0]
    # barycentric coordinates of the nearest point
    d11 = np.einsum("ij,ij->i", e1, e1)
    d12 = np.einsum("ij,ij->i", e1, e2)
    d22 = np.einsum("ij,ij->i", e2, e2)
    dw1 = np.einsum("ij,ij->i", w, e1)
    dw2 = np.einsum("ij,ij->i", w, e2)
    den = d11 * d22 - d12 * d12
    ok = den > 0.0
    safe = np.where(ok, den, 1.0)
    b1 = (d22 * dw1 - d12 * dw2) / safe
    b2 = (d11 * dw2 - d12 * dw1) / safe
    b0 = 1.0 - b1 - b2
    interior = ok & (b0 > _INTERIOR) & (b1 > _INTERIOR) & (b2 > _INTERIOR)
    offset = points - closest
    side = np.einsum("ij,ij->i", offset, normal)
    length = np.sqrt(np.einsum("ij,ij->i", offset, offset)) * np.sqrt(np.einsum("ij,ij->i", normal, normal))
    # off the surface and (as it must be for an interior nearest point) along the normal
    clear = np.abs(side) > 0.5 * length
    clear &= length > 0.0
    decided = interior & clear
    state[decided] = (side[decided] < 0.0).astype(np.int8)
    return state


#: Smallest |cos| between ``q - closest`` and a pseudo-normal for :func:`inside_from_ring` to decide.
_RING_CLEAR = 1e-3


def inside_from_ring(
    points: np.ndarray,
    vertices: np.ndarray,
    triangles: np.ndarray,
    triangle: np.ndarray,
    closest: np.ndarray,
    tolerance: float,
) -> np.ndarray:
    """(k,) int8: 1 inside, 0 outside, -1 undecided, from the pseudo-normals of the nearest point's feature.

    On a closed, outward, non-self-intersecting skin, the sign of ``(q - c) . n`` tells inside from
    outside exactly, where ``c`` is the point of the skin nearest to ``q`` and ``n`` the angle-weighted
    pseudo-normal of the feature holding ``c`` (Baerentzen and Aanaes, IEEE TVCG 11 (2005) 243-253): the
    triangle's normal in its interior, the sum of the two unit normals on an edge, the sum of the unit
    normals weighted by their angle at a vertex. :func:`inside_from_nearest` decides the interior; this
    decides the edges and vertices, where it leaves points undecided.

    Rounding puts ``c`` near, not on, its feature, so every vertex and edge of the nearest triangle
    within ``tolerance`` of ``c`` is taken as a feature (none: its interior), and a point is decided only
    when all of them give the same sign with ``|cos| > 1e-3``. Points within ``tolerance`` of the skin
    stay undecided. ``triangles`` may be a crop of the skin: it must hold every triangle that touches a
    point within ``tolerance`` of ``c``.

    Parameters
    ----------
    points, vertices, triangles, triangle, closest
        As in :func:`inside_from_nearest`.
    tolerance : float
        Distance (length) within which ``c`` counts as on an edge or a vertex; well above the rounding of
        ``c`` and well below the triangles' size (:func:`~wovenflow.contact.crop.cropped_query` takes
        1e-9 of its crop box's extent).

    """
    k = len(points)
    state = np.full(k, -1, dtype=np.int8)
    if k == 0 or len(triangles) == 0:
        return state
    tris = triangles[triangle]  # (k, 3)
    corners = vertices[tris]  # (k, 3, 3)
    at_vertex = np.linalg.norm(closest[:, None, :] - corners, axis=2) <= tolerance  # (k, 3)
    a, b = corners, np.roll(corners, -1, axis=1)  # edge j runs from corner j to corner j + 1
    edge = b - a
    length2 = np.einsum("kjd,kjd->kj", edge, edge)
    along = np.clip(np.einsum("kjd,kjd->kj", closest[:, None, :] - a, edge) / np.where(length2 > 0, length2, 1.0), 0, 1)
    on_edge = np.linalg.norm(a + along[..., None] * edge - closest[:, None, :], axis=2) <= tolerance  # (k, 3)
    # triangles around each vertex: a CSR table over the vertices the triangles use
    flat = triangles.ravel()
    order = np.argsort(flat, kind="stable")
    used, start = np.unique(flat[order], return_index=True)
    stop = np.append(start[1:], len(flat))

    def unit(ids: np.ndarray) -> np.ndarray:
        """(r, 3) unit normals of the triangles ``ids`` (zero for a degenerate one)."""
        p = vertices[triangles[ids]]
        normals = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        scale = np.linalg.norm(normals, axis=1)
        return normals / np.where(scale > 0, scale, 1.0)[:, None]

    def ring(ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(owner row, slot in ``flat``) of every triangle corner at each vertex of ``ids``."""
        slot = np.searchsorted(used, ids)  # every corner of a triangle of ``triangles`` is used
        first, last = start[slot], stop[slot]
        counts = last - first
        owner = np.repeat(np.arange(len(ids)), counts)
        return owner, order[np.repeat(first - np.cumsum(counts) + counts, counts) + np.arange(int(counts.sum()))]

    features: list[tuple[np.ndarray, np.ndarray]] = []  # (query row, pseudo-normal (r, 3))
    vq, vj = np.nonzero(at_vertex)
    if len(vq):
        owner, corner = ring(tris[vq, vj])
        t, slot = corner // 3, corner % 3
        p = vertices[triangles[t]]
        here = p[np.arange(len(t)), slot]
        e1 = p[np.arange(len(t)), (slot + 1) % 3] - here
        e2 = p[np.arange(len(t)), (slot + 2) % 3] - here
        cos = np.einsum("ij,ij->i", e1, e2) / np.maximum(np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1), np.finfo(float).tiny)
        weighted = np.arccos(np.clip(cos, -1.0, 1.0))[:, None] * unit(t)
        normal = np.column_stack([np.bincount(owner, weights=weighted[:, d], minlength=len(vq)) for d in range(3)])
        features.append((vq, normal))
    eq, ej = np.nonzero(on_edge)
    if len(eq):
        other = tris[eq, (ej + 1) % 3]
        owner, corner = ring(tris[eq, ej])
        t = corner // 3
        shares = (triangles[t] == other[owner][:, None]).any(axis=1)
        owner, t = owner[shares], t[shares]
        unit_t = unit(t)
        normal = np.column_stack([np.bincount(owner, weights=unit_t[:, d], minlength=len(eq)) for d in range(3)])
        features.append((eq, normal))
    interior = ~(at_vertex.any(axis=1) | on_edge.any(axis=1))
    features.append((np.flatnonzero(interior), unit(triangle[interior])))
    rows = np.concatenate([f[0] for f in features])
    normal = np.concatenate([f[1] for f in features])
    offset = points[rows] - closest[rows]
    side = np.einsum("ij,ij->i", offset, normal)
    reach = np.linalg.norm(offset, axis=1)
    clear = (np.abs(side) > _RING_CLEAR * reach * np.linalg.norm(normal, axis=1)) & (reach > tolerance)
    count = np.bincount(rows, minlength=k)
    out = np.bincount(rows, weights=clear & (side > 0.0), minlength=k) == count
    inn = np.bincount(rows, weights=clear & (side < 0.0), minlength=k) == count
    state[out & (count > 0)] = 0
    state[inn & (count > 0)] = 1
    return state


def signed_distance_and_nearest(
    points: np.ndarray, vertices: np.ndarray, triangles: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(k,) signed distance to a closed outward skin (negative inside) and the nearest triangle (k,) int64."""
    distance, triangle, closest = point_mesh_distances(vertices, triangles, points)
    state = inside_from_nearest(points, vertices, triangles, triangle, closest)
    unsure = np.flatnonzero(state < 0)
    if len(unsure):
        state[unsure] = (winding_numbers(vertices, triangles, points[unsure]) > 0.5).astype(np.int8)
    return np.where(state == 1, -distance, distance), triangle
