"""2D mesh of a seeded profile, one connectivity shared by every profile of a tow.

``P`` perimeter seeds (seed 0 on the ``+u`` tip, counter-clockwise), ``t`` cells through the thickness.
Node ids ``0 .. P-1`` are the seeds; interior nodes follow. Three layouts:

``"quad"`` (default, all quadrilateral, no boundary node with a single cell except the two tips):

* ``t = 2`` -- *tip quads*: a midline of ``m = P/2 - 2`` edges between the tips; a top row and a bottom
  row of ``m`` quads each; one quad ``(X_m, s_{P-1}, s_0, s_1)`` at each tip. ``P - 2`` cells.
* ``t >= 4`` -- *O-grid*: a ring of ``P`` quads along the profile around a structured inner block of
  ``(P/2 - t + 2) x (t - 2)`` quads; every seed has two cells. ``P + (P/2 - t + 2)(t - 2)`` cells.

``"block"`` (single structured block) maps the profile to a ``(P/2 - t) x t`` logical rectangle whose
short sides are centred on the tips::

    j=t   T(0)=s[P/2-t/2] ... T(i)=s[P/2-t/2-i] ... T(nu)=s[t/2]
     |                                                  |
    L(j)=s[P/2+t/2-j]                             R(j)=s[j-t/2]
     |                                                  |
    j=0   B(0)=s[P/2+t/2] ... B(i)=s[P/2+t/2+i] ... B(nu)=s[P-t/2]

Its four logical corners sit on a smooth boundary, so their angle is nearly 180 degrees (scaled
Jacobian ~0.04 on a lens). ``"mixed"`` is the block with the cells of the two tip columns split into
triangles through the corners (the paper's triangles near high curvature; they become C3D6 wedges).

Interior nodes: the block layouts use transfinite interpolation (TFI), falling back to Laplacian
smoothing where it folds; the others solve, with the seeds fixed, both isoparametric smoothing (each node
the mean of its parallelogram completions ``a + b - c`` over its cells) and Laplacian smoothing, and keep
the one with the better worst corner over the whole tow.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, csc_matrix, identity
from scipy.sparse.linalg import splu

__all__ = ["SectionTopology", "cell_corner_areas", "section_nodes", "section_topology"]


@dataclass(frozen=True)
class SectionTopology:
    """Connectivity of the section mesh, shared by every profile of a tow.

    Attributes
    ----------
    kind : str
        ``"tipquad"``, ``"ogrid"``, ``"block"`` or ``"mixed"``.
    seeds : int
        Perimeter seeds ``P``; node ids ``0 .. P-1`` are the seeds.
    node_count : int
        Nodes per section.
    quads : (cq, 4) int64
        Counter-clockwise quadrilaterals.
    tris : (ct, 3) int64
        Counter-clockwise triangles (``"mixed"`` only, else empty).
    quad_boundary, tri_boundary : (cq, 4), (ct, 3) bool
        Local edge ``m`` (nodes ``m, m+1``) lies on the profile.
    grid : (nu + 1, t + 1) int64 or (0, 0)
        Node id of logical grid point ``(i, j)`` for the block layouts (TFI).

    """

    kind: str
    seeds: int
    node_count: int
    quads: np.ndarray
    tris: np.ndarray
    quad_boundary: np.ndarray
    tri_boundary: np.ndarray
    grid: np.ndarray


def _boundary_flags(cells: np.ndarray, seeds: int) -> np.ndarray:
    """Edge ``m`` of a cell is on the profile when it joins consecutive seeds."""
    a = cells
    b = np.roll(cells, -1, axis=1)
    both = (a < seeds) & (b < seeds)
    step = np.mod(b - a, seeds)
    return both & ((step == 1) | (step == seeds - 1))


def _tipquad(p: int) -> tuple[np.ndarray, int]:
    m = p // 2 - 2
    x = p + np.arange(m + 1)
    i = np.arange(m)
    top = p // 2 - 1 - np.arange(m + 1)
    bottom = p // 2 + 1 + np.arange(m + 1)
    cells = [
        np.stack([x[i], x[i + 1], top[i + 1], top[i]], axis=1),
        np.stack([bottom[i], bottom[i + 1], x[i + 1], x[i]], axis=1),
        np.array([[x[m], p - 1, 0, 1], [x[0], p // 2 - 1, p // 2, p // 2 + 1]]),
    ]
    return np.concatenate(cells).astype(np.int64), p + m + 1


def _ogrid(p: int, t: int) -> tuple[np.ndarray, int]:
    n = t - 2
    m = p // 2 - n
    gid = p + np.arange((m + 1) * (n + 1)).reshape(m + 1, n + 1)
    h = n // 2
    loop = np.concatenate([gid[m, h:], gid[m - 1 :: -1, n], gid[0, n - 1 :: -1], gid[1:, 0], gid[m, 1:h]])
    k = np.arange(p)
    ring = np.stack([loop[k], k, (k + 1) % p, loop[(k + 1) % p]], axis=1)
    ii, jj = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    inner = np.stack([gid[ii, jj], gid[ii + 1, jj], gid[ii + 1, jj + 1], gid[ii, jj + 1]], axis=-1).reshape(-1, 4)
    return np.concatenate([ring, inner]).astype(np.int64), p + (m + 1) * (n + 1)


def _block(p: int, t: int) -> tuple[np.ndarray, np.ndarray, int]:
    nu = p // 2 - t
    half, p2 = t // 2, p // 2
    seed = np.full((nu + 1, t + 1), -1, dtype=np.int64)
    i = np.arange(nu + 1)
    j = np.arange(t + 1)
    seed[:, 0] = p2 + half + i
    seed[:, t] = p2 - half - i
    seed[0, :] = p2 + half - j
    seed[nu, :] = np.mod(j - half, p)
    inside = seed < 0
    grid = seed.copy()
    grid[inside] = p + np.arange(int(inside.sum()))
    ii, jj = np.meshgrid(np.arange(nu), np.arange(t), indexing="ij")
    quads = np.stack([grid[ii, jj], grid[ii + 1, jj], grid[ii + 1, jj + 1], grid[ii, jj + 1]], axis=-1)
    return quads, grid, p + int(inside.sum())


def section_topology(seeds: int, t: int, mode: str = "quad") -> SectionTopology:
    """Build the section connectivity for ``seeds`` perimeter seeds and ``t`` cells through.

    ``mode`` is ``"quad"`` (tip quads for ``t = 2``, O-grid for ``t >= 4``), ``"block"`` or ``"mixed"``.
    Raises ``ValueError`` for an odd or too large ``t``, ``seeds`` not a multiple of 4, or a bad mode.
    """
    if t < 2 or t % 2:
        raise ValueError(f"through_thickness must be an even number >= 2, got {t}")
    if seeds % 4 or seeds < 8:
        raise ValueError(f"perimeter_seeds must be a multiple of 4 and >= 8, got {seeds}")
    if seeds // 2 - t < 2:
        raise ValueError(f"perimeter_seeds {seeds} too few for {t} cells through the thickness")
    empty = np.zeros((0, 0), dtype=np.int64)
    tris = np.zeros((0, 3), dtype=np.int64)
    if mode == "quad":
        kind = "tipquad" if t == 2 else "ogrid"
        quads, count = _tipquad(seeds) if t == 2 else _ogrid(seeds, t)
        grid = empty
    elif mode in ("block", "mixed"):
        kind = mode
        cells, grid, count = _block(seeds, t)
        quads = cells
        if mode == "mixed":
            nu, half = grid.shape[0] - 1, t // 2
            split = []
            for col, low_main in ((0, True), (nu - 1, False)):
                for row in range(t):
                    qa, qb, qc, qd = cells[col, row]
                    main = (row < half) == low_main  # diagonal a-c through the logical corner
                    split += [[qa, qb, qc], [qa, qc, qd]] if main else [[qa, qb, qd], [qb, qc, qd]]
            tris = np.asarray(split, dtype=np.int64)
            quads = cells[1:-1]
        quads = quads.reshape(-1, 4)
    else:
        raise ValueError(f"section_mesh must be 'quad' or 'mixed', got {mode!r}")
    return SectionTopology(
        kind, seeds, count, quads.astype(np.int64), tris, _boundary_flags(quads, seeds), _boundary_flags(tris, seeds), grid
    )


def _tfi(grid: np.ndarray) -> np.ndarray:
    """Fill the interior of (p, nu+1, t+1, 2) ``grid`` from its boundary by transfinite interpolation."""
    _, n1, m1, _ = grid.shape
    xi = np.linspace(0.0, 1.0, n1)[None, :, None, None]
    eta = np.linspace(0.0, 1.0, m1)[None, None, :, None]
    bottom, top = grid[:, :, :1], grid[:, :, -1:]
    left, right = grid[:, :1, :], grid[:, -1:, :]
    c00, c10 = grid[:, :1, :1], grid[:, -1:, :1]
    c01, c11 = grid[:, :1, -1:], grid[:, -1:, -1:]
    return (
        (1 - eta) * bottom + eta * top + (1 - xi) * left + xi * right
        - ((1 - xi) * (1 - eta) * c00 + xi * (1 - eta) * c10 + (1 - xi) * eta * c01 + xi * eta * c11)
    )


def _smoothing_matrix(topo: SectionTopology, kind: str) -> csc_matrix:
    """Row-stochastic (G, G) operator: isoparametric (``a + b - c`` per cell) or Laplacian (edges)."""
    rows, cols, vals = [], [], []
    quads = topo.quads
    for m in range(4):
        i, a, c, b = quads[:, m], quads[:, (m + 1) % 4], quads[:, (m + 2) % 4], quads[:, (m + 3) % 4]
        if kind == "iso":
            rows += [i, i, i]
            cols += [a, b, c]
            vals += [np.ones(len(i)), np.ones(len(i)), -np.ones(len(i))]
        else:
            rows += [i, i]
            cols += [a, b]
            vals += [np.ones(len(i)), np.ones(len(i))]
    r, c_, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    g = topo.node_count
    mat = coo_matrix((v, (r, c_)), shape=(g, g)).tocsr()
    mat.sum_duplicates()
    weight = np.asarray(abs(mat).sum(axis=1)).ravel() if kind == "lap" else np.bincount(r, minlength=g) / 3.0
    weight = np.where(weight > 0, weight, 1.0)
    return csc_matrix(mat.multiply(1.0 / weight[:, None]))


def _solve_interior(seeds_uv: np.ndarray, topo: SectionTopology, kind: str) -> np.ndarray:
    p, s = seeds_uv.shape[:2]
    g = topo.node_count
    mat = _smoothing_matrix(topo, kind)
    inner = np.arange(s, g)
    a_ii = (identity(g - s, format="csc") - mat[inner][:, inner]).tocsc()
    rhs = mat[inner][:, :s] @ seeds_uv.transpose(1, 0, 2).reshape(s, -1)
    x = splu(a_ii).solve(np.asarray(rhs))
    nodes = np.empty((p, g, 2))
    nodes[:, :s] = seeds_uv
    nodes[:, s:] = x.reshape(g - s, p, 2).transpose(1, 0, 2)
    return nodes


def cell_corner_areas(nodes: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Scaled corner cross products (p, c, k) of counter-clockwise cells on (p, G, 2) section nodes.

    Each value is the sine of the interior angle at a corner; all > 0 for valid, convex-cornered cells.
    """
    pts = nodes[:, cells]  # (p, c, k, 2)
    e_next = np.roll(pts, -1, axis=2) - pts
    e_prev = np.roll(pts, 1, axis=2) - pts
    cross = e_next[..., 0] * e_prev[..., 1] - e_next[..., 1] * e_prev[..., 0]
    norm = np.linalg.norm(e_next, axis=-1) * np.linalg.norm(e_prev, axis=-1)
    return cross / np.where(norm > 0, norm, 1.0)


def invalid_sections(nodes: np.ndarray, topo: SectionTopology) -> np.ndarray:
    """(p,) bool: sections with a cell corner whose scaled cross product is <= 0."""
    bad = np.zeros(len(nodes), dtype=bool)
    for cells in (topo.quads, topo.tris):
        if len(cells):
            bad |= (cell_corner_areas(nodes, cells) <= 0).any(axis=(1, 2))
    return bad


def section_nodes(seeds_uv: np.ndarray, topo: SectionTopology) -> tuple[np.ndarray, np.ndarray]:
    """Section node coordinates (p, G, 2) for seeds (p, P, 2) in the local ``(u, v)`` frames.

    Returns
    -------
    nodes : (p, G, 2) float64
        Seeds first, then the interior nodes.
    fallback : (p,) bool
        Block sections whose TFI folded and that were redone by Laplacian smoothing (the caller checks
        validity of the result).

    """
    p, s = seeds_uv.shape[:2]
    if topo.grid.size:
        grid = topo.grid
        coords = np.zeros((p, *grid.shape, 2))
        on = grid < s
        coords[:, on] = seeds_uv[:, grid[on]]
        filled = _tfi(coords)
        nodes = np.empty((p, topo.node_count, 2))
        nodes[:, grid.ravel()] = filled.reshape(p, -1, 2)
        nodes[:, :s] = seeds_uv
    else:
        # isoparametric smoothing suits the tip-quad layout, Laplacian the O-grid (its valence-3 inner
        # corners fold under isoparametric smoothing); take whichever gives the better worst corner
        candidates = [_solve_interior(seeds_uv, topo, kind) for kind in ("iso", "lap")]
        scores = [float(cell_corner_areas(c, topo.quads).min()) for c in candidates]
        nodes = candidates[int(np.argmax(scores))]
    bad = invalid_sections(nodes, topo)
    if bad.any() and topo.grid.size:
        nodes = nodes.copy()
        nodes[bad] = _solve_interior(seeds_uv[bad], topo, "lap")
    return nodes, bad
