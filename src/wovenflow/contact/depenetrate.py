"""Combine one tow's pair solves against all its neighbours into one displacement per skin point."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numpy as np

from wovenflow.contact.pairs import boxes_overlap, pair_displacements
from wovenflow.contact.params import ContactParams
from wovenflow.contact.skin import Skin, SkinSource
from wovenflow.errors import InputError

__all__ = ["VOLUME_WARNING_PERCENT", "ordered_neighbours", "skin_moves", "warnings_for"]

#: A de-penetration that changes a tow's volume by more than this (percent) is flagged in its report.
VOLUME_WARNING_PERCENT = 2.0


def warnings_for(record: dict[str, Any]) -> list[str]:
    """Plain-language warnings about a de-penetration record (volume change, convergence, clamping)."""
    out = []
    change = float(record.get("volume_change_percent", 0.0))
    if abs(change) > VOLUME_WARNING_PERCENT:
        out.append(f"volume changed by {change:.2f} % (more than {VOLUME_WARNING_PERCENT} %)")
    if not record.get("converged", True):
        worst = max((p["residual_penetration"] for p in record.get("pairs", {}).values()), default=0.0)
        out.append(f"did not converge (iteration or displacement limit); residual penetration {worst:.3g}")
    if record.get("clamped_nodes", 0):
        out.append(f"{record['clamped_nodes']} nodes reached the displacement limit")
    return out

T = TypeVar("T")


def ordered_neighbours(own_name: str, neighbours: Sequence[T], name: Callable[[T], str]) -> list[T]:
    """Neighbours sorted by name (the result must not depend on the order given); checks the names."""
    names = [name(n) for n in neighbours]
    if len(set(names)) != len(names):
        raise InputError(f"neighbour names repeat: {sorted(names)}", tow=own_name)
    if own_name in names:
        raise InputError("a tow cannot be its own neighbour", tow=own_name)
    return [n for _, n in sorted(zip(names, neighbours, strict=True), key=lambda item: item[0])]


def skin_moves(
    own: Skin,
    neighbours: Sequence[T],
    name: Callable[[T], str],
    bounds: Callable[[T], np.ndarray],
    build: Callable[[T], Skin | SkinSource],
    params: ContactParams,
) -> tuple[np.ndarray, dict[str, Any]]:
    """Displacement magnitude (v,) of each of ``own``'s skin points along its direction, and a record.

    Only neighbours whose bounding box comes within reach of ``own``'s are solved (the same test from
    either side, so both tasks of a pair agree). Per point the largest pair displacement wins.
    """
    moves = np.zeros(len(own.points))
    pairs: dict[str, Any] = {}
    reach = params.target_gap + params.clearance
    iterations = 0
    converged = True
    for other in ordered_neighbours(own.name, neighbours, name):
        if not boxes_overlap(own.bounds, bounds(other), reach):
            continue
        mine, _, result = pair_displacements(own, build(other), params.target_gap, 0.5 * params.clearance, params.max_iterations)
        moves = np.maximum(moves, mine)
        iterations = max(iterations, result.iterations)
        converged = converged and result.converged
        pairs[name(other)] = {
            "initial_penetration": result.initial_depth,
            "residual_penetration": result.residual_depth,
            "iterations": result.iterations,
            "converged": result.converged,
            "nodes_moved": int(np.count_nonzero(mine)),
        }
    touched = np.flatnonzero(moves > 0)
    clamped = int(np.count_nonzero(moves[touched] >= own.limits(touched))) if len(touched) else 0
    moved = moves > 0
    record = {
        "nodes_moved": int(np.count_nonzero(moved)),
        "max_displacement": float(moves.max(initial=0.0)),
        "mean_displacement": float(moves[moved].mean()) if moved.any() else 0.0,
        "iterations": iterations,
        "converged": converged,
        "clamped_nodes": clamped,
        "pairs": pairs,
    }
    return moves, record
