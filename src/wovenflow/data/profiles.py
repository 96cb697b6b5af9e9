"""Profiles of one tow: the centerline, the material frames and the sliced cross sections."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wovenflow.data.arrays import frozen
from wovenflow.data.payload import register

__all__ = ["TowProfiles"]


@register
@dataclass(frozen=True)
class TowProfiles:
    """Profiles normal to a tow's centerline (seed paper, figure 6).

    Attributes
    ----------
    name, role : str
    centroids : (p, 3) float64
        Profile centroids along the centerline, spaced by the fiber-direction element size.
    axes : (p, 3, 3) float64
        Material frame at each profile; rows are axes 1 (profile normal, along the fibers),
        2 (profile major axis), 3 (minor axis); right-handed, signs continuous along the tow.
    loop_points : (N, 3) float64
        The closed profile polylines (last point not repeated), flat.
    loop_offsets : (p + 1,) int64
        Profile ``i`` is ``loop_points[loop_offsets[i]:loop_offsets[i+1]]``.
    report : dict

    """

    name: str
    role: str
    centroids: np.ndarray
    axes: np.ndarray
    loop_points: np.ndarray
    loop_offsets: np.ndarray
    report: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "centroids", frozen(self.centroids, np.float64, (None, 3), "centroids"))
        p = len(self.centroids)
        object.__setattr__(self, "axes", frozen(self.axes, np.float64, (p, 3, 3), "axes"))
        object.__setattr__(self, "loop_points", frozen(self.loop_points, np.float64, (None, 3), "loop_points"))
        object.__setattr__(self, "loop_offsets", frozen(self.loop_offsets, np.int64, (p + 1,), "loop_offsets"))

    def loop(self, i: int) -> np.ndarray:
        """(k, 3) points of profile ``i``."""
        return self.loop_points[self.loop_offsets[i] : self.loop_offsets[i + 1]]
