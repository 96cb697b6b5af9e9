"""The swept solid mesh of one tow, with one material orientation per element."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wovenflow.data.arrays import frozen
from wovenflow.data.elements import HEX8_FACES, WEDGE6_QUAD_FACES, WEDGE6_TRI_FACES
from wovenflow.data.payload import register

__all__ = ["SKIN_CHUNK", "TowMesh"]

#: Consecutive skin-face rows per chunk of :attr:`TowMesh.skin_chunks`.
SKIN_CHUNK = 64


@register
@dataclass(frozen=True)
class TowMesh:
    """Fiber-aligned solid mesh of one tow.

    Element index ``e`` runs over hexahedra first (``0 .. h-1``), then wedges (``h .. h+w-1``).

    Attributes
    ----------
    name, role : str
    nodes : (n, 3) float64
    hexahedra : (h, 8) int64
        C3D8R connectivity in the order of :mod:`wovenflow.data.elements`, positive volume.
    wedges : (w, 6) int64
        C3D6 connectivity (only with the triangle section-mesh option; empty by default).
    orientations : (h + w, 3, 3) float64
        Rows are material axes 1 (fiber), 2, 3 at each element centroid; orthonormal, right-handed.
    skin_element : (f,) int64
        Element index of each outer skin face.
    skin_face : (f,) int64
        Local face id of each skin face (row of ``HEX8_FACES`` for hexahedra; 0-1 triangle and 2-4
        quadrilateral faces for wedges as in ``WEDGE6_TRI_FACES`` / ``WEDGE6_QUAD_FACES``).
    profile_centroids : (p, 3) float64
        Centroids of the seeded sections (p = number of sections = segments + 1).
    profile_axes : (p, 3, 3) float64
        Material frames of the sections.
    profile_seeds : (p, s, 3) float64
        The perimeter seeds of each section (s = ``perimeter_seeds``), corresponding across sections.
    report : dict
        Quality record (counts, scaled Jacobian min/mean, aspect ratio, volumes, skin distance, axis
        angle) and what later stages did (de-penetration moves ...).
    skin_chunks : (c, 2, 3) float64
        Skin index (see :meth:`with_skin_index`): lower and upper corner of the box of the nodes of each
        run of :data:`SKIN_CHUNK` consecutive skin-face rows (the last run may be shorter). Empty when
        not computed (meshes from older stores): the contact stages then scan the whole skin.
    skin_triangle_size : float
        Diagonal of the largest bounding box of a triangle of :meth:`skin_triangles` (length); -1.0 when
        not computed.

    """

    name: str
    role: str
    nodes: np.ndarray
    hexahedra: np.ndarray
    wedges: np.ndarray
    orientations: np.ndarray
    skin_element: np.ndarray
    skin_face: np.ndarray
    profile_centroids: np.ndarray
    profile_axes: np.ndarray
    profile_seeds: np.ndarray
    report: dict[str, Any] = field(default_factory=dict)
    skin_chunks: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 3)))
    skin_triangle_size: float = -1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "nodes", frozen(self.nodes, np.float64, (None, 3), "nodes"))
        object.__setattr__(self, "hexahedra", frozen(self.hexahedra, np.int64, (None, 8), "hexahedra"))
        object.__setattr__(self, "wedges", frozen(self.wedges, np.int64, (None, 6), "wedges"))
        m = len(self.hexahedra) + len(self.wedges)
        object.__setattr__(self, "orientations", frozen(self.orientations, np.float64, (m, 3, 3), "orientations"))
        object.__setattr__(self, "skin_element", frozen(self.skin_element, np.int64, (None,), "skin_element"))
        f = len(self.skin_element)
        object.__setattr__(self, "skin_face", frozen(self.skin_face, np.int64, (f,), "skin_face"))
        object.__setattr__(self, "profile_centroids", frozen(self.profile_centroids, np.float64, (None, 3), "profile_centroids"))
        p = len(self.profile_centroids)
        object.__setattr__(self, "profile_axes", frozen(self.profile_axes, np.float64, (p, 3, 3), "profile_axes"))
        object.__setattr__(self, "profile_seeds", frozen(self.profile_seeds, np.float64, (p, None, 3), "profile_seeds"))
        object.__setattr__(self, "skin_chunks", frozen(self.skin_chunks, np.float64, (None, 2, 3), "skin_chunks"))
        object.__setattr__(self, "skin_triangle_size", float(self.skin_triangle_size))
        for label, conn in (("hexahedra", self.hexahedra), ("wedges", self.wedges)):
            if conn.size and (conn.min() < 0 or conn.max() >= len(self.nodes)):
                raise ValueError(f"tow {self.name}: {label} node index out of range [0, {len(self.nodes)})")

    @property
    def element_count(self) -> int:
        """Number of solid elements (hexahedra + wedges)."""
        return len(self.hexahedra) + len(self.wedges)

    def skin_polygons(self) -> tuple[np.ndarray, np.ndarray]:
        """Node ids of the skin faces: ``(quads (fq, 4), triangles (ft, 3))`` with outward order.

        Also see :meth:`skin_face_rows`, which says which skin face each row came from.
        """
        quads, tris, _, _ = self._skin_split()
        return quads, tris

    def skin_face_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices into ``skin_element`` of the rows of :meth:`skin_polygons` (quads, triangles)."""
        _, _, quad_rows, tri_rows = self._skin_split()
        return quad_rows, tri_rows

    def _skin_split(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        h = len(self.hexahedra)
        is_hex = self.skin_element < h
        hex_rows = np.flatnonzero(is_hex)
        quads = [np.take_along_axis(self.hexahedra[self.skin_element[hex_rows]], HEX8_FACES[self.skin_face[hex_rows]], axis=1)]
        quad_rows = [hex_rows]
        tris = [np.zeros((0, 3), dtype=np.int64)]
        tri_rows = [np.zeros(0, dtype=np.int64)]
        wedge_rows = np.flatnonzero(~is_hex)
        if len(wedge_rows):
            wedge = self.wedges[self.skin_element[wedge_rows] - h]
            local = self.skin_face[wedge_rows]
            is_tri = local < 2
            rows_t = wedge_rows[is_tri]
            tris.append(np.take_along_axis(wedge[is_tri], WEDGE6_TRI_FACES[local[is_tri]], axis=1))
            tri_rows.append(rows_t)
            rows_q = wedge_rows[~is_tri]
            quads.append(np.take_along_axis(wedge[~is_tri], WEDGE6_QUAD_FACES[local[~is_tri] - 2], axis=1))
            quad_rows.append(rows_q)
        return (
            np.concatenate(quads).astype(np.int64),
            np.concatenate(tris).astype(np.int64),
            np.concatenate(quad_rows).astype(np.int64),
            np.concatenate(tri_rows).astype(np.int64),
        )

    def skin_face_nodes(self) -> np.ndarray:
        """(f, 4) int64 node ids of each skin face, rows as in ``skin_element``; triangles padded with -1."""
        quads, tris = self.skin_polygons()
        quad_rows, tri_rows = self.skin_face_rows()
        table = np.full((len(self.skin_element), 4), -1, dtype=np.int64)
        table[quad_rows] = quads
        table[tri_rows, :3] = tris
        return table

    def skin_triangles(self) -> tuple[np.ndarray, np.ndarray]:
        """Triangulated skin: ``(triangles (t, 3) int64 outward, source_row (t,) int64)``.

        Each quad gives two triangles (0,1,2) and (0,2,3); ``source_row`` indexes ``skin_element``.
        """
        quads, tris, quad_rows, tri_rows = self._skin_split()
        triangles = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]], tris])
        rows = np.concatenate([quad_rows, quad_rows, tri_rows])
        return triangles, rows

    @property
    def has_skin_index(self) -> bool:
        """True when :attr:`skin_chunks` and :attr:`skin_triangle_size` hold this mesh's skin index."""
        f = len(self.skin_element)
        return f > 0 and self.skin_triangle_size >= 0.0 and len(self.skin_chunks) == -(-f // SKIN_CHUNK)

    def with_skin_index(self) -> TowMesh:
        """A copy with the skin index: :attr:`skin_chunks` and :attr:`skin_triangle_size` (one pass, O(f)).

        Computed once by the task that makes the nodes, so that every neighbour's task can crop this
        skin to a box without a pass over all of it. The triangle size is the one the contact stages
        take from the whole skin (``sqrt`` of the largest squared box diagonal), bit for bit.
        """
        f = len(self.skin_element)
        if f == 0:
            return self
        quads, tris, quad_rows, tri_rows = self._skin_split()
        nodes = np.asarray(self.nodes)
        # the node ids of each skin face by row; a triangle face repeats its first node (same box)
        corners = np.empty((f, 4), dtype=np.int64)
        corners[quad_rows] = quads
        corners[tri_rows] = np.column_stack([tris, tris[:, 0]])
        starts = np.arange(0, f, SKIN_CHUNK)
        chunks = np.empty((len(starts), 2, 3))
        by_corner = np.ascontiguousarray(corners.T)  # (4, f): a reduction over rows runs along contiguous memory
        for k in range(3):
            values = np.ascontiguousarray(nodes[:, k])[by_corner]
            chunks[:, 0, k] = np.minimum.reduceat(values.min(axis=0), starts)
            chunks[:, 1, k] = np.maximum.reduceat(values.max(axis=0), starts)
        size = _triangle_size(nodes, np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]], tris]))
        return self._copy(nodes, self.report, chunks, size)

    def with_nodes(self, nodes: np.ndarray, report: dict[str, Any] | None = None) -> TowMesh:
        """Return a copy with moved nodes (same connectivity) and the report updated with ``report``.

        A mesh with a skin index gets the index of its moved nodes.
        """
        merged = dict(self.report) if report is None else {**self.report, **report}
        if self.has_skin_index and np.array_equal(nodes, self.nodes):
            return self._copy(nodes, merged, self.skin_chunks, self.skin_triangle_size)
        moved = self._copy(nodes, merged, np.zeros((0, 2, 3)), -1.0)
        return moved.with_skin_index() if self.has_skin_index else moved

    def _copy(self, nodes: np.ndarray, report: dict[str, Any], chunks: np.ndarray, size: float) -> TowMesh:
        return TowMesh(
            self.name, self.role, nodes, self.hexahedra, self.wedges, self.orientations,
            self.skin_element, self.skin_face, self.profile_centroids, self.profile_axes,
            self.profile_seeds, report, chunks, size,
        )


def _triangle_size(nodes: np.ndarray, triangles: np.ndarray) -> float:
    """Diagonal of the largest triangle bounding box (as ``contact.crop.triangle_size`` takes it)."""
    if len(triangles) == 0:
        return 0.0
    d = []
    for k in range(3):
        column = np.ascontiguousarray(nodes[:, k])
        a, b, c = (column[np.ascontiguousarray(triangles[:, j])] for j in range(3))
        d.append(np.maximum(np.maximum(a, b), c) - np.minimum(np.minimum(a, b), c))
    return float(np.sqrt((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).max()))
