"""The matrix of a box domain meshed block by block, and the join of the block meshes.

fTetWild's time grows with the tow surface it must track and it works on one core, so a large unit cell
is split into ``nx * ny * nz`` blocks (:func:`wovenflow.data.boxes.block_boxes`), each meshed by its own
task: :func:`block_skins` crops and clips the skins of the tows that reach into the block (a node of its
own, so a tow changed elsewhere leaves the block's input as it was) and :func:`block_matrix_mesh_of_skins`
runs the one-piece mesher (:func:`wovenflow.matrix.build.matrix_mesh_of_skins`) on the block box and those
skins, with the envelope kept at the same absolute size as for the whole domain. :func:`join_blocks` stacks the block meshes into one :class:`MatrixMesh`. The blocks'
meshes do not match on the faces they share, so those faces become pairs of interface sides
(``interface_pairs``) that the assembly ties, the block of higher index slave (so chains of ties are acyclic).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from time import perf_counter
from typing import Any

import numpy as np

from wovenflow.data.boxes import block_boxes, block_grid_index
from wovenflow.data.contact import TowTouch
from wovenflow.data.matrix import MatrixMesh
from wovenflow.data.skins import TowSkins
from wovenflow.data.surfaces import DomainSurface
from wovenflow.data.towmesh import TowMesh
from wovenflow.engines.manifold import intersect_meshes
from wovenflow.errors import GeometryError, InputError
from wovenflow.matrix.build import matrix_mesh_of_skins
from wovenflow.matrix.crop import crop_skin, kept_elements
from wovenflow.matrix.faces import BOX_SIDES
from wovenflow.matrix.gaps import close_touch_gaps, closure_report
from wovenflow.matrix.groups import FaceGroups, matrix_of, volume_report
from wovenflow.matrix.params import BlockGrid, CropParams, MatrixParams
from wovenflow.matrix.quality import quality_report

__all__ = ["block_matrix_mesh", "block_matrix_mesh_of_skins", "block_skins", "interface_side", "join_blocks"]

#: Report entries of each block kept in the joined report's ``blocks`` list.
_BLOCK_KEYS = ("tets", "nodes", "input_triangles", "tetwild_tets", "time_tetwild_s", "time_total_s", "matrix_volume",
               "cavity_volume_error", "volume_balance", "off_domain_area", "radius_ratio_min", "min_dihedral_deg",
               "floor_met", "floor_attempts")


def _boxes(domain: DomainSurface, grid: BlockGrid) -> np.ndarray:
    """The block boxes ``(n, 2, 3)`` of the grid over the box ``domain``."""
    if not domain.is_box:
        raise InputError("matrix.blocks needs a box domain", field="matrix.blocks")
    return block_boxes(domain.box, grid.counts)


def _block_of(domain: DomainSurface, grid: BlockGrid) -> tuple[int, np.ndarray, DomainSurface]:
    """``(index, box (2, 3), box surface)`` of the block ``grid.index`` names."""
    boxes = _boxes(domain, grid)
    index = int(grid.index or 0)
    box = boxes[index]
    return index, box, DomainSurface.from_box(box[0], box[1], source=f"matrix block {index}")


def _reaches_into(tow: TowMesh, box: np.ndarray, tol: float) -> bool:
    """True when the tow's nodes span a box that overlaps ``box`` by more than ``tol`` on every axis."""
    lo, hi = tow.nodes.min(axis=0), tow.nodes.max(axis=0)
    return bool(np.all(np.minimum(hi, box[1]) - np.maximum(lo, box[0]) > tol))


def block_skins(
    tows: Sequence[TowMesh], domain: DomainSurface, params: Mapping[str, Any], touches: Sequence[TowTouch] | None = None
) -> TowSkins:
    """The skins one matrix block meshes around: each tow that reaches into it, cropped and clipped to its box.

    Parameters
    ----------
    tows : sequence of TowMesh
        The tows that may reach into the block (a superset is fine: tows whose skin misses the block are
        left out).
    domain : DomainSurface
        The whole (box) domain.
    params : mapping
        ``blocks`` (``[nx, ny, nz]``), ``block`` (flat index, x fastest) and ``edge_length`` (the matrix
        target edge; the crop keeps the elements within half of it of the block box), ``close_gaps`` and,
        when on, ``critical_distance`` (:class:`~wovenflow.matrix.params.CropParams`).
    touches : sequence of TowTouch, optional
        The touch classification of (some of) ``tows``: the touch gaps near the block are closed first
        (:func:`wovenflow.matrix.gaps.close_touch_gaps`), and ``report["gap_closure"]`` says by how much
        each tow grew inside the block.

    Returns
    -------
    TowSkins
        Closed outward skins inside the block box, in ``tows`` order. Each depends only on the tow's elements
        near the block (:func:`wovenflow.matrix.crop.crop_skin`), so a tow changed elsewhere leaves it, and
        the block's mesh, as they were.

    """
    crop = CropParams.from_config(params)
    index, box, block = _block_of(domain, crop.grid)
    tol = 1e-9 * float(np.linalg.norm(np.ptp(domain.bounds, axis=0)))
    margin = 0.5 * crop.edge_length
    dc = crop.gap_distance if touches is not None else None
    reach = [_reaches_into(t, box, tol) for t in tows]
    extra: dict[str, Any] = {}
    if touches is not None and dc is not None:  # every given tow may be a partner, but only nodes near the block move
        tows, moves = close_touch_gaps(tows, touches, dc, box=box, grow=2.0 * margin + dc)
        extra["gap_closure"] = closure_report(moves, box, domain.box)
    members = [t for t, r in zip(tows, reach, strict=True) if r]
    names, skins, cropped = [], [], 0
    for tow in members:
        kept = kept_elements(tow, box, margin)
        skin = crop_skin(tow, box, margin, kept)
        cropped += int(not kept.all())
        if np.all((skin[0] >= box[0]) & (skin[0] <= box[1])):
            clipped = skin  # wholly inside: the exact skin
        else:
            try:
                clipped = intersect_meshes(skin, (block.vertices, block.faces), what=f"tow {tow.name} skin")
            except GeometryError as exc:
                raise GeometryError(f"cannot clip the tow skin to matrix block {index}: {exc}", tow=tow.name) from exc
        if len(clipped[1]):
            names.append(tow.name)
            skins.append(clipped)
    return TowSkins.from_skins(names, skins, {"block": index, "tows": len(names), "cropped": cropped, **extra})


def block_matrix_mesh_of_skins(
    skins: TowSkins, domain: DomainSurface, params: Mapping[str, Any], scratch_dir: Path
) -> MatrixMesh:
    """Mesh the matrix of one block of a box domain around its skins (from :func:`block_skins`).

    Parameters
    ----------
    skins : TowSkins
        The tows' skins inside the block box.
    domain : DomainSurface
        The whole (box) domain.
    params : mapping
        The ``matrix`` config slice (see :func:`wovenflow.matrix.build.matrix_mesh_of_skins`) with ``blocks``
        (``[nx, ny, nz]``) and ``block`` (flat index, x fastest). ``epsilon`` stays relative to the whole
        domain's diagonal, so the envelope is the same absolute size in every block.
    scratch_dir : Path
        Parent of fTetWild's temporary directories.

    Returns
    -------
    MatrixMesh
        The block's mesh: cavities of the tows inside it, boundary sides ``x-`` ... ``z+`` of the block
        box; ``report["block"]`` and ``report["block_box"]`` say which block it is.

    """
    grid = BlockGrid.from_config(params, with_index=True)
    index, box, block = _block_of(domain, grid)
    counts = grid.counts
    scale = float(np.linalg.norm(np.ptp(domain.bounds, axis=0))) / float(np.linalg.norm(box[1] - box[0]))
    local = MatrixParams.from_config(params).scaled_envelope(scale)
    mesh = matrix_mesh_of_skins(skins.names, skins.skins(), block, local, scratch_dir, clipped_to_domain=True,
                                gap_closure=skins.report.get("gap_closure"))
    report = {**mesh.report, "block": index, "block_grid": list(np.unravel_index(index, counts[::-1])[::-1]),
              "block_box": box.tolist()}
    return dataclasses.replace(mesh, report=report)


def block_matrix_mesh(
    tows: Sequence[TowMesh], domain: DomainSurface, params: Mapping[str, Any], scratch_dir: Path,
    touches: Sequence[TowTouch] | None = None,
) -> MatrixMesh:
    """Mesh the matrix of one block: :func:`block_skins` then :func:`block_matrix_mesh_of_skins`."""
    return block_matrix_mesh_of_skins(block_skins(tows, domain, params, touches), domain, params, scratch_dir)


def interface_side(block: int, side: str) -> str:
    """Name of the interface side ``side`` (``x+`` ...) of block ``block`` in a joined mesh."""
    return f"block{block}:{side}"


def _neighbour(ijk: tuple[int, int, int], side: str, counts: Sequence[int]) -> int | None:
    """Flat index of the block across ``side`` of block ``ijk``; None on the domain boundary."""
    axis = "xyz".index(side[0])
    step = 1 if side[1] == "+" else -1
    other = list(ijk)
    other[axis] += step
    if not 0 <= other[axis] < counts[axis]:
        return None
    return block_grid_index(other, counts)


def join_blocks(
    blocks: Sequence[MatrixMesh], tows: Sequence[TowMesh], domain: DomainSurface, params: Mapping[str, Any]
) -> MatrixMesh:
    """Stack the block meshes of a box domain into one matrix mesh with tied interfaces.

    Parameters
    ----------
    blocks : sequence of MatrixMesh
        From :func:`block_matrix_mesh`, in block order (x fastest).
    tows : sequence of TowMesh
        All tows (the final meshes), in pipeline order: the cavities follow this order, and every tow
        with a node inside a block must have been meshed with that block.
    domain : DomainSurface
        The whole box domain.
    params : mapping
        The ``matrix`` config slice of the join: ``blocks`` and the meshing fields
        (:class:`~wovenflow.matrix.params.MatrixParams`; ``engine`` enters the report).

    Returns
    -------
    MatrixMesh
        Nodes and tets of all blocks (block by block, not merged: the block meshes do not match on
        their shared faces); cavities per tow over all blocks; boundary sides ``x-`` ... ``z+`` of the
        domain followed by the interface sides ``block{b}:{side}``; ``interface_pairs`` (slave, master)
        with the side of the higher block index as slave; ``block_of_tet``.

    Raises
    ------
    GeometryError
        A tow reaches into a block that was meshed without it (its de-penetrated mesh moved past the
        margin the blocks were planned with).

    """
    start = perf_counter()
    grid, meshing = BlockGrid.from_config(params), MatrixParams.from_config(params)
    boxes, counts = _boxes(domain, grid), grid.counts
    if len(blocks) != len(boxes):
        raise InputError(f"{len(blocks)} block meshes for a grid of {len(boxes)} blocks", field="matrix.blocks")
    names = tuple(t.name for t in tows)
    _check_members(blocks, tows, boxes, float(np.linalg.norm(np.ptp(domain.bounds, axis=0))))
    node_start = np.concatenate([[0], np.cumsum([len(m.nodes) for m in blocks])]).astype(np.int64)
    tet_start = np.concatenate([[0], np.cumsum([len(m.tets) for m in blocks])]).astype(np.int64)
    nodes = np.concatenate([m.nodes for m in blocks])
    tets = np.concatenate([m.tets + node_start[b] for b, m in enumerate(blocks)])
    block_of_tet = np.repeat(np.arange(len(blocks), dtype=np.int64), [len(m.tets) for m in blocks])
    cavities = _joined_cavities(blocks, names, tet_start)
    boundary = _joined_boundary(blocks, counts, tet_start)
    pairs, empty_interfaces = _interface_pairs(boundary, len(blocks), counts)

    tow_region_tets, tow_region_id = [np.zeros((0, 10), np.int64)], [np.zeros(0, np.int64)]
    for b, mesh in enumerate(blocks):
        if len(mesh.tow_region_tets):
            tow_region_tets.append(mesh.tow_region_tets + node_start[b])
            tow_region_id.append(np.array([names.index(mesh.cavity_tows[i]) for i in mesh.tow_region_id], dtype=np.int64))

    sizes = np.diff(boundary.offsets)
    report: dict[str, Any] = {
        **quality_report(nodes, tets),
        "engine": meshing.engine,
        "route": "blocks",
        "blocks": [{"block": b, "box": m.report.get("block_box"), "tows": len(m.cavity_tows),
                    **{k: m.report[k] for k in _BLOCK_KEYS if k in m.report and not isinstance(m.report[k], dict)}}
                   for b, m in enumerate(blocks)],
        "block_grid": list(counts),
        "interfaces": len(pairs),
        "interface_faces": int(sum(int(sizes[a]) + int(sizes[b]) for a, b in pairs)),
        "interfaces_without_matrix": empty_interfaces,
        "nodes": len(nodes),
        **_summed_report([m.report for m in blocks], names, domain.volume),
        "time_join_s": perf_counter() - start,
        "warnings": [f"block {b}: {w}" for b, m in enumerate(blocks) for w in m.report.get("warnings", [])],
    }
    report["time_total_s"] = report["time_blocks_s"] + report["time_join_s"]
    return matrix_of(
        nodes, tets, cavities, boundary, np.concatenate(tow_region_tets), np.concatenate(tow_region_id), report,
        interface_pairs=np.array(pairs, dtype=np.int64).reshape(-1, 2), block_of_tet=block_of_tet,
    )


def _check_members(blocks: Sequence[MatrixMesh], tows: Sequence[TowMesh], boxes: np.ndarray, diagonal: float) -> None:
    """Refuse block meshes out of order, and a tow with a node strictly inside a block meshed without it."""
    tol = 1e-9 * diagonal
    for b, (mesh, box) in enumerate(zip(blocks, boxes, strict=True)):
        if int(mesh.report.get("block", b)) != b:
            raise InputError(f"block meshes out of order: position {b} holds block {mesh.report.get('block')}")
        for tow in tows:
            if tow.name in mesh.cavity_tows:
                continue
            strictly = np.all((tow.nodes > box[0] + tol) & (tow.nodes < box[1] - tol), axis=1)
            if strictly.any():
                raise GeometryError(
                    f"{int(strictly.sum())} nodes lie inside matrix block {b}, which was meshed without this tow "
                    "(rerun: the blocks are planned from the input surfaces)", tow=tow.name,
                )


def _joined_cavities(blocks: Sequence[MatrixMesh], names: tuple[str, ...], tet_start: np.ndarray) -> FaceGroups:
    """Each tow's cavity faces over all blocks (tets renumbered by ``tet_start``), in ``names`` order."""
    cav_e: list[np.ndarray] = []
    cav_f: list[np.ndarray] = []
    for name in names:
        es, fs = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
        for b, mesh in enumerate(blocks):
            if name in mesh.cavity_tows:
                e, f = mesh.cavity(name)
                es.append(e + tet_start[b])
                fs.append(f)
        cav_e.append(np.concatenate(es))
        cav_f.append(np.concatenate(fs))
    return FaceGroups.of(names, cav_e, cav_f)


def _block_ijk(b: int, counts: tuple[int, int, int]) -> tuple[int, int, int]:
    i, j, k = (int(v) for v in np.unravel_index(b, counts[::-1])[::-1])
    return i, j, k


def _joined_boundary(blocks: Sequence[MatrixMesh], counts: tuple[int, int, int], tet_start: np.ndarray) -> FaceGroups:
    """The domain sides ``x-`` ... ``z+`` (their faces over all blocks), then every block's interface sides."""
    outer: dict[str, tuple[list[np.ndarray], list[np.ndarray]]] = {s: ([], []) for s in BOX_SIDES}
    inner_names: list[str] = []
    inner_e: list[np.ndarray] = []
    inner_f: list[np.ndarray] = []
    for b, mesh in enumerate(blocks):
        ijk = _block_ijk(b, counts)
        for side in BOX_SIDES:
            e, f = mesh.boundary(side) if side in mesh.boundary_sides else (np.zeros(0, np.int64), np.zeros(0, np.int64))
            if _neighbour(ijk, side, counts) is None:
                outer[side][0].append(e + tet_start[b])
                outer[side][1].append(f)
            else:
                inner_names.append(interface_side(b, side))
                inner_e.append(e + tet_start[b])
                inner_f.append(f)
    groups_e = [np.concatenate([np.zeros(0, np.int64), *outer[s][0]]) for s in BOX_SIDES] + inner_e
    groups_f = [np.concatenate([np.zeros(0, np.int64), *outer[s][1]]) for s in BOX_SIDES] + inner_f
    return FaceGroups.of(BOX_SIDES + tuple(inner_names), groups_e, groups_f)


def _interface_pairs(boundary: FaceGroups, n_blocks: int, counts: tuple[int, int, int]) -> tuple[list[tuple[int, int]], list[str]]:
    """``(slave, master)`` side indices of the tied block interfaces, and the interfaces with matrix on one side only.

    The block of higher index is the slave: every tie then points to lower blocks, so the solver's chains of
    tied nodes (where three or four blocks meet) never close into a cycle.
    """
    side_index = {s: i for i, s in enumerate(boundary.names)}
    sizes = np.diff(boundary.offsets)
    pairs: list[tuple[int, int]] = []
    empty_interfaces: list[str] = []
    for b in range(n_blocks):
        ijk = _block_ijk(b, counts)
        for side in ("x+", "y+", "z+"):
            other = _neighbour(ijk, side, counts)
            if other is None:
                continue
            mine, theirs = side_index[interface_side(b, side)], side_index[interface_side(other, side[0] + "-")]
            n_mine, n_theirs = int(sizes[mine]), int(sizes[theirs])
            if not n_mine or not n_theirs:
                if n_mine or n_theirs:  # matrix on one side only: the tows fill the other (cannot be tied)
                    empty_interfaces.append(f"block {b} {side}")
                continue
            pairs.append((theirs, mine))
    return pairs, empty_interfaces


def _summed_report(reports: Sequence[Mapping[str, Any]], names: tuple[str, ...], domain_volume: float) -> dict[str, Any]:
    """The joined report's volumes, per-tow areas, counts and times: the blocks' summed."""
    pair_gaps: dict[str, float] = {}
    for r in reports:
        for pair, volume in (r.get("gap_closure") or {}).get("pair_gap_volume", {}).items():
            pair_gaps[pair] = pair_gaps.get(pair, 0.0) + float(volume)

    def summed(key: str) -> dict[str, float]:
        return {n: float(sum(r.get(key, {}).get(n, 0.0) for r in reports)) for n in names}

    def total(key: str, kind: type = float) -> Any:
        return kind(sum(kind(r.get(key, 0)) for r in reports))

    return {
        **volume_report(total("matrix_volume"), summed("tow_volumes"), domain_volume, float(sum(pair_gaps.values()))),
        "gap_closure": {"pair_gap_volume": dict(sorted(pair_gaps.items())),
                        "moved_nodes": int(sum((r.get("gap_closure") or {}).get("moved_nodes", 0) for r in reports))},
        "cavity_area": summed("cavity_area"),
        "clipped_skin_area": summed("clipped_skin_area"),
        "skin_triangles": total("skin_triangles", int),
        "input_triangles": total("input_triangles", int),
        "tetwild_tets": total("tetwild_tets", int),
        "off_domain_faces": total("off_domain_faces", int),  # matrix missing inside a block (see matrix_warnings)
        "off_domain_area": total("off_domain_area"),
        "time_tetwild_s": total("time_tetwild_s"),
        "floor_met": all(bool(r.get("floor_met", True)) for r in reports),  # every block at or above the quality floor
        "floor_attempts": int(sum(int(r.get("floor_attempts", 1)) for r in reports)),
        "time_blocks_s": total("time_total_s"),
        "time_slowest_block_s": float(max((float(r.get("time_total_s", 0.0)) for r in reports), default=0.0)),
    }
