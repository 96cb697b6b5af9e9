"""Move the vertices of domain-boundary faces exactly onto the domain surface.

fTetWild keeps its surface within the envelope of the input, not on it; snapping makes box sides flat
(every vertex of a side face gets the side's coordinate) and puts the vertices of a general domain on
its surface (closest point). A snap that would invert a tet is undone for that tet's vertices. Cavity vertices can likewise be
moved onto the tow skins (closest point): fTetWild's optimisation pulls them inward within the envelope
(measured: tow cavities about 1 % too small for flat 0.3 mm tows at epsilon 2e-3), which this removes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh

from wovenflow.data.elements import TET4_FACES, tet_volumes
from wovenflow.data.surfaces import DomainSurface
from wovenflow.engines.winding import point_mesh_distances
from wovenflow.matrix.tet10 import EDGE_NODE, tet10_volumes

__all__ = ["curve_cavity_midsides", "face_midsides", "snap_to_domain", "snap_to_skins"]


def snap_to_domain(
    points: np.ndarray,
    tets: np.ndarray,
    element: np.ndarray,
    face: np.ndarray,
    side: np.ndarray,
    domain: DomainSurface,
    limit: float = np.inf,
) -> tuple[np.ndarray, dict[str, float | int]]:
    """Snap the corner nodes of domain faces onto the domain.

    Parameters
    ----------
    points : (n, 3) float64
        Node coordinates.
    tets : (m, 4) int64
        All tets that use ``points`` (matrix and tow regions), positive volume.
    element, face : (b,) int64
        Domain-boundary faces (ids into ``tets``, local face ids).
    side : (b,) int64
        Box side of each face (row of ``BOX_SIDES``); ignored for a non-box domain.
    domain : DomainSurface
        The surface snapped to (a box: side planes; else closest points on its triangles).
    limit : float
        Largest move: a vertex farther from its side (a face misfiled by fTetWild's slivers) stays.

    Returns
    -------
    points : (n, 3) float64
        New array; only boundary vertices moved.
    report : dict
        ``snap_max`` (largest move), ``snap_undone`` (vertices left unsnapped to keep volumes positive),
        ``snap_too_far`` (vertices farther than ``limit``, left in place).

    """
    moved = np.array(points, dtype=np.float64, copy=True)
    corners = np.take_along_axis(np.asarray(tets)[element, :4], TET4_FACES[face], axis=1)
    too_far = 0
    if domain.is_box:
        for k in range(6):
            ids = np.unique(corners[side == k])
            axis, upper = divmod(k, 2)
            near = np.abs(moved[ids, axis] - domain.box[upper, axis]) <= limit
            too_far += int(np.count_nonzero(~near))
            moved[ids[near], axis] = domain.box[upper, axis]
    else:
        ids = np.unique(corners)
        surface = trimesh.Trimesh(domain.vertices, domain.faces, process=False)
        closest, distance, _ = trimesh.proximity.closest_point(surface, moved[ids])
        near = distance <= limit
        too_far = int(np.count_nonzero(~near))
        moved[ids[near]] = closest[near]
    moved, undone = _undo_inversions(points, moved, tets)
    shift = np.linalg.norm(moved - points, axis=1)
    return moved, {"snap_max": float(shift.max(initial=0.0)), "snap_undone": int(undone), "snap_too_far": too_far}


def _undo_inversions(points: np.ndarray, moved: np.ndarray, tets: np.ndarray) -> tuple[np.ndarray, int]:
    undone = 0
    for _ in range(5):
        bad = np.flatnonzero(tet_volumes(moved, tets) <= 0)
        if not len(bad):
            break
        ids = np.unique(tets[bad, :4])
        undone += len(ids)
        moved[ids] = points[ids]
    return moved, undone


def snap_to_skins(
    points: np.ndarray,
    tets: np.ndarray,
    element: np.ndarray,
    face: np.ndarray,
    owner: np.ndarray,
    skins: Sequence[tuple[np.ndarray, np.ndarray]],
    limit: float,
) -> tuple[np.ndarray, dict[str, float | int]]:
    """Move the corner nodes of cavity faces to the closest point of their tow's skin.

    Parameters
    ----------
    points : (n, 3) float64
        Node coordinates.
    tets : (m, 4) int64
        All tets that use ``points``, positive volume.
    element, face : (b,) int64
        Cavity faces (ids into ``tets``, local face ids).
    owner : (b,) int64
        Index into ``skins`` of the tow each face bounds.
    skins : sequence of (vertices, triangles)
        Closed outward tow skins.
    limit : float
        Largest move allowed (the envelope); farther vertices stay where they are.

    Returns
    -------
    points : (n, 3) float64
        New array.
    report : dict
        ``skin_snap_max``, ``skin_snap_mean`` and ``skin_snap_undone`` (vertices restored so that every
        tet keeps a positive volume).

    """
    moved = np.array(points, dtype=np.float64, copy=True)
    corners = np.take_along_axis(np.asarray(tets)[element, :4], TET4_FACES[face], axis=1)
    for i, (v, f) in enumerate(skins):
        ids = np.unique(corners[owner == i])
        if not len(ids):
            continue
        distance, _, closest = point_mesh_distances(v, f, points[ids])
        near = distance <= limit
        moved[ids[near]] = closest[near]
    moved, undone = _undo_inversions(points, moved, tets)
    shift = np.linalg.norm(moved - points, axis=1)
    touched = np.unique(corners)
    return moved, {
        "skin_snap_max": float(shift.max(initial=0.0)),
        "skin_snap_mean": float(shift[touched].mean()) if len(touched) else 0.0,
        "skin_snap_undone": int(undone),
    }


def curve_cavity_midsides(
    nodes: np.ndarray,
    tets10: np.ndarray,
    element: np.ndarray,
    face: np.ndarray,
    owner: np.ndarray,
    skins: Sequence[tuple[np.ndarray, np.ndarray]],
    limit: float,
    fixed: np.ndarray | None = None,
) -> tuple[np.ndarray, dict[str, float | int]]:
    """Move the midside nodes of cavity faces onto their tow's skin (curved C3D10 faces).

    fTetWild's surface is a coarser triangulation than the skins, so on convex tows its flat facets
    cut inside the tow (measured: tows about 1 % too small at epsilon 2e-3). Quadratic tets can follow
    the skin: each midside node of a cavity face goes to the closest skin point when that is within
    ``limit``; a move that would make a Jacobian non-positive is undone (repeatedly, until every tet is
    valid).

    Parameters
    ----------
    nodes : (n, 3) float64
        C3D10 node coordinates.
    tets10 : (m, 10) int64
        Every C3D10 tet that uses ``nodes``.
    element, face : (b,) int64
        Cavity faces (ids into ``tets10``, local face ids).
    owner : (b,) int64
        Index into ``skins`` of each face's tow.
    skins : sequence of (vertices, triangles)
        Closed outward tow skins.
    limit : float
        Largest move allowed.
    fixed : (k,) int64, optional
        Node ids never moved (the midside nodes of domain faces, so box sides stay flat).

    Returns
    -------
    nodes : (n, 3) float64
        New array.
    report : dict
        ``midside_move_max``, ``midside_undone``.

    """
    moved = np.array(nodes, dtype=np.float64, copy=True)
    mids = face_midsides(tets10, element, face, unique=False)
    for i, (v, f) in enumerate(skins):
        ids = np.unique(mids[owner == i])
        if fixed is not None:
            ids = np.setdiff1d(ids, fixed)
        if not len(ids):
            continue
        distance, _, closest = point_mesh_distances(v, f, nodes[ids])
        near = distance <= limit
        moved[ids[near]] = closest[near]
    # undo the midside moves of every tet left with a non-positive Jacobian, again and again: restoring
    # a shared midside can spoil a neighbour, but each round restores more nodes and the all-straight
    # mesh is valid (its corner tets have positive volume), so this ends
    undone = 0
    while True:
        _, det = tet10_volumes(moved, tets10)
        bad = np.flatnonzero(det <= 0)
        if not len(bad):
            break
        ids = np.unique(tets10[bad, 4:])
        ids = ids[np.any(moved[ids] != nodes[ids], axis=1)]
        if not len(ids):
            break  # straight and still not positive: the caller's check reports it
        undone += len(ids)
        moved[ids] = nodes[ids]
    shift = np.linalg.norm(moved - nodes, axis=1)
    return moved, {"midside_move_max": float(shift.max(initial=0.0)), "midside_undone": int(undone)}


def face_midsides(tets10: np.ndarray, element: np.ndarray, face: np.ndarray, unique: bool = True) -> np.ndarray:
    """Midside node ids of local faces of C3D10 tets: (b, 3), or their sorted unique ids."""
    local = TET4_FACES[np.asarray(face, dtype=np.int64)]
    mids_local = np.stack([EDGE_NODE[local[:, k], local[:, (k + 1) % 3]] for k in range(3)], axis=1)
    mids = np.take_along_axis(np.asarray(tets10)[np.asarray(element, dtype=np.int64)], mids_local, axis=1)
    return np.unique(mids) if unique else mids
