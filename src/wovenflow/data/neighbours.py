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
    bounds : (len(names), 2, 3) float64
        Each tow surface's ``[min, max]`` corners (not grown); empty when unknown.
    domain_bounds : (2, 3) float64
        The domain's ``[min, max]`` corners; empty when unknown.
    domain_is_box : bool
        The domain is an axis-aligned box (so it can be split into blocks).

    """

    names: tuple[str, ...]
    pairs: np.ndarray
    report: dict[str, Any] = field(default_factory=dict)
    bounds: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 3)))
    domain_bounds: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    domain_is_box: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "names", tuple(self.names))
        pairs = np.asarray(self.pairs, dtype=np.int64).reshape(-1, 2)
        pairs = np.sort(pairs, axis=1)
        pairs = np.unique(pairs, axis=0) if len(pairs) else pairs
        object.__setattr__(self, "pairs", frozen(pairs, np.int64, (None, 2), "pairs"))
        bounds = np.asarray(self.bounds, dtype=np.float64).reshape(-1, 2, 3)
        if len(bounds) not in (0, len(self.names)):
            raise ValueError(f"bounds: one box per tow, got {len(bounds)} for {len(self.names)} tows")
        object.__setattr__(self, "bounds", frozen(bounds, np.float64, (None, 2, 3), "bounds"))
        object.__setattr__(self, "domain_bounds", frozen(self.domain_bounds, np.float64, (None, 3), "domain_bounds"))
        object.__setattr__(self, "domain_is_box", bool(self.domain_is_box))

    def neighbours_of(self, name: str) -> tuple[str, ...]:
        """Names of the tows adjacent to ``name``, in tow order."""
        i = self.names.index(name)
        mask = (self.pairs == i).any(axis=1)
        others = self.pairs[mask].ravel()
        return tuple(self.names[j] for j in sorted(set(others.tolist()) - {i}))
