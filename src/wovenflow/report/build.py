"""``build_report(inputs, record)``: the JSON-able run report (schema ``data_schemas/report.schema.json``).

Counts, volumes and quality come from the assembled model (what the decks hold); what each stage did
(de-penetration moves, touch areas, mesh quality records) from the stage reports; timings and cache hits
from the run record. Lengths in the workflow's unit, volumes in unit^3, areas in unit^2.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from wovenflow.data.elements import tet_volumes
from wovenflow.data.model import AssembledModel
from wovenflow.data.payload import jsonable
from wovenflow.export.material_sources import material_sources
from wovenflow.export.measures import tet_mean_ratio, wedge_volumes
from wovenflow.geometry.checks import repair_summary
from wovenflow.report.analysis import analysis_sections
from wovenflow.report.inputs import ReportInputs
from wovenflow.report.summary import paper_table, report_warnings
from wovenflow.report.timestep import time_increment_section, time_increment_warnings

__all__ = ["LOW_HEX_JACOBIAN", "LOW_TET_RATIO", "REPORT_VERSION", "VOLUME_CHANGE_LIMIT", "build_report", "element_quality"]

REPORT_VERSION = 1
#: Hexahedra whose minimum corner scaled Jacobian is below this are counted as low quality.
LOW_HEX_JACOBIAN = 0.2
#: Matrix tetrahedra whose mean-ratio quality is below this are counted as low quality.
LOW_TET_RATIO = 0.1
#: Relative tow volume change (input surface -> final mesh) above which the report warns.
VOLUME_CHANGE_LIMIT = 0.02

ELEMENT_TYPES = ("C3D10", "C3D8R", "C3D6", "COH3D8", "COH3D6")


#: Elements per chunk of the per-element measures (bounds the temporaries to some tens of MB).
CHUNK = 50_000


def _chunked(measure: Any, points: np.ndarray, conn: np.ndarray) -> np.ndarray:
    if len(conn) <= CHUNK:
        return np.asarray(measure(points, conn), dtype=float)
    return np.concatenate([measure(points, conn[i : i + CHUNK]) for i in range(0, len(conn), CHUNK)]).astype(float)


#: Corner frames of the hexahedron (corner, then its neighbours along the local axes, right-handed).
_FRAMES = np.array([[0, 1, 3, 4], [1, 2, 0, 5], [2, 3, 1, 6], [3, 0, 2, 7], [4, 7, 5, 0], [5, 4, 6, 1], [6, 5, 7, 2], [7, 6, 4, 3]])
#: The six tetrahedra (0, i, j, 6) of a hexahedron around its 0-6 diagonal (as the exporter splits it).
_DIAGONAL_PAIRS = np.array([[1, 2], [2, 3], [3, 7], [7, 4], [4, 5], [5, 1]])


def hex_measures(points: np.ndarray, hexahedra: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(min corner scaled Jacobian (h,), volume (h,))`` of hexahedra in one pass over their corners.

    Same definitions as :func:`wovenflow.export.measures.hex_quality` and ``hex_volumes`` (six tetrahedra
    around the 0-6 diagonal), with triple products instead of 3x3 determinants.
    """
    p = points[hexahedra]  # (h, 8, 3)
    edges = p[:, _FRAMES[:, 1:]] - p[:, _FRAMES[:, :1]]  # (h, 8, 3, 3)
    edges /= np.maximum(np.linalg.norm(edges, axis=-1, keepdims=True), np.finfo(float).tiny)
    det = np.einsum("hci,hci->hc", edges[:, :, 0], np.cross(edges[:, :, 1], edges[:, :, 2]))
    rel = p - p[:, :1]
    area = np.cross(rel[:, _DIAGONAL_PAIRS[:, 0]], rel[:, _DIAGONAL_PAIRS[:, 1]]).sum(axis=1)
    return det.min(axis=1), np.einsum("hi,hi->h", area, rel[:, 6]) / 6.0


def element_quality(model: AssembledModel) -> dict[str, np.ndarray]:
    """Per-element measures, computed in chunks.

    ``hex`` (h,) minimum corner scaled Jacobian, ``hex_volume`` (h,) volume, ``tet`` (t,) mean ratio in
    [0, 1] (negative for inverted tets).
    """
    hexes = model.hexahedra
    jac, vol = [], []
    for i in range(0, len(hexes), CHUNK):
        j, v = hex_measures(model.nodes, hexes[i : i + CHUNK])
        jac.append(j)
        vol.append(v)
    return {
        "hex": np.concatenate(jac) if jac else np.zeros(0),
        "hex_volume": np.concatenate(vol) if vol else np.zeros(0),
        "tet": _chunked(tet_mean_ratio, model.nodes, model.tets),
    }


def _stats(values: np.ndarray, low: float) -> dict[str, Any]:
    if not len(values):
        return {"min": None, "mean": None, "below_threshold": 0, "threshold": low}
    return {"min": float(values.min()), "mean": float(values.mean()), "below_threshold": int((values < low).sum()), "threshold": low}


def _moves(report: Mapping[str, Any]) -> dict[str, Any]:
    d = dict(report.get("depenetration") or {})
    keys = ("nodes_moved", "max_displacement", "mean_displacement", "iterations", "converged", "clamped_nodes", "volume_change_percent")
    return {k: jsonable(d[k]) for k in keys if k in d}


def _tows(inputs: ReportInputs, quality: dict[str, np.ndarray]) -> list[dict[str, Any]]:
    model = inputs.model
    n = len(model.tow_names)
    hex_count = np.bincount(model.hex_tow, minlength=n)
    wedge_count = np.bincount(model.wedge_tow, minlength=n)
    coh8 = np.bincount(model.coh8_tow, minlength=n)
    coh6 = np.bincount(model.coh6_tow, minlength=n)
    vol_out = np.bincount(model.hex_tow, weights=quality["hex_volume"], minlength=n)
    vol_out = vol_out + np.bincount(model.wedge_tow, weights=_chunked(wedge_volumes, model.nodes, model.wedges), minlength=n)
    rows = []
    for t, (name, role) in enumerate(zip(model.tow_names, model.tow_roles, strict=True)):
        mesh_report = dict(inputs.mesh_reports.get(name, {}))
        mq = dict(mesh_report.get("quality") or {})
        v_in = inputs.surface_volumes.get(name)
        v_out = float(vol_out[t])
        touch = dict(inputs.touch_reports.get(name, {}).get("touch") or {})
        partners = {p: {"area": float(v.get("area", 0.0)), "faces": int(v.get("faces", 0))} for p, v in dict(touch.get("partners") or {}).items()}
        rows.append({
            "name": name,
            "role": role,
            "elements": {"C3D8R": int(hex_count[t]), "C3D6": int(wedge_count[t]), "COH3D8": int(coh8[t]), "COH3D6": int(coh6[t])},
            "volume_in": None if v_in is None else float(v_in),
            "volume_mesh": None if "volume" not in mq else float(mq["volume"]),
            "volume_out": v_out,
            "volume_change": None if not v_in else (v_out - float(v_in)) / float(v_in),
            "repairs": repair_summary(inputs.surface_reports.get(name, {})),
            "surface_moves": _moves(inputs.moved_surface_reports.get(name, {})),
            "mesh_moves": _moves(mesh_report),
            "touch": {
                "partners": partners,
                "touch_area": float(sum(p["area"] for p in partners.values())),
                "matrix_area": None if "matrix_area" not in touch else float(touch["matrix_area"]),
                "skin_area": None if "skin_area" not in touch else float(touch["skin_area"]),
            },
            "quality": {
                "scaled_jacobian": _stats(quality["hex"][model.hex_tow == t], LOW_HEX_JACOBIAN),
                **{k: jsonable(mq[k]) for k in ("aspect_ratio_max", "scaled_jacobian_mean", "skin_distance_max",
                                                "axis1_tangent_angle_max_deg", "not_compdam_compatible") if k in mq},
            },
            "warnings": [str(w) for r in (inputs.moved_surface_reports.get(name, {}), mesh_report)
                         for w in (r.get("depenetration") or {}).get("warnings", [])],
        })
    return rows


def _matrix(inputs: ReportInputs, quality: dict[str, np.ndarray]) -> dict[str, Any]:
    model, rep = inputs.model, dict(inputs.matrix_report)
    keys = ("radius_ratio_min", "radius_ratio_mean", "min_dihedral_deg", "max_dihedral_deg", "domain_volume", "engine", "route")
    return {
        "tets": len(model.tets),
        "volume": float(_chunked(tet_volumes, model.nodes, model.tets).sum()) if len(model.tets) else 0.0,
        "mean_ratio": _stats(quality["tet"], LOW_TET_RATIO),
        **{k: jsonable(rep[k]) for k in keys if k in rep},
        "warnings": [str(w) for w in rep.get("warnings", [])],  # matrix missing inside the domain
    }


def _classes(partner: np.ndarray, owner: np.ndarray, roles: tuple[str, ...]) -> dict[str, Any]:
    by_roles: dict[str, int] = {}
    for t, p in zip(owner.tolist(), partner.tolist(), strict=True):
        label = ("matrix" if t < 0 else roles[t]) + "/" + ("matrix" if p < 0 else roles[p])
        by_roles[label] = by_roles.get(label, 0) + 1
    return {"tow_matrix": int(((partner < 0) & (owner >= 0)).sum()), "tow_tow": int((partner >= 0).sum()),
            "matrix_matrix": int((owner < 0).sum()), "by_roles": dict(sorted(by_roles.items()))}


def _assembly(model: AssembledModel) -> dict[str, Any]:
    roles = model.tow_roles
    return {
        "cohesive": {
            "COH3D8": _classes(model.coh8_partner, model.coh8_tow, roles),
            "COH3D6": _classes(model.coh6_partner, model.coh6_tow, roles),
        },
        "ties": _classes(model.tie_partner, model.tie_tow, roles),
        "ccx_ties": _classes(model.ccx_tie_partner, model.ccx_tie_tow, roles),
        "warnings": [str(w) for w in model.report.get("warnings", [])],
    }


def _totals(model: AssembledModel) -> dict[str, Any]:
    by_type = {"C3D10": len(model.tets), "C3D8R": len(model.hexahedra), "C3D6": len(model.wedges),
               "COH3D8": len(model.coh8), "COH3D6": len(model.coh6)}
    return {"nodes": len(model.nodes), "elements": model.element_count, "elements_by_type": by_type,
            "dof": 3 * len(model.nodes), "ties": len(model.tie_tow)}


def run_section(record: Mapping[str, Any]) -> dict[str, Any]:
    """The part of the report that comes from the run record (status, timings and cache hits per stage)."""
    stages = {k: {c: jsonable(v.get(c, 0)) for c in ("computed", "cached", "failed", "skipped", "seconds")}
              for k, v in dict(record.get("stages") or {}).items()}
    return {
        "run_id": str(record.get("run_id", "")),
        "workflow": str(record.get("workflow", "")),
        "status": str(record.get("status", "")),
        "scheduler": str(record.get("scheduler", "")),
        "wall_seconds": float(record.get("wall_seconds", 0.0)),
        "stages": stages,
        "computed": int(sum(s["computed"] for s in stages.values())),
        "cache_hits": int(sum(s["cached"] for s in stages.values())),
    }


def contact_section(inputs: ReportInputs) -> dict[str, Any]:
    """Overlap volume (unit^3) of all tow pairs before and after the mesh de-penetration.

    From the per-tow records (each pair is recorded by the tow whose name sorts first): ``before`` between
    the swept meshes, ``after`` between the final meshes (zero when the de-penetration did its job).
    """
    before = {f"{tow}|{other}": float(v) for tow, r in inputs.mesh_reports.items()
              for other, v in dict((r.get("depenetration") or {}).get("overlap_before") or {}).items()}
    after = {f"{tow}|{other}": float(v) for tow, r in inputs.touch_reports.items()
             for other, v in dict((r.get("touch") or {}).get("overlap_after") or {}).items()}
    worst = max(after.items(), key=lambda kv: kv[1], default=("", 0.0))
    return {
        "recorded": bool(before or after),
        "overlap_before": float(sum(before.values())),
        "overlap_after": float(sum(after.values())),
        "pairs_overlapping_before": sum(v > 0 for v in before.values()),
        "pairs_overlapping_after": sum(v > 0 for v in after.values()),
        "worst_pair_after": {"pair": worst[0], "volume": float(worst[1])},
    }


def build_report(inputs: ReportInputs, record: Mapping[str, Any], quality: Mapping[str, np.ndarray] | None = None) -> dict[str, Any]:
    """The run report as a JSON-able dict (see the module docstring and the report schema).

    ``quality`` is :func:`element_quality` of the model when the caller has it already.
    """
    model = inputs.model
    quality = dict(quality) if quality is not None else element_quality(model)
    tows = _tows(inputs, quality)
    matrix = _matrix(inputs, quality)
    tow_volume = float(sum(t["volume_out"] for t in tows))
    total = tow_volume + matrix["volume"]
    vt = tow_volume / total if total > 0 else 0.0
    fiber_in_tows = float(model.settings.get("materials", {}).get("tow_fiber_volume_fraction", 0.8))
    report: dict[str, Any] = {
        "version": REPORT_VERSION,
        "workflow": str(record.get("workflow", "")),
        "units": inputs.units,
        "tows": tows,
        "matrix": matrix,
        "assembly": _assembly(model),
        "totals": _totals(model),
        "volume_fractions": {
            "tow_volume": tow_volume, "matrix_volume": matrix["volume"], "tow": vt,
            "tow_fiber_volume_fraction": fiber_in_tows, "fiber": vt * fiber_in_tows,
        },
        "contact": contact_section(inputs),
        "run": run_section(record),
    }
    report.update(analysis_sections(model))
    settings = model.settings
    if "analysis" in settings and "materials" in settings and "target_increment" in settings["analysis"]:
        report["time_increment"] = time_increment_section(model, settings["materials"], settings["analysis"])
    if "materials" in settings:
        report["materials"] = material_sources(settings["materials"])
    report["table"] = paper_table(report)
    report["warnings"] = report_warnings(report, inputs.failures, VOLUME_CHANGE_LIMIT)
    if "time_increment" in report:
        report["warnings"] += time_increment_warnings(report["time_increment"])
    return report
