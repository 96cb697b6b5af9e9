"""Tow contact: interpenetration removal (surfaces before meshing, meshes after) and touch detection.

Per tow, against its neighbours only; each overlap is split symmetrically between the two tows by a
rule both tows' tasks compute identically (:mod:`wovenflow.contact.pairs`), so independent per-tow
tasks, run in any order, give an interpenetration-free whole. :mod:`wovenflow.contact.checks` verifies
the end state independently.
"""

from wovenflow.contact.checks import max_penetration, overlap_table, overlap_volume
from wovenflow.contact.meshes import depenetrate_mesh
from wovenflow.contact.surfaces import depenetrate_surface
from wovenflow.contact.touch import detect_touch

__all__ = [
    "depenetrate_mesh",
    "depenetrate_surface",
    "detect_touch",
    "max_penetration",
    "overlap_table",
    "overlap_volume",
]
