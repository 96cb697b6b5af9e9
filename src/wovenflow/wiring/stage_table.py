"""The stage table: every stage, the source it is keyed by, the engines it declares and its worker adapter.

A stage's adapter (``run_<stage>``) lives in the stage's own package (``wovenflow.<package>.tasks``) and is
named here by an import path, so the worker resolves it and nothing here imports stage code. A stage's
key digests its own package (which holds its adapter), the containers and the tolerances, never another
stage's adapter: editing the export adapter leaves the cached geometry and tow meshes as they were.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from wovenflow.stage_types import StageSpec

__all__ = ["STAGES", "STAGE_ORDER", "adapter"]

#: Source files every stage's key covers besides its own package (which holds its adapter): the containers
#: and the tolerances.
_COMMON = ("wovenflow.data", "wovenflow.tolerances")
_GEOMETRY = ("wovenflow.geometry", "wovenflow.engines.manifold", "wovenflow.engines.winding", "wovenflow.engines.vtkfiles",
             *_COMMON)
_TOWS = ("wovenflow.tows", "wovenflow.engines.winding", *_COMMON)
_MATRIX = ("wovenflow.matrix", "wovenflow.engines", *_COMMON)
_MATRIX_ENGINES = ("pytetwild", "manifold3d", "libigl", "trimesh", "numpy")
_CONTACT = ("wovenflow.contact", "wovenflow.engines.manifold", "wovenflow.engines.winding", *_COMMON)

STAGES: dict[str, StageSpec] = {
    s.name: s
    for s in [
        StageSpec("domain", 1, _GEOMETRY, ("trimesh", "manifold3d", "numpy", "pyvista", "pytexgen"), "wovenflow.geometry.tasks:run_domain",
                  per_tow=False),
        StageSpec("tow_surface", 1, _GEOMETRY, ("trimesh", "manifold3d", "libigl", "numpy", "scipy", "pyvista", "pytexgen"),
                  "wovenflow.geometry.tasks:run_tow_surface"),
        StageSpec("neighbours", 1, _GEOMETRY, ("numpy",), "wovenflow.geometry.tasks:run_neighbours", per_tow=False),
        StageSpec("surface_depenetrate", 1, _CONTACT, ("trimesh", "libigl", "manifold3d", "numpy", "scipy"), "wovenflow.contact.tasks:run_surface_depenetrate"),
        StageSpec("tow_profiles", 1, _TOWS, ("trimesh", "numpy", "scipy", "libigl"), "wovenflow.tows.tasks:run_tow_profiles"),
        StageSpec("tow_mesh", 1, _TOWS, ("trimesh", "numpy", "scipy", "libigl"), "wovenflow.tows.tasks:run_tow_mesh"),
        StageSpec("mesh_depenetrate", 1, _CONTACT, ("trimesh", "libigl", "manifold3d", "numpy", "scipy"), "wovenflow.contact.tasks:run_mesh_depenetrate"),
        StageSpec("touch", 1, _CONTACT, ("trimesh", "libigl", "manifold3d", "numpy", "scipy"), "wovenflow.contact.tasks:run_touch"),
        StageSpec("block_skins", 1, _MATRIX, ("manifold3d", "numpy"), "wovenflow.matrix.tasks:run_block_skins", per_tow=False),
        StageSpec("matrix_block", 2, _MATRIX, _MATRIX_ENGINES, "wovenflow.matrix.tasks:run_matrix_block", per_tow=False),
        StageSpec("matrix", 1, _MATRIX, _MATRIX_ENGINES, "wovenflow.matrix.tasks:run_matrix", per_tow=False),
        # assembly/rims.py measures rim nodes with the libigl distance of engines/winding.py
        StageSpec("assembly", 1, ("wovenflow.assembly", "wovenflow.engines.winding", *_COMMON), ("numpy", "scipy", "libigl"),
                  "wovenflow.assembly.tasks:run_assembly", per_tow=False),
        StageSpec("export", 1, ("wovenflow.export", "wovenflow.assembly", "wovenflow.engines.winding", *_COMMON),
                  ("numpy", "meshio", "matplotlib"), "wovenflow.export.tasks:run_export", per_tow=False),
    ]
}

#: Display order of the stages.
STAGE_ORDER = tuple(STAGES)


def adapter(stage: str) -> Callable[..., Any]:
    """The worker adapter of ``stage``, imported from the path the table names (for in-process callers).

    Raises
    ------
    KeyError
        ``stage`` is not in :data:`STAGES`.

    """
    module, _, name = STAGES[stage].func.partition(":")
    func: Callable[..., Any] = getattr(importlib.import_module(module), name)
    return func
