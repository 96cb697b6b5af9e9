"""The paper-style summary table and the warnings of a report (shared by the HTML page and the CLI)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from wovenflow.geometry.checks import repair_text

__all__ = ["paper_table", "report_warnings"]


def paper_table(report: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Rows ``{"item", "type", "count"}`` like the paper's summary table.

    Elements per tow role and type, the C3D10 matrix, the continuum total, cohesive elements per class,
    ties, all elements, nodes and degrees of freedom (3 per node).
    """
    rows: list[dict[str, Any]] = []
    tows = report["tows"]
    for role in sorted({t["role"] for t in tows}):
        members = [t for t in tows if t["role"] == role]
        for etype in ("C3D8R", "C3D6"):
            count = sum(t["elements"][etype] for t in members)
            if count:
                rows.append({"item": f"{role} tows ({len(members)})", "type": etype, "count": count})
    totals = report["totals"]["elements_by_type"]
    rows.append({"item": "matrix", "type": "C3D10", "count": totals["C3D10"]})
    rows.append({"item": "continuum elements", "type": "all", "count": totals["C3D10"] + totals["C3D8R"] + totals["C3D6"]})
    cohesive = report["assembly"]["cohesive"]
    for etype in ("COH3D8", "COH3D6"):
        for label, key in (("tow/matrix cohesive", "tow_matrix"), ("tow/tow cohesive", "tow_tow")):
            if cohesive[etype][key]:
                rows.append({"item": label, "type": etype, "count": cohesive[etype][key]})
    ties = report["assembly"]["ties"]
    rows.append({"item": "ties tow/matrix", "type": "*Tie", "count": ties["tow_matrix"]})
    rows.append({"item": "ties tow/tow", "type": "*Tie", "count": ties["tow_tow"]})
    rows.append({"item": "elements", "type": "all", "count": report["totals"]["elements"]})
    rows.append({"item": "nodes", "type": "all", "count": report["totals"]["nodes"]})
    rows.append({"item": "degrees of freedom", "type": "3 per node", "count": report["totals"]["dof"]})
    return rows


def report_warnings(report: Mapping[str, Any], failures: Sequence[Mapping[str, Any]], volume_limit: float) -> list[dict[str, Any]]:
    """Warnings ``{"kind", "tow", "message"}`` of a built report.

    Failed tows, what loading repaired on the input surfaces (one ``repair`` warning per tow: degenerate,
    duplicate and flipped triangles, filled holes, untangled folds ...; merged vertices alone are not a
    repair), copies of a tessellated tow that were not joined (``tessellation``), volume changes over ``volume_limit`` (a fraction), de-penetration that did not converge,
    low-quality elements and the warnings the stages recorded.
    """
    out: list[dict[str, Any]] = []
    for f in failures:
        out.append({"kind": "failed", "tow": f.get("tow"), "message": f"{f.get('node', f.get('stage', '?'))} failed: {f.get('error', '')}"})
    repaired: dict[str, str] = {}  # tow (the whole tow for the pieces a domain cut) -> its repair line
    for tow in report["tows"]:
        text = repair_text(dict(tow.get("repairs") or {}))
        whole = tow["name"].rpartition(".")[0] or tow["name"]
        if text and repaired.get(whole) != text:  # the pieces of one tow share its surface report: listed once
            repaired[whole] = text
            out.append({"kind": "repair", "tow": tow["name"], "message": f"input surface repaired: {text}"})
        tessellation = dict((tow.get("repairs") or {}).get("tessellation") or {})
        if tessellation.get("warning"):
            out.append({"kind": "tessellation", "tow": tow["name"], "message": str(tessellation["warning"])})
    for tow in report["tows"]:
        change = tow["volume_change"]
        if change is not None and abs(change) > volume_limit:
            out.append({"kind": "volume_change", "tow": tow["name"],
                        "message": f"volume changed by {100 * change:+.2f} % (input surface {tow['volume_in']:.4g} -> mesh {tow['volume_out']:.4g})"})
        for moves in (tow["surface_moves"], tow["mesh_moves"]):
            pct = moves.get("volume_change_percent")
            if pct is not None and abs(float(pct)) > 100 * volume_limit:
                out.append({"kind": "volume_change", "tow": tow["name"], "message": f"de-penetration changed the volume by {float(pct):+.2f} %"})
            if moves.get("converged") is False:
                out.append({"kind": "depenetration", "tow": tow["name"], "message": "de-penetration did not converge"})
        sj = tow["quality"]["scaled_jacobian"]
        if sj["below_threshold"]:
            out.append({"kind": "low_quality", "tow": tow["name"],
                        "message": f"{sj['below_threshold']} hexahedra with scaled Jacobian < {sj['threshold']} (min {sj['min']:.3g})"})
        if tow["quality"].get("not_compdam_compatible"):
            out.append({"kind": "low_quality", "tow": tow["name"],
                        "message": f"{tow['quality']['not_compdam_compatible']} elements CompDam cannot use (C3D6 wedges)"})
        for w in tow["warnings"]:
            out.append({"kind": "stage", "tow": tow["name"], "message": w})
    contact = report.get("contact") or {}
    tow_volume = float(report["volume_fractions"]["tow_volume"])
    if contact.get("recorded") and contact["overlap_after"] > 1e-6 * tow_volume:
        worst = contact["worst_pair_after"]
        out.append({"kind": "depenetration", "tow": worst["pair"].split("|")[0] or None,
                    "message": f"tows still overlap after de-penetration: {contact['overlap_after']:.3g} in "
                               f"{contact['pairs_overlapping_after']} pairs (worst {worst['pair']}: {worst['volume']:.3g})"})
    mr = report["matrix"]["mean_ratio"]
    if mr["below_threshold"]:
        out.append({"kind": "low_quality", "tow": None,
                    "message": f"{mr['below_threshold']} matrix tetrahedra with mean ratio < {mr['threshold']} (min {mr['min']:.3g})"})
    for w in report["matrix"].get("warnings", []):
        out.append({"kind": "matrix", "tow": None, "message": w})
    for w in report["assembly"]["warnings"]:
        out.append({"kind": "stage", "tow": None, "message": w})
    return out
