"""One skin of a pair solve: the whole skin's arrays, its crop to the pair's box, and the crop as a skin.

A side is built from a whole :class:`~wovenflow.contact.skin.Skin` (the task's own tow) or from a
:class:`~wovenflow.contact.skin.SkinSource` (a neighbour: only the crop's move directions are computed,
so a task does not build the whole skin of every long neighbour). Either way the crop points carry the
whole skin's directions and limits bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from wovenflow.contact.crop import Crop, SkinProbe, crop_triangles
from wovenflow.contact.skin import Skin, SkinSource, local_thickness, skin_part

__all__ = ["Limits", "Side", "side_of"]


@dataclass(frozen=True)
class Side:
    """Whole skin ``points`` (n, 3) / ``triangles`` (m, 3) and ``bounds`` (2, 3), its ``crop``, the crop as ``part``.

    ``cropped`` is False when the crop is the whole skin (no crop checks needed). ``whole_skin`` builds
    the whole :class:`Skin` (for a solve without crop). ``triangles_of`` gives the whole skin's
    triangles (built when first needed), ``extent`` the largest extent of the box of ``points``.
    """

    points: np.ndarray
    triangles_of: Callable[[], np.ndarray]
    extent: float
    bounds: np.ndarray
    max_displacement: float
    crop: Crop
    part: Skin
    cropped: bool
    whole_skin: Callable[[], Skin]

    @property
    def triangles(self) -> np.ndarray:
        """(m, 3) int64 the whole skin's triangles."""
        return self.triangles_of()

    def whole(self, current: np.ndarray) -> Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The whole skin with the crop points at ``current`` (the rest never moves), on demand."""

        def build() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            points = np.array(self.points)
            points[self.crop.point_ids] = current
            return points, self.triangles, self.crop.triangle_map

        return build

    def limits(self, which: np.ndarray, probe: SkinProbe | None) -> np.ndarray:
        """Displacement limits of the crop points ``which`` (as :meth:`Skin.limits` of the whole skin)."""
        idx = np.asarray(which, dtype=np.int64)
        thickness = local_thickness(
            self.points, self.triangles_of, self.part.direction[idx], start=self.part.points[idx], probe=probe,
            extent=self.extent,
        )
        return self.max_displacement * thickness


def side_of(skin: Skin | SkinSource, lo: np.ndarray, hi: np.ndarray, cropped: bool) -> Side:
    """The side of ``skin`` cropped to the box ``[lo, hi]`` (``cropped=False``: an infinite box)."""
    if isinstance(skin, Skin):
        # the task's own skin is cropped once per neighbour: through its index
        crop = crop_triangles(skin.points, skin.triangles, lo, hi, index=skin.triangle_index)
        part = skin_part(skin, crop.point_ids, crop.triangles)
        whole_triangles = skin.triangles
        return Side(skin.points, lambda: whole_triangles, skin.extent, skin.bounds, skin.max_displacement, crop, part,
                    cropped, lambda: skin)
    crop = skin.crop(lo, hi)
    part = skin.part(crop.point_ids, crop.triangles)
    source = skin
    return Side(skin.points, lambda: source.triangles, skin.extent, skin.bounds, skin.max_displacement, crop, part,
                cropped, skin.whole)


class Limits:
    """Displacement limits of a side's crop points (from its whole skin), computed when first needed."""

    def __init__(self, side: Side, other_bounds: np.ndarray, reach: float) -> None:
        self.side = side
        self.values = np.full(len(side.part.points), np.nan)
        box = other_bounds
        points = side.part.points
        self.likely = np.all((points >= box[0] - reach) & (points <= box[1] + reach), axis=1)
        crop = (points, side.part.triangles, side.crop.lo, side.crop.hi) if side.cropped else None
        self.probe = SkinProbe(side.points, side.triangles_of, crop)

    def _ensure(self, ids: np.ndarray) -> None:
        todo = ids[np.isnan(self.values[ids])]
        if len(todo):
            # one batch for every point near the other tow (each value depends on its point only)
            todo = np.union1d(todo, np.flatnonzero(self.likely & np.isnan(self.values)))
            self.values[todo] = self.side.limits(todo, self.probe)

    def movable(self, moves: np.ndarray, ids: np.ndarray) -> np.ndarray:
        """(k,) bool: which of the points ``ids`` are still below their limit."""
        self._ensure(ids)
        return moves[ids] < self.values[ids] * (1.0 - 1e-12)

    def clamp(self, moves: np.ndarray) -> np.ndarray:
        """``moves`` (v,) with every positive move capped at its point's limit."""
        self._ensure(np.flatnonzero(moves > 0))
        return np.where(moves > 0, np.minimum(moves, self.values), moves)
