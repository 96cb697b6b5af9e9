"""Shared contact parameters and tiny tow pairs."""

import numpy as np
import pytest

from wovenflow.contact.checks import closed_skin
from wovenflow.data.surfaces import TowSurface

DEFAULTS = {
    "depenetrate_surfaces": True,
    "penetration_tolerance": 1.0e-3,
    "critical_distance": 0.02,
    "min_gap": 0.0,
    "max_iterations": 50,
    "max_displacement": 0.5,
    "move_direction": "normal",
    "touching_roles": [["warp", "weft"], ["binder", "weft"]],
}


@pytest.fixture
def params():
    return dict(DEFAULTS)


def surface_of(mesh):
    """The closed skin of a tow mesh as a TowSurface (same name and role)."""
    points, triangles = closed_skin(mesh)
    return TowSurface(mesh.name, mesh.role, points, triangles, np.array([1.0, 0.0, 0.0]))
