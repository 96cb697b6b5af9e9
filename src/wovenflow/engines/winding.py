"""Adapter for libigl: fast generalized winding numbers and point-to-mesh distances.

The only module of wovenflow that imports ``igl``. Winding numbers are robust inside tests: a point inside
a closed, outward surface has winding number 1, outside 0, and a surface with small holes still gives
values close to 0 or 1 away from the holes. Every call runs in bounded batches of query points so the
memory use stays flat for large queries; dtypes are explicit (float64 points, int64 triangles).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wovenflow.errors import EngineError

__all__ = ["point_mesh_distances", "winding_numbers"]


def _igl() -> Any:
    try:
        import igl
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise EngineError("libigl is not installed: `pip install libigl`") from exc
    return igl


def _prepare(vertices: np.ndarray, faces: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    q = np.ascontiguousarray(points, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise EngineError(f"vertices must have shape (n, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise EngineError(f"faces must have shape (m, 3), got {f.shape}")
    if q.ndim != 2 or q.shape[1] != 3:
        raise EngineError(f"points must have shape (k, 3), got {q.shape}")
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise EngineError(f"face index out of range [0, {len(v)}): [{f.min()}, {f.max()}]")
    return v, f, q


def winding_numbers(
    vertices: np.ndarray, faces: np.ndarray, points: np.ndarray, batch: int = 200_000
) -> np.ndarray:
    """Generalized winding number of a triangle surface at query points (libigl, fast approximation).

    Parameters
    ----------
    vertices : (n, 3) float
        Surface vertices (any length unit).
    faces : (m, 3) int
        Triangles, outward (counter-clockwise seen from outside).
    points : (k, 3) float
        Query points.
    batch : int
        Largest number of query points passed to libigl at once.

    Returns
    -------
    (k,) float64
        About 1 inside, 0 outside a closed outward surface (-1 inside an inward one); 0.5 on it.

    """
    v, f, q = _prepare(vertices, faces, points)
    out = np.zeros(len(q), dtype=np.float64)
    if len(q) == 0 or len(f) == 0:
        return out
    igl = _igl()
    step = max(int(batch), 1)
    for start in range(0, len(q), step):
        chunk = q[start : start + step]
        out[start : start + len(chunk)] = np.asarray(igl.fast_winding_number(v, f, chunk), dtype=np.float64)
    return out


def point_mesh_distances(
    vertices: np.ndarray, faces: np.ndarray, points: np.ndarray, batch: int = 200_000
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unsigned distance from query points to a triangle surface (libigl AABB tree).

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    points : (k, 3) float
    batch : int
        Largest number of query points passed to libigl at once.

    Returns
    -------
    distance : (k,) float64
        Euclidean distance to the nearest triangle (``inf`` when the surface has no triangles).
    triangle : (k,) int64
        Index of the nearest triangle (-1 when there is none).
    closest : (k, 3) float64
        The nearest point on the surface.

    """
    v, f, q = _prepare(vertices, faces, points)
    k = len(q)
    if len(f) == 0:
        return np.full(k, np.inf), np.full(k, -1, dtype=np.int64), np.full((k, 3), np.nan)
    distance = np.zeros(k, dtype=np.float64)
    triangle = np.zeros(k, dtype=np.int64)
    closest = np.zeros((k, 3), dtype=np.float64)
    if k == 0:
        return distance, triangle, closest
    igl = _igl()
    step = max(int(batch), 1)
    for start in range(0, k, step):
        chunk = q[start : start + step]
        sq, idx, cp = igl.point_mesh_squared_distance(chunk, v, f)
        stop = start + len(chunk)
        distance[start:stop] = np.sqrt(np.maximum(np.asarray(sq, dtype=np.float64), 0.0))
        triangle[start:stop] = np.asarray(idx, dtype=np.int64)
        closest[start:stop] = np.asarray(cp, dtype=np.float64)
    return distance, triangle, closest
