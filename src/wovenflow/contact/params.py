"""The contact parameters, read once from the plain config mapping and checked."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from wovenflow.errors import InputError

__all__ = ["MOVE_DIRECTIONS", "ContactParams", "read_params"]

#: How penetrating nodes move: along the inward vertex normal, or toward their section's centroid.
MOVE_DIRECTIONS = ("normal", "centerline")


@dataclass(frozen=True)
class ContactParams:
    """Checked contact parameters (lengths in the workflow's unit).

    ``clearance`` is derived: the separation every sample point of a moved skin keeps from a neighbour's
    skin (a quarter of the penetration tolerance), so that two moved tows never share volume.
    """

    depenetrate_surfaces: bool
    penetration_tolerance: float
    critical_distance: float
    min_gap: float
    max_iterations: int
    max_displacement: float
    move_direction: str
    touching_roles: frozenset[frozenset[str]]

    @property
    def clearance(self) -> float:
        """Separation kept between moved skins, on top of ``min_gap`` (length)."""
        return 0.25 * self.penetration_tolerance

    @property
    def target_gap(self) -> float:
        """Smallest signed distance a moved skin sample may have to a neighbour's skin (length)."""
        return max(self.min_gap, self.clearance)

    def counts(self, role_a: str, role_b: str) -> bool:
        """True when the unordered role pair touches (is in ``touching_roles``)."""
        return frozenset((role_a, role_b)) in self.touching_roles


def _number(params: Mapping[str, Any], key: str, minimum: float, strict: bool = False) -> float:
    try:
        value = float(params[key])
    except KeyError as exc:
        raise InputError("missing contact parameter", field=f"contact.{key}") from exc
    except (TypeError, ValueError) as exc:
        raise InputError(f"must be a number, got {params[key]!r}", field=f"contact.{key}") from exc
    if value < minimum or (strict and value == minimum):
        raise InputError(f"must be {'>' if strict else '>='} {minimum}, got {value}", field=f"contact.{key}")
    return value


def read_params(params: Mapping[str, Any]) -> ContactParams:
    """Read and check the contact config slice (keys as in the workflow's ``contact`` section)."""
    direction = str(params.get("move_direction", "normal"))
    if direction not in MOVE_DIRECTIONS:
        raise InputError(f"must be one of {MOVE_DIRECTIONS}, got {direction!r}", field="contact.move_direction")
    pairs = params.get("touching_roles", [["warp", "weft"], ["binder", "weft"]])
    roles: set[frozenset[str]] = set()
    for pair in pairs:
        items = [str(p) for p in pair]
        if len(items) != 2:
            raise InputError(f"each entry must be a pair of roles, got {pair!r}", field="contact.touching_roles")
        roles.add(frozenset(items))
    iterations = int(_number(params, "max_iterations", 1.0))
    return ContactParams(
        depenetrate_surfaces=bool(params.get("depenetrate_surfaces", True)),
        penetration_tolerance=_number(params, "penetration_tolerance", 0.0, strict=True),
        critical_distance=_number(params, "critical_distance", 0.0),
        min_gap=_number(params, "min_gap", 0.0),
        max_iterations=iterations,
        max_displacement=_number(params, "max_displacement", 0.0, strict=True),
        move_direction=direction,
        touching_roles=frozenset(roles),
    )
