"""Tow centerline from plane sections (seed paper, "Tows"): first normal to the major axis, then refined.

Lengths are in the workflow's unit. A centerline is an ordered ``(k, 3)`` polyline of loop centroids that
runs from one tow end to the other; the end points are the centroids of the end profiles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wovenflow.errors import GeometryError
from wovenflow.tows.slicing import Loop, Slicer, plane_basis, points_in_polygon

__all__ = ["EndPlane", "find_end", "initial_centerline", "pick_loop", "resample_polyline", "tangents"]


@dataclass(frozen=True)
class EndPlane:
    """Where a tow ends.

    Attributes
    ----------
    origin, normal : (3,) float64
        The end plane; ``normal`` points out of the tow.
    loop : Loop
        The end profile, lying on the plane.
    kind : str
        ``"cap"`` for a flat cap (a tow clipped by the domain) or ``"trimmed"`` for a rounded end cut
        half an element inside its tip.

    """

    origin: np.ndarray
    normal: np.ndarray
    loop: Loop
    kind: str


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


def _cap_plane(slicer: Slicer, end: np.ndarray, tau: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Find the dominant flat patch of outward faces near the tow end ``end``: ``(origin, normal)``.

    Candidates face within 60 degrees of ``tau`` and lie beyond ``end - spacing`` along it; the patch is
    the largest group of candidates whose normals agree within 2 degrees and whose planes agree within
    ``1e-3 spacing``. ``None`` when no such patch exists.
    """
    tri = slicer.vertices[slicer.faces]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    farea = 0.5 * np.linalg.norm(fn, axis=1)
    unit = fn / np.where(farea[:, None] > 0, 2.0 * farea[:, None], 1.0)
    fc = tri.mean(axis=1)
    cand = np.flatnonzero((unit @ tau > 0.5) & ((fc - end) @ tau > -spacing) & (farea > 0))
    if len(cand) == 0:
        return None
    if len(cand) > 2000:
        cand = cand[np.argsort(-farea[cand])[:2000]]
    n = unit[cand]
    w = farea[cand]
    close = (n @ n.T) > np.cos(np.radians(2.0))
    offset = np.einsum("ij,ij->i", fc[cand], n)
    tol = 1e-3 * spacing
    coplanar = np.abs(offset[:, None] - np.einsum("ij,kj->ik", fc[cand], n)) < tol  # face j on plane of face i
    group = close & coplanar
    best = int(np.argmax(group.astype(np.float64) @ w))
    members = np.flatnonzero(group[best])
    normal = (n[members] * w[members, None]).sum(axis=0)
    normal /= np.linalg.norm(normal)
    origin = (fc[cand][members] * w[members, None]).sum(axis=0) / w[members].sum()
    dev = np.abs((tri[cand][members].reshape(-1, 3) - origin) @ normal).max()
    if dev > tol:
        return None
    return origin, normal


def find_end(slicer: Slicer, end: np.ndarray, inner: np.ndarray, spacing: float, tow: str, label: str) -> EndPlane:
    """Find the tow end beyond centerline point ``end`` (``inner`` is its neighbour towards the middle).

    A flat cap (see :func:`_cap_plane`) that covers the whole section on its plane gives an end profile
    on the cap: the surface is cut ``1e-3 spacing`` inside the cap and the loop projected onto it.
    Otherwise the tow is cut normal to its end direction half an element inside its tip.
    """
    tau = end - inner
    tau = tau / np.linalg.norm(tau)
    tol = 1e-3 * spacing
    cap = _cap_plane(slicer, end, tau, spacing)
    if cap is not None:
        origin, normal = cap
        cut = origin - tol * normal
        loop = pick_loop(slicer.section(cut, normal), cut, normal, end)
        tri = slicer.vertices[slicer.faces]
        fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        on_cap = (np.abs((tri.reshape(-1, 3) - origin) @ normal).reshape(-1, 3).max(axis=1) < tol)
        cap_area = 0.5 * float(np.linalg.norm(fn[on_cap], axis=1).sum())
        if loop is not None and cap_area > 0.9 * loop.area:
            pts = loop.points - np.outer((loop.points - origin) @ normal, normal)
            e1, e2 = plane_basis(normal)
            uv = np.stack([(pts - origin) @ e1, (pts - origin) @ e2], axis=1)
            centroid = loop.centroid - ((loop.centroid - origin) @ normal) * normal
            return EndPlane(origin, normal, Loop(pts, loop.area, centroid, uv, loop.tube_axis, loop.axis_ratio), "cap")
    tip = float(((slicer.vertices - end) @ tau).max())
    origin = end + max(tip - 0.5 * spacing, 0.0) * tau
    loop = pick_loop(slicer.section(origin, tau), origin, tau, end)
    if loop is None:
        raise GeometryError("no section near the tow end", tow=tow, where=label)
    return EndPlane(origin, tau, loop, "trimmed")
