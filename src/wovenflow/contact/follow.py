"""Interior nodes follow the skin: a harmonic extension of the skin displacement into the mesh."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["fiber_alignment", "harmonic_extension", "mesh_edges"]

#: The 12 edges of a C3D8 hexahedron and the 9 of a C3D6 wedge (local node pairs).
_HEX_EDGES = np.array(
    [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]],
    dtype=np.int64,
)
_WEDGE_EDGES = np.array([[0, 1], [1, 2], [2, 0], [3, 4], [4, 5], [5, 3], [0, 3], [1, 4], [2, 5]], dtype=np.int64)


def mesh_edges(hexahedra: np.ndarray, wedges: np.ndarray) -> np.ndarray:
    """(e, 2) int64 unique undirected edges (sorted pairs) of a hex/wedge mesh."""
    parts = [hexahedra[:, _HEX_EDGES].reshape(-1, 2), wedges[:, _WEDGE_EDGES].reshape(-1, 2)]
    edges = np.sort(np.concatenate(parts).astype(np.int64), axis=1)
    return np.unique(edges, axis=0)


def fiber_alignment(
    nodes: np.ndarray, hexahedra: np.ndarray, wedges: np.ndarray, fibers: np.ndarray, edges: np.ndarray
) -> np.ndarray:
    """(e,) float64 in [0, 1]: largest |cos| between each edge and the fiber axis of an element holding it.

    ``fibers`` (h + w, 3) are the elements' material axes 1; ``edges`` come from :func:`mesh_edges`.
    """
    width = len(nodes)
    codes = edges[:, 0] * width + edges[:, 1]
    align = np.zeros(len(edges))
    for conn, table, offset in ((hexahedra, _HEX_EDGES, 0), (wedges, _WEDGE_EDGES, len(hexahedra))):
        if len(conn) == 0:
            continue
        pairs = np.sort(conn[:, table], axis=2)  # (m, k, 2)
        vec = nodes[pairs[..., 1]] - nodes[pairs[..., 0]]
        length = np.maximum(np.linalg.norm(vec, axis=2), np.finfo(float).tiny)
        fiber = fibers[offset : offset + len(conn)]
        cos = np.abs(np.einsum("mkj,mj->mk", vec, fiber)) / length
        where = np.searchsorted(codes, (pairs[..., 0] * width + pairs[..., 1]).ravel())
        np.maximum.at(align, where, cos.ravel())
    return align


def harmonic_extension(
    n: int, edges: np.ndarray, fixed: np.ndarray, fixed_values: np.ndarray, weights: np.ndarray | None = None
) -> np.ndarray:
    """Extend values given at ``fixed`` nodes to all ``n`` nodes by the graph Laplace equation.

    Parameters
    ----------
    n : int
        Number of nodes.
    edges : (e, 2) int64
        Undirected edges.
    weights : (e,) float64, optional
        Edge weights (uniform by default). Small weights on the edges along the fiber make each section
        follow its own skin (see :func:`wovenflow.contact.meshes.depenetrate_mesh`).
    fixed : (b,) int64
        Nodes with prescribed values (the skin).
    fixed_values : (b, d) float64
        Their values (e.g. displacements).

    Returns
    -------
    (n, d) float64
        Each free node holds the average of its neighbours' values; fixed nodes keep theirs. Free nodes
        not connected to any fixed node get 0.

    """
    values = np.zeros((n, fixed_values.shape[1]))
    values[fixed] = fixed_values
    free = np.setdiff1d(np.arange(n, dtype=np.int64), fixed)
    if len(free) == 0 or not np.any(fixed_values):
        return values
    i, j = edges[:, 0], edges[:, 1]
    ones = np.ones(len(edges)) if weights is None else np.asarray(weights, dtype=np.float64)
    adjacency = sp.coo_matrix((np.concatenate([ones, ones]), (np.concatenate([i, j]), np.concatenate([j, i]))), shape=(n, n)).tocsr()
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    laplacian = (sp.diags(degree) - adjacency).tocsr()
    l_ff = laplacian[free][:, free].tocsc()
    rhs = -(laplacian[free][:, fixed] @ values[fixed])
    isolated = degree[free] == 0
    if isolated.any():
        l_ff = (l_ff + sp.diags(isolated.astype(float))).tocsc()
    solve = spla.factorized(l_ff)
    values[free] = np.column_stack([solve(np.ascontiguousarray(rhs[:, k])) for k in range(rhs.shape[1])])
    return values
