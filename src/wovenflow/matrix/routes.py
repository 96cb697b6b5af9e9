"""The three ways to get a labelled tet mesh of the domain from the tow skins.

Each route returns ``(points (n, 3), tets (m, 4) positive, labels (m,))`` with ``labels`` -1 for matrix
and ``i`` for tow ``i``, plus a dict of timings and counts.

``embed``  fTetWild on the domain surface + the tow skins clipped to it: the domain faces are tracked
           in the envelope (no trim needed), the tow regions come out as labelled tets.
``trim``   the paper's route: fTetWild on a box grown from the domain + the skins, winding split, a
           manifold3d intersection of the matrix surface with the domain, then fTetWild again on the
           trimmed surface (the remesh). Only matrix tets come out.
``csg``    fTetWild's CSG mode on (domain minus the union of the tows). Only matrix tets come out.

fTetWild's own filter is off in the embed route and in the trim route's first mesh (``filtering=False``);
the tets kept are those whose centroid lies inside the domain (the grown box), decided on the exact input
(:func:`inside_domain`), and the winding-number split on the exact skins labels the tows. fTetWild's filter
judges each tet by the winding number of the surface it *tracked* (its ``filter_outside``, on
``get_tracked_surface``), whose faces it orients one by one; where tow skins lie on each other (the closed
touch gaps) that surface is evidently not a closed outward one, and matrix next to the stack was thrown
away. Measured: three boxes stacked face on face under 0.1 of matrix lost 3.0-3.4 % of the matrix with the
filter, 0.00 % without (two stacked boxes lost nothing); on the paper cell 1 mm pockets of the 0.23 mm of
matrix above the weft/warp stacks were missing (face z+ 94.6 % covered by element faces).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from time import perf_counter
from typing import Any

import numpy as np

from wovenflow.data.elements import TET4_FACES
from wovenflow.data.surfaces import DomainSurface
from wovenflow.engines.manifold import intersect_meshes
from wovenflow.engines.tetwild import tetrahedralize, tetrahedralize_csg
from wovenflow.engines.winding import winding_numbers
from wovenflow.errors import GeometryError
from wovenflow.matrix.faces import boundary_faces
from wovenflow.matrix.floor import Judged, QualityFloor, mesh_above_floor
from wovenflow.matrix.params import read_floor
from wovenflow.matrix.skins import Skin, soup
from wovenflow.matrix.split import label_points

__all__ = ["Labelled", "inside_domain", "route_csg", "route_embed", "route_trim"]

Labelled = tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]


#: The trim route's first mesh (the grown box) is only split and trimmed, then remeshed: not judged.
_NO_FLOOR = QualityFloor(min_dihedral_deg=0.0, radius_ratio_q1=0.0, attempts=1)


def inside_domain(points: np.ndarray, tets: np.ndarray, domain: DomainSurface) -> np.ndarray:
    """(m,) bool: the tets whose corner centroid lies inside ``domain``.

    A box by its coordinates (exact), any other closed outward surface by its generalized winding number
    (> 0.5). ``points`` (n, 3) float64, ``tets`` (m, 4+) int64 (the first four columns are the corners).
    """
    centroids = _centroids(points, tets)
    if domain.is_box:
        return np.all((centroids > domain.box[0]) & (centroids < domain.box[1]), axis=1)
    return winding_numbers(domain.vertices, domain.faces, centroids) > 0.5


def _tetwild(
    vertices: np.ndarray, faces: np.ndarray, params: Any, scratch: Path, floor: QualityFloor | None = None,
    judged: Judged | None = None, within: DomainSurface | None = None,
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Run fTetWild on a soup, again while below the quality floor (:mod:`wovenflow.matrix.floor`).

    ``floor`` defaults to the one the ``matrix`` params give (:func:`wovenflow.matrix.params.read_floor`);
    ``judged`` picks the tets judged (default all). With ``within``, fTetWild's own filter is off and the
    tets kept are those inside ``within`` (:func:`inside_domain`; see the module docstring); without it,
    fTetWild's filter keeps the tets inside the soup (right for one closed surface, the trim's remesh).
    """

    def once() -> tuple[np.ndarray, np.ndarray]:
        points, tets = tetrahedralize(
            vertices,
            faces,
            edge_length=float(params["edge_length"]),
            epsilon=float(params["epsilon"]),
            optimize=bool(params["optimize"]),
            simplify=bool(params.get("simplify", True)),
            stop_energy=float(params.get("stop_energy", 10.0)),
            max_its=int(params.get("max_its", 80)),
            coarsen=bool(params.get("coarsen", False)),
            num_threads=int(params["max_threads"]),
            filtering=within is None,
            scratch_dir=scratch,
        )
        return points, (tets if within is None else tets[inside_domain(points, tets, within)])

    return mesh_above_floor(once, read_floor(params) if floor is None else floor, judged)


def _centroids(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    return points[tets[:, :4]].mean(axis=1)


def route_embed(clipped: Sequence[Skin], domain: DomainSurface, params: Any, scratch: Path) -> Labelled:
    """Run fTetWild on (domain surface + clipped skins), then the winding-number split."""
    vertices, faces, _ = soup([(domain.vertices, domain.faces), *clipped])
    t0 = perf_counter()
    split: dict[int, np.ndarray] = {}  # labels of the last result judged (the one kept, when it passes)

    def matrix_tets(points: np.ndarray, tets: np.ndarray) -> np.ndarray:  # the floor judges the matrix
        split.clear()
        split[id(tets)] = label_points(_centroids(points, tets), clipped)
        return tets[split[id(tets)] == -1]

    points, tets, floor = _tetwild(vertices, faces, params, scratch, judged=None if params.get("tet_tows") else matrix_tets,
                                   within=domain)
    t1 = perf_counter()
    labels = split[id(tets)] if id(tets) in split else label_points(_centroids(points, tets), clipped)
    t2 = perf_counter()
    return points, tets, labels, {
        **floor,
        "route": "embed",
        "input_triangles": len(faces),
        "tetwild_tets": len(tets),
        "time_tetwild_s": t1 - t0,
        "time_split_s": t2 - t1,
    }


def grown_box(domain: DomainSurface, margin: float) -> DomainSurface:
    """Return the domain's bounding box grown by ``margin`` times its diagonal on every side."""
    lo, hi = domain.bounds
    pad = float(margin) * float(np.linalg.norm(hi - lo))
    return DomainSurface.from_box(lo - pad, hi + pad, source="grown box")


def _matrix_surface(points: np.ndarray, tets: np.ndarray) -> Skin:
    element, face = boundary_faces(tets)
    triangles = np.take_along_axis(tets[element, :4], TET4_FACES[face], axis=1)
    used, inverse = np.unique(triangles, return_inverse=True)
    return points[used], inverse.reshape(-1, 3).astype(np.int64)


def route_trim(skins: Sequence[Skin], domain: DomainSurface, params: Any, scratch: Path) -> Labelled:
    """Run the paper's route: grown box + skins, split, boolean trim to the domain, remesh."""
    box = grown_box(domain, float(params["box_margin"]))
    inside_box = []
    for v, f in skins:
        lo, hi = box.box
        inside_box.append((v, f) if np.all((v >= lo) & (v <= hi)) else intersect_meshes((v, f), (box.vertices, box.faces), what="tow skin"))
    vertices, faces, _ = soup([(box.vertices, box.faces), *inside_box])
    t0 = perf_counter()
    points, tets, _ = _tetwild(vertices, faces, params, scratch, floor=_NO_FLOOR, within=box)
    t1 = perf_counter()
    labels = label_points(_centroids(points, tets), inside_box)
    t2 = perf_counter()
    surface = _matrix_surface(points, tets[labels == -1])
    try:
        trimmed = intersect_meshes(surface, (domain.vertices, domain.faces), what="matrix surface")
    except GeometryError as exc:
        raise GeometryError(f"the boolean trim of the matrix to the domain failed: {exc}", where="matrix") from exc
    t3 = perf_counter()
    points2, tets2, floor = _tetwild(trimmed[0], trimmed[1], params, scratch)
    t4 = perf_counter()
    return points2, tets2, np.full(len(tets2), -1, dtype=np.int64), {
        **floor,
        "route": "trim",
        "input_triangles": len(faces),
        "tetwild_tets": len(tets),
        "trimmed_triangles": len(trimmed[1]),
        "remesh_tets": len(tets2),
        "time_tetwild_s": t1 - t0,
        "time_split_s": t2 - t1,
        "time_trim_s": t3 - t2,
        "time_remesh_s": t4 - t3,
    }


def route_csg(clipped: Sequence[Skin], domain: DomainSurface, params: Any, scratch: Path) -> Labelled:
    """Run fTetWild CSG: domain minus the union of the (clipped) tow skins."""
    t0 = perf_counter()
    points, tets, floor = mesh_above_floor(
        lambda: tetrahedralize_csg(
            (domain.vertices, domain.faces),
            list(clipped),
            edge_length=float(params["edge_length"]),
            epsilon=float(params["epsilon"]),
            num_threads=int(params["max_threads"]),
            scratch_dir=scratch,
        ),
        read_floor(params),
    )
    t1 = perf_counter()
    return points, tets, np.full(len(tets), -1, dtype=np.int64), {
        **floor,
        "route": "csg",
        "input_triangles": len(domain.faces) + sum(len(f) for _, f in clipped),
        "tetwild_tets": len(tets),
        "time_tetwild_s": t1 - t0,
    }
