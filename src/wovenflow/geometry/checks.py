"""Checks and the per-tow table that ``wovenflow validate`` prints before anything is meshed.

Overlap volumes come from manifold3d intersections of neighbouring tows (pairs of the neighbour
graph); the depth estimate of an overlap is the smallest extent of the intersection's bounding box
(exact for a slab-like overlap, an upper bound otherwise).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from wovenflow.data.neighbours import NeighbourGraph
from wovenflow.data.surfaces import DomainSurface, TowSurface
from wovenflow.engines.manifold import pairwise_overlap_volumes
from wovenflow.errors import GeometryError
from wovenflow.geometry.repair import edge_use_counts

__all__ = ["OVERLAP_VOLUME_TOL", "domain_summary", "overlaps", "tow_table", "watertight"]

#: Overlap volumes below this fraction of the smaller tow's volume are reported as touching (0).
OVERLAP_VOLUME_TOL = 1e-9


def watertight(tow: TowSurface | DomainSurface) -> bool:
    """Return True when every edge is shared by exactly two triangles used in opposite directions."""
    faces = tow.faces
    if len(faces) == 0:
        return False
    _, counts = edge_use_counts(faces)
    if np.any(counts != 2):
        return False
    half = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    return len(np.unique(half, axis=0)) == len(half)


def overlaps(tows: Sequence[TowSurface], neighbours: NeighbourGraph) -> list[dict[str, Any]]:
    """Overlapping neighbour pairs: ``{"a", "b", "volume", "depth"}``, volumes above the tolerance only."""
    index = {t.name: i for i, t in enumerate(tows)}
    order = [index[name] for name in neighbours.names]
    pairs = np.array([[order[i], order[j]] for i, j in neighbours.pairs.tolist()], dtype=np.int64).reshape(-1, 2)
    if len(pairs) == 0:
        return []
    try:
        volumes, boxes = pairwise_overlap_volumes([(t.vertices, t.faces) for t in tows], pairs)
    except GeometryError:
        return [{"a": "?", "b": "?", "volume": float("nan"), "depth": float("nan"),
                 "note": "a tow is not a closed 2-manifold; overlaps not computed"}]
    out = []
    for (i, j), vol, box in zip(pairs.tolist(), volumes, boxes, strict=True):
        floor = OVERLAP_VOLUME_TOL * min(tows[i].volume, tows[j].volume)
        if vol > floor and len(box):
            out.append({"a": tows[i].name, "b": tows[j].name, "volume": float(vol),
                        "depth": float(np.min(box[1] - box[0]))})
    return out


def domain_summary(tows: Sequence[TowSurface], domain: DomainSurface,
                   overlap_rows: Sequence[dict[str, Any]] = ()) -> dict[str, Any]:
    """Domain row: volume, bounds, watertightness and the tow volume fraction (overlaps counted once)."""
    total = float(sum(t.volume for t in tows))
    doubled = float(sum(r["volume"] for r in overlap_rows if np.isfinite(r["volume"])))
    volume = domain.volume
    return {
        "name": "domain",
        "role": "domain",
        "watertight": watertight(domain),
        "triangles": len(domain.faces),
        "volume": volume,
        "bounds": domain.bounds.tolist(),
        "is_box": domain.is_box,
        "tows": len(tows),
        "tow_volume": total - doubled,
        "tow_volume_fraction": (total - doubled) / volume if volume > 0 else float("nan"),
        "overlapping_pairs": len(overlap_rows),
    }


def tow_table(tows: Sequence[TowSurface], domain: DomainSurface, neighbours: NeighbourGraph) -> list[dict[str, Any]]:
    """One JSON-able row per tow, then a final ``"domain"`` row (see :func:`domain_summary`).

    Tow rows: ``name, role, watertight, triangles, volume, bounds, major_axis, neighbours`` (count),
    ``overlaps`` (list of ``{"partner", "volume", "depth"}``), ``repairs`` (what loading repaired).
    """
    pair_rows = overlaps(tows, neighbours)
    by_tow: dict[str, list[dict[str, Any]]] = {t.name: [] for t in tows}
    for row in pair_rows:
        for me, other in ((row["a"], row["b"]), (row["b"], row["a"])):
            if me in by_tow:
                by_tow[me].append({"partner": other, "volume": row["volume"], "depth": row["depth"]})
    degree = {name: len(neighbours.neighbours_of(name)) for name in neighbours.names}
    repair_keys = ("merged_vertices", "degenerate_triangles_removed", "duplicate_triangles_removed",
                   "triangles_flipped", "holes_filled", "open_ends_capped", "components_inverted",
                   "slivers_dropped")
    rows: list[dict[str, Any]] = []
    for t in tows:
        rows.append({
            "name": t.name,
            "role": t.role,
            "watertight": watertight(t),
            "triangles": len(t.faces),
            "volume": t.volume,
            "bounds": t.bounds.tolist(),
            "major_axis": t.major_axis.tolist(),
            "clipped": bool(t.report.get("clipped", False)),
            "neighbours": degree.get(t.name, 0),
            "overlaps": by_tow[t.name],
            "repairs": {k: t.report[k] for k in repair_keys if k in t.report},
        })
    rows.append(domain_summary(tows, domain, pair_rows))
    return rows
