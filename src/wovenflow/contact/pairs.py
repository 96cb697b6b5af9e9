"""The symmetric de-penetration of one pair of tows, computed the same way by both tows' tasks.

Rule (what makes per-tow tasks give an interpenetration-free whole): the overlap of tows X and Y is
split between them. Both tasks solve the *pair* problem from the same inputs (X's and Y's skins before
either moved), in a canonical order (by name), so both get bit-identical displacements for both tows and
each keeps its own part. In each iteration every sample point of either skin (vertices, edge midpoints,
triangle centroids) that lies inside the other skin, or closer to it than the target gap, asks its
parent points to retreat along their move direction by half the missing separation (plus half the
clearance); both sides move at once from the previous iterate. Two faces that face each other meet
halfway, near the mid-surface of the overlap; a node that pokes into a face that cannot respond retreats
all the way over the iterations. Where one tow overlaps a thin part of the other (a yarn edge) past its
middle, the nearest side of the thin part is its far side: a sample there moves on through rather than
pushing that far side onto the near one (which would pinch the thin part shut and fold its sections). The loop ends when no sample is closer than the target gap (signed
distance, negative inside), at ``max_iterations``, or when every wanted move is clamped by the limit.

Across neighbours a tow takes, per point, the largest of its pair displacements (all along the same
direction), which keeps every pair's separation.

Each pair solve runs on the two skins cropped to the pair's box (the overlap of their bounding boxes,
grown by a margin; :mod:`wovenflow.contact.crop`), so its cost follows the size of the overlap, not the
length of the tows. The crop gives the whole skins' answers: every query it cannot answer exactly goes to
the whole skin, and a solve that leaves the crop's exact region (a moved point outside the core, a skin
growing out of its box, a nearest triangle outside the crop) is solved again on the whole skins.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from wovenflow.contact.crop import cropped_query
from wovenflow.contact.crossing import crossing_edges
from wovenflow.contact.inside import signed_distance_and_nearest
from wovenflow.contact.sides import Limits, Side, side_of
from wovenflow.contact.skin import Skin, SkinSource

__all__ = ["PairResult", "boxes_overlap", "pair_displacements", "signed_distances"]


@dataclass(frozen=True)
class PairResult:
    """Outcome of one pair solve: displacement magnitudes for both skins and a record."""

    first: np.ndarray
    second: np.ndarray
    iterations: int
    converged: bool
    initial_depth: float
    residual_depth: float


def boxes_overlap(a: np.ndarray, b: np.ndarray, grow: float) -> bool:
    """True when two (2, 3) boxes overlap after growing each by ``grow`` (length)."""
    return bool(np.all(a[0] - grow <= b[1] + grow) and np.all(b[0] - grow <= a[1] + grow))


def signed_distances(
    points: np.ndarray, vertices: np.ndarray, triangles: np.ndarray, nearest: bool = False
) -> Any:
    """(k,) signed distance of points to a closed outward skin: negative inside.

    Inside is decided by the nearest triangle's normal where the nearest point is inside a triangle,
    else by the winding number (> 1/2); see :mod:`wovenflow.contact.inside`.

    With ``nearest=True`` returns ``(signed distance, nearest triangle (k,) int64)``.
    """
    if len(points) == 0:
        empty = np.zeros(0)
        return (empty, np.zeros(0, dtype=np.int64)) if nearest else empty
    sd, triangle = signed_distance_and_nearest(points, vertices, triangles)
    return (sd, triangle) if nearest else sd


class _CropFailed(Exception):
    """A pair solve left the region its crop answers exactly: solve it on the whole skins."""


def _shortfall(
    points: np.ndarray,
    parents: np.ndarray,
    weights: np.ndarray,
    other: Side,
    other_points: np.ndarray,
    other_bounds: tuple[np.ndarray, np.ndarray],
    reach: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (s,) of each sample to the other skin (``+inf`` out of reach), nearest triangle.

    ``other_points`` are the other side's crop points now, ``other_bounds`` its whole skin's box now.
    """
    samples = np.einsum("sk,skj->sj", weights, points[parents])
    lo = other_bounds[0] - reach
    hi = other_bounds[1] + reach
    near = np.flatnonzero(np.all((samples >= lo) & (samples <= hi), axis=1))
    sd = np.full(len(samples), np.inf)
    tri = np.full(len(samples), -1, dtype=np.int64)
    if len(near):
        distance, state, nearest = cropped_query(
            samples[near], other_points, other.part.triangles, other.crop.lo, other.crop.hi, other.whole(other_points)
        )
        if np.any(nearest < 0):
            raise _CropFailed
        sd[near] = np.where(state == 1, -distance, distance)
        tri[near] = nearest
    return sd, tri


def _triangle_normals(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(t, 3) unit outward normals of triangles."""
    p = points[triangles]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), np.finfo(float).tiny)


#: Below this rate (sample move along its direction per unit of separation gained) a side does not try.
_MIN_EFFICIENCY = 0.3


def _level_asks(
    rows: np.ndarray, sd: np.ndarray, tri: np.ndarray, skin: Skin, other: Skin, other_normals: np.ndarray,
    target: float, overshoot: float, movable: Callable[[np.ndarray], np.ndarray], again: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Asks of the short samples ``rows`` of one skin: ``(own need (v,), need passed to the other)``.

    A sample asks its parents for half the missing separation (all of it when the sample was already
    short in the previous iteration: the other side did not help), divided by the efficiency of its
    move (the cosine between its move direction and the other skin's outward normal there). A sample
    whose parents are all held by their limit, or whose move would be inefficient (a tip moving along
    the other's surface), passes the whole of it to the corners of the other skin's nearest triangle:
    the other side yields where this one cannot. A sample deep inside the other whose move leads away
    from the other's nearest side (it came in through the far side of a thin part) moves on instead,
    with the efficiency of its way out through the far side, and passes nothing.
    """
    need = np.zeros(len(skin.points))
    passed = np.zeros(len(other.points))
    if len(rows) == 0:
        return need, passed
    parents = skin.parents[rows]
    real = skin.weights[rows] > 0.0
    asked = np.unique(parents[real])
    can = np.zeros(len(skin.points), dtype=bool)
    can[asked] = movable(asked)
    weights = skin.weights[rows]
    move = np.einsum("sk,skj->sj", weights, skin.direction[parents])
    move /= np.maximum(np.linalg.norm(move, axis=1, keepdims=True), np.finfo(float).tiny)
    efficiency = np.einsum("sj,sj->s", move, other_normals[tri[rows]])
    # a sample deep inside the other tow whose move leads away from the nearest side came in through
    # the far side of a thin part (a yarn edge): it moves on through the middle, where the far side
    # becomes the nearest, instead of having the near side pushed onto the far one (which pinches the
    # other tow); deeper than the target gap, so a sample on a face it shares with the other is not one
    through = (sd[rows] < -(target + overshoot)) & (efficiency <= -_MIN_EFFICIENCY)
    efficiency = np.where(through, -efficiency, efficiency)
    held = ~np.any(can[parents] & real, axis=1) | (efficiency < _MIN_EFFICIENCY)
    missing = target - sd[rows]
    share = np.where(again[rows], 1.0, 0.5) / np.maximum(efficiency, _MIN_EFFICIENCY)
    amount = np.where(real & ~held[:, None], (share * missing)[:, None] + overshoot, 0.0)
    np.maximum.at(need, parents.ravel(), amount.ravel())
    need[~can] = 0.0
    passing = held & ~through
    if passing.any():
        corners = other.triangles[tri[rows[passing]]]
        np.maximum.at(passed, corners.ravel(), np.repeat(missing[passing] + overshoot, 3))
    return need, passed


def _near_edges(points: np.ndarray, edges: np.ndarray, sd: np.ndarray, cuts: tuple[int, ...], slack: float) -> np.ndarray:
    """Ids of the edges that may touch the other skin: some sample within a quarter of the edge length.

    Every point of an edge lies within a quarter of its length of one of its samples (its two ends and
    its midpoint), so an edge all of whose samples are farther from the other skin cannot cross it.
    Samples out of reach (``inf``) are unknown: their edges stay.
    """
    ends = sd[cuts[0] : cuts[1]]
    a, b, mid = np.abs(ends[edges[:, 0]]), np.abs(ends[edges[:, 1]]), np.abs(sd[cuts[1] : cuts[2]])
    length = np.linalg.norm(points[edges[:, 1]] - points[edges[:, 0]], axis=1)
    unknown = ~(np.isfinite(a) & np.isfinite(b) & np.isfinite(mid))
    close = np.minimum(np.minimum(a, b), mid) <= 0.25 * length * (1.0 + 1e-6) + slack
    return np.flatnonzero(unknown | close)


def _crossings(
    sides: tuple[tuple[np.ndarray, Skin, np.ndarray], tuple[np.ndarray, Skin, np.ndarray]], bump: float
) -> tuple[np.ndarray, np.ndarray]:
    """Retreat ``bump`` for every point of an edge or triangle involved in a crossing of the two skins.

    ``sides`` holds, per skin, its current points, the skin and its samples' signed distances to the other.
    """
    (cx, x, sdx), (cy, y, sdy) = sides
    nx = np.zeros(len(cx))
    ny = np.zeros(len(cy))
    slack = 1e-6 * max(x.triangle_size, y.triangle_size)
    for (pe, skin, sd, po, t, ne, nt) in ((cx, x, sdx, cy, y.triangles, nx, ny), (cy, y, sdy, cx, x.triangles, ny, nx)):
        e = skin.edges[_near_edges(pe, skin.edges, sd, skin.cuts, slack)]
        edge_ids, tri_ids = crossing_edges(pe, e, po, t)
        ne[e[edge_ids].ravel()] = bump
        nt[t[tri_ids].ravel()] = bump
    return nx, ny


def _pair_box(x: Skin | SkinSource, y: Skin | SkinSource, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """The crop box of a pair: the overlap of the two boxes grown by ``reach``, then by a margin.

    The margin (the overlap's largest extent, twice the largest triangle and ``reach``) keeps the
    samples that can be short (all inside the grown overlap) and their parents well inside the crop.
    """
    bx, by = x.bounds, y.bounds
    lo = np.maximum(bx[0], by[0]) - reach
    hi = np.minimum(bx[1], by[1]) + reach
    longest = max(x.triangle_size, y.triangle_size)
    margin = float(np.maximum(hi - lo, 0.0).max()) + 2.0 * longest + reach
    return lo - margin, hi + margin


def _solve(
    x: Skin | SkinSource, y: Skin | SkinSource, target: float, overshoot: float, max_iterations: int, crop: bool = True
) -> PairResult:
    """The pair solve on the skins cropped to the pair's box; on the whole skins when the crop fails."""
    if crop:
        lo, hi = _pair_box(x, y, target + overshoot)
        try:
            return _solve_sides(side_of(x, lo, hi, True), side_of(y, lo, hi, True), target, overshoot, max_iterations)
        except _CropFailed:
            pass
    everywhere = (np.full(3, -np.inf), np.full(3, np.inf))
    sx, sy = side_of(_whole(x), *everywhere, False), side_of(_whole(y), *everywhere, False)
    return _solve_sides(sx, sy, target, overshoot, max_iterations)


def _whole(skin: Skin | SkinSource) -> Skin:
    return skin if isinstance(skin, Skin) else skin.whole()


def _check(side: Side, bounds: tuple[np.ndarray, np.ndarray], moves: np.ndarray) -> None:
    """The crop answers exactly while its skin stays in its box and only core points move."""
    if not side.cropped:
        return
    box = side.bounds
    if np.any(bounds[0] < box[0]) or np.any(bounds[1] > box[1]) or np.any(moves[~side.crop.core] != 0.0):
        raise _CropFailed


def _solve_sides(sx: Side, sy: Side, target: float, overshoot: float, max_iterations: int) -> PairResult:
    x, y = sx.part, sy.part
    px, wx, cuts_x = x.parents, x.weights, x.cuts
    py, wy, cuts_y = y.parents, y.weights, y.cuts
    reach = target + overshoot
    lim_x = Limits(sx, sy.bounds, 4.0 * reach + 0.05 * float((sy.bounds[1] - sy.bounds[0]).min()))
    lim_y = Limits(sy, sx.bounds, 4.0 * reach + 0.05 * float((sx.bounds[1] - sx.bounds[0]).min()))
    mx = np.zeros(len(x.points))
    my = np.zeros(len(y.points))
    initial = None
    depth = 0.0
    converged = False
    iterations = 0
    streak = 0
    short_x: np.ndarray | None = None
    short_y: np.ndarray | None = None
    for iterations in range(1, max_iterations + 1):
        cx = x.points + mx[:, None] * x.direction
        cy = y.points + my[:, None] * y.direction
        box_x, box_y = sx.crop.bounds_with(cx), sy.crop.bounds_with(cy)
        _check(sx, box_x, mx)
        _check(sy, box_y, my)
        normals_x, normals_y = _triangle_normals(cx, x.triangles), _triangle_normals(cy, y.triangles)
        sdx, trx = _shortfall(cx, px, wx, sy, cy, box_y, reach)
        sdy, tr_y = _shortfall(cy, py, wy, sx, cx, box_x, reach)
        if short_x is None:
            short_x, short_y = np.zeros(len(sdx), dtype=bool), np.zeros(len(sdy), dtype=bool)
        assert short_y is not None  # set together with short_x
        depth = float(max(0.0, -sdx[: cuts_x[1]].min(initial=0.0), -sdy[: cuts_y[1]].min(initial=0.0)))
        initial = depth if initial is None else initial
        # the coarsest sample level short of the target (on either side) decides this iteration's
        # moves, so the bulk moves with the points themselves and finer samples only fix what is left
        level = 3
        nx = np.zeros(len(cx))
        ny = np.zeros(len(cy))
        for k in range(3):
            rows_x = cuts_x[k] + np.flatnonzero(sdx[cuts_x[k] : cuts_x[k + 1]] < target)
            rows_y = cuts_y[k] + np.flatnonzero(sdy[cuts_y[k] : cuts_y[k + 1]] < target)
            own_x, to_y = _level_asks(
                rows_x, sdx, trx, x, y, normals_y, target, overshoot, partial(lim_x.movable, mx), short_x
            )
            own_y, to_x = _level_asks(
                rows_y, sdy, tr_y, y, x, normals_x, target, overshoot, partial(lim_y.movable, my), short_y
            )
            nx = np.maximum(own_x, to_x)
            ny = np.maximum(own_y, to_y)
            for need, lim, moved in ((nx, lim_x, mx), (ny, lim_y, my)):
                asked = np.flatnonzero(need)
                need[asked[~lim.movable(moved, asked)]] = 0.0
            if nx.any() or ny.any():
                level = k
                break
        short_x, short_y = sdx < target, sdy < target
        if level == 3:
            # samples are clear (or only clamped points are short); two skew edges may still cross
            # between samples. The bump doubles while crossings persist, so a deep sliver clears fast.
            bump = 2.0 * overshoot * 2.0**streak
            streak += 1
            nx, ny = _crossings(((cx, x, sdx), (cy, y, sdy)), bump)
            clear = bool(np.all(sdx >= target) and np.all(sdy >= target))
            if clear and not (nx.any() or ny.any()):
                converged = True
                iterations -= 1
                break
            for need, lim, moved in ((nx, lim_x, mx), (ny, lim_y, my)):
                asked = np.flatnonzero(need)
                need[asked[~lim.movable(moved, asked)]] = 0.0
            if not (nx.any() or ny.any()):
                break  # what is left is held by the displacement limit
        else:
            streak = 0
        new_x = lim_x.clamp(mx + nx)
        new_y = lim_y.clamp(my + ny)
        if np.array_equal(new_x, mx) and np.array_equal(new_y, my):
            break  # every wanted move is clamped
        mx, my = new_x, new_y
    _check(sx, sx.crop.bounds_with(x.points + mx[:, None] * x.direction), mx)
    _check(sy, sy.crop.bounds_with(y.points + my[:, None] * y.direction), my)
    first = np.zeros(len(sx.points))
    second = np.zeros(len(sy.points))
    first[sx.crop.point_ids] = mx
    second[sy.crop.point_ids] = my
    return PairResult(first, second, iterations, converged, float(initial or 0.0), depth)


def pair_displacements(
    own: Skin | SkinSource, other: Skin | SkinSource, target: float, overshoot: float, max_iterations: int
) -> tuple[np.ndarray, np.ndarray, PairResult]:
    """Displacement magnitudes of ``own``'s and ``other``'s points from splitting their overlap.

    Parameters
    ----------
    own, other : Skin or SkinSource
        The two tows' skins before either moved (their names must differ); a source builds only the
        part of the skin the pair's crop needs.
    target : float
        Separation the moved skins keep (``max(min_gap, clearance)``), length.
    overshoot : float
        Extra half-step added to every retreat so the loop ends (half the clearance), length.
    max_iterations : int

    Returns
    -------
    own_moves : (v_own,) float64
    other_moves : (v_other,) float64
        Magnitudes along each skin's ``direction``, at most its ``limit`` (for a
        :class:`~wovenflow.contact.skin.SkinSource`, indexed like its ``points``).
    result : PairResult
        In canonical (name) order: ``first`` belongs to the smaller name.

    The computation runs in the canonical order, so ``pair_displacements(a, b)`` and
    ``pair_displacements(b, a)`` give identical numbers.

    """
    if own.name == other.name:
        raise ValueError(f"a tow cannot be its own neighbour: {own.name}")
    if own.name < other.name:
        result = _solve(own, other, target, overshoot, max_iterations)
        return result.first, result.second, result
    result = _solve(other, own, target, overshoot, max_iterations)
    return result.second, result.first, result
