"""Stage ``mesh_depenetrate``: remove the interpenetration of a swept tow mesh with its neighbours."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from wovenflow.contact.depenetrate import skin_moves
from wovenflow.contact.follow import harmonic_extension, mesh_edges
from wovenflow.contact.params import read_params
from wovenflow.contact.skin import mesh_skin
from wovenflow.data.elements import hex_corner_jacobians
from wovenflow.data.towmesh import TowMesh
from wovenflow.errors import MeshQualityError

__all__ = ["depenetrate_mesh", "inverted_elements", "mesh_volume"]


def mesh_volume(nodes: np.ndarray, mesh: TowMesh) -> float:
    """Volume enclosed by the mesh's skin at ``nodes`` (divergence theorem), length^3."""
    triangles, _ = mesh.skin_triangles()
    p = nodes[triangles]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)


def inverted_elements(nodes: np.ndarray, mesh: TowMesh) -> int:
    """Number of hexahedra with a non-positive corner Jacobian plus wedges with a non-positive volume."""
    count = 0
    if len(mesh.hexahedra):
        count += int(np.count_nonzero(hex_corner_jacobians(nodes, mesh.hexahedra).min(axis=1) <= 0.0))
    if len(mesh.wedges):
        p = nodes[mesh.wedges]
        tets = ((0, 1, 2, 3), (1, 2, 3, 4), (2, 3, 4, 5))
        for a, b, c, d in tets:
            vol = np.einsum("ij,ij->i", np.cross(p[:, b] - p[:, a], p[:, c] - p[:, a]), p[:, d] - p[:, a])
            count += int(np.count_nonzero(vol <= 0.0))
    return count


def depenetrate_mesh(mesh: TowMesh, neighbours: Sequence[TowMesh], params: Mapping[str, Any]) -> TowMesh:
    """Move the skin nodes of ``mesh`` that penetrate its neighbours toward its interior.

    Parameters
    ----------
    mesh : TowMesh
        The tow's swept mesh.
    neighbours : sequence of TowMesh
        The neighbours' swept meshes *before* their own de-penetration (any order; names unique).
    params : mapping
        The contact config slice; reads ``penetration_tolerance``, ``min_gap``, ``max_iterations``,
        ``max_displacement``, ``move_direction``.

    Returns
    -------
    TowMesh
        Same connectivity, moved nodes. Skin nodes move by the symmetric pair rule of
        :mod:`wovenflow.contact.pairs` (each tow retreats by about half of each overlap depth, so the
        neighbours' tasks, run on the same inputs, move their side by the other half); interior nodes
        follow by a harmonic extension of the skin displacement. ``report["depenetration"]`` holds nodes
        moved, max/mean displacement, volume change (%), iterations, per-neighbour penetration before and
        after the pair solve.

    Raises
    ------
    MeshQualityError
        When the move inverts an element that was not inverted before.

    """
    p = read_params(params)
    skin = mesh_skin(mesh, p.max_displacement, p.move_direction)
    moves, record = skin_moves(
        skin,
        neighbours,
        name=lambda t: t.name,
        bounds=lambda t: np.stack([t.nodes.min(axis=0), t.nodes.max(axis=0)]),
        build=lambda t: mesh_skin(t, p.max_displacement, p.move_direction),
        params=p,
    )
    before = mesh_volume(mesh.nodes, mesh)
    if not moves.any():
        record.update(volume_change_percent=0.0, interior_nodes_moved=0)
        return mesh.with_nodes(np.array(mesh.nodes), {"depenetration": record})
    skin_displacement = moves[:, None] * skin.direction
    displacement = harmonic_extension(
        len(mesh.nodes), mesh_edges(mesh.hexahedra, mesh.wedges), skin.ids, skin_displacement
    )
    nodes = mesh.nodes + displacement
    inverted_before = inverted_elements(mesh.nodes, mesh)
    inverted_after = inverted_elements(nodes, mesh)
    if inverted_after > inverted_before:
        raise MeshQualityError(
            f"de-penetration inverted {inverted_after - inverted_before} elements "
            f"(largest skin move {record['max_displacement']:.4g})",
            tow=mesh.name,
        )
    after = mesh_volume(nodes, mesh)
    interior = np.setdiff1d(np.arange(len(mesh.nodes)), skin.ids)
    record.update(
        volume_change_percent=100.0 * (after - before) / before if before else 0.0,
        interior_nodes_moved=int(np.count_nonzero(np.linalg.norm(displacement[interior], axis=1) > 0.0)),
    )
    return mesh.with_nodes(nodes, {"depenetration": record})
