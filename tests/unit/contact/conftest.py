"""Shared contact parameters and tiny tow pairs."""

import pytest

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
