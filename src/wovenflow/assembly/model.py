"""Stage ``assembly`` (global): tows + matrix -> one :class:`AssembledModel`.

Node numbering: matrix nodes, then every tow's nodes (tow order), then the outer cohesive nodes (tow order,
patch order: matrix patch first, then partners by tow index). Element numbering follows the block order of
:mod:`wovenflow.data.model`.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from wovenflow.assembly.boundary import face_nodes, pins
from wovenflow.assembly.cohesive import cohesive_patch
from wovenflow.assembly.params import AssemblyParams, LoadCase
from wovenflow.assembly.rims import rim_skins, tie_tolerance
from wovenflow.assembly.skins import TowSkin, global_skin
from wovenflow.assembly.ties import block_ties, ccx_ties, cohesive_master
from wovenflow.data import DomainSurface, MatrixMesh, TowMesh, TowTouch
from wovenflow.data.arrays import ragged_join
from wovenflow.data.model import PART_COHESIVE, PART_MATRIX, PART_TOW, AssembledModel
from wovenflow.errors import GeometryError, InputError

__all__ = ["assemble"]


def assemble(
    tows: Sequence[TowMesh],
    touches: Sequence[TowTouch],
    matrix: MatrixMesh,
    domain: DomainSurface,
    params: Mapping[str, Any],
) -> AssembledModel:
    """Assemble tows, cohesive layers, matrix, ties and boundary sets into one model.

    Parameters
    ----------
    tows : TowMesh per tow (de-penetrated); touches : TowTouch per tow (matched by name)
    matrix : MatrixMesh whose cavities are named after the tows
    domain : DomainSurface (box domains give the boundary planes; else the node bounds are used)
    params : mapping with ``materials`` (recorded), ``assembly`` (``cohesive_thickness``) and ``analysis``
        (``load_direction``, ``fixed_side``, ``loaded_side``, ``constraint`` = ``axial`` | ``clamped``), read once
        into :class:`~wovenflow.assembly.params.AssemblyParams`.

    Raises
    ------
    InputError
        Duplicate tow names, a tow without touch data, bad analysis sides.
    GeometryError
        A tow without a matrix cavity while some of its skin faces the matrix.

    """
    start = time.perf_counter()
    read = AssemblyParams.from_config(params)
    names = [t.name for t in tows]
    if len(set(names)) != len(names):
        raise InputError(f"tow names are not unique: {names}")
    tow_index = {n: i for i, n in enumerate(names)}
    touch_by_name = {t.name: t for t in touches}
    missing = [n for n in names if n not in touch_by_name]
    if missing:
        raise InputError(f"no touch classification for tows {missing}")

    solids = _Solids.stack(matrix, tows)
    points = solids.points
    box = domain.box if domain.is_box else np.stack([points.min(axis=0), points.max(axis=0)])
    tol = 1e-5 * float(np.linalg.norm(box[1] - box[0]))
    n_tets, n_hex = len(matrix.tets), len(solids.hexahedra)
    skins: list[TowSkin] = [
        global_skin(i, t, touch_by_name[t.name], tow_index, int(solids.node_offsets[i + 1]),
                 n_tets + int(solids.hex_starts[i]), n_tets + n_hex + int(solids.wedge_starts[i]), points, box, tol)
        for i, t in enumerate(tows)
    ]
    for skin in skins:
        if len(skin.rows_facing(-1)) and names[skin.tow] not in matrix.cavity_tows:
            raise GeometryError("the matrix mesh has no cavity for this tow", tow=names[skin.tow])

    # the cohesive layers take the rim faces of each touch patch into the patch they face (assembly/rims.py);
    # the CalculiX deck ties the skins as classified
    layer_skins, rims = rim_skins(skins, points, matrix, names, tie_tolerance(points, solids.hexahedra))
    layers = _Layers.build(layer_skins, points, matrix, names, read.cohesive_thickness)
    # the blocks of a matrix meshed block by block are tied at their shared faces
    ties = layers.ties + [t[:5] for t in block_ties(matrix)]
    warnings = layers.warnings + _wedge_warnings(points, solids.wedges, solids.orientations[n_hex:])
    n_outer = len(layers.outer_points)
    all_points = np.concatenate([points, layers.outer_points]) if n_outer else points
    node_part = np.concatenate([
        np.full(len(matrix.nodes), PART_MATRIX), np.full(len(points) - len(matrix.nodes), PART_TOW),
        np.full(n_outer, PART_COHESIVE),
    ]).astype(np.int64)
    node_tow = np.concatenate(
        [np.full(len(matrix.nodes), -1)] + [np.full(len(t.nodes), i) for i, t in enumerate(tows)] + [layers.outer_tow]
    ).astype(np.int64)
    cc = ccx_ties(skins, matrix, names, points)
    sets = _boundary_sets(all_points, node_part, ties, cc, box, tol, read.load)

    load = read.load
    others = [a for a in range(3) if a != load.axis]
    extent = box[1] - box[0]
    settings = {
        **read.settings,
        "load": {
            "axis": load.axis, "direction": load.direction, "fixed_side": load.fixed_side,
            "loaded_side": load.loaded_side, "constraint": load.constraint, "length": float(extent[load.axis]),
            "area": float(extent[others[0]] * extent[others[1]]), "box": box.tolist(), "tolerance": tol,
        },
    }
    report = {
        "nodes": len(all_points), "tets": n_tets, "hexahedra": n_hex, "wedges": len(solids.wedges),
        "coh8": len(layers.coh8), "coh6": len(layers.coh6),
        "ties": len(ties), "ccx_ties": len(cc), "outer_nodes": n_outer, "block_ties": len(matrix.interface_pairs),
        "skin_faces_on_boundary": int(sum(int(s.on_boundary.sum()) for s in skins)),
        "rim_faces": rims,
        "warnings": warnings, "seconds": round(time.perf_counter() - start, 3),
    }
    return AssembledModel(
        nodes=all_points, node_part=node_part, node_tow=node_tow, tow_names=tuple(names),
        tow_roles=tuple(t.role for t in tows), tets=matrix.tets, hexahedra=solids.hexahedra, hex_tow=solids.hex_tow,
        wedges=solids.wedges, wedge_tow=solids.wedge_tow, orientations=solids.orientations,
        coh8=layers.coh8, coh8_tow=layers.coh8_meta[:, 0], coh8_partner=layers.coh8_meta[:, 1],
        coh8_skin_row=layers.coh8_meta[:, 2],
        coh6=layers.coh6, coh6_tow=layers.coh6_meta[:, 0], coh6_partner=layers.coh6_meta[:, 1],
        coh6_skin_row=layers.coh6_meta[:, 2],
        **_tie_fields("tie", ties),
        **_tie_fields("ccx_tie", cc),
        ccx_tie_slave_is_tow=np.array([t[5] for t in cc], dtype=np.int64),
        **sets, settings=settings, report=report,
    )


@dataclass(frozen=True)
class _Solids:
    """The solid blocks of the model.

    Matrix nodes then every tow's (``node_offsets``), the tows' hexahedra and wedges renumbered
    (``hex_starts``, ``wedge_starts``: first element of each tow) and their orientations (hexahedra first,
    then wedges).
    """

    points: np.ndarray
    node_offsets: np.ndarray
    hexahedra: np.ndarray
    hex_tow: np.ndarray
    hex_starts: np.ndarray
    wedges: np.ndarray
    wedge_tow: np.ndarray
    wedge_starts: np.ndarray
    orientations: np.ndarray

    @classmethod
    def stack(cls, matrix: MatrixMesh, tows: Sequence[TowMesh]) -> _Solids:
        node_blocks = [matrix.nodes] + [t.nodes for t in tows]
        node_offsets = np.concatenate([[0], np.cumsum([len(b) for b in node_blocks])]).astype(np.int64)
        hex_counts = np.array([len(t.hexahedra) for t in tows], dtype=np.int64)
        wedge_counts = np.array([len(t.wedges) for t in tows], dtype=np.int64)
        empty8, empty6 = np.zeros((0, 8), np.int64), np.zeros((0, 6), np.int64)
        return cls(
            points=np.concatenate(node_blocks),
            node_offsets=node_offsets,
            hexahedra=np.concatenate([empty8] + [t.hexahedra + node_offsets[i + 1] for i, t in enumerate(tows)]),
            hex_tow=np.repeat(np.arange(len(tows)), hex_counts),
            hex_starts=np.concatenate([[0], np.cumsum(hex_counts)]),
            wedges=np.concatenate([empty6] + [t.wedges + node_offsets[i + 1] for i, t in enumerate(tows)]),
            wedge_tow=np.repeat(np.arange(len(tows)), wedge_counts),
            wedge_starts=np.concatenate([[0], np.cumsum(wedge_counts)]),
            orientations=np.concatenate(
                [np.zeros((0, 3, 3))] + [t.orientations[: len(t.hexahedra)] for t in tows]
                + [t.orientations[len(t.hexahedra):] for t in tows]
            ),
        )


Tie = tuple[int, int, np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class _Layers:
    """The cohesive layers.

    Outer nodes (numbered after the solid nodes, ``outer_tow`` per node), COH3D8 and COH3D6 elements with
    ``(tow, partner, skin row)`` per element, one tie per layer patch, warnings.
    """

    outer_points: np.ndarray
    outer_tow: np.ndarray
    coh8: np.ndarray
    coh8_meta: np.ndarray
    coh6: np.ndarray
    coh6_meta: np.ndarray
    ties: list[Tie]
    warnings: list[str]

    @classmethod
    def build(
        cls, skins: Sequence[TowSkin], points: np.ndarray, matrix: MatrixMesh, names: Sequence[str], thickness: float
    ) -> _Layers:
        """One cohesive patch per tow and partner (matrix first), each tied to the partner's faces."""
        next_id = len(points)
        outer_points: list[np.ndarray] = [np.zeros((0, 3))]
        outer_tow: list[np.ndarray] = [np.zeros(0, np.int64)]
        coh8, coh6 = [np.zeros((0, 8), np.int64)], [np.zeros((0, 6), np.int64)]
        c8_meta: list[np.ndarray] = [np.zeros((0, 3), np.int64)]
        c6_meta: list[np.ndarray] = [np.zeros((0, 3), np.int64)]
        ties: list[Tie] = []
        warnings: list[str] = []
        for skin in skins:
            partners = sorted({int(p) for p in skin.partner[~skin.on_boundary]})
            for partner in partners:
                rows = skin.rows_facing(partner)
                q, t, qr, tr = skin.polygons(rows)
                patch = cohesive_patch(points, q, t, qr, tr, next_id, thickness)
                next_id += len(patch.outer_nodes)
                outer_points.append(patch.outer_points)
                outer_tow.append(np.full(len(patch.outer_nodes), skin.tow))
                coh8.append(patch.coh8)
                coh6.append(patch.coh6)
                c8_meta.append(np.stack([np.full(len(qr), skin.tow), np.full(len(qr), partner), qr], axis=1))
                c6_meta.append(np.stack([np.full(len(tr), skin.tow), np.full(len(tr), partner), tr], axis=1))
                elements, faces, exact = cohesive_master(skins, skin.tow, partner, matrix, names)
                if not len(elements):
                    where = "matrix cavity" if partner < 0 else f"skin of {names[partner]}"
                    raise GeometryError(f"{len(rows)} skin faces face the {where}, which is empty", tow=names[skin.tow])
                if not exact:
                    warnings.append(f"{names[partner]} does not list {names[skin.tow]} as touching; whole skin is master")
                ties.append((skin.tow, partner, patch.outer_nodes, elements, faces))
        return cls(np.concatenate(outer_points), np.concatenate(outer_tow).astype(np.int64), np.concatenate(coh8),
                   np.concatenate(c8_meta), np.concatenate(coh6), np.concatenate(c6_meta), ties, warnings)


def _wedge_warnings(points: np.ndarray, wedges: np.ndarray, orientations: np.ndarray) -> list[str]:
    """A warning when C3D6 wedges have their 1->4 edge off material axis 3 (CompDam needs it along axis 3)."""
    if not len(wedges):
        return []
    edge = points[wedges[:, 3]] - points[wedges[:, 0]]
    edge /= np.linalg.norm(edge, axis=1, keepdims=True)
    off_axis = int(np.count_nonzero(np.abs(np.einsum("ij,ij->i", edge, orientations[:, 2])) < 0.9))
    if off_axis:
        return [f"{off_axis} C3D6 wedges have their 1->4 edge off material axis 3; CompDam needs it along axis 3"]
    return []


def _boundary_sets(
    points: np.ndarray, node_part: np.ndarray, ties: Sequence[Tie], cc: Sequence[tuple[Any, ...]], box: np.ndarray,
    tol: float, load: LoadCase,
) -> dict[str, np.ndarray]:
    """The fixed and loaded face nodes and the pins of both decks.

    Tie slaves carry no boundary condition; the CalculiX deck has no cohesive nodes.
    """
    every = np.arange(len(points), dtype=np.int64)
    slaves = np.concatenate([np.zeros(0, np.int64)] + [t[2] for t in ties])
    cc_slaves = np.concatenate([np.zeros(0, np.int64)] + [t[2] for t in cc])
    pda = every[~np.isin(every, slaves)]
    ccx = every[(node_part != PART_COHESIVE) & ~np.isin(every, cc_slaves)]
    fixed = face_nodes(points, pda, box, load.fixed_side, tol)
    ccx_fixed = face_nodes(points, ccx, box, load.fixed_side, tol)
    no_pins = np.array([-1, -1], dtype=np.int64)
    axial = load.constraint == "axial"
    return {
        "fixed_nodes": fixed,
        "loaded_nodes": face_nodes(points, pda, box, load.loaded_side, tol),
        "ccx_fixed_nodes": ccx_fixed,
        "ccx_loaded_nodes": face_nodes(points, ccx, box, load.loaded_side, tol),
        "pin_nodes": pins(points, fixed, load.axis) if axial else no_pins,
        "ccx_pin_nodes": pins(points, ccx_fixed, load.axis) if axial else no_pins,
    }


def _tie_fields(prefix: str, items: Sequence[tuple[Any, ...]]) -> dict[str, np.ndarray]:
    """The ``<prefix>_*`` fields of :class:`AssembledModel`: ragged slaves and masters of the ties.

    Each tie is ``(tow, partner, slave nodes, master elements, master faces, ...)``.
    """
    slave_flat, slave_off = ragged_join([t[2] for t in items], np.int64)
    elem_flat, elem_off = ragged_join([t[3] for t in items], np.int64)
    face_flat, _ = ragged_join([t[4] for t in items], np.int64)
    return {
        f"{prefix}_tow": np.array([t[0] for t in items], dtype=np.int64),
        f"{prefix}_partner": np.array([t[1] for t in items], dtype=np.int64),
        f"{prefix}_slave_nodes": slave_flat,
        f"{prefix}_slave_offsets": slave_off,
        f"{prefix}_master_element": elem_flat,
        f"{prefix}_master_face": face_flat,
        f"{prefix}_master_offsets": elem_off,
    }
