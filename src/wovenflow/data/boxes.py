"""Axis-aligned boxes: the block grid of a box domain and box overlap tests (pure numpy)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["block_boxes", "block_grid_index", "boxes_overlap"]


def block_boxes(bounds: np.ndarray, counts: Sequence[int]) -> np.ndarray:
    """Split a box into ``nx * ny * nz`` equal blocks.

    Parameters
    ----------
    bounds : (2, 3) float64
        ``[min, max]`` corners of the box (length unit).
    counts : (3,) int
        Blocks along x, y and z, each >= 1.

    Returns
    -------
    (nx * ny * nz, 2, 3) float64
        Block corners, x fastest (block ``i + nx * (j + ny * k)`` is column ``i, j, k``). Shared faces
        are bit-identical between neighbours and the outer faces equal the box's.

    """
    bounds = np.asarray(bounds, dtype=np.float64).reshape(2, 3)
    n = [int(c) for c in counts]
    if len(n) != 3 or min(n) < 1:
        raise ValueError(f"counts must be three integers >= 1, got {list(counts)}")
    planes = [np.linspace(bounds[0, a], bounds[1, a], n[a] + 1) for a in range(3)]
    for a in range(3):
        planes[a][0], planes[a][-1] = bounds[0, a], bounds[1, a]
    out = np.empty((n[0] * n[1] * n[2], 2, 3))
    for k in range(n[2]):
        for j in range(n[1]):
            for i in range(n[0]):
                b = block_grid_index((i, j, k), n)
                out[b, 0] = planes[0][i], planes[1][j], planes[2][k]
                out[b, 1] = planes[0][i + 1], planes[1][j + 1], planes[2][k + 1]
    return out


def block_grid_index(ijk: Sequence[int], counts: Sequence[int]) -> int:
    """Flat index of block column ``(i, j, k)`` in :func:`block_boxes` order."""
    i, j, k = (int(v) for v in ijk)
    return i + int(counts[0]) * (j + int(counts[1]) * k)


def boxes_overlap(boxes: np.ndarray, box: np.ndarray) -> np.ndarray:
    """``(n,) bool``: which of ``boxes`` (n, 2, 3) overlap ``box`` (2, 3), touching faces included."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 2, 3)
    box = np.asarray(box, dtype=np.float64).reshape(2, 3)
    return np.all((boxes[:, 0] <= box[1]) & (boxes[:, 1] >= box[0]), axis=1)
