"""Quadratic (C3D10) tetrahedra from corner tets, with shared straight midside nodes."""

from __future__ import annotations

import numpy as np

from wovenflow.data.elements import TET10_EDGES

__all__ = ["quadratic_tets"]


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
