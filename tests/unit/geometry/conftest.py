"""Shared helpers for the geometry tests: a geometry config slice with every key the lead's model gives."""

import pytest


def make_geometry(**over):
    geometry = {
        "source": "generator",
        "tows": None,
        "domain": None,
        "roles": {},
        "major_axes": {},
        "repair": True,
        "clip_to_domain": True,
        "file": None,
        "generator": {"kind": "plain_weave", "preset": None, "params": {}, "tessellate": [1, 1], "moves": {},
                      "resolution": 24, "path_points": 0},
    }
    gen = over.pop("generator", None)
    geometry.update(over)
    if gen:
        geometry["generator"] = {**geometry["generator"], **gen}
    return geometry


@pytest.fixture
def geometry_config():
    return make_geometry
