"""Stage ``tow_mesh``: seed the profiles, mesh each section, sweep consecutive sections into solids.

Seed paper, "Tows" (figure 7). Section nodes are placed in each profile's plane (``u`` along axis 2,
``v`` along axis 3, lifted along axis 1 onto the profile plane, which differs from the plane normal to
axis 1 only on a tilted end cap). Section ``k`` and ``k + 1`` give the bottom (nodes 0-3) and top
(nodes 4-7) of the C3D8R hexahedra of slab ``k``; with ``section_mesh="mixed"`` the triangles of the tip
columns give C3D6 wedges (not CompDam-compatible, see :mod:`wovenflow.tows.quality`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from wovenflow.data.elements import hex_corner_jacobians
from wovenflow.data.profiles import TowProfiles
from wovenflow.data.surfaces import DomainSurface, TowSurface
from wovenflow.data.towmesh import TowMesh
from wovenflow.errors import GeometryError, InputError
from wovenflow.tows.cut_ends import CutSections, crop_sections, piece_surface, section_frames
from wovenflow.tows.params import SweepParams
from wovenflow.tows.quality import check_invariants, interpolate_frames, tow_mesh_quality, wedge_corner_jacobians
from wovenflow.tows.section import SectionTopology, invalid_sections, section_nodes, section_topology
from wovenflow.tows.seeding import area_preserving_offset, local_uv, seed_profile
from wovenflow.tows.slicing import polygon_area_centroid

__all__ = ["sweep_tow"]

#: Hexahedron face id (row of HEX8_FACES) of quad edge m; wedge face id of triangle edge m.
_QUAD_EDGE_FACE = np.array([2, 3, 4, 5], dtype=np.int64)
_TRI_EDGE_FACE = np.array([2, 3, 4], dtype=np.int64)


def _plane_normals(profiles: TowProfiles) -> np.ndarray:
    """(p, 3) unit normal of each profile's plane (best fit of its loop), on the side of axis 1."""
    out = np.empty((len(profiles.centroids), 3))
    for k in range(len(out)):
        loop = profiles.loop(k)
        _, _, vt = np.linalg.svd(loop - loop.mean(axis=0), full_matrices=False)
        n = vt[2]
        out[k] = n if n @ profiles.axes[k, 0] > 0 else -n
    return out


def _lift(uv: np.ndarray, centroids: np.ndarray, axes: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """3D points (p, G, 3) of section coordinates (p, G, 2) on each profile plane."""
    a1, a2, a3 = axes[:, None, 0], axes[:, None, 1], axes[:, None, 2]
    n = normals[:, None, :]
    flat = uv[..., :1] * a2 + uv[..., 1:] * a3
    w = -np.einsum("pgk,pgk->pg", flat, np.broadcast_to(n, flat.shape)) / np.einsum("pk,pk->p", normals, axes[:, 0])[:, None]
    return centroids[:, None, :] + flat + w[..., None] * a1


def _solids(topo: SectionTopology, sections: int) -> tuple[np.ndarray, np.ndarray]:
    g = topo.node_count
    base = (np.arange(sections - 1, dtype=np.int64) * g)[:, None, None]
    hexa = np.concatenate([topo.quads[None] + base, topo.quads[None] + base + g], axis=2).reshape(-1, 8)
    wedge = np.concatenate([topo.tris[None] + base, topo.tris[None] + base + g], axis=2).reshape(-1, 6)
    return hexa, wedge


def _skin(topo: SectionTopology, sections: int) -> tuple[np.ndarray, np.ndarray]:
    """Element ids and local face ids of all outer faces (sides, then the two end caps)."""
    cq, ct = len(topo.quads), len(topo.tris)
    slabs = sections - 1
    n_hex = cq * slabs
    elem, face = [], []
    slab = np.arange(slabs, dtype=np.int64)
    for cells, flags, table, offset, count in (
        (topo.quads, topo.quad_boundary, _QUAD_EDGE_FACE, 0, cq),
        (topo.tris, topo.tri_boundary, _TRI_EDGE_FACE, n_hex, ct),
    ):
        if not len(cells):
            continue
        c, m = np.nonzero(flags)
        elem.append((offset + slab[:, None] * count + c[None, :]).ravel())
        face.append(np.broadcast_to(table[m], (slabs, len(m))).ravel())
        for k, local in ((0, 0), (slabs - 1, 1)):
            ids = offset + k * count + np.arange(count, dtype=np.int64)
            elem.append(ids)
            face.append(np.full(count, local, dtype=np.int64))
    return np.concatenate(elem), np.concatenate(face)


def _crop(
    nodes3: np.ndarray, profiles: TowProfiles, domain: DomainSurface | None, piece: int | None, name: str,
    components: int = 1,
) -> CutSections | None:
    """The swept sections cropped to the domain when the profiles lie on the tow before the cut, else None.

    ``components`` is the number of pieces of the cut surface (the pipeline plans one mesh per piece from
    it); a different number of pieces along the fibre lines is an error, so that no piece goes unmeshed.
    """
    if not profiles.report.get("cut_by_domain"):
        if piece not in (None, 0):
            raise GeometryError(f"no piece {piece}: the domain does not cut this tow in pieces", tow=name)
        return None
    if domain is None:
        raise GeometryError("the profiles lie on the tow before the domain cut it: the mesher needs the domain", tow=name)
    try:
        cut = crop_sections(nodes3, profiles.centroids, profiles.axes, domain.vertices, domain.faces, piece,
                            profiles.name)
    except ValueError as exc:
        raise GeometryError(str(exc), tow=name) from exc
    if piece is not None and cut.report["pieces"] != components:
        raise GeometryError(f"the domain cuts the swept tow into {cut.report['pieces']} pieces but its surface into "
                            f"{components}", tow=name)
    return cut


def sweep_tow(
    surface: TowSurface, profiles: TowProfiles, params: Mapping[str, Any] | SweepParams,
    domain: DomainSurface | None = None, piece: int | None = None,
) -> TowMesh:
    """Swept, fiber-aligned solid mesh of one tow (or of one piece of a tow the domain cuts in pieces).

    Parameters
    ----------
    surface : TowSurface
        The tow surface the profiles were cut from (for the quality record).
    profiles : TowProfiles
        From :func:`wovenflow.tows.profiles.tow_profiles`.
    params : SweepParams or mapping
        :class:`~wovenflow.tows.params.SweepParams` (a ``tows`` config slice is read into one):
        ``perimeter_seeds`` (int, multiple of 4, paper 40), ``through_thickness`` (2 or 4; any even
        number works), ``section_mesh`` (``"quad"``: only C3D8R; ``"mixed"``: C3D6 wedges at
        the tips, not CompDam-compatible; ``"block"``: one structured block, for comparison),
        ``preserve_section_area`` (bool: offset the seeds so each section keeps its
        profile's area, see :func:`wovenflow.tows.seeding.area_preserving_offset`).
    domain : DomainSurface, optional
        Needed when ``profiles.report["cut_by_domain"]``: the sweep is then cropped to the domain, every
        fibre line ending on the domain surface (:mod:`wovenflow.tows.cut_ends`).
    piece : int, optional
        Which piece of a tow the domain cuts into several (0-based along the tow); the mesh is then
        named ``<tow>.<piece>``. ``None``: the tow must be one piece.

    Returns
    -------
    TowMesh
        ``section cells x (p - 1)`` elements (``P - 2`` cells for ``t = 2``, ``P + (P/2 - t + 2)(t - 2)``
        for ``t >= 4``, see :mod:`wovenflow.tows.section`); every element has a positive scaled Jacobian
        at every corner; ``report["quality"]`` holds the record of :func:`tow_mesh_quality`.

    Raises
    ------
    InputError
        Bad parameters.
    GeometryError
        A profile cannot be seeded or meshed, or a slab between two profiles inverts (``where`` names
        the profile).

    """
    name = surface.name
    read = params if isinstance(params, SweepParams) else SweepParams.from_config(params, tow=name)
    seeds, t, mode, preserve = read.perimeter_seeds, read.through_thickness, read.section_mesh, read.preserve_section_area
    try:
        topo = section_topology(seeds, t, mode)
    except ValueError as exc:
        raise InputError(str(exc), tow=name, field="perimeter_seeds/through_thickness/section_mesh") from exc
    p = len(profiles.centroids)
    if p < 2:
        raise GeometryError(f"needs at least 2 profiles, got {p}", tow=name)
    centroids, axes = profiles.centroids, profiles.axes
    seed3 = np.stack(
        [seed_profile(profiles.loop(k), centroids[k], axes[k], seeds, name, f"profile {k}") for k in range(p)]
    )
    seed_uv = np.stack([local_uv(seed3[k], centroids[k], axes[k]) for k in range(p)])
    offset = np.zeros(p)
    if preserve:
        target = np.array([abs(polygon_area_centroid(local_uv(profiles.loop(k), centroids[k], axes[k]))[0]) for k in range(p)])
        seed_uv, offset = area_preserving_offset(seed_uv, target)
    uv, fallback = section_nodes(seed_uv, topo)
    bad = np.flatnonzero(invalid_sections(uv, topo))
    if len(bad):
        raise GeometryError("the section mesh folds", tow=name, where=f"profile {bad[0]}")
    nodes3 = _lift(uv, centroids, axes, _plane_normals(profiles))
    if not preserve:
        nodes3[:, :seeds] = seed3  # boundary nodes exactly on the profiles
    name = name if piece is None else f"{name}.{piece}"
    cut = _crop(nodes3, profiles, domain, piece, name, int(surface.report.get("components", 1)))
    if cut is not None:
        nodes3, centroids, axes, p = cut.nodes, cut.centroids, cut.axes, len(cut.nodes)
        surface = piece_surface(surface, nodes3)
    nodes = nodes3.reshape(-1, 3)
    hexa, wedge = _solids(topo, p)
    jac_h = hex_corner_jacobians(nodes, hexa)
    jac_w = wedge_corner_jacobians(nodes, wedge)
    for jac, count in ((jac_h, len(topo.quads)), (jac_w, len(topo.tris))):
        if jac.size and (jac.min() <= 0):
            slab = int(np.argmin(jac.min(axis=1))) // count
            raise GeometryError(
                f"element inverted between profiles {slab} and {slab + 1} (scaled Jacobian {jac.min():.3g})",
                tow=name, where=f"profile {slab}",
            )
    slab_of = np.concatenate([np.repeat(np.arange(p - 1), len(topo.quads)), np.repeat(np.arange(p - 1), len(topo.tris))])
    elem_nodes = [nodes[hexa].mean(axis=1), nodes[wedge].mean(axis=1)] if len(wedge) else [nodes[hexa].mean(axis=1)]
    if cut is None:
        orient = interpolate_frames(centroids, axes, slab_of, np.concatenate(elem_nodes))
    else:  # each element's frame at its own level on the uncut sweep (the levels differ across a cut end)
        orient = np.concatenate([section_frames(profiles.centroids, profiles.axes, cut.levels[conn])[1]
                                 for conn in (hexa, wedge) if len(conn)])
    skin_e, skin_f = _skin(topo, p)
    report = {
        "section_mesh": mode,
        "perimeter_seeds": seeds,
        "through_thickness": t,
        "section_cells": len(topo.quads) + len(topo.tris),
        "segments": p - 1,
        "section_layout": topo.kind,
        "laplacian_fallback_profiles": int(fallback.sum()),
        "preserve_section_area": preserve,
        "seed_offset_max": float(np.abs(offset).max()),
        "profiles": dict(profiles.report),
        "domain_cut": None if cut is None else cut.report,
    }
    boundary = nodes3[:, :seeds]
    mesh = TowMesh(name, profiles.role, nodes, hexa, wedge, orient, skin_e, skin_f, centroids, axes, boundary, report)
    quality = tow_mesh_quality(mesh, surface)
    mesh = TowMesh(
        name, profiles.role, nodes, hexa, wedge, orient, skin_e, skin_f, centroids, axes, boundary,
        {**report, "quality": quality},
    )
    check_invariants(mesh)
    # the skin index, once here, lets every neighbour's contact task crop this skin without a whole pass
    return mesh.with_skin_index()
