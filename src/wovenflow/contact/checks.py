"""Independent end-state checks: how deep a tow's nodes sit inside others, and shared volume."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wovenflow.data.surfaces import TowSurface
from wovenflow.data.towmesh import TowMesh
from wovenflow.engines import manifold
from wovenflow.engines.winding import point_mesh_distances, winding_numbers

__all__ = ["closed_skin", "max_penetration", "overlap_table", "overlap_volume", "pair_overlaps"]


def closed_skin(tow: TowMesh | TowSurface) -> tuple[np.ndarray, np.ndarray]:
    """The tow's closed outward triangle surface with only the points it uses: ``(points, triangles)``."""
    if isinstance(tow, TowSurface):
        triangles, points = np.asarray(tow.faces), np.asarray(tow.vertices)
    else:
        triangles, _ = tow.skin_triangles()
        points = np.asarray(tow.nodes)
    used, local = np.unique(triangles, return_inverse=True)
    return points[used], local.reshape(-1, 3).astype(np.int64)


def max_penetration(mesh: TowMesh, others: Sequence[TowMesh]) -> float:
    """Largest depth (length) of any node of ``mesh`` inside any of ``others`` (0.0 when none is inside).

    Inside means a winding number above 1/2 against the other's skin; the depth is the distance to it.
    """
    deepest = 0.0
    nodes = np.asarray(mesh.nodes)
    for other in others:
        points, triangles = closed_skin(other)
        lo, hi = points.min(axis=0), points.max(axis=0)
        near = np.flatnonzero(np.all((nodes >= lo) & (nodes <= hi), axis=1))
        if len(near) == 0:
            continue
        inside = near[winding_numbers(points, triangles, nodes[near]) > 0.5]
        if len(inside):
            distance, _, _ = point_mesh_distances(points, triangles, nodes[inside])
            deepest = max(deepest, float(distance.max()))
    return deepest


def overlap_volume(a: TowMesh | TowSurface, b: TowMesh | TowSurface) -> float:
    """Volume (length^3) shared by two tows: manifold3d intersection of their closed skins.

    Exactly 0.0 when the skins are disjoint or only touch.
    """
    return float(manifold.overlap_volume(closed_skin(a), closed_skin(b)))


def overlap_table(tows: Sequence[TowMesh | TowSurface], grow: float = 0.0) -> dict[str, float]:
    """Shared volume of every pair of tows whose bounding boxes (grown by ``grow``) meet.

    Returns ``{"a|b": volume}`` with names in sorted order (pairs whose boxes do not meet are left out:
    their shared volume is 0). For the global before/after record of the de-penetration.
    """
    skins = [closed_skin(t) for t in tows]
    boxes = [np.stack([p.min(axis=0) - grow, p.max(axis=0) + grow]) for p, _ in skins]
    pairs = [
        (i, j)
        for i in range(len(tows))
        for j in range(i + 1, len(tows))
        if np.all(boxes[i][0] <= boxes[j][1]) and np.all(boxes[j][0] <= boxes[i][1])
    ]
    if not pairs:
        return {}
    volumes, _ = manifold.pairwise_overlap_volumes(skins, np.array(pairs, dtype=np.int64))
    table = {"|".join(sorted((tows[i].name, tows[j].name))): float(v) for (i, j), v in zip(pairs, volumes, strict=True)}
    return dict(sorted(table.items()))


def pair_overlaps(tow: TowMesh | TowSurface, neighbours: Sequence[TowMesh | TowSurface]) -> dict[str, float]:
    """Shared volume (length^3) of ``tow`` with each neighbour whose name sorts after its own.

    Each unordered pair is thus counted by exactly one of its two tows, so summing the per-tow records
    gives the model's total overlap. Pairs whose bounding boxes do not meet are 0.0 without a boolean.
    """
    points, triangles = closed_skin(tow)
    lo, hi = points.min(axis=0), points.max(axis=0)
    out: dict[str, float] = {}
    skins = [(points, triangles)]
    meeting: list[str] = []
    for other in sorted(neighbours, key=lambda t: t.name):
        if other.name <= tow.name:
            continue
        other_points, other_triangles = closed_skin(other)
        out[other.name] = 0.0
        if np.any(other_points.min(axis=0) > hi) or np.any(other_points.max(axis=0) < lo):
            continue
        meeting.append(other.name)
        skins.append((other_points, other_triangles))
    if meeting:
        # the tow's skin is converted once for all its pairs
        pairs = np.column_stack([np.zeros(len(meeting), dtype=np.int64), np.arange(1, len(skins), dtype=np.int64)])
        volumes, _ = manifold.pairwise_overlap_volumes(skins, pairs)
        out.update({name: float(v) for name, v in zip(meeting, volumes, strict=True)})
    return out
