"""The assembled finite element model: every node, element, interface layer, tie and boundary set.

All numbering is 0-based and global inside the model. Elements are numbered in one sequence, in this
order of blocks::

    tets (matrix C3D10) | hexahedra (tow C3D8R) | wedges (tow C3D6) | coh8 (COH3D8) | coh6 (COH3D6)

so that an element-based surface is a list of ``(global element index, local face id)`` pairs, the face id
being the row of the element's face table in :mod:`wovenflow.data.elements` (Abaqus label ``S{id+1}``).
The writers in :mod:`wovenflow.export` turn indices into 1-based numbers; nothing else does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wovenflow.data.arrays import frozen, ragged_split
from wovenflow.data.payload import register

__all__ = ["PART_COHESIVE", "PART_MATRIX", "PART_TOW", "AssembledModel"]

#: ``node_part`` codes.
PART_MATRIX, PART_TOW, PART_COHESIVE = 0, 1, 2


def _ragged(obj: Any, flat: str, offsets: str, count: int, dtype: Any = np.int64) -> None:
    object.__setattr__(obj, flat, frozen(getattr(obj, flat), dtype, (None,), flat))
    object.__setattr__(obj, offsets, frozen(getattr(obj, offsets), np.int64, (count + 1,), offsets))
    off = getattr(obj, offsets)
    if off[0] != 0 or off[-1] != len(getattr(obj, flat)) or np.any(np.diff(off) < 0):
        raise ValueError(f"{offsets} must rise from 0 to len({flat}) = {len(getattr(obj, flat))}, got {off.tolist()[:5]}...")


@register
@dataclass(frozen=True)
class AssembledModel:
    """A complete, solver-neutral model of tows, matrix, cohesive layers and ties.

    Attributes
    ----------
    nodes : (n, 3) float64
        All nodes: matrix nodes, then each tow's nodes, then the outer cohesive nodes.
    node_part : (n,) int64
        ``PART_MATRIX`` / ``PART_TOW`` / ``PART_COHESIVE`` per node.
    node_tow : (n,) int64
        Tow index per node (-1 for matrix nodes).
    tow_names, tow_roles : tuple of str
        One per tow, in tow index order.
    tets : (t, 10) int64
        Matrix C3D10 connectivity (global node ids).
    hexahedra : (h, 8) int64, hex_tow : (h,) int64
        Tow C3D8R elements and the tow of each.
    wedges : (w, 6) int64, wedge_tow : (w,) int64
    orientations : (h + w, 3, 3) float64
        Rows are material axes 1 (fiber), 2, 3 of each tow element (hexahedra first).
    coh8 : (c8, 8) int64, coh6 : (c6, 6) int64
        Zero-thickness cohesive elements; nodes 0-3 (0-2) on the tow skin in outward order, 4-7 (3-5) the
        outer nodes, so the thickness direction 0->4 is the skin's outward normal.
    coh8_tow, coh8_partner, coh6_tow, coh6_partner : int64
        Tow of each cohesive element and the partner it faces (tow index, -1 = matrix).
    coh8_skin_row, coh6_skin_row : int64
        Row in the tow's ``skin_element`` of the face each cohesive element sits on.
    tie_tow, tie_partner : (k,) int64
        Cohesive-deck ties, one per patch (tow, partner): slave = the patch's outer cohesive nodes, master
        = the matrix cavity (partner -1) or the partner tow's continuum skin facing this tow.
    tie_slave_nodes, tie_slave_offsets : ragged (flat, k + 1) int64
    tie_master_element, tie_master_face, tie_master_offsets : ragged (flat, flat, k + 1) int64
    ccx_tie_tow, ccx_tie_partner, ccx_tie_slave_is_tow : (q,) int64
        Ties of the cohesive-free (CalculiX) variant: tow tied directly to the matrix or a touching tow; the
        finer side is the slave (``ccx_tie_slave_is_tow`` 1 when the tow ``ccx_tie_tow`` is slave).
    ccx_tie_slave_nodes, ccx_tie_slave_offsets, ccx_tie_master_element, ccx_tie_master_face,
    ccx_tie_master_offsets : ragged int64, as for the cohesive-deck ties.
    fixed_nodes, loaded_nodes : int64
        Nodes on the fixed / loaded domain face, without tie slaves (cohesive deck).
    ccx_fixed_nodes, ccx_loaded_nodes : int64
        The same for the cohesive-free deck (no cohesive nodes, no ccx slaves).
    pin_nodes, ccx_pin_nodes : (2,) int64
        Two nodes on the fixed face that remove the remaining rigid-body motions (first: both transverse
        DOFs, second: one transverse DOF); -1 when the constraint mode fixes every DOF of the face.
    settings : dict
        The ``materials``, ``assembly`` and ``analysis`` parameters the model was built with, plus derived
        load data (``direction``, ``length``, ``area``, ``box``, constraint mode).
    report : dict
        Counts, volumes and timings.

    """

    nodes: np.ndarray
    node_part: np.ndarray
    node_tow: np.ndarray
    tow_names: tuple[str, ...]
    tow_roles: tuple[str, ...]
    tets: np.ndarray
    hexahedra: np.ndarray
    hex_tow: np.ndarray
    wedges: np.ndarray
    wedge_tow: np.ndarray
    orientations: np.ndarray
    coh8: np.ndarray
    coh8_tow: np.ndarray
    coh8_partner: np.ndarray
    coh8_skin_row: np.ndarray
    coh6: np.ndarray
    coh6_tow: np.ndarray
    coh6_partner: np.ndarray
    coh6_skin_row: np.ndarray
    tie_tow: np.ndarray
    tie_partner: np.ndarray
    tie_slave_nodes: np.ndarray
    tie_slave_offsets: np.ndarray
    tie_master_element: np.ndarray
    tie_master_face: np.ndarray
    tie_master_offsets: np.ndarray
    ccx_tie_tow: np.ndarray
    ccx_tie_partner: np.ndarray
    ccx_tie_slave_is_tow: np.ndarray
    ccx_tie_slave_nodes: np.ndarray
    ccx_tie_slave_offsets: np.ndarray
    ccx_tie_master_element: np.ndarray
    ccx_tie_master_face: np.ndarray
    ccx_tie_master_offsets: np.ndarray
    fixed_nodes: np.ndarray
    loaded_nodes: np.ndarray
    ccx_fixed_nodes: np.ndarray
    ccx_loaded_nodes: np.ndarray
    pin_nodes: np.ndarray
    ccx_pin_nodes: np.ndarray
    settings: dict[str, Any] = field(default_factory=dict)
    report: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(frozen(self.nodes, np.float64, (None, 3), "nodes"))
        object.__setattr__(self, "nodes", frozen(self.nodes, np.float64, (None, 3), "nodes"))
        object.__setattr__(self, "tow_names", tuple(self.tow_names))
        object.__setattr__(self, "tow_roles", tuple(self.tow_roles))
        for name in ("node_part", "node_tow"):
            object.__setattr__(self, name, frozen(getattr(self, name), np.int64, (n,), name))
        for name, width in (("tets", 10), ("hexahedra", 8), ("wedges", 6), ("coh8", 8), ("coh6", 6)):
            conn = frozen(getattr(self, name), np.int64, (None, width), name)
            if conn.size and (conn.min() < 0 or conn.max() >= n):
                raise ValueError(f"{name}: node index outside [0, {n}), got [{conn.min()}, {conn.max()}]")
            object.__setattr__(self, name, conn)
        per_element = {
            "hex_tow": len(self.hexahedra), "wedge_tow": len(self.wedges),
            "coh8_tow": len(self.coh8), "coh8_partner": len(self.coh8), "coh8_skin_row": len(self.coh8),
            "coh6_tow": len(self.coh6), "coh6_partner": len(self.coh6), "coh6_skin_row": len(self.coh6),
        }
        for name, count in per_element.items():
            object.__setattr__(self, name, frozen(getattr(self, name), np.int64, (count,), name))
        m = len(self.hexahedra) + len(self.wedges)
        object.__setattr__(self, "orientations", frozen(self.orientations, np.float64, (m, 3, 3), "orientations"))
        for prefix in ("tie_", "ccx_tie_"):
            k = len(frozen(getattr(self, prefix + "tow"), np.int64, (None,), prefix + "tow"))
            names = ["tow", "partner"] + (["slave_is_tow"] if prefix == "ccx_tie_" else [])
            for name in names:
                object.__setattr__(self, prefix + name, frozen(getattr(self, prefix + name), np.int64, (k,), prefix + name))
            _ragged(self, prefix + "slave_nodes", prefix + "slave_offsets", k)
            _ragged(self, prefix + "master_element", prefix + "master_offsets", k)
            face = frozen(getattr(self, prefix + "master_face"), np.int64, (len(getattr(self, prefix + "master_element")),), prefix + "master_face")
            object.__setattr__(self, prefix + "master_face", face)
        for name in ("fixed_nodes", "loaded_nodes", "ccx_fixed_nodes", "ccx_loaded_nodes"):
            object.__setattr__(self, name, frozen(getattr(self, name), np.int64, (None,), name))
        for name in ("pin_nodes", "ccx_pin_nodes"):
            object.__setattr__(self, name, frozen(getattr(self, name), np.int64, (2,), name))

    # ----------------------------------------------------------------------------------------------
    @property
    def block_offsets(self) -> dict[str, int]:
        """First global element index of each block: ``tets, hexahedra, wedges, coh8, coh6, end``."""
        counts = [len(self.tets), len(self.hexahedra), len(self.wedges), len(self.coh8), len(self.coh6)]
        starts = np.concatenate([[0], np.cumsum(counts)]).tolist()
        return dict(zip(["tets", "hexahedra", "wedges", "coh8", "coh6", "end"], starts, strict=True))

    @property
    def element_count(self) -> int:
        """Total number of elements of every kind."""
        return self.block_offsets["end"]

    def ties(self, ccx: bool = False) -> list[tuple[int, int, np.ndarray, np.ndarray, np.ndarray]]:
        """Ties as ``(tow, partner, slave nodes, master elements, master faces)``; ``ccx`` picks the variant."""
        p = "ccx_tie_" if ccx else "tie_"
        slaves = ragged_split(getattr(self, p + "slave_nodes"), getattr(self, p + "slave_offsets"))
        elems = ragged_split(getattr(self, p + "master_element"), getattr(self, p + "master_offsets"))
        faces = ragged_split(getattr(self, p + "master_face"), getattr(self, p + "master_offsets"))
        tows, partners = getattr(self, p + "tow"), getattr(self, p + "partner")
        return [(int(tows[i]), int(partners[i]), slaves[i], elems[i], faces[i]) for i in range(len(tows))]
