"""Stage ``touch``: which skin faces of a tow touch which neighbour, and which face the matrix."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from wovenflow.contact.chunks import chunked
from wovenflow.contact.crop import column_bounds, cropped_query, triangle_boxes, triangle_size
from wovenflow.contact.depenetrate import ordered_neighbours
from wovenflow.contact.params import read_params
from wovenflow.data.contact import TowTouch
from wovenflow.data.elements import HEX8_FACES
from wovenflow.data.towmesh import TowMesh

__all__ = ["detect_touch", "skin_face_areas"]


def skin_face_areas(mesh: TowMesh) -> np.ndarray:
    """(f,) float64 area of each skin face (row of ``skin_element``), from its triangulation."""
    triangles, rows = mesh.skin_triangles()
    p = mesh.nodes[triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    return np.bincount(rows, weights=area, minlength=len(mesh.skin_element))


class _LazySkin:
    """A neighbour's skin triangles, whole only when needed (``whole``); ``near(lo, hi)`` the ones near a box.

    For a mesh of hexahedra only, the triangles near a box come from the skin faces of the elements whose
    box meets it (a triangle is inside its element's box), numbered as in the whole
    :meth:`~wovenflow.data.towmesh.TowMesh.skin_triangles`: face row ``r`` gives triangles ``r`` and
    ``f + r``. With the mesh's stored skin index (:mod:`wovenflow.contact.chunks`) they are the faces
    whose own box meets it, found from the chunks that meet it (no pass over the whole mesh). Other
    meshes build the whole skin.
    """

    def __init__(self, mesh: TowMesh) -> None:
        self.mesh = mesh
        self._whole: np.ndarray | None = None
        self.chunks = chunked(mesh)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Box ``(lo (3,), hi (3,))`` of the skin points: from the chunk boxes, else of all the nodes."""
        if self.chunks is not None:
            box = self.chunks.bounds
            return box[0], box[1]
        lo, hi = column_bounds(self.mesh.nodes)
        return lo, hi

    def whole(self) -> np.ndarray:
        """(m, 3) int64 the whole skin's triangles (built once)."""
        if self._whole is None:
            self._whole = np.asarray(self.mesh.skin_triangles()[0], dtype=np.int64)
        return self._whole

    def near(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(ids (k,) sorted, triangles (k, 3))``: every triangle whose box meets ``[lo, hi]``, maybe more."""
        if self._whole is not None or len(self.mesh.wedges):
            triangles = self.whole()
            ids = _meeting(self.mesh.nodes, triangles, lo, hi)
            return ids, triangles[ids]
        mesh = self.mesh
        f = len(mesh.skin_element)
        if self.chunks is not None:
            rows, quads = self.chunks.faces_meeting(lo, hi)
            return np.concatenate([rows, f + rows]), np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
        code = _plane_codes(mesh.nodes, lo, hi)
        beyond = code[mesh.hexahedra[:, 0]]
        for k in range(1, 8):
            beyond &= code[mesh.hexahedra[:, k]]
        rows = np.flatnonzero((beyond == 0)[mesh.skin_element])
        quads = np.take_along_axis(mesh.hexahedra[mesh.skin_element[rows]], HEX8_FACES[mesh.skin_face[rows]], axis=1)
        ids = np.concatenate([rows, f + rows])
        triangles = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
        return ids, triangles


def _plane_codes(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(n,) uint8: one bit per plane of the box ``[lo, hi]`` the point lies beyond."""
    code = np.zeros(len(points), dtype=np.uint8)
    for k in range(3):
        code |= (points[:, k] < lo[k]).astype(np.uint8) << np.uint8(2 * k)
        code |= (points[:, k] > hi[k]).astype(np.uint8) << np.uint8(2 * k + 1)
    return code


def _distances(query: np.ndarray, points: np.ndarray, skin: _LazySkin, dc: float) -> tuple[np.ndarray, np.ndarray]:
    """Distance (k,) of the nodes to a neighbour's closed skin, and which are near (within dc, or inside).

    The skin (on ``points``) is cropped to the box of the nodes grown by a margin (their largest extent,
    ``dc`` and twice the largest triangle near them), which holds the nearest triangle of every node that
    matters; :func:`cropped_query` answers the others on the whole skin, so the result is the whole
    skin's. The crop is built from the skin faces of the elements that meet the box (no pass that builds
    the whole skin of a long neighbour; the whole skin only for the few queries the crop cannot answer).
    """
    lo, hi = _crop_box(query, points, skin, dc)
    kept, triangles = skin.near(lo, hi)
    point_ids, local = np.unique(triangles, return_inverse=True)

    def whole() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        everything = skin.whole()
        triangle_map = np.full(len(everything), -1, dtype=np.int64)
        triangle_map[kept] = np.arange(len(kept), dtype=np.int64)
        return points, everything, triangle_map

    distance, state, _ = cropped_query(
        query, points[point_ids], local.reshape(-1, 3).astype(np.int64), lo, hi, whole, want_inside=lambda d: d > dc,
    )
    # nodes inside the neighbour are near too (only the nodes beyond dc need the inside test)
    return distance, (distance <= dc) | (state == 1)


def _crop_box(query: np.ndarray, points: np.ndarray, skin: _LazySkin, dc: float) -> tuple[np.ndarray, np.ndarray]:
    """The box a touch query crops the neighbour's skin to (see :func:`_distances`)."""
    lo, hi = column_bounds(query)
    reach = float((hi - lo).max()) + dc
    _, near = skin.near(lo - reach, hi + reach)
    margin = reach + 2.0 * triangle_size(triangle_boxes(points, near))
    return lo - margin, hi + margin


def _meeting(points: np.ndarray, triangles: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Sorted ids of the triangles whose box meets ``[lo, hi]``: not all three corners beyond one plane."""
    code = _plane_codes(points, lo, hi)
    beyond = code[triangles[:, 0]] & code[triangles[:, 1]] & code[triangles[:, 2]]
    return np.flatnonzero(beyond == 0).astype(np.int64)


#: One neighbour's touching faces: (name, face rows (k,), mean node distance of each (k,), near nodes).
_Candidate = tuple[str, np.ndarray, np.ndarray, int]


def _in_box(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(n,) bool: which points lie in the box ``[lo, hi]`` (one column at a time)."""
    inside = np.ones(len(points), dtype=bool)
    for k in range(3):
        inside &= (points[:, k] >= lo[k]) & (points[:, k] <= hi[k])
    return inside


class _OwnSkin:
    """The task's own skin nodes in a box: through its skin index when it has one (no pass over them all)."""

    def __init__(self, mesh: TowMesh, skin_ids: np.ndarray, skin_nodes: np.ndarray) -> None:
        self.mesh = mesh
        self.skin_ids = skin_ids
        self.skin_nodes = skin_nodes
        self.chunks = chunked(mesh)

    def in_box(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(ids (k,) sorted, positions (k, 3))`` of the skin nodes in the box ``[lo, hi]``.

        A skin node in the box lies in the box of each face that uses it, so in a face (and a chunk)
        that meets the box: the nodes of those faces hold every answer.
        """
        if self.chunks is None:
            inside = _in_box(self.skin_nodes, lo, hi)
            return self.skin_ids[inside], self.skin_nodes[inside]
        _, quads = self.chunks.faces_meeting(lo, hi)
        ids = np.unique(quads)
        points = np.asarray(self.mesh.nodes[ids])
        inside = _in_box(points, lo, hi)
        return ids[inside], points[inside]


class _FacesOfNodes:
    """The skin faces (rows of ``faces`` (f, 4), -1 padded) that use given nodes, without a pass over all faces."""

    def __init__(self, faces: np.ndarray, n: int) -> None:
        rows, cols = np.nonzero(faces >= 0)
        nodes = faces[rows, cols]
        order = np.argsort(nodes, kind="stable")
        self.rows = rows[order]
        self.start = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(nodes, minlength=n), out=self.start[1:])
        self.flag = np.zeros(n, dtype=bool)
        self.value = np.full(n, np.inf)

    def of(self, nodes: np.ndarray) -> np.ndarray:
        """Sorted unique rows of the faces that use any of ``nodes``."""
        first, last = self.start[nodes], self.start[nodes + 1]
        counts = last - first
        if counts.sum() == 0:
            return np.zeros(0, dtype=np.int64)
        offsets = np.repeat(first - np.cumsum(counts) + counts, counts) + np.arange(int(counts.sum()))
        return np.unique(self.rows[offsets])


def _faces_near(
    faces: np.ndarray, valid: np.ndarray, faces_of: _FacesOfNodes, local: np.ndarray, distance: np.ndarray,
    near: np.ndarray,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Rows (k,) of the faces with three or more near nodes and their mean node distance (k,), or None.

    Only faces around a near node can have near nodes; a node of theirs outside ``local`` has an
    infinite distance (as it is not near the neighbour's box), so the face's mean is infinite.
    """
    near_ids = local[near]
    if len(near_ids) < 3:
        return None
    rows = faces_of.of(near_ids)
    table, ok = faces[rows], valid[rows]
    safe = np.where(ok, table, 0)
    faces_of.flag[near_ids] = True
    faces_of.value[local] = distance
    try:
        count = np.where(ok, faces_of.flag[safe], False).sum(axis=1)
        touching = count >= 3
        total = np.where(ok, faces_of.value[safe], 0.0)[touching].sum(axis=1)
    finally:
        faces_of.flag[near_ids] = False
        faces_of.value[local] = np.inf
    if not touching.any():
        return None
    return rows[touching], total / ok[touching].sum(axis=1)


def _assign(candidates: list[_Candidate], f: int) -> tuple[np.ndarray, tuple[str, ...]]:
    """``skin_partner`` (f,) and ``partners``: each face goes to the candidate of smallest mean distance.

    Ties go to the first candidate (name order); a face whose smallest mean is infinite faces the matrix.
    """
    skin_partner = np.full(f, -1, dtype=np.int64)
    if not candidates:
        return skin_partner, ()
    rows = np.concatenate([c[1] for c in candidates])
    mean = np.concatenate([c[2] for c in candidates])
    which = np.concatenate([np.full(len(c[1]), k, dtype=np.int64) for k, c in enumerate(candidates)])
    order = np.lexsort((which, mean, rows))  # by face, then mean, then name order
    rows, mean, which = rows[order], mean[order], which[order]
    first = np.ones(len(rows), dtype=bool)
    first[1:] = rows[1:] != rows[:-1]
    best = first & np.isfinite(mean)
    used = np.unique(which[best])
    remap = np.full(len(candidates), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    skin_partner[rows[best]] = remap[which[best]]
    return skin_partner, tuple(candidates[k][0] for k in used)


def detect_touch(mesh: TowMesh, neighbours: Sequence[TowMesh], params: Mapping[str, Any]) -> TowTouch:
    """Classify every skin face of ``mesh``: touching one neighbour, or facing the matrix.

    Parameters
    ----------
    mesh : TowMesh
        The tow's de-penetrated mesh.
    neighbours : sequence of TowMesh
        The neighbours' de-penetrated meshes (any order, unique names).
    params : mapping
        The contact config slice; reads ``critical_distance`` (dc, length) and ``touching_roles``.

    Returns
    -------
    TowTouch
        A skin node is *near* neighbour j when its distance to j's skin is at most dc (nodes inside j
        count as near). A skin face with three or more nodes near j touches j, for neighbours whose role
        pair is in ``touching_roles``; a face touching several goes to the one with the smallest mean
        node distance (ties: the first name). ``partners`` lists, sorted by name, the neighbours touched
        by at least one face; ``skin_partner`` is -1 for matrix faces. ``report["touch"]`` holds the
        touch area and face/node counts per partner and the matrix-facing area.

    """
    p = read_params(params)
    dc = p.critical_distance
    faces = mesh.skin_face_nodes()
    valid = faces >= 0
    skin_ids = np.unique(faces[valid])
    skin_nodes = np.asarray(mesh.nodes[skin_ids])
    lo, hi = column_bounds(skin_nodes) + np.array([[-dc], [dc]])
    f = len(faces)
    faces_of = _FacesOfNodes(faces, len(mesh.nodes))
    own_skin = _OwnSkin(mesh, skin_ids, skin_nodes)
    candidates: list[_Candidate] = []
    for other in ordered_neighbours(mesh.name, neighbours, lambda t: t.name):
        if not p.counts(mesh.role, other.role):
            continue
        # the neighbour's skin triangles on its nodes (interior nodes unused: the queries ignore them)
        triangles = _LazySkin(other)
        # the box of its skin (the box of its nodes without the index: they agree for a valid mesh, as an
        # interior node lies inside the skin): a neighbour out of reach is skipped before its skin is read
        node_lo, node_hi = triangles.bounds()
        if not (np.all(node_lo <= hi) and np.all(node_hi >= lo)):
            continue
        local, query = own_skin.in_box(node_lo - dc, node_hi + dc)
        if len(local) == 0:
            continue
        points = np.asarray(other.nodes, dtype=np.float64)
        distance, near = _distances(query, points, triangles, dc)
        found = _faces_near(faces, valid, faces_of, local, distance, near)
        if found is not None:
            candidates.append((other.name, *found, int(near.sum())))
    skin_partner, partners = _assign(candidates, f)
    areas = skin_face_areas(mesh)
    near_nodes = {name: count for name, _, _, count in candidates}
    report = {
        "critical_distance": dc,
        "partners": {
            name: {
                "area": float(areas[skin_partner == k].sum()),
                "faces": int(np.count_nonzero(skin_partner == k)),
                "near_nodes": near_nodes[name],
            }
            for k, name in enumerate(partners)
        },
        "matrix_area": float(areas[skin_partner == -1].sum()),
        "matrix_faces": int(np.count_nonzero(skin_partner == -1)),
        "skin_area": float(areas.sum()),
    }
    return TowTouch(mesh.name, partners, skin_partner, {"touch": report})
