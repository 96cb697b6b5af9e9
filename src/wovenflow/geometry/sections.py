"""Tow surfaces from a series of cross sections (JSON or CSV files), as in the paper.

File formats (one file per tow, the stem is the tow name):

* JSON: ``{"units": "mm", "sections": [[[x, y, z], ...], ...]}`` (schema:
  ``data_schemas/tow_sections.schema.json``); ``units`` is optional.
* CSV: a header ``section,x,y,z`` then one row per point; ``section`` is an integer label, sections are
  taken in increasing label order and points in file order. An optional first line ``# units: mm``.

Each section is a closed polyline (the last point is not repeated; a repeated closing point is
dropped). Sections with the same number of points are connected point to point; otherwise every
section is resampled uniformly by arc length to the largest count, starting at a consistent point (the
one in the direction of the previous section's start) and running in a consistent direction, so the
surface does not twist. Both ends are capped.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from wovenflow.errors import InputError
from wovenflow.geometry.axes import pca_axis
from wovenflow.geometry.tube import tube_mesh

__all__ = ["align_sections", "read_sections_file", "resample_closed", "sections_to_surface"]


def _newell_normal(ring: np.ndarray) -> np.ndarray:
    nxt = np.roll(ring, -1, axis=0)
    normal = np.array([
        np.sum((ring[:, 1] - nxt[:, 1]) * (ring[:, 2] + nxt[:, 2])),
        np.sum((ring[:, 2] - nxt[:, 2]) * (ring[:, 0] + nxt[:, 0])),
        np.sum((ring[:, 0] - nxt[:, 0]) * (ring[:, 1] + nxt[:, 1])),
    ])
    return normal


def resample_closed(ring: np.ndarray, count: int, start: float = 0.0) -> np.ndarray:
    """Resample a closed (k, 3) polyline to ``count`` points uniformly by arc length.

    ``start`` is the arc-length parameter (in ``[0, perimeter)``) of the first new point.
    """
    closed = np.vstack([ring, ring[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    perimeter = cum[-1]
    s = (start + perimeter * np.arange(count) / count) % perimeter
    return np.stack([np.interp(s, cum, closed[:, d]) for d in range(3)], axis=1)


def align_sections(sections: list[np.ndarray]) -> list[np.ndarray]:
    """Give every section the same winding (about the tow direction) and a consistent start point.

    The first section starts at its point farthest along its principal (major) axis; each next one at
    the point in the direction of the previous start (both measured from the section centroids). Returns
    new arrays, winding counter-clockwise about the direction from the first to the last centroid.
    """
    centres = np.array([s.mean(axis=0) for s in sections])
    direction = centres[-1] - centres[0]
    if np.linalg.norm(direction) == 0:
        raise ValueError("the first and the last section have the same centroid")
    out = []
    reference = None
    for i, ring in enumerate(sections):
        local_dir = centres[min(i + 1, len(sections) - 1)] - centres[max(i - 1, 0)]
        if _newell_normal(ring) @ local_dir < 0:
            ring = ring[::-1]
        rel = ring - centres[i]
        if reference is None:
            reference = pca_axis(ring)
        # reference projected onto this section's plane
        normal = _newell_normal(ring)
        normal = normal / max(np.linalg.norm(normal), 1e-300)
        ref = reference - (reference @ normal) * normal
        start = int(np.argmax(rel @ ref / np.maximum(np.linalg.norm(rel, axis=1), 1e-300)))
        ring = np.roll(ring, -start, axis=0)
        reference = ring[0] - centres[i]
        out.append(ring)
    return out


def _fine_start(ring: np.ndarray, reference: np.ndarray) -> float:
    """Arc-length parameter of the ring point closest in direction to ``reference`` (dense search)."""
    dense = resample_closed(ring, 16 * len(ring))
    rel = dense - ring.mean(axis=0)
    best = int(np.argmax(rel @ reference / np.maximum(np.linalg.norm(rel, axis=1), 1e-300)))
    perimeter = float(np.linalg.norm(np.diff(np.vstack([ring, ring[:1]]), axis=0), axis=1).sum())
    return perimeter * best / len(dense)


def sections_to_surface(sections: list[np.ndarray], report: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Build a closed, capped, outward triangle surface from ordered cross sections.

    Parameters
    ----------
    sections : list of (k_i, 3) float
        At least two closed polylines of at least 3 points each, ordered along the tow.
    report : dict
        Receives ``sections``, ``points_per_section`` and whether resampling was needed.

    Returns
    -------
    vertices (n, 3) float64, faces (m, 3) int64

    """
    rings = align_sections(sections)
    counts = {len(r) for r in rings}
    report["sections"] = len(rings)
    if len(counts) == 1:
        report["resampled"] = False
        stack = np.stack(rings)
    else:
        count = max(counts)
        report["resampled"] = True
        resampled = [resample_closed(rings[0], count, 0.0)]
        for ring in rings[1:]:
            reference = resampled[-1][0] - resampled[-1].mean(axis=0)
            resampled.append(resample_closed(ring, count, _fine_start(ring, reference)))
        stack = np.stack(resampled)
    report["points_per_section"] = int(stack.shape[1])
    return tube_mesh(stack)


def _parse_json(path: Path, tow: str | None) -> tuple[str | None, list[Any]]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"not a JSON sections file ({exc})", file=path, tow=tow) from exc
    if not isinstance(data, dict) or "sections" not in data:
        raise InputError('a JSON sections file must be an object with a "sections" list', file=path, tow=tow)
    units = data.get("units")
    if units is not None and not isinstance(units, str):
        raise InputError('"units" must be a string such as "mm"', file=path, tow=tow)
    if not isinstance(data["sections"], list):
        raise InputError('"sections" must be a list of sections', file=path, tow=tow)
    return units, data["sections"]


def _parse_csv(path: Path, tow: str | None) -> tuple[str | None, list[Any]]:
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"not a CSV sections file ({exc})", file=path, tow=tow) from exc
    lines = text.splitlines()
    units = None
    if lines and lines[0].lstrip().startswith("#"):
        head = lines.pop(0).lstrip("# \t").strip()
        if head.lower().startswith("units"):
            units = head.split(":", 1)[-1].strip()
    rows = list(csv.reader(lines))
    if not rows or [c.strip().lower() for c in rows[0]] != ["section", "x", "y", "z"]:
        raise InputError("a CSV sections file needs the header 'section,x,y,z'", file=path, tow=tow)
    groups: dict[int, list[list[float]]] = {}
    for n, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != 4:
            raise InputError(f"line {n}: expected 4 columns, got {len(row)}", file=path, tow=tow)
        try:
            label = int(row[0])
            point = [float(c) for c in row[1:]]
        except ValueError as exc:
            raise InputError(f"line {n}: {exc}", file=path, tow=tow) from exc
        groups.setdefault(label, []).append(point)
    return units, [groups[k] for k in sorted(groups)]


def read_sections_file(path: Path, units: str, tow: str | None = None) -> list[np.ndarray]:
    """Read and validate one sections file (``.json`` or ``.csv``).

    Raises
    ------
    InputError
        Naming the file and the tow: unreadable, fewer than 2 sections, a section with fewer than 3
        points, non-finite coordinates, units other than ``units``.

    """
    path = Path(path)
    try:
        if path.stat().st_size == 0:
            raise InputError("the file is empty", file=path, tow=tow)
    except OSError as exc:
        raise InputError(f"cannot read the file ({exc.strerror})", file=path, tow=tow) from exc
    suffix = path.suffix.lower()
    if suffix == ".json":
        file_units, raw = _parse_json(path, tow)
    elif suffix == ".csv":
        file_units, raw = _parse_csv(path, tow)
    else:
        raise InputError(f"unsupported sections format {suffix!r} (use .json or .csv)", file=path, tow=tow)
    if file_units is not None and file_units.strip().lower() != units.strip().lower():
        raise InputError(f"mixed units: the file is in {file_units!r}, the workflow in {units!r}", file=path, tow=tow)
    if len(raw) < 2:
        raise InputError(f"a tow needs at least 2 sections, the file has {len(raw)}", file=path, tow=tow)
    sections = []
    for i, sec in enumerate(raw):
        try:
            pts = np.asarray(sec, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InputError(f"section {i}: not a list of [x, y, z] points", file=path, tow=tow) from exc
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise InputError(f"section {i}: points must be [x, y, z], got shape {pts.shape}", file=path, tow=tow)
        if not np.isfinite(pts).all():
            raise InputError(f"section {i}: NaN or infinite coordinates", file=path, tow=tow)
        if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
            pts = pts[:-1]
        if len(pts) < 3:
            raise InputError(f"section {i} has {len(pts)} points, at least 3 are needed", file=path, tow=tow)
        if np.linalg.norm(_newell_normal(pts)) == 0:
            raise InputError(f"section {i} encloses no area", file=path, tow=tow)
        sections.append(pts)
    return sections
