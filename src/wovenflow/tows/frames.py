"""Material frames of tow profiles.

Axis 1 is the profile normal, axis 2 the profile's major axis (PCA of its area), axis 3 = axis 1 x
axis 2; signs and the choice of axis 2 are continuous along the tow.
"""

from __future__ import annotations

import numpy as np

from wovenflow.tows.slicing import plane_basis

__all__ = ["ANISOTROPY_MIN", "MAX_TURN_DEG", "profile_frames", "section_major_axis"]

#: Below this anisotropy ``(l1 - l2) / (l1 + l2)`` of the area moments the PCA axis is not trusted and
#: axis 2 is carried over (parallel transport) from the neighbouring profile.
ANISOTROPY_MIN = 0.05
#: A PCA axis turning more than this from the transported one between neighbours is not trusted either.
MAX_TURN_DEG = 30.0


def section_major_axis(points: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, float]:
    """Major axis (3,) and anisotropy in [0, 1] of a closed planar loop (k, 3) from its area moments.

    The loop is projected on the plane normal to ``normal``; the axis is a unit vector in that plane
    (sign arbitrary).
    """
    e1, e2 = plane_basis(normal)
    x = points @ e1
    y = points @ e2
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    area = 0.5 * c.sum()
    if abs(area) < 1e-300:
        return e1, 0.0
    cx = ((x + xn) * c).sum() / (6 * area)
    cy = ((y + yn) * c).sum() / (6 * area)
    ixx = (c * (x * x + x * xn + xn * xn)).sum() / 12 - area * cx * cx
    iyy = (c * (y * y + y * yn + yn * yn)).sum() / 12 - area * cy * cy
    ixy = (c * (x * yn + 2 * x * y + 2 * xn * yn + xn * y)).sum() / 24 - area * cx * cy
    cov = np.array([[ixx, ixy], [ixy, iyy]]) * np.sign(area)
    lam, vec = np.linalg.eigh(cov)
    major = vec[:, 1]
    aniso = float((lam[1] - lam[0]) / max(lam[1] + lam[0], 1e-300))
    return major[0] * e1 + major[1] * e2, aniso


def _transport(axis: np.ndarray, normal: np.ndarray) -> np.ndarray:
    a = axis - (axis @ normal) * normal
    norm = np.linalg.norm(a)
    if norm < 1e-9:
        a = plane_basis(normal)[0]
        norm = 1.0
    return a / norm


def _reference_axis(normal: np.ndarray) -> np.ndarray:
    """Return a deterministic in-plane axis: the global axis most normal to ``normal``, projected."""
    ref = np.eye(3)[int(np.argmin(np.abs(normal)))]
    return _transport(ref, normal)


def profile_frames(normals: np.ndarray, loops: list[np.ndarray]) -> tuple[np.ndarray, dict[str, int]]:
    """Right-handed frames (p, 3, 3) (rows axes 1, 2, 3) for profiles with unit ``normals`` (p, 3).

    Axis 2 is the PCA major axis of each loop when the loop is anisotropic enough and the axis turns at
    most :data:`MAX_TURN_DEG` from the neighbour's; otherwise the neighbour's axis 2, transported. Its sign
    follows the neighbour; the first trusted axis 2 gets its largest global component positive.

    Returns
    -------
    axes : (p, 3, 3) float64
    counts : dict
        ``{"pca": n_trusted, "transported": n_carried}``.

    """
    p = len(normals)
    major = np.zeros((p, 3))
    aniso = np.zeros(p)
    for i in range(p):
        major[i], aniso[i] = section_major_axis(loops[i], normals[i])
    trusted = aniso >= ANISOTROPY_MIN
    start = int(np.argmax(aniso)) if not trusted.any() else int(np.flatnonzero(trusted)[0])
    seed = major[start] if trusted.any() else _reference_axis(normals[start])
    if seed[np.argmax(np.abs(seed))] < 0:
        seed = -seed
    axis2 = np.zeros((p, 3))
    axis2[start] = _transport(seed, normals[start])
    used = 0
    cos_max = np.cos(np.radians(MAX_TURN_DEG))
    for order in (range(start + 1, p), range(start - 1, -1, -1)):
        step = 1 if order.step > 0 else -1
        for i in order:
            carried = _transport(axis2[i - step], normals[i])
            cand = major[i] if major[i] @ carried >= 0 else -major[i]
            if trusted[i] and cand @ carried >= cos_max:
                axis2[i] = _transport(cand, normals[i])
                used += 1
            else:
                axis2[i] = carried
    used += int(trusted[start])
    axes = np.empty((p, 3, 3))
    axes[:, 0] = normals
    axes[:, 1] = axis2
    axes[:, 2] = np.cross(normals, axis2)
    axes[:, 2] /= np.linalg.norm(axes[:, 2], axis=1, keepdims=True)
    return axes, {"pca": used, "transported": p - used}
