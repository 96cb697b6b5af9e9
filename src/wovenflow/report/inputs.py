"""What the report reads: the assembled model plus the stage reports of the artifacts that built it."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from wovenflow.data.contact import TowTouch
from wovenflow.data.model import AssembledModel
from wovenflow.data.profiles import TowProfiles
from wovenflow.data.towmesh import TowMesh

__all__ = ["ReportInputs", "pick_tows"]


@dataclass(frozen=True)
class ReportInputs:
    """Everything the report is computed from (nothing is recomputed: these are stored artifacts).

    Attributes
    ----------
    model : AssembledModel
        The final model (the ``assembly`` artifact); element counts, volumes and quality come from it.
    surface_reports : mapping tow -> dict
        ``report`` of each tow's input surface (``tow_surface``), with ``volume`` (length unit^3).
    surface_volumes : mapping tow -> float
        Enclosed volume of each input surface (length unit^3).
    moved_surface_reports : mapping tow -> dict
        ``report`` of each de-penetrated input surface (``surface_depenetrate``), when that stage ran.
    mesh_reports : mapping tow -> dict
        ``report`` of each tow's final swept mesh (``mesh_depenetrate``): quality and de-penetration.
    touch_reports : mapping tow -> dict
        ``report`` of each tow's touch classification (areas per partner).
    matrix_report : dict
        ``report`` of the matrix mesh.
    profile_tow : (TowProfiles, TowMesh) or None
        The profiles and the final mesh of the tow drawn in the profile picture.
    touch_tow : (TowMesh, TowTouch) or None
        The final mesh and the touch classes of the tow drawn in the touch picture.
    failures : list of dict
        Failed nodes from the run record (``node``, ``stage``, ``tow``, ``error``).
    units : str
        The workflow's length unit (``mm`` ...), for labels.

    """

    model: AssembledModel
    surface_reports: Mapping[str, dict[str, Any]] = field(default_factory=dict)
    surface_volumes: Mapping[str, float] = field(default_factory=dict)
    moved_surface_reports: Mapping[str, dict[str, Any]] = field(default_factory=dict)
    mesh_reports: Mapping[str, dict[str, Any]] = field(default_factory=dict)
    touch_reports: Mapping[str, dict[str, Any]] = field(default_factory=dict)
    matrix_report: Mapping[str, Any] = field(default_factory=dict)
    profile_tow: tuple[TowProfiles, TowMesh] | None = None
    touch_tow: tuple[TowMesh, TowTouch] | None = None
    failures: list[dict[str, Any]] = field(default_factory=list)
    units: str = ""


def touch_area(report: Mapping[str, Any]) -> float:
    """Total touching area of one tow (sum over partners) from its touch report (length unit^2)."""
    partners = dict(report.get("touch", {}).get("partners", {}))
    return float(sum(float(p.get("area", 0.0)) for p in partners.values()))


def pick_tows(names: tuple[str, ...], roles: tuple[str, ...], touch_reports: Mapping[str, Mapping[str, Any]]) -> tuple[str, str]:
    """Which tows the pictures show: ``(profile tow, touch tow)``.

    The touch picture shows the first binder (the paper's figure 10), or the tow with the largest touching
    area when there is no binder; the profile picture shows the first binder too (its frames turn with the
    path), else the first warp tow, else the first tow.
    """
    if not names:
        raise ValueError("a model without tows has nothing to draw")
    binders = [n for n, r in zip(names, roles, strict=True) if r == "binder"]
    if binders:
        touch = binders[0]
    else:
        touch = max(names, key=lambda n: (touch_area(touch_reports.get(n, {})), -names.index(n)))
    warps = [n for n, r in zip(names, roles, strict=True) if r == "warp"]
    return (binders or warps or list(names))[0], touch
