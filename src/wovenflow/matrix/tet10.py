"""Quadratic (C3D10) tetrahedra from corner tets, with shared straight midside nodes."""

from __future__ import annotations

import numpy as np

from wovenflow.data.elements import TET10_EDGES

__all__ = ["EDGE_NODE", "quadratic_tets", "tet10_volumes"]


def quadratic_tets(points: np.ndarray, tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Add one midside node per unique edge.

    Parameters
    ----------
    points : (n, 3) float64
        Corner coordinates.
    tets : (m, 4) int64
        Positive-volume corner tets.

    Returns
    -------
    nodes : (n + e, 3) float64
        The input points first (ids unchanged), then the ``e`` edge midpoints.
    tets10 : (m, 10) int64
        Corners 0-3 as given; nodes 4-9 on edges (0,1) (1,2) (2,0) (0,3) (1,3) (2,3), shared between
        every tet that holds the edge.

    """
    tets = np.asarray(tets, dtype=np.int64)
    edges = np.sort(tets[:, TET10_EDGES].reshape(-1, 2), axis=1)
    n = int(edges.max(initial=0)) + 1
    if n < 2**31:  # encode the pair in one int64: a fast 1-D unique
        codes, inverse = np.unique(edges[:, 0] * n + edges[:, 1], return_inverse=True)
        unique = np.stack([codes // n, codes % n], axis=1)
    else:
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    mids = 0.5 * (points[unique[:, 0]] + points[unique[:, 1]])
    nodes = np.concatenate([np.asarray(points, dtype=np.float64), mids])
    tets10 = np.concatenate([tets, len(points) + inverse.reshape(-1, 6)], axis=1)
    return nodes, tets10


#: ``EDGE_NODE[i, j]``: local C3D10 node on the edge between corners i and j (-1 on the diagonal).
EDGE_NODE = np.full((4, 4), -1, dtype=np.int64)
for _k, (_a, _b) in enumerate(TET10_EDGES):
    EDGE_NODE[_a, _b] = EDGE_NODE[_b, _a] = 4 + _k

# Degree-3 rule on the unit tet (Stroud T3-3, one negative weight); det J of a C3D10 is cubic.
_QP = np.array([[0.25, 0.25, 0.25], [0.5, 1 / 6, 1 / 6], [1 / 6, 0.5, 1 / 6], [1 / 6, 1 / 6, 0.5], [1 / 6, 1 / 6, 1 / 6]])
_QW = np.array([-4 / 5, 9 / 20, 9 / 20, 9 / 20, 9 / 20]) / 6.0


def _shape_gradients(xi: np.ndarray) -> np.ndarray:
    """(q, 10, 3) derivatives of the C3D10 shape functions at local points ``xi`` (q, 3)."""
    r, s, t = xi[:, 0], xi[:, 1], xi[:, 2]
    u = 1.0 - r - s - t
    z = np.zeros_like(r)
    # corner 0 at (0,0,0) with L0 = u, corners 1, 2, 3 at r, s, t
    d = np.stack(
        [
            np.stack([1 - 4 * u] * 3, axis=-1),
            np.stack([4 * r - 1, z, z], axis=-1),
            np.stack([z, 4 * s - 1, z], axis=-1),
            np.stack([z, z, 4 * t - 1], axis=-1),
            np.stack([4 * (u - r), -4 * r, -4 * r], axis=-1),
            np.stack([4 * s, 4 * r, z], axis=-1),
            np.stack([-4 * s, 4 * (u - s), -4 * s], axis=-1),
            np.stack([-4 * t, -4 * t, 4 * (u - t)], axis=-1),
            np.stack([4 * t, z, 4 * r], axis=-1),
            np.stack([z, 4 * t, 4 * s], axis=-1),
        ],
        axis=1,
    )
    return d


def tet10_volumes(nodes: np.ndarray, tets10: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Volumes of (possibly curved) C3D10 tets and the smallest Jacobian determinant sampled.

    Parameters
    ----------
    nodes : (n, 3) float64
        Node coordinates.
    tets10 : (m, 10) int64
        C3D10 connectivity (corners 0-3, midside nodes 4-9 on the edges of ``TET10_EDGES``).

    Returns
    -------
    volumes : (m,) float64
        Exact for straight or curved edges (det J is cubic; the rule is of degree 3).
    min_detj : (m,) float64
        Smallest det J over the quadrature points and the corners (positive for a valid element).

    """
    x = nodes[np.asarray(tets10, dtype=np.int64)]  # (m, 10, 3)
    corners = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    grads = _shape_gradients(np.concatenate([_QP, corners]))  # (9, 10, 3)
    jac = np.einsum("mai,qaj->mqij", x, grads)
    det = np.linalg.det(jac)
    return det[:, : len(_QP)] @ _QW, det.min(axis=1)

