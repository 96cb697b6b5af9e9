"""Where a tow touches its neighbours: a class for every skin face."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wovenflow.data.arrays import frozen
from wovenflow.data.payload import register

__all__ = ["TowTouch"]


@register
@dataclass(frozen=True)
class TowTouch:
    """Touch classification of one tow's skin faces.

    Attributes
    ----------
    name : str
        The tow.
    partners : tuple of str
        Names of the tows this tow touches (only role pairs that count).
    skin_partner : (f,) int64
        For each skin face of the tow's (de-penetrated) ``TowMesh``: index into ``partners`` of the tow
        it touches, or -1 when it faces the matrix. Every skin face is in exactly one class.
    report : dict
        Touch area per partner, matrix-facing area, touching node counts.

    """

    name: str
    partners: tuple[str, ...]
    skin_partner: np.ndarray
    report: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "partners", tuple(self.partners))
        sp = frozen(self.skin_partner, np.int64, (None,), "skin_partner")
        if sp.size and (sp.min() < -1 or sp.max() >= len(self.partners)):
            raise ValueError(f"tow {self.name}: skin_partner outside [-1, {len(self.partners)})")
        object.__setattr__(self, "skin_partner", sp)
