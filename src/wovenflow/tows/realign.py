"""Local tow tangents from closely spaced sections, and profiles re-cut normal to them.

The average of the adjacent centerline segments (the paper's profile normal) is off by about a quarter
of a segment's turning where a straight run enters a bend (7 degrees at 0.2 mm on a 0.4 mm bend). The
centroids of two sections a quarter element either side of a profile give the local direction with a
quarter of that error, whatever the section shape or its twist. End profiles use a one-sided,
second-order difference of sections parallel to the end plane (exact on a straight tow meeting an
oblique cap).
"""

from __future__ import annotations

import numpy as np

from wovenflow.tows.centerline import pick_loop
from wovenflow.tows.ends import EndPlane, reaches_end
from wovenflow.tows.slicing import Loop, Slicer

__all__ = ["MAX_TURN_DEG", "end_tangent", "local_tangent", "realign"]

#: A local tangent further than this from the centerline normal is not trusted (the normal is kept).
MAX_TURN_DEG = 30.0


def _centroid(
    slicer: Slicer, point: np.ndarray, normal: np.ndarray, ends: tuple[EndPlane, ...] = ()
) -> np.ndarray | None:
    """Centroid of the section through ``point``; ``None`` when missing or reaching an end plane."""
    loop = pick_loop(slicer.section(point, normal), point, normal, point)
    if loop is None:
        return None
    return None if reaches_end(loop, ends) else loop.centroid


def _trusted(tangent: np.ndarray | None, guess: np.ndarray) -> np.ndarray:
    if tangent is None or not np.all(np.isfinite(tangent)) or np.linalg.norm(tangent) == 0:
        return guess
    t = tangent / np.linalg.norm(tangent)
    return t if t @ guess >= np.cos(np.radians(MAX_TURN_DEG)) else guess


def local_tangent(
    slicer: Slicer, loop: Loop, point: np.ndarray, normal: np.ndarray, delta: float, ends: tuple[EndPlane, ...]
) -> np.ndarray:
    """Unit tow direction at the profile ``loop`` cut at ``point`` normal to ``normal``.

    A central difference of sections at ``point +- delta normal``; next to an end plane (a section
    that would reach it is spoiled) a one-sided second-order difference from the other side; ``normal``
    when neither works or the result turns more than :data:`MAX_TURN_DEG`.
    """
    ahead = _centroid(slicer, point + delta * normal, normal, ends)
    behind = _centroid(slicer, point - delta * normal, normal, ends)
    if ahead is not None and behind is not None:
        return _trusted(ahead - behind, normal)
    c0 = loop.centroid
    if behind is not None:
        behind2 = _centroid(slicer, point - 2 * delta * normal, normal, ends)
        return _trusted(None if behind2 is None else 3 * c0 - 4 * behind + behind2, normal)
    if ahead is not None:
        ahead2 = _centroid(slicer, point + 2 * delta * normal, normal, ends)
        return _trusted(None if ahead2 is None else -3 * c0 + 4 * ahead - ahead2, normal)
    return normal


def end_tangent(slicer: Slicer, end: EndPlane, guess: np.ndarray, delta: float) -> np.ndarray:
    """Unit tow direction at an end profile, oriented like ``guess`` (``guess`` if unsure)."""
    c0 = end.loop.centroid
    c1 = _centroid(slicer, c0 - delta * end.normal, end.normal)
    c2 = _centroid(slicer, c0 - 2 * delta * end.normal, end.normal)
    if c1 is None or c2 is None:
        return guess
    inward = -3 * c0 + 4 * c1 - c2
    return _trusted(inward if inward @ guess >= 0 else -inward, guess)


def realign(
    slicer: Slicer, points: np.ndarray, normals: np.ndarray, loops: list[Loop], delta: float,
    ends: tuple[EndPlane, ...] = (),
) -> tuple[list[Loop], np.ndarray, int]:
    """Re-cut each interior profile ``k`` (``loops[k - 1]``) normal to its local tangent.

    Returns the loops, the normals of all points (ends unchanged) and how many profiles changed.
    """
    normals = normals.copy()
    out: list[Loop] = []
    changed = 0
    for k, loop in enumerate(loops, start=1):
        t = local_tangent(slicer, loop, points[k], normals[k], delta, ends)
        if t @ normals[k] > 1 - 1e-12:
            out.append(loop)
            continue
        new = pick_loop(slicer.section(points[k], t), points[k], t, points[k])
        if new is None:
            out.append(loop)
            continue
        out.append(new)
        normals[k] = t
        changed += 1
    return out, normals, changed
