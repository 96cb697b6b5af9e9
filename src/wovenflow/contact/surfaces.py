"""Stage ``surface_depenetrate``: remove the interpenetration of tow surfaces before meshing."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from wovenflow.contact.depenetrate import skin_moves, warnings_for
from wovenflow.contact.params import read_params
from wovenflow.contact.skin import surface_skin, surface_source
from wovenflow.data.surfaces import TowSurface

__all__ = ["depenetrate_surface"]


def depenetrate_surface(tow: TowSurface, neighbours: Sequence[TowSurface], params: Mapping[str, Any]) -> TowSurface:
    """Move the vertices of ``tow`` that penetrate its neighbours toward its interior.

    Parameters
    ----------
    tow : TowSurface
    neighbours : sequence of TowSurface
        The neighbours' input surfaces (before their own de-penetration; any order, unique names).
    params : mapping
        The contact config slice; reads ``depenetrate_surfaces`` (False: return ``tow`` unchanged),
        ``penetration_tolerance``, ``min_gap``, ``max_iterations``, ``max_displacement``.
        Vertices always move along the inward vertex normal (a surface has no sections; the
        ``centerline`` option applies to meshes).

    Returns
    -------
    TowSurface
        Same faces, moved vertices, ``report["depenetration"]`` as in
        :func:`wovenflow.contact.meshes.depenetrate_mesh`. Each overlap is split symmetrically with the
        neighbour (its task moves its side by the same rule).

    """
    p = read_params(params)
    if not p.depenetrate_surfaces:
        return tow.with_vertices(np.array(tow.vertices), {"depenetration": {"skipped": True}})
    skin = surface_skin(tow, p.max_displacement)
    moves, record = skin_moves(
        skin,
        neighbours,
        name=lambda t: t.name,
        bounds=lambda t: t.bounds,
        build=lambda t: surface_source(t, p.max_displacement),
        params=p,
    )
    vertices = np.array(tow.vertices)
    vertices[skin.ids] += moves[:, None] * skin.direction
    before = tow.volume
    after = TowSurface(tow.name, tow.role, vertices, tow.faces, tow.major_axis).volume
    record["volume_change_percent"] = 100.0 * (after - before) / before if before else 0.0
    record["warnings"] = warnings_for(record)
    return tow.with_vertices(vertices, {"depenetration": record})
