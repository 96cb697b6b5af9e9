"""Perimeter seeds of a profile (seed paper, figure 7a).

In the profile's local frame (``u`` along axis 2, ``v`` along axis 3, origin at the centroid) the loop is
split at its crossings with the four half-axes ``+u, +v, -u, -v`` into four quadrant arcs; each arc gets
``q = seeds / 4`` seeds uniformly spaced by arc length. Seed 0 is the ``+u`` crossing and the seeds run
counter-clockwise about axis 1, so seeds correspond from profile to profile and the sweep cannot twist.
"""

from __future__ import annotations

import numpy as np

from wovenflow.errors import GeometryError

__all__ = ["local_uv", "seed_profile"]


def local_uv(points: np.ndarray, centroid: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """(k, 2) coordinates of (k, 3) ``points`` along axes 2 and 3 of the frame ``axes`` (3, 3)."""
    d = points - centroid
    return np.stack([d @ axes[1], d @ axes[2]], axis=1)


def _ray_hit(uv: np.ndarray, s: np.ndarray, direction: int) -> float:
    """Arc-length parameter of the farthest crossing of the closed polygon with half-axis ``direction``.

    ``direction`` 0: +u, 1: +v, 2: -u, 3: -v. Returns ``nan`` when the half-axis misses the polygon.
    """
    comp = direction % 2  # coordinate along the ray
    other = 1 - comp
    sign = 1.0 if direction < 2 else -1.0
    a = uv
    b = np.roll(uv, -1, axis=0)
    oa, ob = a[:, other], b[:, other]
    straddle = (oa > 0) != (ob > 0)
    if not straddle.any():
        return float("nan")
    idx = np.flatnonzero(straddle)
    t = oa[idx] / (oa[idx] - ob[idx])
    along = sign * (a[idx, comp] + t * (b[idx, comp] - a[idx, comp]))
    keep = along > 0
    if not keep.any():
        return float("nan")
    j = int(np.argmax(np.where(keep, along, -np.inf)))
    seg = np.diff(s)
    return float(s[idx[j]] + t[j] * seg[idx[j]])


def seed_profile(points: np.ndarray, centroid: np.ndarray, axes: np.ndarray, seeds: int, tow: str, where: str) -> np.ndarray:
    """Seeds (seeds, 3) on the closed loop ``points`` (k, 3); see the module docstring.

    Raises
    ------
    GeometryError
        The centroid is outside the profile, or the four half-axis crossings are not in
        counter-clockwise order (a profile too irregular for four quadrants).

    """
    if seeds % 4 or seeds < 8:
        raise GeometryError(f"perimeter_seeds must be a multiple of 4 and >= 8, got {seeds}", tow=tow, where=where)
    uv = local_uv(points, centroid, axes)
    x, y = uv[:, 0], uv[:, 1]
    if 0.5 * (x * np.roll(y, -1) - np.roll(x, -1) * y).sum() < 0:
        points, uv = points[::-1], uv[::-1]
    closed3 = np.concatenate([points, points[:1]])
    closed2 = np.concatenate([uv, uv[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed2, axis=0), axis=1))])
    perimeter = s[-1]
    hits = np.array([_ray_hit(closed2[:-1], s, d) for d in range(4)])
    if np.isnan(hits).any():
        raise GeometryError("a local axis misses the profile (centroid outside it?)", tow=tow, where=where)
    rel = np.mod(hits - hits[0], perimeter)
    rel[0] = 0.0
    if not (rel[0] < rel[1] < rel[2] < rel[3] < perimeter):
        raise GeometryError("the profile's quadrant split points are out of order", tow=tow, where=where)
    q = seeds // 4
    bounds = np.append(rel, perimeter)
    frac = np.arange(q) / q
    target = (bounds[:-1, None] + frac[None, :] * np.diff(bounds)[:, None]).ravel()
    target = np.mod(target + hits[0], perimeter)
    return np.stack([np.interp(target, s, closed3[:, j]) for j in range(3)], axis=1)


def area_preserving_offset(seeds_uv: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Move counter-clockwise seed polygons (p, P, 2) along their vertex normals to enclose ``target`` (p,).

    Seeds on a convex profile cut its curved arcs by chords, so the seeded polygon encloses less than the
    profile (about 1 % at 40 seeds on a 12:1 ellipse). Each polygon is offset by one distance ``delta``
    (outward positive), solved from ``A(delta) = A0 + A1 delta + A2 delta^2 = target`` exactly.

    Returns
    -------
    moved : (p, P, 2) float64
    delta : (p,) float64
        The offsets (length unit), typically a few thousandths of the profile width.

    """
    s = seeds_uv
    tangent = np.roll(s, -1, axis=1) - np.roll(s, 1, axis=1)
    normal = np.stack([tangent[..., 1], -tangent[..., 0]], axis=-1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)

    def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]).sum(axis=1) * 0.5

    s1, n1 = np.roll(s, -1, axis=1), np.roll(normal, -1, axis=1)
    a0 = cross(s, s1)
    a1 = cross(s, n1) + cross(normal, s1)
    a2 = cross(normal, n1)
    c = a0 - target
    linear = -c / a1
    disc = np.maximum(a1 * a1 - 4 * a2 * c, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        root = (-a1 + np.sqrt(disc)) / (2 * a2)
    delta = np.where(np.abs(a2) * np.abs(linear) < 1e-9 * np.abs(a1), linear, root)
    delta = np.where(np.isfinite(delta), delta, linear)
    return s + delta[:, None, None] * normal, delta
