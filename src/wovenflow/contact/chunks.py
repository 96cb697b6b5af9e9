"""A neighbour's skin cropped through its stored skin index: the work of a crop follows the crop, not the tow.

A tow's mesh task stores the box of every run of :data:`~wovenflow.data.towmesh.SKIN_CHUNK` consecutive
skin-face rows and the size of its largest skin triangle (:meth:`~wovenflow.data.towmesh.TowMesh.with_skin_index`).
From those, a pair solve in a neighbour's task finds everything it took from the whole skin with a pass
over it, with the same values bit for bit:

* the skin's box (of the chunk boxes) and its largest triangle (stored);
* the crop (:class:`~wovenflow.contact.crop.Crop`): the triangles whose box meets ``[lo, hi]``, in the
  whole skin's order, from the faces of the chunks whose box meets it (a triangle lies in its face's box,
  a face in its chunk's box);
* which crop points are core: a triangle that uses a crop point ``p`` has ``p`` in its box, so its face
  meets the box of the crop points, and counting the triangles of those faces counts all of ``p``'s;
* the box of the skin points outside the crop: the points of the chunks that meet the box of the crop
  points, minus the crop, and the boxes of the other chunks (which hold no crop point);
* the move directions of the crop points (from the faces around them, which meet the box of those points).

Only meshes of hexahedra: face row ``r`` gives triangles ``r`` and ``f + r`` of the whole skin
(:meth:`~wovenflow.data.towmesh.TowMesh.skin_triangles`). The faces a crop reads are counted in
:attr:`ChunkedSkin.faces_read` (the tests check it does not follow the tow's length).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from wovenflow.contact.crop import Crop, column_bounds
from wovenflow.data.elements import HEX8_FACES
from wovenflow.data.towmesh import SKIN_CHUNK, TowMesh

__all__ = ["ChunkedSkin", "chunked"]


def chunked(mesh: TowMesh) -> ChunkedSkin | None:
    """The chunked skin of ``mesh``, or None when it has no skin index or has wedges."""
    if len(mesh.wedges) or not mesh.has_skin_index:
        return None
    return ChunkedSkin(mesh)


class ChunkedSkin:
    """The skin of a hexahedral mesh with a skin index, read a few chunks at a time."""

    def __init__(self, mesh: TowMesh) -> None:
        self.mesh = mesh
        self.nodes = np.asarray(mesh.nodes, dtype=np.float64)
        self.faces = len(mesh.skin_element)
        self.lo = np.ascontiguousarray(mesh.skin_chunks[:, 0, :].T)
        self.hi = np.ascontiguousarray(mesh.skin_chunks[:, 1, :].T)
        self.triangle_size = float(mesh.skin_triangle_size)
        self.faces_read = 0
        self._around: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) box of the skin points (the points the skin triangles use)."""
        return np.array([[self.lo[k].min() for k in range(3)], [self.hi[k].max() for k in range(3)]])

    def chunks_meeting(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(c,) bool: which chunks' boxes meet ``[lo, hi]``."""
        meet = np.ones(self.lo.shape[1], dtype=bool)
        for k in range(3):
            meet &= (self.lo[k] <= hi[k]) & (self.hi[k] >= lo[k])
        return meet

    def _rows(self, chunks: np.ndarray) -> np.ndarray:
        """Sorted face rows of the chunks ``chunks`` (sorted ids)."""
        if len(chunks) == 0:
            return np.zeros(0, dtype=np.int64)
        rows = (chunks[:, None] * SKIN_CHUNK + np.arange(SKIN_CHUNK)[None, :]).ravel()
        return rows[rows < self.faces].astype(np.int64)

    def quads(self, rows: np.ndarray) -> np.ndarray:
        """(k, 4) int64 node ids of the skin faces ``rows`` (outward order, as :meth:`TowMesh.skin_polygons`)."""
        mesh = self.mesh
        self.faces_read += len(rows)
        return np.take_along_axis(mesh.hexahedra[mesh.skin_element[rows]], HEX8_FACES[mesh.skin_face[rows]], axis=1)

    def faces_meeting(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(rows (k,) sorted, quads (k, 4))``: every skin face whose box meets ``[lo, hi]``."""
        rows = self._rows(np.flatnonzero(self.chunks_meeting(lo, hi)))
        quads = self.quads(rows)
        keep = _meeting(self.nodes, quads, lo, hi)
        return rows[keep], quads[keep]

    def crop(self, lo: np.ndarray, hi: np.ndarray) -> Crop:
        """The crop of the whole skin to ``[lo, hi]``, as :func:`~wovenflow.contact.crop.crop_triangles` gives it."""
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        rows = self._rows(np.flatnonzero(self.chunks_meeting(lo, hi)))
        quads = self.quads(rows)
        code = _codes(self.nodes, quads, lo, hi)
        keep_first, keep_second = _none_beyond(code, (0, 1, 2)), _none_beyond(code, (0, 2, 3))
        first, second = quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]
        # whole-skin ids: row r gives triangles r and f + r, so the two runs are in the whole skin's order
        triangle_ids = np.concatenate([rows[keep_first], self.faces + rows[keep_second]]).astype(np.int64)
        kept = np.concatenate([first[keep_first], second[keep_second]])
        point_ids, local = np.unique(kept, return_inverse=True)
        point_ids = point_ids.astype(np.int64)
        local = local.reshape(-1).astype(np.int64)
        box = column_bounds(self.nodes[point_ids])
        near = self.chunks_meeting(box[0], box[1])
        near_rows = self._rows(np.flatnonzero(near))
        near_quads = self.quads(near_rows)
        # the triangles of every face that can use a crop point: all of the crop points' triangles
        around = near_quads[_meeting(self.nodes, near_quads, box[0], box[1])]
        self._around = (point_ids, around)  # the faces the directions of these points read
        counts = _counts(around, point_ids)
        core = np.bincount(local, minlength=len(point_ids)) == counts
        rest_lo, rest_hi = self._rest(near, near_quads, point_ids)
        return Crop(point_ids, local.reshape(-1, 3), triangle_ids, 2 * self.faces, core, lo, hi, rest_lo, rest_hi)

    def _rest(self, near: np.ndarray, near_quads: np.ndarray, point_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Box of the skin points outside the crop: the near chunks' points less the crop, and the far chunks."""
        rest_lo, rest_hi = np.full(3, np.inf), np.full(3, -np.inf)
        far = ~near
        if far.any():
            for k in range(3):
                rest_lo[k] = self.lo[k][far].min()
                rest_hi[k] = self.hi[k][far].max()
        used = np.unique(near_quads)
        rest = used[~np.isin(used, point_ids, assume_unique=True)]
        if len(rest):
            box = column_bounds(self.nodes[rest])
            rest_lo, rest_hi = np.minimum(rest_lo, box[0]), np.maximum(rest_hi, box[1])
        return rest_lo, rest_hi

    def triangles(self) -> np.ndarray:
        """(2f, 3) int64 the whole skin's triangles (:meth:`TowMesh.skin_triangles`)."""
        quads = self.quads(np.arange(self.faces, dtype=np.int64))
        return np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]).astype(np.int64)

    def faces_around(self, ids: np.ndarray) -> np.ndarray:
        """(k, 4) the skin faces (in row order) that use any of the nodes ``ids``."""
        if len(ids) == 0:
            return np.zeros((0, 4), dtype=np.int64)
        last = self._around
        if last is not None and len(last[0]) == len(ids) and np.array_equal(last[0], ids):
            quads = last[1]  # the faces that meet the box of the points of the last crop
        else:
            box = column_bounds(self.nodes[ids])
            _, quads = self.faces_meeting(box[0], box[1])
        hit = np.isin(quads, ids).any(axis=1)
        return quads[hit]


def _codes(points: np.ndarray, faces: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(k, c) uint8 per face corner: one bit per plane of ``[lo, hi]`` the corner lies beyond."""
    code = np.zeros(faces.shape, dtype=np.uint8)
    for k in range(3):
        values = points[faces, k]
        code |= (values < lo[k]).astype(np.uint8) << np.uint8(2 * k)
        code |= (values > hi[k]).astype(np.uint8) << np.uint8(2 * k + 1)
    return code


def _meeting(points: np.ndarray, faces: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(k,) bool: which faces' boxes meet ``[lo, hi]``: not all corners beyond one plane.

    The box of a face meets the box where, along each axis, its smallest coordinate is at most ``hi`` and
    its largest at least ``lo`` (the test of :func:`~wovenflow.contact.crop.crop_triangles`): the same
    comparisons, corner by corner.
    """
    code = _codes(points, faces, lo, hi)
    return _none_beyond(code, range(faces.shape[1]))


def _none_beyond(code: np.ndarray, corners: Iterable[int]) -> np.ndarray:
    """(k,) bool: the corners ``corners`` of each face lie beyond no plane together."""
    columns = iter(corners)
    beyond = code[:, next(columns)].copy()
    for j in columns:
        beyond &= code[:, j]
    return beyond == 0


def _counts(triangle_faces: np.ndarray, point_ids: np.ndarray) -> np.ndarray:
    """(p,) number of triangles of the faces (two per quad: (0,1,2), (0,2,3)) that use each of ``point_ids``."""
    if len(point_ids) == 0:
        return np.zeros(0, dtype=np.int64)
    uses = np.concatenate([triangle_faces[:, [0, 1, 2]].ravel(), triangle_faces[:, [0, 2, 3]].ravel()])
    where = np.searchsorted(point_ids, uses)
    where = np.minimum(where, len(point_ids) - 1)
    hit = point_ids[where] == uses
    return np.bincount(where[hit], minlength=len(point_ids))
