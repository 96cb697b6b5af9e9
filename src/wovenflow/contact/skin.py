"""The outward skin of a tow as the contact algorithms see it: points, triangles, move directions, limits.

A :class:`Skin` is built from one tow alone (its surface, or its mesh's skin faces), so every task that
needs it builds the same one: the pair computations in :mod:`wovenflow.contact.pairs` rely on this.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from wovenflow.contact.chunks import ChunkedSkin, chunked
from wovenflow.contact.crop import (
    Crop,
    SkinProbe,
    TriangleIndex,
    column_bounds,
    crop_triangles,
    triangle_boxes,
    triangle_size,
)
from wovenflow.data.surfaces import TowSurface
from wovenflow.data.towmesh import TowMesh

__all__ = [
    "Skin",
    "SkinSource",
    "inward_normals",
    "local_thickness",
    "mesh_skin",
    "mesh_source",
    "node_sections",
    "point_extent",
    "polygon_inward_normals",
    "sample_points",
    "skin_part",
    "surface_skin",
    "surface_source",
    "unique_edges",
]


@dataclass(frozen=True)
class Skin:
    """Closed outward triangle skin of one tow, with what its points may do.

    Attributes
    ----------
    name, role : str
    ids : (v,) int64
        Ids of the skin points in the tow's own node / vertex array.
    points : (v, 3) float64
    triangles : (t, 3) int64
        Outward triangles, indices into ``points``.
    direction : (v, 3) float64
        Unit direction each point moves in when it must retreat (toward the tow's interior).
    max_displacement : float
        Largest total displacement as a fraction of the local thickness (see :meth:`limits`).
    edges : (e, 2) int64
        Unique edges of ``triangles``.
    parents, weights : (s, 3) int64, (s, 3) float64
        Contact sample points (see :func:`sample_points`).
    cuts : tuple of int
        Sample index ranges of the levels: points ``[c0, c1)``, edge midpoints, triangle centroids.

    """

    name: str
    role: str
    ids: np.ndarray
    points: np.ndarray
    triangles: np.ndarray
    direction: np.ndarray
    max_displacement: float
    edges: np.ndarray
    parents: np.ndarray
    weights: np.ndarray
    cuts: tuple[int, ...]

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) bounding box of the points."""
        return column_bounds(self.points)

    @cached_property
    def triangle_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """(t, 3) lower and upper corners of each triangle's bounding box."""
        return triangle_boxes(self.points, self.triangles)

    @cached_property
    def triangle_size(self) -> float:
        """Diagonal of the largest triangle box (at least the longest edge)."""
        return triangle_size(self.triangle_boxes)

    @cached_property
    def extent(self) -> float:
        """Largest extent of the box of the points, length."""
        return point_extent(self.points)

    @cached_property
    def triangle_index(self) -> TriangleIndex:
        """The triangles sorted for repeated crops (:class:`~wovenflow.contact.crop.TriangleIndex`)."""
        return TriangleIndex(self.points, self.triangles, self.triangle_boxes)

    def limits(self, which: np.ndarray, probe: SkinProbe | None = None) -> np.ndarray:
        """Largest total displacement (length) of the points ``which``: fraction x local thickness.

        Each point's value depends on that point and the skin only, so it can be computed for any
        subset, in any order, with the same result. ``probe`` (on this skin, see
        :class:`wovenflow.contact.crop.SkinProbe`) answers the queries on a crop where it can.
        """
        idx = np.asarray(which, dtype=np.int64)
        thickness = local_thickness(
            self.points, self.triangles, self.direction[idx], start=self.points[idx], probe=probe, extent=self.extent
        )
        return self.max_displacement * thickness


def inward_normals(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(v, 3) unit inward vertex normals of an outward triangle surface (area weighted)."""
    p = points[triangles]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])  # 2 x area x outward unit normal
    acc = np.zeros_like(points)
    for k in range(3):
        np.add.at(acc, triangles[:, k], face)
    norm = np.linalg.norm(acc, axis=1, keepdims=True)
    return -acc / np.where(norm > 0, norm, 1.0)


def polygon_inward_normals(points: np.ndarray, quads: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(v, 3) unit inward vertex normals of an outward quad/triangle skin, area weighted.

    A quad's normal is the cross product of its diagonals (independent of how it is triangulated), so
    symmetric meshes get symmetric normals.
    """
    acc = np.zeros_like(points)
    if len(quads):
        q = points[quads]
        face = 0.5 * np.cross(q[:, 2] - q[:, 0], q[:, 3] - q[:, 1])
        for k in range(4):
            np.add.at(acc, quads[:, k], face)
    if len(triangles):
        p = points[triangles]
        face = 0.5 * np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        for k in range(3):
            np.add.at(acc, triangles[:, k], face)
    norm = np.linalg.norm(acc, axis=1, keepdims=True)
    return -acc / np.where(norm > 0, norm, 1.0)


def local_thickness(
    points: np.ndarray,
    triangles: np.ndarray | Callable[[], np.ndarray],
    direction: np.ndarray,
    steps: int = 12,
    bisections: int = 6,
    start: np.ndarray | None = None,
    probe: SkinProbe | None = None,
    extent: float | None = None,
) -> np.ndarray:
    """Local thickness of the tow at each start point, (k,) float64 (length).

    The smaller of the chord from the point along ``direction`` through the tow and the diameter of the
    largest ball centred at the chord's midpoint. The chord comes from a vectorised ray march: winding numbers (against the skin ``points``/``triangles``) of
    ``start + t * direction`` on a geometric grid of ``t`` up to the skin's largest bounding-box extent,
    then ``bisections`` bisection steps on the first exit. Rays that never leave get the largest extent;
    rays that never enter (a direction pointing out of the tow) get 0.
    ``start`` defaults to ``points`` (then ``direction`` is (v, 3)). ``probe`` answers the inside and
    distance queries (default: on the whole skin ``points``/``triangles``; a cropped probe gives the same).
    ``extent`` is the largest extent of the box of ``points`` when known (:func:`point_extent`).
    """
    extent = point_extent(points) if extent is None else extent
    origin = points if start is None else np.asarray(start, dtype=np.float64)
    v = len(origin)
    if v == 0 or extent == 0.0:
        return np.zeros(v)
    probe = SkinProbe(points, triangles) if probe is None else probe
    # geometric grid: fine near the surface (thin tows), coarse far away (wide ones)
    t = extent * np.geomspace(1e-3, 1.0, steps)
    probes = (origin[:, None, :] + t[None, :, None] * direction[:, None, :]).reshape(-1, 3)
    inside = _ray_inside(probe, probes, v, steps)
    entered = np.maximum.accumulate(inside, axis=1)
    exited = entered & ~inside
    first = np.where(exited.any(axis=1), exited.argmax(axis=1), steps)
    hi = np.where(first < steps, t[np.minimum(first, steps - 1)], extent)
    lo = np.where(first > 0, t[np.maximum(first - 1, 0)], 0.0)
    lo = np.where(first < steps, lo, extent)
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        inside_mid = probe.inside(origin + mid[:, None] * direction)
        lo = np.where(inside_mid, mid, lo)
        hi = np.where(inside_mid, hi, mid)
    chord = 0.5 * (lo + hi)
    # the tow's thickness there: the diameter of the largest ball at the chord's midpoint (a chord along
    # the width of a flat tow is long, but the tow is thin)
    middle = origin + 0.5 * chord[:, None] * direction
    radius = probe.distance(middle)
    ball_inside = probe.inside(middle)
    thickness = np.where(ball_inside, np.minimum(chord, 2.0 * radius), chord)
    # a ray that never enters the tow (a direction that points out, at a sharp corner): no room to move
    return np.where(entered[:, -1], thickness, 0.0)


def _ray_inside(probe: SkinProbe, probes: np.ndarray, v: int, steps: int) -> np.ndarray:
    """(v, steps) bool inside state of the ray probes, as the whole skin's winding numbers give it.

    Only the first exit of each ray (and whether it entered) is used: a ray whose first exit the crop
    decides (every probe before it decided) needs no other probe; the other rays ask the whole skin.
    """
    known = probe.cheap_inside(probes).reshape(v, steps)
    inside = known == 1
    decided = np.logical_and.accumulate(known >= 0, axis=1)
    resolved = (np.maximum.accumulate(inside, axis=1) & ~inside & decided).any(axis=1)
    need = ~resolved[:, None] & (known < 0)
    if need.any():
        inside[need] = probe.inside_whole(probes.reshape(v, steps, 3)[need])
    return inside


def unique_edges(triangles: np.ndarray) -> np.ndarray:
    """(e, 2) int64 sorted unique edges of a triangle list (sorted by first, then second node)."""
    if len(triangles) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    width = int(edges.max()) + 1
    code = np.unique(edges[:, 0].astype(np.int64) * width + edges[:, 1])
    return np.stack([code // width, code % width], axis=1).astype(np.int64)


def sample_points(triangles: np.ndarray, v: int) -> tuple[np.ndarray, np.ndarray]:
    """Points checked for contact on a triangle skin: vertices, edge midpoints, triangle centroids.

    Returns
    -------
    parents : (s, 3) int64
        The (up to three) skin points each sample interpolates.
    weights : (s, 3) float64
        Interpolation weights (rows sum to 1).

    """
    verts = np.arange(v, dtype=np.int64)
    edges = unique_edges(triangles)
    parents = np.concatenate(
        [np.stack([verts, verts, verts], axis=1), np.column_stack([edges, edges[:, 1]]), triangles]
    ).astype(np.int64)
    weights = np.concatenate(
        [
            np.tile([1.0, 0.0, 0.0], (v, 1)),
            np.tile([0.5, 0.5, 0.0], (len(edges), 1)),
            np.full((len(triangles), 3), 1.0 / 3.0),
        ]
    )
    return parents, weights


def node_sections(mesh: TowMesh, nodes: np.ndarray) -> np.ndarray:
    """(k,) int64 index of the section (``profile_centroids``) each point lies on.

    Among the four nearest section centroids (a far section's plane may pass near a node of a curved
    tow), the one whose plane is nearest.
    """
    centroids = mesh.profile_centroids
    if len(centroids) == 0:
        return np.zeros(len(nodes), dtype=np.int64)
    near = min(4, len(centroids))
    _, candidates = cKDTree(centroids).query(nodes, k=near)
    candidates = np.asarray(candidates, dtype=np.int64).reshape(len(nodes), near)
    offset = nodes[:, None, :] - centroids[candidates]
    along = np.abs(np.einsum("kcj,kcj->kc", offset, mesh.profile_axes[candidates, 0, :]))
    best = np.argmin(along, axis=1)
    return candidates[np.arange(len(nodes)), best]


def _finish(
    name: str, role: str, ids: np.ndarray, points: np.ndarray, triangles: np.ndarray,
    direction: np.ndarray, max_displacement: float,
) -> Skin:
    edges = unique_edges(triangles)
    parents, weights = sample_points(triangles, len(points))
    cuts = (0, len(points), len(points) + len(edges), len(parents))
    return Skin(name, role, ids, points, triangles, direction, max_displacement, edges, parents, weights, cuts)


def skin_part(skin: Skin, point_ids: np.ndarray, triangles: np.ndarray) -> Skin:
    """The skin made of some of ``skin``'s triangles: ``triangles`` index the sorted ``point_ids``.

    Points keep their position and direction, so the part's samples (in the order of the sorted ids)
    are the whole skin's samples of those triangles, at bitwise the same positions.
    """
    ids = np.asarray(point_ids, dtype=np.int64)
    return _finish(skin.name, skin.role, skin.ids[ids], skin.points[ids], triangles, skin.direction[ids], skin.max_displacement)


def surface_skin(tow: TowSurface, max_displacement: float) -> Skin:
    """Skin of a tow surface; points move along the inward vertex normal."""
    points = np.asarray(tow.vertices, dtype=np.float64)
    triangles = np.asarray(tow.faces, dtype=np.int64)
    ids = np.arange(len(points), dtype=np.int64)
    return _finish(tow.name, tow.role, ids, points, triangles, inward_normals(points, triangles), max_displacement)


def mesh_skin(mesh: TowMesh, max_displacement: float, move_direction: str) -> Skin:
    """Skin of a swept mesh (its skin faces, triangulated); points move per ``move_direction``.

    ``"normal"``: inward vertex normal of the skin; ``"centerline"``: toward the centroid of the node's
    section (falls back to the normal where the node sits on the centroid).
    """
    triangles_all, _ = mesh.skin_triangles()
    ids, local = np.unique(triangles_all, return_inverse=True)
    triangles = local.reshape(-1, 3).astype(np.int64)
    points = np.asarray(mesh.nodes[ids], dtype=np.float64)
    quads, tris = mesh.skin_polygons()
    normals = polygon_inward_normals(points, np.searchsorted(ids, quads), np.searchsorted(ids, tris))
    direction = normals
    if move_direction == "centerline":
        toward = mesh.profile_centroids[node_sections(mesh, points)] - points
        norm = np.linalg.norm(toward, axis=1, keepdims=True)
        direction = np.where(norm > 1e-12, toward / np.where(norm > 0, norm, 1.0), normals)
    return _finish(mesh.name, mesh.role, ids.astype(np.int64), points, triangles, direction, max_displacement)


@dataclass(frozen=True)
class SkinSource:
    """A neighbour's skin before it is built: the crop of a pair solve builds only its own part.

    ``points`` (n, 3) are the surface vertices or the mesh nodes (interior nodes unused);
    ``triangles_of()`` gives the outward skin triangles (m, 3) into them, built only when a query needs
    the whole skin. ``directions(ids)`` gives the move directions of the points ``ids`` (k,) -> (k, 3),
    bitwise those of the whole :class:`Skin` (they are computed from all the faces around each point);
    ``whole()`` builds the whole skin. ``index`` (a mesh's stored skin index,
    :class:`~wovenflow.contact.chunks.ChunkedSkin`) gives the box, the largest triangle and the crops
    without a pass over the whole skin; without it they come from the triangles.
    """

    name: str
    role: str
    points: np.ndarray
    max_displacement: float
    directions: Callable[[np.ndarray], np.ndarray]
    whole: Callable[[], Skin]
    triangles_of: Callable[[], np.ndarray]
    index: ChunkedSkin | None = None

    @cached_property
    def triangles(self) -> np.ndarray:
        """(m, 3) int64 the whole skin's outward triangles."""
        return self.triangles_of()

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) bounding box of the skin points (the points the triangles use): of the triangle boxes."""
        if self.index is not None:
            return self.index.bounds
        lo, hi = self.triangle_boxes
        return np.stack([column_bounds(lo)[0], column_bounds(hi)[1]])

    @cached_property
    def triangle_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """(t, 3) lower and upper corners of each triangle's bounding box."""
        return triangle_boxes(self.points, self.triangles)

    @cached_property
    def triangle_size(self) -> float:
        """Diagonal of the largest triangle box (at least the longest edge)."""
        if self.index is not None:
            return self.index.triangle_size
        return triangle_size(self.triangle_boxes)

    @cached_property
    def extent(self) -> float:
        """Largest extent of the box of ``points`` (as :func:`local_thickness` takes it), length."""
        return point_extent(self.points)

    def crop(self, lo: np.ndarray, hi: np.ndarray) -> Crop:
        """The crop of the skin to ``[lo, hi]`` (:func:`~wovenflow.contact.crop.crop_triangles`)."""
        if self.index is not None:
            return self.index.crop(lo, hi)
        return crop_triangles(self.points, self.triangles, lo, hi, self.triangle_boxes)

    def part(self, point_ids: np.ndarray, triangles: np.ndarray) -> Skin:
        """The skin of some triangles (indices into the sorted ``point_ids``), as :func:`skin_part` gives it."""
        ids = np.asarray(point_ids, dtype=np.int64)
        return _finish(self.name, self.role, ids, self.points[ids], triangles, self.directions(ids), self.max_displacement)


def point_extent(points: np.ndarray) -> float:
    """Largest extent of the box of ``points`` (k, 3) (``np.ptp(points, axis=0).max()``, bit for bit); 0.0 if none."""
    if len(points) == 0:
        return 0.0
    box = column_bounds(points)
    return float((box[1] - box[0]).max())


def _around(points: np.ndarray, ids: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The faces (in order) that use any of the points ``ids``."""
    mask = np.zeros(len(points), dtype=bool)
    mask[ids] = True
    if len(faces) == 0:
        return faces
    hit = mask[faces[:, 0]]
    for k in range(1, faces.shape[1]):
        hit |= mask[faces[:, k]]
    return faces[hit]


def surface_source(tow: TowSurface, max_displacement: float) -> SkinSource:
    """:func:`surface_skin` of a neighbour, built per crop."""
    points = np.asarray(tow.vertices, dtype=np.float64)
    triangles = np.asarray(tow.faces, dtype=np.int64)

    def directions(ids: np.ndarray) -> np.ndarray:
        ring = _around(points, ids, triangles)
        used = np.unique(ring)
        return inward_normals(points[used], np.searchsorted(used, ring))[np.searchsorted(used, ids)]

    return SkinSource(tow.name, tow.role, points, max_displacement, directions,
                      lambda: surface_skin(tow, max_displacement), lambda: triangles)


def mesh_source(mesh: TowMesh, max_displacement: float, move_direction: str) -> SkinSource:
    """:func:`mesh_skin` of a neighbour, built per crop (``points`` are all the mesh nodes).

    With the mesh's stored skin index (:func:`~wovenflow.contact.chunks.chunked`) no step reads the
    whole skin: the crops, the box, the largest triangle and the directions come from the chunks near
    the crop. Without it (older stores, wedges) the skin faces are split once here.
    """
    nodes = np.asarray(mesh.nodes, dtype=np.float64)
    index = chunked(mesh)

    def centerline(ids: np.ndarray, normals: np.ndarray) -> np.ndarray:
        if move_direction != "centerline":
            return normals
        points = nodes[ids]
        toward = mesh.profile_centroids[node_sections(mesh, points)] - points
        norm = np.linalg.norm(toward, axis=1, keepdims=True)
        return np.where(norm > 1e-12, toward / np.where(norm > 0, norm, 1.0), normals)

    def whole() -> Skin:
        return mesh_skin(mesh, max_displacement, move_direction)

    if index is not None:
        chunks = index

        def chunk_directions(ids: np.ndarray) -> np.ndarray:
            near_quads = chunks.faces_around(ids)
            used = np.unique(near_quads)
            no_tris = np.zeros((0, 3), dtype=np.int64)
            normals = polygon_inward_normals(nodes[used], np.searchsorted(used, near_quads), no_tris)
            return centerline(ids, normals[np.searchsorted(used, ids)])

        return SkinSource(mesh.name, mesh.role, nodes, max_displacement, chunk_directions, whole,
                          chunks.triangles, chunks)

    # the skin faces split once: the triangles as TowMesh.skin_triangles splits them, and the directions
    quads, tris = mesh.skin_polygons()
    triangles_all = np.asarray(np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]], tris]), dtype=np.int64)

    def directions(ids: np.ndarray) -> np.ndarray:
        near_quads, near_tris = _around(nodes, ids, quads), _around(nodes, ids, tris)
        used = np.unique(np.concatenate([near_quads.ravel(), near_tris.ravel()]))
        normals = polygon_inward_normals(nodes[used], np.searchsorted(used, near_quads), np.searchsorted(used, near_tris))
        return centerline(ids, normals[np.searchsorted(used, ids)])

    return SkinSource(mesh.name, mesh.role, nodes, max_displacement, directions, whole, lambda: triangles_all)
