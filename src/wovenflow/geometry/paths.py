"""Tow centre-line paths for the built-in generators (pure functions of parameters).

Paths are ``(k, 3) float64`` polylines in the workflow unit (mm in the defaults).
"""

from __future__ import annotations

import numpy as np

__all__ = ["cosine_blend_path", "step_path"]


def cosine_blend_path(stations: np.ndarray, heights: np.ndarray, per_segment: int) -> tuple[np.ndarray, np.ndarray]:
    """Smooth undulation through ``heights`` at ``stations``: a half-cosine between neighbours.

    The curve has zero slope at every station (C1), so a tow lies flat over or under each crossing
    and stays flat along floats (equal neighbouring heights).

    Parameters
    ----------
    stations : (s,) float
        Increasing positions along the tow (e.g. crossing positions).
    heights : (s,) float
        Centre-line height at each station.
    per_segment : int
        Points per segment between stations (>= 1).

    Returns
    -------
    t : (k,) float64
        Positions along the tow, ``k = per_segment (s - 1) + 1``.
    z : (k,) float64
        Heights at ``t``.

    """
    stations = np.asarray(stations, dtype=np.float64)
    heights = np.asarray(heights, dtype=np.float64)
    frac = np.arange(per_segment) / per_segment
    t = (stations[:-1, None] + np.diff(stations)[:, None] * frac[None]).ravel()
    blend = 0.5 * (1.0 - np.cos(np.pi * frac))
    z = (heights[:-1, None] + np.diff(heights)[:, None] * blend[None]).ravel()
    return np.append(t, stations[-1]), np.append(z, heights[-1])


def step_path(
    x_start: float,
    x_end: float,
    transitions: list[tuple[float, float, float]],
    z_start: float,
    radius: float,
    spacing: float,
    n_arc: int,
) -> np.ndarray:
    """(k, 2) ``(x, z)`` path that runs horizontally and turns through the thickness at given places.

    Parameters
    ----------
    x_start, x_end : float
        Ends of the path.
    transitions : list of (x, z_from, z_to)
        At ``x`` the path leaves height ``z_from`` with a quarter circle of ``radius``, runs
        vertically, and returns to horizontal at ``z_to`` with another quarter circle; the vertical
        stretch is at exactly ``x``. Sorted by ``x``, at least ``2 radius`` apart.
    z_start : float
        Height before the first transition.
    radius : float
        Bend radius (centre line) of every turn; ``|z_to - z_from| >= 2 radius``.
    spacing : float
        Target point spacing on straight stretches.
    n_arc : int
        Points per quarter circle (>= 2).

    Returns
    -------
    (k, 2) float64
        ``x`` non-decreasing, no two consecutive points equal.

    """
    pts: list[np.ndarray] = []

    def line(p0: tuple[float, float], p1: tuple[float, float]) -> None:
        length = float(np.hypot(p1[0] - p0[0], p1[1] - p0[1]))
        n = max(int(np.ceil(length / spacing)), 1)
        f = np.arange(n) / n
        pts.append(np.stack([p0[0] + (p1[0] - p0[0]) * f, p0[1] + (p1[1] - p0[1]) * f], axis=1))

    def arc(centre: tuple[float, float], a0: float, a1: float) -> None:
        a = np.linspace(a0, a1, n_arc)[:-1]
        pts.append(np.stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)], axis=1))

    cur = (x_start, z_start)
    r = radius
    for x, z_from, z_to in transitions:
        down = z_to < z_from
        s = -1.0 if down else 1.0
        line(cur, (x - r, z_from))
        # first quarter: from horizontal (+x) to vertical, centre at (x - r, z_from + s r)
        arc((x - r, z_from + s * r), -s * 0.5 * np.pi, 0.0)
        line((x, z_from + s * r), (x, z_to - s * r))
        # second quarter: from vertical back to +x, centre at (x + r, z_to - s r)
        arc((x + r, z_to - s * r), np.pi, np.pi - s * 0.5 * np.pi)
        cur = (x + r, z_to)
    line(cur, (x_end, cur[1]))
    pts.append(np.array([[x_end, cur[1]]]))
    return np.concatenate(pts)
