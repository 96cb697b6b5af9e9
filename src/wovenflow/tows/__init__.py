"""Tow meshing (seed paper, "Tows"): profiles along the centerline, swept fiber-aligned hexahedra.

Stages the pipeline calls, one chain per tow:

* :func:`tow_profiles` (stage ``tow_profiles``) -- centerline, profile planes, profiles, material frames;
* :func:`sweep_tow` (stage ``tow_mesh``) -- seeds, section mesh, sweep, orientations, skin, quality;
* :func:`tow_mesh_quality` -- the quality record (also stored in ``TowMesh.report["quality"]``).
"""

from wovenflow.tows.profiles import tow_profiles
from wovenflow.tows.quality import tow_mesh_quality
from wovenflow.tows.sweep import sweep_tow

__all__ = ["sweep_tow", "tow_mesh_quality", "tow_profiles"]
