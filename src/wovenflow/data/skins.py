"""Closed triangle skins of several tows, as one artifact (the tow surfaces one matrix block meshes around)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wovenflow.data.arrays import frozen, ragged_join
from wovenflow.data.payload import register

__all__ = ["TowSkins"]


@register
@dataclass(frozen=True)
class TowSkins:
    """Outward triangle skins of named tows.

    Attributes
    ----------
    names : tuple of str
        One per skin.
    vertices : (n, 3) float64
        All skins' vertices, skin after skin (length unit of the workflow).
    triangles : (m, 3) int64
        All skins' triangles, each indexing its own skin's vertices (0-based within the skin).
    vertex_offsets, triangle_offsets : (len(names) + 1,) int64
        Where each skin's rows start and end.
    report : dict
        What made them (which block, how many tows were cropped ...).

    """

    names: tuple[str, ...]
    vertices: np.ndarray
    triangles: np.ndarray
    vertex_offsets: np.ndarray
    triangle_offsets: np.ndarray
    report: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "vertices", frozen(self.vertices, np.float64, (None, 3), "vertices"))
        object.__setattr__(self, "triangles", frozen(self.triangles, np.int64, (None, 3), "triangles"))
        k = len(self.names) + 1
        object.__setattr__(self, "vertex_offsets", frozen(self.vertex_offsets, np.int64, (k,), "vertex_offsets"))
        object.__setattr__(self, "triangle_offsets", frozen(self.triangle_offsets, np.int64, (k,), "triangle_offsets"))
        if self.vertex_offsets[-1] != len(self.vertices) or self.triangle_offsets[-1] != len(self.triangles):
            raise ValueError("TowSkins offsets do not match the vertex / triangle counts")

    @classmethod
    def from_skins(cls, names: list[str], skins: list[tuple[np.ndarray, np.ndarray]], report: dict[str, Any]) -> TowSkins:
        """Pack ``(vertices, triangles)`` pairs, one per name."""
        vertices, v_off = ragged_join([v for v, _ in skins], np.float64, (3,))
        triangles, t_off = ragged_join([f for _, f in skins], np.int64, (3,))
        return cls(tuple(names), vertices, triangles, v_off, t_off, report)

    def skin(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Skin ``i`` as ``(vertices (n, 3), triangles (m, 3))``."""
        v = self.vertices[self.vertex_offsets[i] : self.vertex_offsets[i + 1]]
        f = self.triangles[self.triangle_offsets[i] : self.triangle_offsets[i + 1]]
        return np.array(v), np.array(f)

    def skins(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Every skin, in ``names`` order."""
        return [self.skin(i) for i in range(len(self.names))]
