"""Where a tow ends: a flat cap (a tow clipped by the domain boundary) or a rounded tip.

Flat caps are found on the surface itself, independently of any centerline direction: the faces are
grouped by plane (normal to 1e-3, offset to ``1e-3 spacing``); a plane group is the cap of an end when
it lies near that end, faces away from the middle of the tow, and covers the whole section cut just
inside it. The end profile is that section projected onto the cap, so it lies on the domain boundary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wovenflow.errors import GeometryError
from wovenflow.tows.centerline import pick_loop
from wovenflow.tows.slicing import Loop, Slicer, plane_basis, polygon_area_centroid

__all__ = ["EndPlane", "Patches", "Plane", "find_end", "flat_patches", "reaches_end", "recut_end"]

#: Plane groups examined as caps of one end (nearest first).
MAX_PATCHES = 32


@dataclass(frozen=True)
class Plane:
    """A group of coplanar faces: ``origin`` (area centroid), unit ``normal`` (outward), ``area``."""

    origin: np.ndarray
    normal: np.ndarray
    area: float


@dataclass(frozen=True)
class Patches:
    """All groups of coplanar faces of a surface: origins (g, 3), unit normals (g, 3), areas (g,)."""

    origins: np.ndarray
    normals: np.ndarray
    areas: np.ndarray

    def plane(self, g: int) -> Plane:
        """Group ``g`` as a :class:`Plane`."""
        return Plane(self.origins[g], self.normals[g], float(self.areas[g]))


@dataclass(frozen=True)
class EndPlane:
    """The end of a tow.

    Attributes
    ----------
    origin, normal : (3,) float64
        The end plane; ``normal`` points out of the tow.
    loop : Loop
        The end profile, lying on the plane.
    kind : str
        ``"cap"`` for a flat cap or ``"trimmed"`` for a rounded end cut half an element inside its tip.

    """

    origin: np.ndarray
    normal: np.ndarray
    loop: Loop
    kind: str


def flat_patches(slicer: Slicer, spacing: float) -> Patches:
    """Group the faces of the surface by plane (normal to 1e-3, offset to ``1e-3 spacing``)."""
    tri = slicer.vertices[slicer.faces]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    double = np.linalg.norm(fn, axis=1)
    ok = double > 0
    unit = fn[ok] / double[ok, None]
    centre = tri[ok].mean(axis=1)
    w = 0.5 * double[ok]
    offset = np.einsum("ij,ij->i", unit, centre)
    tol = 1e-3 * spacing
    key = np.concatenate([np.round(unit * 1e3), np.round(offset / tol)[:, None]], axis=1).astype(np.int64)
    _, group = np.unique(key, axis=0, return_inverse=True)
    group = group.ravel()
    g = int(group.max()) + 1 if len(group) else 0
    area = np.bincount(group, weights=w, minlength=g)
    normals = np.stack([np.bincount(group, weights=w * unit[:, j], minlength=g) for j in range(3)], axis=1)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    origins = np.stack([np.bincount(group, weights=w * centre[:, j], minlength=g) for j in range(3)], axis=1)
    origins /= np.maximum(area, 1e-300)[:, None]
    return Patches(origins, normals, area)


def _cap_loop(slicer: Slicer, plane: Plane, near: np.ndarray, spacing: float, min_area: float) -> Loop | None:
    """The section just inside ``plane`` projected onto it, when the plane's faces cover it."""
    tol = 1e-3 * spacing
    cut = plane.origin - tol * plane.normal
    loop = pick_loop(slicer.section(cut, plane.normal), cut, plane.normal, near)
    if loop is None or loop.area < min_area:
        return None
    tri = slicer.vertices[slicer.faces]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    on = np.abs((tri.reshape(-1, 3) - plane.origin) @ plane.normal).reshape(-1, 3).max(axis=1) < tol
    on &= fn @ plane.normal > 0
    if 0.5 * float(np.linalg.norm(fn[on], axis=1).sum()) < 0.9 * loop.area:
        return None
    n, o = plane.normal, plane.origin
    # project along the tube (exact for a straight tube meeting an oblique cap), else along the normal
    d = loop.tube_axis if loop.tube_axis @ n >= 0 else -loop.tube_axis
    if loop.axis_ratio >= 0.3 or d @ n < 0.2:
        d = n
    pts = loop.points - np.outer((loop.points - o) @ n / (d @ n), d)
    e1, e2 = plane_basis(n)
    uv = np.stack([(pts - o) @ e1, (pts - o) @ e2], axis=1)
    centroid = loop.centroid - ((loop.centroid - o) @ n) / (d @ n) * d
    area = abs(polygon_area_centroid(uv)[0])
    return Loop(pts, area, centroid, uv, loop.tube_axis, loop.axis_ratio)


def find_end(
    slicer: Slicer,
    patches: Patches | None,
    end: np.ndarray,
    inner: np.ndarray,
    middle: np.ndarray,
    spacing: float,
    section_area: float,
    tow: str,
    label: str,
) -> EndPlane:
    """The end of the tow beyond centerline point ``end`` (``inner`` its neighbour towards the middle).

    The nearest flat patch within reach of ``end`` (half the distance to ``middle`` plus one spacing)
    that faces away from ``middle`` and caps a section of at least a quarter of ``section_area`` gives a
    ``"cap"`` end. Otherwise the tow is cut normal to ``end - inner`` half an element inside its tip.
    """
    reach = 0.5 * float(np.linalg.norm(end - middle)) + spacing
    if patches is not None and len(patches.areas):
        dist = np.linalg.norm(patches.origins - end, axis=1)
        facing = np.einsum("ij,ij->i", patches.normals, patches.origins - middle) > 0
        near = np.flatnonzero((dist <= reach) & facing & (patches.areas >= 0.25 * section_area))
        for g in near[np.argsort(dist[near])][:MAX_PATCHES]:
            plane = patches.plane(int(g))
            loop = _cap_loop(slicer, plane, end, spacing, 0.25 * section_area)
            if loop is not None:
                return EndPlane(plane.origin, plane.normal, loop, "cap")
    tau = end - inner
    tau = tau / np.linalg.norm(tau)
    tip = float(((slicer.vertices - end) @ tau).max())
    origin = end + max(tip - 0.5 * spacing, 0.0) * tau
    loop = pick_loop(slicer.section(origin, tau), origin, tau, end)
    if loop is None:
        raise GeometryError("no section near the tow end", tow=tow, where=label)
    return EndPlane(origin, tau, loop, "trimmed")


def recut_end(slicer: Slicer, end: EndPlane, near: np.ndarray, spacing: float, section_area: float) -> EndPlane | None:
    """The end profile on ``end``'s plane, cut from another surface of the same tow (``None`` if none there).

    Used to cut a de-penetrated surface at the end planes found on the tow's own surface: a cap end needs
    the new surface's faces to cover the section there again, a trimmed end takes the loop nearest ``near``.
    """
    if end.kind == "cap":
        loop = _cap_loop(slicer, Plane(end.origin, end.normal, 0.0), near, spacing, 0.25 * section_area)
    else:
        loop = pick_loop(slicer.section(end.origin, end.normal), end.origin, end.normal, near)
    return None if loop is None else EndPlane(end.origin, end.normal, loop, end.kind)


def reaches_end(loop: Loop, ends: tuple[EndPlane, ...]) -> bool:
    """True when the loop touches or crosses an end plane near its end profile (cut short by a cap)."""
    tol = 1e-6 * float(np.sqrt(loop.area))
    for e in ends:
        reach = 1.5 * float(np.linalg.norm(e.loop.points - e.loop.centroid, axis=1).max())
        near = np.linalg.norm(loop.points - e.loop.centroid, axis=1) < reach
        if (((loop.points - e.origin) @ e.normal > -tol) & near).any():
            return True
    return False
