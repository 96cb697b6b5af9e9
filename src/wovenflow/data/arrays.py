"""Helpers that make read-only, contiguous arrays of a fixed dtype and check their shapes."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

__all__ = ["frozen", "ragged_join", "ragged_split"]


def frozen(
    values: npt.ArrayLike,
    dtype: npt.DTypeLike,
    shape: Sequence[int | None],
    name: str,
) -> np.ndarray:
    """Return a read-only C-contiguous copy of ``values`` as ``dtype`` with shape ``shape``.

    ``None`` in ``shape`` accepts any length on that axis. Raises ``ValueError`` naming ``name``, the
    expected and the actual shape when they differ.
    """
    array = np.array(values, dtype=dtype, order="C", copy=True)
    if array.ndim != len(shape) or any(
        want is not None and have != want for have, want in zip(array.shape, shape, strict=True)
    ):
        want_text = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{name} must have shape {want_text}, got {array.shape}")
    array.flags.writeable = False
    return array


def ragged_join(parts: Sequence[np.ndarray], dtype: npt.DTypeLike, tail: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """Flatten a list of arrays into ``(flat, offsets)``; ``offsets`` has ``len(parts) + 1`` entries."""
    counts = np.array([len(p) for p in parts], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    if parts:
        flat = np.concatenate([np.asarray(p, dtype=dtype).reshape((-1, *tail)) for p in parts])
    else:
        flat = np.zeros((0, *tail), dtype=dtype)
    return flat, offsets


def ragged_split(flat: np.ndarray, offsets: np.ndarray) -> list[np.ndarray]:
    """Inverse of :func:`ragged_join`."""
    return [flat[offsets[i] : offsets[i + 1]] for i in range(len(offsets) - 1)]
