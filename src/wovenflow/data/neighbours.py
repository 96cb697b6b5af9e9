"""Which tows can interact: bounding boxes grown by the contact critical distance that overlap."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wovenflow.data.arrays import frozen
from wovenflow.data.payload import register

__all__ = ["NeighbourGraph"]


@register
@dataclass(frozen=True)
class NeighbourGraph:
    """Undirected graph of tows that may touch or overlap.

    Attributes
    ----------
    names : tuple of str
        Tow names, in the pipeline's tow order.
    pairs : (k, 2) int64
        Index pairs ``i < j`` into ``names``, sorted lexicographically.
    report : dict
        JSON-able (grow distance, overlap estimates ...).

    """

    names: tuple[str, ...]
    pairs: np.ndarray
    report: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "names", tuple(self.names))
        pairs = np.asarray(self.pairs, dtype=np.int64).reshape(-1, 2)
        pairs = np.sort(pairs, axis=1)
        pairs = np.unique(pairs, axis=0) if len(pairs) else pairs
        object.__setattr__(self, "pairs", frozen(pairs, np.int64, (None, 2), "pairs"))

    def neighbours_of(self, name: str) -> tuple[str, ...]:
        """Names of the tows adjacent to ``name``, in tow order."""
        i = self.names.index(name)
        mask = (self.pairs == i).any(axis=1)
        others = self.pairs[mask].ravel()
        return tuple(self.names[j] for j in sorted(set(others.tolist()) - {i}))
