"""Tiny canonical swept-hex tow meshes (elliptic cylinders and boxes) for tests and examples.

Both builders return a :class:`~wovenflow.data.TowMesh` with C3D8 connectivity in the order of
:mod:`wovenflow.data.elements` (positive Jacobians), outward skin faces, one orthonormal right-handed
orientation per element (axis 1 along the tow) and the section data (centroids, frames, perimeter seeds).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wovenflow.data.surfaces import TowSurface
from wovenflow.data.towmesh import TowMesh

__all__ = ["box_tow_mesh", "cylinder_tow_mesh", "section_frame", "skin_surface"]


def section_frame(axis: Sequence[float], up: Sequence[float] = (0.0, 0.0, 1.0)) -> np.ndarray:
    """(3, 3) rows ``e1`` (along ``axis``), ``e2`` (width), ``e3`` (thickness, closest to ``up``).

    Right-handed: ``e2 x e3 = e1``. For ``axis = x`` and ``up = z``: ``e2 = y``, ``e3 = z``.
    """
    e1 = np.asarray(axis, dtype=np.float64)
    e1 = e1 / np.linalg.norm(e1)
    u = np.asarray(up, dtype=np.float64)
    e3 = u - e1 * (u @ e1)
    if np.linalg.norm(e3) < 1e-9:
        e3 = np.array([1.0, 0.0, 0.0]) - e1 * e1[0]
    e3 = e3 / np.linalg.norm(e3)
    e2 = np.cross(e3, e1)
    return np.stack([e1, e2, e3])


def _square_loop(k: int) -> np.ndarray:
    """Counter-clockwise boundary loop of a (k+1) x (k+1) grid as (4k, 2) integer (i, j) pairs."""
    bottom = [(i, 0) for i in range(k)]
    right = [(k, j) for j in range(k)]
    top = [(i, k) for i in range(k, 0, -1)]
    left = [(0, j) for j in range(k, 0, -1)]
    return np.array(bottom + right + top + left, dtype=np.int64)


def _disc_section(n_around: int, n_radial: int, core: float = 0.45) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All-quad O-grid of the unit disc: ``(points (q, 2), quads (c, 4) CCW, outer_quads (n_around,))``.

    A central (k x k) square block (k = n_around / 4) and ``n_radial`` rings out to the unit circle; the
    last ``n_around`` points are the perimeter loop (counter-clockwise) and ``outer_quads`` are the quads
    whose edge 1-2 lies on it.
    """
    k = n_around // 4
    grid = np.stack(np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij"), axis=-1).reshape(-1, 2)
    grid_xy = core * (2.0 * grid / k - 1.0)
    gid = (grid[:, 0] * (k + 1) + grid[:, 1]).reshape(k + 1, k + 1)
    quads = [
        np.stack([gid[:-1, :-1], gid[1:, :-1], gid[1:, 1:], gid[:-1, 1:]], axis=-1).reshape(-1, 4)
    ]
    loop = _square_loop(k)
    inner_ids = gid[loop[:, 0], loop[:, 1]]
    inner_xy = grid_xy[inner_ids]
    angle = np.arctan2(inner_xy[:, 1], inner_xy[:, 0])
    outer_xy = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    points = [grid_xy]
    base = len(grid_xy)
    previous = inner_ids
    nxt = np.roll(np.arange(n_around), -1)
    for r in range(1, n_radial + 1):
        t = r / n_radial
        points.append((1.0 - t) * inner_xy + t * outer_xy)
        ring = base + (r - 1) * n_around + np.arange(n_around)
        quads.append(np.stack([previous, ring, ring[nxt], previous[nxt]], axis=1))
        previous = ring
    all_quads = np.concatenate(quads).astype(np.int64)
    outer = np.arange(len(all_quads) - n_around, len(all_quads), dtype=np.int64)
    return np.concatenate(points), all_quads, outer


def _sweep(
    section_points: np.ndarray,
    section_quads: np.ndarray,
    stations: np.ndarray,
    lateral_faces: Sequence[tuple[np.ndarray, int]],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Sweep a quad section through stations: ``(nodes, hexahedra, skin_element, skin_face)``.

    ``section_points`` (q, 2) map through ``stations`` (p, 3, 3) rows ``[origin, e2-vector, e3-vector]``
    (the e2/e3 rows carry the semi-axes). ``lateral_faces`` lists (section-quad ids, local hex face id).
    """
    q = len(section_points)
    p = len(stations)
    nodes = (
        stations[:, None, 0, :]
        + section_points[None, :, 0, None] * stations[:, None, 1, :]
        + section_points[None, :, 1, None] * stations[:, None, 2, :]
    ).reshape(-1, 3)
    segs = np.arange(p - 1, dtype=np.int64)
    bottom = segs[:, None, None] * q + section_quads[None, :, :]
    hexahedra = np.concatenate([bottom, bottom + q], axis=2).reshape(-1, 8)
    c = len(section_quads)
    elements, faces = [], []
    for quad_ids, local in lateral_faces:
        ids = (segs[:, None] * c + np.asarray(quad_ids, dtype=np.int64)[None, :]).ravel()
        elements.append(ids)
        faces.append(np.full(len(ids), local, dtype=np.int64))
    elements.append(np.arange(c, dtype=np.int64))
    faces.append(np.zeros(c, dtype=np.int64))
    elements.append((p - 2) * c + np.arange(c, dtype=np.int64))
    faces.append(np.ones(c, dtype=np.int64))
    return nodes, hexahedra, np.concatenate(elements), np.concatenate(faces)


def cylinder_tow_mesh(
    radius_a: float,
    radius_b: float,
    length: float,
    axis: Sequence[float] = (1.0, 0.0, 0.0),
    center: Sequence[float] = (0.0, 0.0, 0.0),
    n_around: int = 16,
    n_radial: int = 2,
    n_along: int = 10,
    name: str = "tow",
    role: str = "tow",
    up: Sequence[float] = (0.0, 0.0, 1.0),
) -> TowMesh:
    """Structured hex mesh of a straight elliptic cylinder (an O-grid section swept along a line).

    Parameters
    ----------
    radius_a, radius_b : float
        Semi-axes of the ellipse along ``e2`` (width) and ``e3`` (thickness, toward ``up``); length unit.
    length : float
        Length along ``axis``; the tow spans ``center +- length/2 * axis``.
    n_around : int
        Perimeter nodes per section (a multiple of 4).
    n_radial : int
        Rings of quads between the square core and the perimeter.
    n_along : int
        Segments along the axis (``n_along + 1`` sections).

    Returns
    -------
    TowMesh
        ``n_along * ((n_around/4)**2 + n_radial * n_around)`` hexahedra; the skin is the lateral surface
        plus both end caps. The volume tends to ``pi a b L`` as ``n_around`` grows.
    """
    if n_around < 4 or n_around % 4:
        raise ValueError(f"n_around must be a positive multiple of 4, got {n_around}")
    if n_radial < 1 or n_along < 1:
        raise ValueError(f"n_radial and n_along must be >= 1, got {n_radial}, {n_along}")
    frame = section_frame(axis, up)
    c0 = np.asarray(center, dtype=np.float64)
    points, quads, outer = _disc_section(n_around, n_radial)
    t = np.linspace(-0.5 * length, 0.5 * length, n_along + 1)
    origins = c0[None, :] + t[:, None] * frame[0][None, :]
    stations = np.stack(
        [origins, np.broadcast_to(radius_a * frame[1], origins.shape), np.broadcast_to(radius_b * frame[2], origins.shape)],
        axis=1,
    )
    nodes, hexahedra, skin_element, skin_face = _sweep(points, quads, stations, [(outer, 3)])
    perimeter = points[-n_around:]
    seeds = (
        origins[:, None, :]
        + perimeter[None, :, 0, None] * radius_a * frame[1]
        + perimeter[None, :, 1, None] * radius_b * frame[2]
    )
    return _straight_tow(name, role, nodes, hexahedra, skin_element, skin_face, frame, origins, seeds,
                         {"generator": "cylinder_tow_mesh", "radius_a": radius_a, "radius_b": radius_b, "length": length})


def box_tow_mesh(
    lower: Sequence[float],
    upper: Sequence[float],
    divisions: Sequence[int] = (4, 4, 2),
    axis: int = 0,
    name: str = "tow",
    role: str = "tow",
) -> TowMesh:
    """Structured hex mesh of an axis-aligned box ``[lower, upper]``, fiber along coordinate ``axis``.

    ``divisions`` are the hex counts along x, y, z. Every boundary face is a skin face; the sections are
    the grid planes normal to ``axis``. Volume is exactly ``prod(upper - lower)``.
    """
    lo = np.asarray(lower, dtype=np.float64)
    hi = np.asarray(upper, dtype=np.float64)
    if not np.all(hi > lo):
        raise ValueError(f"upper {hi.tolist()} must exceed lower {lo.tolist()}")
    nx, ny, nz = (int(d) for d in divisions)
    xs, ys, zs = (np.linspace(lo[i], hi[i], n + 1) for i, n in enumerate((nx, ny, nz)))
    grid = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1)
    nodes = grid.reshape(-1, 3)
    ids = np.arange(len(nodes), dtype=np.int64).reshape(nx + 1, ny + 1, nz + 1)
    corner = [
        ids[:-1, :-1, :-1], ids[1:, :-1, :-1], ids[1:, 1:, :-1], ids[:-1, 1:, :-1],
        ids[:-1, :-1, 1:], ids[1:, :-1, 1:], ids[1:, 1:, 1:], ids[:-1, 1:, 1:],
    ]
    hexahedra = np.stack(corner, axis=-1).reshape(-1, 8)
    eid = np.arange(len(hexahedra), dtype=np.int64).reshape(nx, ny, nz)
    sides = [
        (eid[0], 5), (eid[-1], 3), (eid[:, 0], 2), (eid[:, -1], 4), (eid[:, :, 0], 0), (eid[:, :, -1], 1),
    ]
    skin_element = np.concatenate([s.ravel() for s, _ in sides])
    skin_face = np.concatenate([np.full(s.size, f, dtype=np.int64) for s, f in sides])
    e = np.eye(3)
    frame = np.stack([e[axis], e[(axis + 1) % 3], e[(axis + 2) % 3]])
    count = (nx, ny, nz)[axis]
    stations = np.linspace(lo[axis], hi[axis], count + 1)
    centroids = np.broadcast_to((lo + hi) / 2.0, (count + 1, 3)).copy()
    centroids[:, axis] = stations
    b1, b2 = (axis + 1) % 3, (axis + 2) % 3
    corners = np.array([[lo[b1], lo[b2]], [hi[b1], lo[b2]], [hi[b1], hi[b2]], [lo[b1], hi[b2]]])
    seeds = np.zeros((count + 1, 4, 3))
    seeds[:, :, axis] = stations[:, None]
    seeds[:, :, b1] = corners[None, :, 0]
    seeds[:, :, b2] = corners[None, :, 1]
    return _straight_tow(name, role, nodes, hexahedra, skin_element, skin_face, frame, centroids, seeds,
                         {"generator": "box_tow_mesh"})


def skin_surface(mesh: TowMesh) -> TowSurface:
    """The closed outward skin of a tow mesh as a :class:`~wovenflow.data.TowSurface` (same name, role).

    Only the skin nodes are kept (renumbered); ``major_axis`` is the mean fiber direction.
    """
    triangles, _ = mesh.skin_triangles()
    used, local = np.unique(triangles, return_inverse=True)
    axis = mesh.orientations[:, 0].mean(axis=0) if mesh.element_count else np.array([1.0, 0.0, 0.0])
    axis = axis / (np.linalg.norm(axis) or 1.0)
    return TowSurface(mesh.name, mesh.role, mesh.nodes[used], local.reshape(-1, 3), axis, source="skin_surface")


def _straight_tow(name: str, role: str, nodes: np.ndarray, hexahedra: np.ndarray, skin_element: np.ndarray,
                  skin_face: np.ndarray, frame: np.ndarray, centroids: np.ndarray, seeds: np.ndarray,
                  report: dict) -> TowMesh:
    """A hexahedral TowMesh of a straight tow: one material frame (3, 3) for every element and profile."""
    return TowMesh(
        name=name,
        role=role,
        nodes=nodes,
        hexahedra=hexahedra,
        wedges=np.zeros((0, 6), dtype=np.int64),
        orientations=np.broadcast_to(frame, (len(hexahedra), 3, 3)),
        skin_element=skin_element,
        skin_face=skin_face,
        profile_centroids=centroids,
        profile_axes=np.broadcast_to(frame, (len(centroids), 3, 3)),
        profile_seeds=seeds,
        report=report,
    )
