"""Stage "matrix": the C3D10 matrix mesh around the tows, with cavity and domain-boundary surfaces.

Pipeline entry point :func:`matrix_mesh` (one global task after de-penetration).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from time import perf_counter
from typing import Any

import numpy as np

from wovenflow.data.contact import TowTouch
from wovenflow.data.elements import tet_volumes
from wovenflow.data.matrix import MatrixMesh
from wovenflow.data.surface_ops import compact
from wovenflow.data.surfaces import DomainSurface
from wovenflow.data.towmesh import TowMesh
from wovenflow.engines.winding import point_mesh_distances
from wovenflow.errors import InputError, MeshQualityError
from wovenflow.matrix.faces import (
    BOX_SIDES,
    boundary_faces,
    box_sides_by_position,
    face_geometry,
    face_owners_by_neighbour,
    face_owners_by_probe,
)
from wovenflow.matrix.gaps import close_touch_gaps, closure_report, pair_gap_volumes
from wovenflow.matrix.groups import FaceGroups, matrix_of, volume_report
from wovenflow.matrix.params import MatrixParams, gap_distance
from wovenflow.matrix.quality import quality_report
from wovenflow.matrix.routes import route_csg, route_embed, route_trim
from wovenflow.matrix.skins import Surface, clip_to_domain, coarsen_skin, skin_surface, surface_area, surface_volume
from wovenflow.matrix.snap import curve_cavity_midsides, face_midsides, snap_to_domain, snap_to_skins
from wovenflow.matrix.tet10 import quadratic_tets, tet10_volumes

__all__ = ["gap_distance", "matrix_mesh", "matrix_mesh_of_skins"]


def matrix_mesh(
    tows: Sequence[TowMesh],
    domain: DomainSurface,
    params: Mapping[str, Any],
    scratch_dir: Path,
    touches: Sequence[TowTouch] | None = None,
) -> MatrixMesh:
    """Mesh the matrix around the skins of ``tows``: :func:`matrix_mesh_of_skins` with ``skin_surface`` of each.

    ``params`` is the node's config slice: the ``matrix`` fields of :class:`~wovenflow.matrix.params.MatrixParams`
    and, with ``touches``, ``close_gaps`` and ``critical_distance`` (:func:`~wovenflow.matrix.params.gap_distance`);
    it is read once here. With ``touches`` (the touch stage's classification of the same tows) and ``close_gaps``,
    the skins are first closed over the gaps between touching faces (:func:`wovenflow.matrix.gaps.close_touch_gaps`): no matrix is meshed between faces tied tow to tow.
    With ``tet_tows`` the closed gaps then belong to the tow regions (to the tow of the larger winding number).
    """
    closure: dict[str, Any] | None = None
    meshing = MatrixParams.of(params)
    dc = gap_distance(params) if touches is not None else None
    if touches is not None and dc is not None:
        tows, moves = close_touch_gaps(tows, touches, dc)
        closure = closure_report(moves)
    skins = [skin_surface(t) for t in tows]
    return matrix_mesh_of_skins(tuple(t.name for t in tows), skins, domain, meshing, scratch_dir, gap_closure=closure)


def matrix_mesh_of_skins(
    names: Sequence[str],
    skins: Sequence[Surface],
    domain: DomainSurface,
    params: Mapping[str, Any] | MatrixParams,
    scratch_dir: Path,
    clipped_to_domain: bool = False,
    gap_closure: Mapping[str, Any] | None = None,
) -> MatrixMesh:
    """Mesh the matrix: the domain minus the tows, as C3D10 tets.

    Parameters
    ----------
    names : sequence of str
        Tow names, one per skin.
    skins : sequence of Surface
        Closed outward skins of the de-penetrated tows (their exact boundary faces): they bound the cavities.
    domain : DomainSurface
        Closed outward domain surface (a box or any closed surface).
    params : MatrixParams or mapping
        The meshing parameters (:class:`~wovenflow.matrix.params.MatrixParams`; a mapping is read into
        one): ``route`` picks the wildmesh route (``auto`` embeds for a box domain and trims otherwise),
        ``remesh`` is required by the trim route, ``tet_tows`` (keep tow-region tets) needs the embed route,
        ``snap_cavities`` moves cavity nodes onto the tow skins, ``curved_cavities`` moves the midside
        nodes of cavity faces onto the skins (curved C3D10 faces, volumes by quadrature).
    scratch_dir : Path
        Parent of fTetWild's per-call temporary directories.
    clipped_to_domain : bool
        The skins are already clipped to the domain (a matrix block's cropped skins): not clipped again.
    gap_closure : mapping, optional
        :func:`wovenflow.matrix.gaps.closure_report` of the skins when their touch gaps were closed: the
        report's ``tow_volumes`` are then the tows' own (the closed volume less the growth), the matrix
        volume given up per touching pair is ``gap_closure["pair_gap_volume"]``
        (:func:`wovenflow.matrix.gaps.pair_gap_volumes`), and their sum ``gap_volume`` enters the balance.

    Returns
    -------
    MatrixMesh
        Positive-volume C3D10 tets; cavity faces per tow (in ``names`` order); domain faces by side
        (``x-`` ... ``z+`` for a box, else ``boundary``); report with counts, quality, volumes, times.

    """
    p = MatrixParams.of(params)
    start = perf_counter()
    names = tuple(names)
    route = _checked_route(p, domain, clipped_to_domain)
    skins = list(skins)
    clipped = skins if clipped_to_domain else [clip_to_domain(s, domain, n) for s, n in zip(skins, names, strict=True)]
    envelope = p.epsilon * float(np.linalg.norm(np.ptp(domain.bounds, axis=0)))
    tolerance = p.skin_simplify * envelope
    coarse = [coarsen_skin(s, tolerance, domain, n) for s, n in zip(clipped, names, strict=True)] if tolerance > 0 else clipped
    t_skins = perf_counter()
    options = p.tetwild_options()
    if route == "embed":
        points, tets, labels, route_report = route_embed(coarse, domain, options, scratch_dir)
    elif route == "trim":
        points, tets, labels, route_report = route_trim(skins, domain, options, scratch_dir)
    else:
        points, tets, labels, route_report = route_csg(coarse, domain, options, scratch_dir)
    t_mesh = perf_counter()

    owned = _face_owners(route, points, tets, labels, coarse, domain)
    keep_tets = np.ones(len(tets), dtype=bool) if p.tet_tows else labels == -1
    kept = np.flatnonzero(keep_tets)
    limit = 2.0 * (envelope + tolerance)  # fTetWild's envelope around the coarse skins, plus their deviation
    off_domain = off_domain_faces(points, tets, owned, domain, limit)
    points, snap_report = _snap(points, tets, kept, keep_tets, owned, clipped, domain, limit, p)
    t_faces = perf_counter()

    # compact, quadratic, split matrix / tow regions
    nodes, tets10 = quadratic_tets(*compact(points, tets[kept]))
    is_matrix = labels[kept] == -1
    matrix_index = np.full(len(tets), -1, dtype=np.int64)
    matrix_index[kept[is_matrix]] = np.arange(int(is_matrix.sum()))
    matrix_tets = tets10[is_matrix]
    volumes = tet_volumes(nodes, matrix_tets)
    if len(volumes) and volumes.min() <= 0:
        raise MeshQualityError(f"{int((volumes <= 0).sum())} matrix tets have non-positive volume (min {volumes.min():.3e})")
    curve_report: dict[str, Any] = {}
    if p.curved_cavities:
        new_id = np.full(len(tets), -1, dtype=np.int64)
        new_id[kept] = np.arange(len(kept))
        nodes, volumes, curve_report = _curve(nodes, tets10, matrix_tets, new_id, owned, clipped, domain, limit)

    cavities = FaceGroups.of(names, *_cavity_faces(owned, matrix_index, len(names)))
    boundary = _boundary_groups(owned, matrix_index, domain.is_box)
    tow_region_tets = tets10[~is_matrix] if p.tet_tows else np.zeros((0, 10), dtype=np.int64)
    tow_region_id = labels[kept[~is_matrix]] if p.tet_tows else np.zeros(0, dtype=np.int64)
    growth = dict((gap_closure or {}).get("tow_growth", {}))
    tow_volumes = [surface_volume(s) - sum(growth.get(n, {}).values()) for s, n in zip(clipped, names, strict=True)]
    pair_gaps, estimated = pair_gap_volumes(growth, dict(zip(names, clipped, strict=True))) if growth else ({}, [])
    _, _, areas = face_geometry(nodes, matrix_tets, cavities.element, cavities.face)
    report: dict[str, Any] = {
        **route_report,
        **quality_report(nodes, matrix_tets),
        **snap_report,
        **curve_report,
        "engine": p.engine,
        "nodes": len(nodes),
        **volume_report(float(volumes.sum()), dict(zip(names, tow_volumes, strict=True)), domain.volume,
                        float(sum(pair_gaps.values()))),
        "gap_closure": {**dict(gap_closure or {}), "pair_gap_volume": pair_gaps, "pair_gap_estimated": estimated},
        "skin_triangles": sum(len(s[1]) for s in clipped),
        "coarse_skin_triangles": sum(len(s[1]) for s in coarse),
        "cavity_area": {n: float(areas[cavities.offsets[i] : cavities.offsets[i + 1]].sum()) for i, n in enumerate(names)},
        "clipped_skin_area": {n: surface_area(s) for n, s in zip(names, clipped, strict=True)},
        **owned.report(),
        **off_domain,
        "domain_area": surface_area((domain.vertices, domain.faces)),
        "tow_region_tets": len(tow_region_tets),
        "time_skins_s": t_skins - start,
        "time_mesh_s": t_mesh - t_skins,
        "time_faces_s": t_faces - t_mesh,
        "time_total_s": perf_counter() - start,
    }
    report["warnings"] = matrix_warnings(report)
    return matrix_of(nodes, matrix_tets, cavities, boundary, tow_region_tets, tow_region_id, report)


def off_domain_faces(points: np.ndarray, tets: np.ndarray, owned: _Owners, domain: DomainSurface, limit: float) -> dict[str, Any]:
    """The matrix faces filed as domain faces (nothing across them) that lie off the domain: holes in the matrix.

    A matrix boundary face with no tet across it must lie on the domain (within fTetWild's envelope); one
    farther than ``limit`` (length unit) from it bounds a region where the matrix is missing (a pocket
    that fTetWild's mesh lost) or a tow cavity with no tow tet across it. ``points`` (n, 3), ``tets``
    (m, 4) the labelled linear mesh the faces of ``owned`` index. Returns ``off_domain_faces`` (count) and
    ``off_domain_area`` (length unit squared), measured before the snap onto the domain.
    """
    on = np.flatnonzero(owned.on_domain)
    if not len(on):
        return {"off_domain_faces": 0, "off_domain_area": 0.0}
    centroids, _, _ = face_geometry(points, tets, owned.element[on], owned.face[on])
    if domain.is_box:
        axis, upper = np.divmod(owned.side[on], 2)
        distance = np.abs(centroids[np.arange(len(on)), axis] - domain.box[upper, axis])
    else:
        distance, _, _ = point_mesh_distances(domain.vertices, domain.faces, centroids)
    off = distance > limit
    return {"off_domain_faces": int(np.count_nonzero(off)), "off_domain_area": float(owned.area[on][off].sum())}


#: ``off_domain_area`` above this fraction of the domain's surface area is reported as missing matrix.
OFF_DOMAIN_AREA_LIMIT = 1e-4


def matrix_warnings(report: Mapping[str, Any], where: str = "") -> list[str]:
    """The warnings a matrix report carries: matrix missing inside the domain (:func:`off_domain_faces`).

    ``report`` needs ``off_domain_faces``, ``off_domain_area``, ``domain_area``, ``volume_balance``;
    ``where`` prefixes the message (``"block 12: "``).
    """
    area, domain_area = float(report.get("off_domain_area", 0.0)), float(report.get("domain_area", 0.0))
    if area <= OFF_DOMAIN_AREA_LIMIT * domain_area:
        return []
    return [f"{where}matrix missing inside the domain: {int(report['off_domain_faces'])} matrix faces "
            f"({area:.4g} length^2) bound no tow and lie off the domain surface; volume balance "
            f"{100 * float(report['volume_balance']):+.2f} % (matrix + tows + closed gaps against the domain)"]


def _checked_route(p: MatrixParams, domain: DomainSurface, clipped_to_domain: bool) -> str:
    """The route taken (``embed``, ``trim`` or ``csg``), refused where it cannot mesh these skins."""
    route = p.route_for(domain.is_box)
    if route == "trim" and clipped_to_domain:
        raise InputError("the trim route meshes a box grown around the domain: it needs the unclipped tow skins", field="matrix.route")
    if route == "trim" and not p.remesh:
        raise InputError("the trim route needs remesh: the boolean leaves elements unfit for analysis", field="matrix.remesh")
    if p.tet_tows and route != "embed":
        raise InputError(f"tet_tows needs the embed route (box domain, engine wildmesh), not {route}", field="matrix.tet_tows")
    return route


@dataclass(frozen=True)
class _Owners:
    """The matrix boundary faces ``(element, face)`` of the labelled linear mesh and who lies across each.

    ``owner`` is the tow index, -1 for the domain; ``confidence`` the probe's (below 0.5: doubtful);
    ``side`` the box side index of each face (0 for a non-box domain); ``area`` the face areas.
    """

    element: np.ndarray
    face: np.ndarray
    owner: np.ndarray
    confidence: np.ndarray
    disagree: int
    side: np.ndarray
    area: np.ndarray

    @property
    def on_domain(self) -> np.ndarray:
        return self.owner == -1

    def report(self) -> dict[str, Any]:
        witnessed = self.confidence >= 0.5
        return {
            "owner_probe_disagreements": self.disagree,
            "owner_doubtful_faces": int(np.count_nonzero(~witnessed)),
            "owner_doubtful_area": float(self.area[~witnessed].sum()),
        }


def _face_owners(
    route: str, points: np.ndarray, tets: np.ndarray, labels: np.ndarray, coarse: Sequence[Surface], domain: DomainSurface
) -> _Owners:
    """Owners of the matrix boundary faces.

    Embed: the tet across each face decides, and the probe is a check on it; a probe that lands in no tow
    (a sliver of matrix where two tows touch within the envelope) is no witness, only doubtful.
    """
    if route == "embed":
        element, face, owner = face_owners_by_neighbour(tets, labels)
        probe, confidence = face_owners_by_probe(points, tets, element, face, coarse, domain)
        disagree = int(np.count_nonzero((confidence >= 0.5) & (probe != owner)))
    else:
        matrix_ids = np.flatnonzero(labels == -1)
        element, face = boundary_faces(tets[matrix_ids])
        element = matrix_ids[element]
        owner, confidence = face_owners_by_probe(points, tets, element, face, coarse, domain)
        disagree = 0
    centroids, normals, face_areas = face_geometry(points, tets, element, face)
    side = box_sides_by_position(centroids, normals, domain.box) if domain.is_box else np.zeros(len(owner), dtype=np.int64)
    return _Owners(element, face, owner, confidence, disagree, side, face_areas)


def _snap(
    points: np.ndarray, tets: np.ndarray, kept: np.ndarray, keep_tets: np.ndarray, owned: _Owners,
    clipped: Sequence[Surface], domain: DomainSurface, limit: float, p: MatrixParams,
) -> tuple[np.ndarray, dict[str, Any]]:
    """Move the nodes of the kept tets onto the domain (and, with ``snap_cavities``, onto the skins)."""
    position = np.cumsum(keep_tets) - 1  # id of a kept tet within tets[kept]
    on_domain = owned.on_domain
    if p.tet_tows:  # the embed mesh fills the domain: its outer faces are the domain faces
        snap_e, snap_f = boundary_faces(tets[kept])
        snap_c, snap_n, _ = face_geometry(points, tets[kept], snap_e, snap_f)
        snap_side = box_sides_by_position(snap_c, snap_n, domain.box)
    else:
        snap_e, snap_f, snap_side = position[owned.element[on_domain]], owned.face[on_domain], owned.side[on_domain]
    skin_report: dict[str, Any] = {}
    if p.snap_cavities:
        cav = ~on_domain
        points, skin_report = snap_to_skins(
            points, tets[kept], position[owned.element[cav]], owned.face[cav], owned.owner[cav], clipped, limit
        )
    points, snap_report = snap_to_domain(points, tets[kept], snap_e, snap_f, snap_side, domain, limit)
    return points, {**snap_report, **skin_report}


def _curve(
    nodes: np.ndarray, tets10: np.ndarray, matrix_tets: np.ndarray, new_id: np.ndarray, owned: _Owners,
    clipped: Sequence[Surface], domain: DomainSurface, limit: float,
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Move the cavity faces' midside nodes onto the skins (and a curved domain's onto it).

    Returns the nodes, the matrix tet volumes (by quadrature; exact corner volumes for straight tets whose
    sampled det J rounds to <= 0) and the report; raises when a curved tet has a non-positive Jacobian.
    """
    on_domain = owned.on_domain
    cav = ~on_domain
    fixed = face_midsides(tets10, new_id[owned.element[on_domain]], owned.face[on_domain])  # keep domain faces flat
    straight_nodes = nodes
    nodes, curve_report = curve_cavity_midsides(
        nodes, tets10, new_id[owned.element[cav]], owned.face[cav], owned.owner[cav], clipped, limit, fixed=fixed
    )
    if not domain.is_box:  # follow a curved domain the same way
        nodes, domain_curve = curve_cavity_midsides(
            nodes, tets10, new_id[owned.element[on_domain]], owned.face[on_domain],
            np.zeros(int(on_domain.sum()), dtype=np.int64), [(domain.vertices, domain.faces)], limit,
        )
        curve_report.update({f"domain_{k}": v for k, v in domain_curve.items()})
    volumes, det = tet10_volumes(nodes, matrix_tets)
    # a tet left straight was checked above by its corner volume; its sampled det J can still round to
    # <= 0 when that volume is tiny (a near-flat fTetWild sliver), so only curved tets are judged here
    moved = np.any(nodes != straight_nodes, axis=1)
    curved = moved[matrix_tets[:, 4:]].any(axis=1)
    if np.any(curved & (det <= 0)):
        raise MeshQualityError(f"{int((curved & (det <= 0)).sum())} curved matrix tets have a non-positive Jacobian")
    flat = ~curved & (det <= 0)
    if flat.any():  # use the exact corner volumes for those
        volumes = np.where(flat, tet_volumes(straight_nodes, matrix_tets), volumes)
    curve_report["straight_tets_det_rounding"] = int(flat.sum())
    return nodes, volumes, curve_report


def _cavity_faces(owned: _Owners, matrix_index: np.ndarray, count: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per tow ``0 .. count-1``: the matrix tets (``matrix_index`` numbering) and faces of its cavity."""
    rows = [np.flatnonzero(owned.owner == i) for i in range(count)]
    return [matrix_index[owned.element[r]] for r in rows], [owned.face[r] for r in rows]


def _boundary_groups(owned: _Owners, matrix_index: np.ndarray, is_box: bool) -> FaceGroups:
    """The domain faces by side: ``x-`` ... ``z+`` for a box, else one group ``boundary``."""
    on_domain = owned.on_domain
    if is_box:
        sides = BOX_SIDES
        groups = [np.flatnonzero(on_domain & (owned.side == k)) for k in range(6)]
    else:
        sides = ("boundary",)
        groups = [np.flatnonzero(on_domain)]
    return FaceGroups.of(sides, [matrix_index[owned.element[g]] for g in groups], [owned.face[g] for g in groups])
