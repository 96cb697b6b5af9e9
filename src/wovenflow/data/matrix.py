"""The matrix mesh: quadratic tetrahedra filling the domain around the tows."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wovenflow.data.arrays import frozen
from wovenflow.data.payload import register

__all__ = ["MatrixMesh"]


@register
@dataclass(frozen=True)
class MatrixMesh:
    """C3D10 matrix mesh with the element surfaces that bound each tow cavity and the domain.

    Attributes
    ----------
    nodes : (n, 3) float64
    tets : (m, 10) int64
        C3D10 connectivity (corners 0-3 positive volume, midside nodes 4-9 shared between elements).
    cavity_tows : tuple of str
        Tow names, one per cavity.
    cavity_element, cavity_face : (k,) int64
        Element index and local face id (``TET4_FACES`` row) of the matrix faces bounding the cavities,
        flat over tows.
    cavity_offsets : (len(cavity_tows) + 1,) int64
        Cavity ``i`` is rows ``cavity_offsets[i]:cavity_offsets[i+1]``.
    boundary_sides : tuple of str
        Names of the domain-boundary face groups (``x-``, ``x+``, ``y-`` ... for a box, else ``boundary``).
    boundary_element, boundary_face : (b,) int64
        Matrix faces on the domain boundary, flat over sides.
    boundary_offsets : (len(boundary_sides) + 1,) int64
    tow_region_tets : (t, 10) int64
        Optional: C3D10 tets of the tow regions (the paper's tetrahedral-tow alternative); else empty.
    tow_region_id : (t,) int64
        Index into ``cavity_tows`` of each tow-region tet.
    interface_pairs : (p, 2) int64
        Rows ``(slave side, master side)``, indices into ``boundary_sides``: faces inside the domain where
        two separately meshed blocks meet, to be tied (empty for a mesh in one piece).
    block_of_tet : (m,) int64
        Block index of each tet (all 0 for a mesh in one piece; may be empty for older artifacts).
    report : dict
        Tet count, quality, volumes, timings.

    """

    nodes: np.ndarray
    tets: np.ndarray
    cavity_tows: tuple[str, ...]
    cavity_element: np.ndarray
    cavity_face: np.ndarray
    cavity_offsets: np.ndarray
    boundary_sides: tuple[str, ...]
    boundary_element: np.ndarray
    boundary_face: np.ndarray
    boundary_offsets: np.ndarray
    tow_region_tets: np.ndarray = field(default_factory=lambda: np.zeros((0, 10), dtype=np.int64))
    tow_region_id: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    report: dict[str, Any] = field(default_factory=dict)
    interface_pairs: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    block_of_tet: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self) -> None:
        object.__setattr__(self, "nodes", frozen(self.nodes, np.float64, (None, 3), "nodes"))
        object.__setattr__(self, "tets", frozen(self.tets, np.int64, (None, 10), "tets"))
        object.__setattr__(self, "cavity_tows", tuple(self.cavity_tows))
        object.__setattr__(self, "boundary_sides", tuple(self.boundary_sides))
        for name in ("cavity_element", "cavity_face", "boundary_element", "boundary_face", "tow_region_id"):
            object.__setattr__(self, name, frozen(getattr(self, name), np.int64, (None,), name))
        object.__setattr__(self, "cavity_offsets", frozen(self.cavity_offsets, np.int64, (len(self.cavity_tows) + 1,), "cavity_offsets"))
        object.__setattr__(self, "boundary_offsets", frozen(self.boundary_offsets, np.int64, (len(self.boundary_sides) + 1,), "boundary_offsets"))
        object.__setattr__(self, "tow_region_tets", frozen(self.tow_region_tets, np.int64, (None, 10), "tow_region_tets"))
        pairs = frozen(np.asarray(self.interface_pairs).reshape(-1, 2), np.int64, (None, 2), "interface_pairs")
        if pairs.size and (pairs.min() < 0 or pairs.max() >= len(self.boundary_sides)):
            raise ValueError(f"interface_pairs must index boundary_sides (0..{len(self.boundary_sides) - 1})")
        object.__setattr__(self, "interface_pairs", pairs)
        block = frozen(self.block_of_tet, np.int64, (None,), "block_of_tet")
        if len(block) not in (0, len(self.tets)):
            raise ValueError(f"block_of_tet: one entry per tet, got {len(block)} for {len(self.tets)}")
        object.__setattr__(self, "block_of_tet", block)

    def cavity(self, tow: str) -> tuple[np.ndarray, np.ndarray]:
        """``(element ids, local face ids)`` of the matrix faces around ``tow``'s cavity."""
        i = self.cavity_tows.index(tow)
        sl = slice(self.cavity_offsets[i], self.cavity_offsets[i + 1])
        return self.cavity_element[sl], self.cavity_face[sl]

    def interfaces(self) -> list[tuple[str, str]]:
        """``(slave side, master side)`` names of the block interfaces to tie."""
        return [(self.boundary_sides[a], self.boundary_sides[b]) for a, b in self.interface_pairs.tolist()]

    def boundary(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """``(element ids, local face ids)`` of the matrix faces on domain side ``side``."""
        i = self.boundary_sides.index(side)
        sl = slice(self.boundary_offsets[i], self.boundary_offsets[i + 1])
        return self.boundary_element[sl], self.boundary_face[sl]
