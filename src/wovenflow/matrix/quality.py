"""Shape measures of corner tetrahedra: dihedral angles and the radius ratio."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["dihedral_angles", "quality_report", "radius_ratios"]

_EDGE_PAIRS = np.array([[0, 1, 2, 3], [0, 2, 1, 3], [0, 3, 1, 2], [1, 2, 0, 3], [1, 3, 0, 2], [2, 3, 0, 1]])


def dihedral_angles(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Interior dihedral angles in degrees, shape (m, 6), one per edge.

    For edge (a, b) with opposite corners (c, d), the angle between the faces (a, b, c) and (a, b, d).
    """
    p = points[np.asarray(tets)[:, :4]]
    a, b, c, d = (p[:, _EDGE_PAIRS[:, k]] for k in range(4))  # each (m, 6, 3)
    e = b - a
    e /= np.linalg.norm(e, axis=-1, keepdims=True)
    u = c - a
    v = d - a
    u -= np.einsum("mki,mki->mk", u, e)[..., None] * e
    v -= np.einsum("mki,mki->mk", v, e)[..., None] * e
    cos = np.einsum("mki,mki->mk", u, v) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def radius_ratios(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Normalised radius ratio ``3 r_in / R_circ`` (m,), 1 for the regular tet, 0 for a flat one."""
    p = points[np.asarray(tets)[:, :4]]
    a = p[:, 1] - p[:, 0]
    b = p[:, 2] - p[:, 0]
    c = p[:, 3] - p[:, 0]
    six_v = np.abs(np.einsum("ij,ij->i", np.cross(a, b), c))
    faces = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    area = sum(
        0.5 * np.linalg.norm(np.cross(p[:, f[1]] - p[:, f[0]], p[:, f[2]] - p[:, f[0]]), axis=1) for f in faces
    )
    r_in = six_v / (2.0 * area)
    # circumradius: |a^2 (b x c) + b^2 (c x a) + c^2 (a x b)| / (2 * 6V)
    num = (
        np.einsum("ij,ij->i", a, a)[:, None] * np.cross(b, c)
        + np.einsum("ij,ij->i", b, b)[:, None] * np.cross(c, a)
        + np.einsum("ij,ij->i", c, c)[:, None] * np.cross(a, b)
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        r_circ = np.linalg.norm(num, axis=1) / (2.0 * six_v)
        ratio = np.where(six_v > 0, 3.0 * r_in / r_circ, 0.0)
    return ratio


def quality_report(points: np.ndarray, tets: np.ndarray) -> dict[str, Any]:
    """JSON-able summary: count, min/mean dihedral angle, radius-ratio quantiles and histogram."""
    if not len(tets):
        return {"tets": 0}
    dihedral = dihedral_angles(points, tets)
    ratio = radius_ratios(points, tets)
    counts, edges = np.histogram(ratio, bins=10, range=(0.0, 1.0))
    return {
        "tets": len(tets),
        "min_dihedral_deg": float(dihedral.min()),
        "max_dihedral_deg": float(dihedral.max()),
        "radius_ratio_min": float(ratio.min()),
        "radius_ratio_mean": float(ratio.mean()),
        "radius_ratio_quantiles": {f"q{q:g}": float(np.quantile(ratio, q / 100)) for q in (1, 5, 50)},
        "radius_ratio_histogram": {"edges": edges.round(2).tolist(), "counts": counts.tolist()},
    }
