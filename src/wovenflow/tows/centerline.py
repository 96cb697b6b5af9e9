"""Tow centerline from plane sections (seed paper, "Tows"): first normal to the major axis, then refined.

Lengths are in the workflow's unit. A centerline is an ordered ``(k, 3)`` polyline of loop centroids that
runs from one tow end to the other; the end points are the centroids of the end profiles.
"""

from __future__ import annotations

import numpy as np

from wovenflow.errors import GeometryError
from wovenflow.tows.slicing import Loop, Slicer, plane_basis, points_in_polygon

__all__ = ["initial_centerline", "pick_loop", "resample_polyline", "tangents"]


def pick_loop(loops: list[Loop], origin: np.ndarray, normal: np.ndarray, predicted: np.ndarray | None) -> Loop | None:
    """Return the loop of a section that belongs to the tow at ``predicted``.

    The loop containing the predicted point (projected on the plane) wins, else the loop whose centroid is
    nearest to it; with no prediction the largest loop. ``None`` when there is no loop.
    """
    if not loops:
        return None
    if predicted is None or len(loops) == 1:
        return max(loops, key=lambda lp: lp.area) if predicted is None else loops[0]
    e1, e2 = plane_basis(normal)
    q = np.asarray(predicted) - np.asarray(origin)
    quv = np.array([[q @ e1, q @ e2]])
    inside = [lp for lp in loops if points_in_polygon(quv, lp.uv)[0]]
    if inside:
        return min(inside, key=lambda lp: lp.area)
    return min(loops, key=lambda lp: float(np.linalg.norm(lp.centroid - predicted)))


def tangents(points: np.ndarray) -> np.ndarray:
    """(k, 3) unit tangents of a polyline: the average of the adjacent unit segment vectors."""
    seg = np.diff(points, axis=0)
    seg = seg / np.linalg.norm(seg, axis=1, keepdims=True)
    t = np.empty_like(points)
    t[0], t[-1] = seg[0], seg[-1]
    t[1:-1] = seg[:-1] + seg[1:]
    return t / np.linalg.norm(t, axis=1, keepdims=True)


def resample_polyline(points: np.ndarray, count: int) -> np.ndarray:
    """``count`` points uniformly spaced by arc length along a polyline (ends kept)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.linspace(0.0, s[-1], count)
    return np.stack([np.interp(target, s, points[:, j]) for j in range(3)], axis=1)


def initial_centerline(slicer: Slicer, axis: np.ndarray, spacing: float, tow: str) -> np.ndarray:
    """Centroids of sections normal to ``axis`` at about ``spacing`` apart, ordered along ``axis``.

    Each plane takes the loop nearest to the previous centroid. Raises GeometryError when fewer than two
    planes cut the tow.
    """
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    proj = slicer.vertices @ axis
    lo, hi = float(proj.min()), float(proj.max())
    count = max(4, int(np.ceil((hi - lo) / spacing)))
    offsets = lo + (np.arange(count) + 0.5) * (hi - lo) / count
    centre = slicer.vertices.mean(axis=0)
    centre = centre - (centre @ axis) * axis
    out: list[np.ndarray] = []
    previous: np.ndarray | None = None
    for off in offsets:
        origin = centre + off * axis
        loop = pick_loop(slicer.section(origin, axis), origin, axis, previous)
        if loop is None:
            continue
        out.append(loop.centroid)
        previous = loop.centroid
    if len(out) < 2:
        raise GeometryError(f"only {len(out)} section(s) normal to the major axis cut the tow", tow=tow)
    return np.asarray(out)
