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

__all__ = ["inside_from_nearest", "signed_distance_and_nearest"]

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
