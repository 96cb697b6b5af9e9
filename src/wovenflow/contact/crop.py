"""Crop a closed skin to the box where a query can reach it, with exact fallbacks to the whole skin.

A pair of tows interacts only where their bounding boxes overlap, but a long tow has many neighbours:
querying its whole skin from each of them makes the contact stages grow with the square of the tow
length. The queries here run on the triangles whose bounding box meets a box ``[lo, hi]`` (the crop),
and give the whole skin's answer:

* distance: a query whose nearest crop triangle is at distance ``d`` with the ball of radius ``d``
  inside the box has the whole skin's nearest distance (every triangle that meets the ball meets the box,
  so it is in the crop); the others are answered by the whole skin.
* inside: decided by the nearest triangle as in :mod:`wovenflow.contact.inside`. Where that is undecided
  the winding number of the crop (an open patch: it lacks the solid angle of the cut-off part, small seen
  from well inside the box) decides when it is at least :data:`SURE` away from 1/2; the few left take the
  whole skin's winding number, as before.

The nearest triangle is a nearest triangle of the whole skin; where a query is equally near several
(on their shared edge or corner) libigl's tree order picks one, and the crop's tree may pick another of
them, as a change far away in the whole skin could before. The pair solve uses that triangle's normal,
so such a tie can change a move by a rounding error (see ``tests/unit/contact/test_crop.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property, partial

import numpy as np

from wovenflow.contact.inside import inside_from_nearest, inside_from_ring
from wovenflow.engines.winding import point_mesh_distances, winding_numbers

__all__ = ["SURE", "Crop", "SkinProbe", "TriangleIndex", "column_bounds", "crop_triangles", "cropped_query", "room_in_box", "triangle_boxes", "triangle_size"]

#: A crop winding number at least this far from 1/2 decides inside / outside without the whole skin.
SURE = 0.3

#: Feature tolerance of :func:`~wovenflow.contact.inside.inside_from_ring`, relative to the crop box's extent.
RING_TOLERANCE = 1e-9

#: Whole skin on demand: ``(points (n, 3), triangles (m, 3), crop index of each triangle (m,) or -1)``.
WholeSkin = Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Crop:
    """The triangles of a skin whose bounding box meets ``[lo, hi]``.

    Attributes
    ----------
    point_ids : (p,) int64
        Sorted ids (into the whole skin's points) of the points the crop uses.
    triangles : (c, 3) int64
        Crop triangles (same order as in the whole skin), indices into ``point_ids``.
    triangle_ids : (c,) int64
        Whole-skin index of each crop triangle.
    triangle_count : int
        Number of triangles ``m`` of the whole skin.
    core : (p,) bool
        Points all of whose triangles are in the crop (every point inside the box is core).
    lo, hi : (3,) float64
        The box.
    rest_lo, rest_hi : (3,) float64
        Bounding box of the whole skin's points that are not in the crop (``+inf`` / ``-inf`` if none).

    """

    point_ids: np.ndarray
    triangles: np.ndarray
    triangle_ids: np.ndarray
    triangle_count: int
    core: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    rest_lo: np.ndarray
    rest_hi: np.ndarray

    @cached_property
    def triangle_map(self) -> np.ndarray:
        """(m,) int64 crop index of each whole-skin triangle, -1 outside the crop (built when first asked)."""
        triangle_map = np.full(self.triangle_count, -1, dtype=np.int64)
        triangle_map[self.triangle_ids] = np.arange(len(self.triangle_ids), dtype=np.int64)
        return triangle_map

    def bounds_with(self, crop_points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Whole-skin bounding box when the crop points are at ``crop_points`` and the rest did not move."""
        if len(crop_points) == 0:
            return self.rest_lo, self.rest_hi
        box = column_bounds(crop_points)
        return np.minimum(self.rest_lo, box[0]), np.maximum(self.rest_hi, box[1])


def column_bounds(points: np.ndarray) -> np.ndarray:
    """(2, 3) box of ``points`` (k, 3); empty points give ``+inf`` / ``-inf``.

    One column at a time: numpy reduces a (k, 3) array along axis 0 about ten times slower than its
    three columns one by one (measured with numpy 2.4), and the contact stages take the box of every
    neighbour.
    """
    if len(points) == 0:
        return np.array([np.full(3, np.inf), np.full(3, -np.inf)])
    columns = [points[:, k] for k in range(3)]
    return np.array([[c.min() for c in columns], [c.max() for c in columns]])


def triangle_boxes(points: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m, 3) lower and upper corners of each triangle's bounding box (Fortran-ordered: columns contiguous).

    One coordinate at a time, from the contiguous coordinate column and corner columns: gathering whole
    (m, 3) rows and reducing them costs about three times as much (measured with numpy 2.4 on a
    20 000-quad neighbour, 3.3 -> 1.1 ms), and every pair solve takes the boxes of its neighbour's
    whole skin. The values are the same ``min(min(p0, p1), p2)`` / ``max(max(p0, p1), p2)``, bit for bit.
    """
    m = len(triangles)
    lo = np.empty((3, m))
    hi = np.empty((3, m))
    corners = [np.ascontiguousarray(triangles[:, j]) for j in range(3)]
    for k in range(3):
        column = np.ascontiguousarray(points[:, k])
        a, b, c = column[corners[0]], column[corners[1]], column[corners[2]]
        np.minimum(np.minimum(a, b, out=lo[k]), c, out=lo[k])
        np.maximum(np.maximum(a, b, out=hi[k]), c, out=hi[k])
    return lo.T, hi.T


def triangle_size(boxes: tuple[np.ndarray, np.ndarray]) -> float:
    """Diagonal of the largest triangle box (at least the longest edge); 0.0 without triangles."""
    lo, hi = boxes
    if len(lo) == 0:
        return 0.0
    d = hi - lo
    return float(np.sqrt((d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]).max()))


def crop_triangles(
    points: np.ndarray,
    triangles: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    boxes: tuple[np.ndarray, np.ndarray] | None = None,
    index: TriangleIndex | None = None,
) -> Crop:
    """Crop the skin ``(points (n, 3), triangles (m, 3))`` to the triangles whose box meets ``[lo, hi]``.

    ``points`` may hold points no triangle uses (a mesh's interior nodes): they are in no crop and not
    in the rest. ``boxes`` are the :func:`triangle_boxes`, when known. ``index`` (a
    :class:`TriangleIndex` of this skin, for a skin cropped once per neighbour) finds the crop without
    a pass over every triangle and point; the crop is the same.
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    if index is not None:
        return index.crop(lo, hi)
    tri_lo, tri_hi = triangle_boxes(points, triangles) if boxes is None else boxes
    keep = np.ones(len(triangles), dtype=bool)
    for k in range(3):
        keep &= (tri_lo[:, k] <= hi[k]) & (tri_hi[:, k] >= lo[k])
    triangle_ids = np.flatnonzero(keep).astype(np.int64)
    counts = np.bincount(triangles.ravel(), minlength=len(points))
    return _crop_of(points, triangles, triangle_ids, counts, lo, hi, partial(_rest_scan, points))


def _crop_of(
    points: np.ndarray, triangles: np.ndarray, triangle_ids: np.ndarray, counts: np.ndarray,
    lo: np.ndarray, hi: np.ndarray, rest_box: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
) -> Crop:
    """The :class:`Crop` of the sorted ``triangle_ids``; ``counts`` (n,) triangles per point (whole skin).

    ``rest_box(points, crop point ids)`` gives the box of the used points outside the crop.
    """
    kept = triangles[triangle_ids]
    point_ids, local = np.unique(kept, return_inverse=True)
    point_ids = point_ids.astype(np.int64)
    local = local.reshape(-1).astype(np.int64)
    local_triangles = local.reshape(-1, 3)
    # a point is core when no triangle outside the crop uses it: all its triangles are kept
    core = np.bincount(local, minlength=len(point_ids)) == counts[point_ids]
    rest_lo, rest_hi = rest_box(counts, point_ids)
    return Crop(point_ids, local_triangles, triangle_ids, len(triangles), core, lo, hi, rest_lo, rest_hi)


def _rest_scan(points: np.ndarray, counts: np.ndarray, point_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Box of the used points (``counts > 0``) outside the crop, by one pass over the points."""
    rest = counts > 0
    rest[point_ids] = False
    if not rest.any():
        return np.full(3, np.inf), np.full(3, -np.inf)
    picked = [points[:, k][rest] for k in range(3)]
    return np.array([c.min() for c in picked]), np.array([c.max() for c in picked])


class TriangleIndex:
    """The triangles of a closed skin sorted along the longest axis of its box, for repeated crops.

    :meth:`crop` gives :func:`crop_triangles`'s crop from the triangles in a slab around the box (an
    element meeting the box starts on the axis within ``[lo - largest extent, hi]``) and finds the box
    of the rest from the points sorted along each axis (the first and last points outside the crop), so
    one crop costs about the size of the crop, not of the skin.
    """

    def __init__(self, points: np.ndarray, triangles: np.ndarray, boxes: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        self.points = points
        self.triangles = triangles
        tri_lo, tri_hi = triangle_boxes(points, triangles) if boxes is None else boxes
        self.lo_t, self.hi_t = np.ascontiguousarray(tri_lo.T), np.ascontiguousarray(tri_hi.T)
        self.counts = np.bincount(triangles.ravel(), minlength=len(points))
        used = np.flatnonzero(self.counts)
        extent = (column_bounds(tri_hi)[1] - column_bounds(tri_lo)[0]) if len(triangles) else np.zeros(3)
        self.axis = int(np.argmax(extent))
        self.order = np.argsort(self.lo_t[self.axis], kind="stable")
        self.starts = self.lo_t[self.axis][self.order]
        self.size = float((self.hi_t[self.axis] - self.lo_t[self.axis]).max(initial=0.0))
        self.by_axis = [used[np.argsort(points[used, k], kind="stable")] for k in range(3)]
        self._in_crop = np.zeros(len(points), dtype=bool)

    def slab(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Ids of the triangles a crop to ``[lo, hi]`` examines: those starting on the axis in ``[lo - size, hi]``."""
        first = int(np.searchsorted(self.starts, lo[self.axis] - self.size, side="left"))
        last = int(np.searchsorted(self.starts, hi[self.axis], side="right"))
        return self.order[first:last]

    def crop(self, lo: np.ndarray, hi: np.ndarray) -> Crop:
        """:func:`crop_triangles` of the skin to ``[lo, hi]``."""
        ids = self.slab(lo, hi)
        keep = np.ones(len(ids), dtype=bool)
        for k in range(3):
            keep &= (self.lo_t[k][ids] <= hi[k]) & (self.hi_t[k][ids] >= lo[k])
        triangle_ids = np.sort(ids[keep]).astype(np.int64)
        return _crop_of(self.points, self.triangles, triangle_ids, self.counts, lo, hi, self._rest)

    def _rest(self, counts: np.ndarray, point_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Box of the used points outside the crop: the first and last of them along each axis."""
        rest_lo, rest_hi = np.full(3, np.inf), np.full(3, -np.inf)
        n = len(self.by_axis[0])
        if n == len(point_ids):
            return rest_lo, rest_hi
        self._in_crop[point_ids] = True
        try:
            # among any len(point_ids) + 1 used points one is outside the crop
            span = min(n, len(point_ids) + 1)
            for k, order in enumerate(self.by_axis):
                head, tail = order[:span], order[n - span :]
                rest_lo[k] = self.points[head[np.argmin(self._in_crop[head])], k]
                rest_hi[k] = self.points[tail[len(tail) - 1 - np.argmin(self._in_crop[tail][::-1])], k]
        finally:
            self._in_crop[point_ids] = False
        return rest_lo, rest_hi


def room_in_box(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(k,) radius of the largest ball around each point that stays in the box (negative outside)."""
    if len(points) == 0:
        return np.zeros(0)
    return np.minimum(points - lo, hi - points).min(axis=1)


def cropped_query(
    queries: np.ndarray,
    points: np.ndarray,
    triangles: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    whole: WholeSkin,
    want_inside: np.ndarray | Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance, inside state and nearest crop triangle of ``queries`` to a closed skin, from its crop.

    Parameters
    ----------
    queries : (k, 3) float64
    points, triangles : (p, 3) float64, (c, 3) int64
        The crop (at its current positions) of a closed outward skin; every triangle of the whole skin
        that meets the box ``[lo, hi]`` must be in it.
    lo, hi : (3,) float64
    whole : callable
        Returns the whole skin (see :data:`WholeSkin`), called only for the queries the crop cannot answer.
    want_inside : (k,) bool or callable, optional
        Which queries need the inside state (default all); a callable gets the distances (k,).

    Returns
    -------
    distance : (k,) float64
        Unsigned distance to the whole skin (bitwise as a query on the whole skin).
    state : (k,) int8
        1 inside, 0 outside, -2 not asked.
    triangle : (k,) int64
        Nearest triangle (crop index), -1 where the whole skin's nearest triangle is not in the crop.

    """
    k = len(queries)
    state = np.full(k, -2, dtype=np.int8)
    if k == 0:
        return np.zeros(0), state, np.zeros(0, dtype=np.int64)
    distance, triangle, closest = point_mesh_distances(points, triangles, queries)
    room = room_in_box(queries, lo, hi)
    exact = distance <= room
    tolerance = RING_TOLERANCE * float(np.max(hi - lo))
    bad = np.flatnonzero(~exact)
    full: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    bad_triangle = np.zeros(0, dtype=np.int64)
    bad_closest = np.zeros((0, 3))
    if len(bad):
        full = whole()
        distance[bad], bad_triangle, bad_closest = point_mesh_distances(full[0], full[1], queries[bad])
        triangle[bad] = full[2][bad_triangle]
    if want_inside is None:
        ask = np.ones(k, dtype=bool)
    elif callable(want_inside):
        ask = np.asarray(want_inside(distance), dtype=bool)
    else:
        ask = np.asarray(want_inside, dtype=bool)
    todo = np.flatnonzero(ask & exact)
    if len(todo):
        decided = inside_from_nearest(queries[todo], points, triangles, triangle[todo], closest[todo])
        unsure = np.flatnonzero(decided < 0)
        # the ring needs every triangle near the nearest point: a ball of radius distance + tolerance in the box
        ring = unsure[room[todo[unsure]] - distance[todo[unsure]] > 2.0 * tolerance]
        if len(ring):
            decided[ring] = inside_from_ring(queries[todo[ring]], points, triangles, triangle[todo[ring]],
                                             closest[todo[ring]], tolerance)
            unsure = unsure[decided[unsure] < 0]
        if len(unsure):
            w = winding_numbers(points, triangles, queries[todo[unsure]])
            sure = np.abs(w - 0.5) >= SURE
            decided[unsure[sure]] = (w[sure] > 0.5).astype(np.int8)
            redo = todo[unsure[~sure]]
            if len(redo):
                full = whole() if full is None else full
                w_full = winding_numbers(full[0], full[1], queries[redo])
                decided[unsure[~sure]] = (w_full > 0.5).astype(np.int8)
        state[todo] = decided
    sel = ask[bad]
    asked = bad[sel]
    if len(asked) and full is not None:
        decided = inside_from_nearest(queries[asked], full[0], full[1], bad_triangle[sel], bad_closest[sel])
        unsure = np.flatnonzero(decided < 0)
        if len(unsure):
            decided[unsure] = inside_from_ring(queries[asked[unsure]], full[0], full[1], bad_triangle[sel][unsure],
                                               bad_closest[sel][unsure], tolerance)
            unsure = unsure[decided[unsure] < 0]
        if len(unsure):
            decided[unsure] = (winding_numbers(full[0], full[1], queries[asked[unsure]]) > 0.5).astype(np.int8)
        state[asked] = decided
    return distance, state, triangle.astype(np.int64)


class SkinProbe:
    """Inside and distance queries on a closed skin, answered on a crop where that gives the same answer.

    ``crop`` (points, triangles, box) may be None: then every query runs on the whole skin.
    ``triangles`` may be a callable that builds the whole skin's triangles when a query first needs them.
    """

    def __init__(
        self,
        points: np.ndarray,
        triangles: np.ndarray | Callable[[], np.ndarray],
        crop: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> None:
        self.points = points
        self._triangles = triangles
        self.crop = crop

    @property
    def triangles(self) -> np.ndarray:
        """(m, 3) the whole skin's triangles (a callable given is called when first needed)."""
        if callable(self._triangles):
            self._triangles = self._triangles()
        return self._triangles

    def _whole(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.points, self.triangles, np.full(len(self.triangles), -1, dtype=np.int64)

    def cheap_inside(self, queries: np.ndarray) -> np.ndarray:
        """(k,) int8: 1 inside, 0 outside where the crop's winding number decides (in its box), else -1."""
        state = np.full(len(queries), -1, dtype=np.int8)
        if self.crop is None or len(queries) == 0:
            return state
        points, triangles, lo, hi = self.crop
        inbox = np.flatnonzero(room_in_box(queries, lo, hi) >= 0.0)
        if len(inbox):
            w = winding_numbers(points, triangles, queries[inbox])
            sure = np.abs(w - 0.5) >= SURE
            state[inbox[sure]] = (w[sure] > 0.5).astype(np.int8)
        return state

    def inside_whole(self, queries: np.ndarray) -> np.ndarray:
        """(k,) bool: winding number of the whole skin above 1/2."""
        return winding_numbers(self.points, self.triangles, queries) > 0.5

    def inside(self, queries: np.ndarray) -> np.ndarray:
        """(k,) bool: inside the whole skin (winding number above 1/2), from the crop where it decides."""
        state = self.cheap_inside(queries)
        unknown = np.flatnonzero(state < 0)
        if len(unknown):
            state[unknown] = self.inside_whole(queries[unknown]).astype(np.int8)
        return state == 1

    def distance(self, queries: np.ndarray) -> np.ndarray:
        """(k,) unsigned distance to the whole skin (bitwise as on the whole skin)."""
        if self.crop is None:
            distance, _, _ = point_mesh_distances(self.points, self.triangles, queries)
            return distance
        points, triangles, lo, hi = self.crop
        distance, _, _ = cropped_query(queries, points, triangles, lo, hi, self._whole, np.zeros(len(queries), dtype=bool))
        return distance
