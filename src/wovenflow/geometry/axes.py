"""Major axis of a tow: principal direction of its vertices, or given by a glob rule."""

from __future__ import annotations

from collections.abc import Mapping
from fnmatch import fnmatchcase
from typing import Any

import numpy as np

__all__ = ["canonical_sign", "given_axis", "pca_axis"]


def canonical_sign(axis: np.ndarray) -> np.ndarray:
    """Return ``axis`` as a unit vector whose largest-magnitude component is positive (deterministic)."""
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    return -axis if axis[np.argmax(np.abs(axis))] < 0 else axis


def pca_axis(vertices: np.ndarray) -> np.ndarray:
    """(3,) unit principal direction (largest variance) of (n, 3) ``vertices``, sign canonical."""
    points = np.asarray(vertices, dtype=np.float64)
    centred = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    return canonical_sign(vt[0])


def given_axis(name: str, rules: Mapping[str, Any]) -> np.ndarray | None:
    """Return the axis of the first rule (sorted glob order) matching ``name`` as a unit vector, else ``None``.

    Raises ``ValueError`` for a zero or non-3-vector.
    """
    for pattern in sorted(rules):
        if fnmatchcase(name, pattern):
            axis = np.asarray(rules[pattern], dtype=np.float64).reshape(-1)
            if axis.shape != (3,) or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) == 0:
                raise ValueError(f"major axis for {pattern!r} must be a non-zero [x, y, z], got {rules[pattern]!r}")
            return axis / np.linalg.norm(axis)
    return None
