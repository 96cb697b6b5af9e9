"""``model.inp``: the flat Abaqus/Explicit progressive damage deck (CompDam tows, cohesive layers, ties).

Layout: nodes, elements (matrix C3D10, tows C3D8R/C3D6 per tow, cohesive COH3D8/COH3D6 per patch), sets
(per tow, per role, per interface patch and class), orientations, sections, materials, ties, initial
conditions, amplitude, one ``*Dynamic, Explicit`` step with fixed mass scaling, boundary conditions
and outputs. No ``*Part`` / ``*Assembly``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from wovenflow.data.model import AssembledModel
from wovenflow.export.abaqus import (
    element_ids,
    node_ids,
    safe_name,
    write_elements,
    write_nodes,
    write_set,
    write_surface,
)
from wovenflow.export.common import (
    boundary_cards,
    boundary_sets,
    cohesive_name,
    orientation_cards,
    solid_elements,
    tie_label,
    tow_set,
)
from wovenflow.export.materials import (
    cohesive_properties,
    compdam_cohesive_constants,
    compdam_tow_constants,
    user_material_lines,
)
from wovenflow.export.measures import hex_volumes

__all__ = ["COHESIVE_DENSITY_LENGTH", "DEPVAR_NAMES", "abaqus_deck", "tow_thickness"]

DEPVAR_NAMES = (
    "CDM_d2", "CDM_Fb1", "CDM_Fb2", "CDM_Fb3", "CDM_B", "CDM_Lc1", "CDM_Lc2", "CDM_Lc3", "CDM_FIm", "CDM_alpha",
    "CDM_STATUS", "CDM_Plas12", "CDM_Inel12", "CDM_FIfT", "CDM_slide1", "CDM_slide2", "CDM_FIfC", "CDM_d1T", "CDM_d1C",
)
#: Cohesive mass per area = matrix density x this length (mm), with the constitutive thickness 1.
COHESIVE_DENSITY_LENGTH = 1.0e-3


def tow_thickness(model: AssembledModel) -> float:
    """CompDam's ``thickness`` constant: the cube root of the median tow element volume (length unit)."""
    vol = hex_volumes(model.nodes, model.hexahedra)
    return float(np.cbrt(np.median(vol))) if len(vol) else 1.0


def _depvar(names: tuple[str, ...], delete: bool = False) -> str:
    head = "*Depvar, delete=11\n" if delete else "*Depvar\n"
    return head + "19,\n" + "".join(f"{i + 1}, {n}\n" for i, n in enumerate(names))


def _initial_solution(elset: str, alpha: float) -> str:
    values = [0.0] * 19
    values[9], values[10] = alpha, 1.0  # CDM_alpha, CDM_STATUS
    fmt = [f"{v:g}" for v in values]
    return ("*Initial Conditions, type=SOLUTION\n" + ", ".join([elset, *fmt[:7]]) + "\n"
            + ", ".join(fmt[7:15]) + "\n" + ", ".join(fmt[15:]) + "\n")


def _cohesive_block(model: AssembledModel, materials: Mapping[str, Any]) -> tuple[str, str]:
    """Cohesive elements + sets, and their sections/materials."""
    off = model.block_offsets
    elems, sets = [], []
    classes: dict[str, list[np.ndarray]] = {"COH_TOW_MATRIX": [], "COH_TOW_TOW": []}
    for block, conn, tows, partners, etype in (
        ("coh8", model.coh8, model.coh8_tow, model.coh8_partner, "COH3D8"),
        ("coh6", model.coh6, model.coh6_tow, model.coh6_partner, "COH3D6"),
    ):
        pairs = np.unique(np.stack([tows, partners], axis=1), axis=0) if len(tows) else np.zeros((0, 2), np.int64)
        for tow, partner in pairs.tolist():
            sel = np.flatnonzero((tows == tow) & (partners == partner))
            elems.append(write_elements(etype, off[block] + sel, conn[sel], cohesive_name(model, tow, partner)))
            classes["COH_TOW_MATRIX" if partner < 0 else "COH_TOW_TOW"].append(element_ids(off[block] + sel))
        for tow in range(len(model.tow_names)):
            sel = np.flatnonzero(tows == tow)
            if len(sel):
                sets.append(write_set("*Elset", safe_name(model.tow_names[tow], "COH_") + "__ALL", element_ids(off[block] + sel)))
    for name, ids in classes.items():
        sets.append(write_set("*Elset", name, np.concatenate([np.zeros(0, np.int64), *ids])))
    law = str(materials["cohesive"]["law"]).lower()
    density = float(materials["matrix"]["density"]) * COHESIVE_DENSITY_LENGTH
    cards = []
    for elset, tow_tow in (("COH_TOW_MATRIX", False), ("COH_TOW_TOW", True)):
        if not len(np.concatenate([np.zeros(0), *classes[elset]])):
            continue
        mat = elset.replace("COH_", "MAT_COH_")
        cards.append(f"*Cohesive Section, elset={elset}, material={mat}, response=TRACTION SEPARATION, "
                     "thickness=SPECIFIED, controls=COH_CONTROLS\n1.,\n")
        props = cohesive_properties(materials, tow_tow)
        cards.append(f"*Material, name={mat}\n*Density\n{density:.6g},\n")
        if law == "compdam":
            cards.append(_depvar(("COH_dmg", "COH_delta_s1", "COH_delta_n", "COH_delta_s2", "COH_B", "COH_6", "COH_7",
                                  "COH_8", "COH_FI", "COH_10", "COH_STATUS", "COH_12", "COH_13", "COH_14",
                                  "COH_slide1", "COH_slide2", "COH_17", "COH_18", "COH_19")))
            cards.append(user_material_lines(compdam_cohesive_constants(props, 1.0)))
        elif law == "abaqus":
            k = props["stiffness"]
            cards.append(f"*Elastic, type=TRACTION\n{k:.6g}, {k:.6g}, {k:.6g}\n"
                         f"*Damage Initiation, criterion=QUADS\n{props['YT']:.6g}, {props['SL']:.6g}, {props['SL']:.6g}\n"
                         f"*Damage Evolution, type=ENERGY, mixed mode behavior=BK, power={props['eta_BK']:.6g}\n"
                         f"{props['GIc']:.6g}, {props['GIIc']:.6g}, {props['GIIc']:.6g}\n")
        else:
            raise ValueError(f"cohesive law must be 'compdam' or 'abaqus', got {law!r}")
    if cards:
        cards.insert(0, "*Section Controls, name=COH_CONTROLS, element deletion=YES\n")
        if law == "compdam":
            cards.extend(_initial_solution(e, 0.0) for e in ("COH_TOW_MATRIX", "COH_TOW_TOW") if len(np.concatenate([np.zeros(0), *classes[e]])))
    return "".join(elems) + "".join(sets), "".join(cards)


def _ties(model: AssembledModel) -> str:
    tol = 0.25 * tow_thickness(model)
    parts = []
    for k, (tow, partner, slaves, elements, faces) in enumerate(model.ties()):
        name = safe_name(f"{k + 1}", "TIE_")
        parts.append(write_set("*Nset", name + "_SLAVE", node_ids(slaves)))
        parts.append(f"*Surface, type=NODE, name={name}_S\n{name}_SLAVE, 1.\n")
        parts.append(write_surface(name + "_M", elements, faces))
        label = tie_label(model, tow, partner)
        parts.append(f"** tie {k + 1}: {label}\n*Tie, name={name}, adjust=NO, position tolerance={tol:.6g}\n{name}_S, {name}_M\n")
    return "".join(parts)


def abaqus_deck(model: AssembledModel, materials: Mapping[str, Any], analysis: Mapping[str, Any]) -> str:
    """The complete ``model.inp`` text (Abaqus/Explicit with CompDam); see the module docstring."""
    tow = materials["tow"]
    matrix = materials["matrix"]
    load = model.settings["load"]
    displacement = float(analysis["strain"]) * float(load["length"])
    duration = float(analysis["duration"])
    outputs = analysis["outputs"]
    history = [str(v).upper() for v in outputs["history"]]
    d = int(load["axis"]) + 1
    solids, _ = solid_elements(model, "C3D8R")
    cohesive_elems, cohesive_cards = _cohesive_block(model, materials)
    every = np.arange(len(model.nodes))
    deck = [
        "*Heading\nwovenflow progressive damage model (Abaqus/Explicit, CompDam_DGD VUMAT, double precision)\n",
        "** units: mm, N, s, tonne/mm^3, MPa; flat deck (no *Part/*Assembly)\n",
        "*Preprint, echo=NO, model=NO, history=NO, contact=NO\n",
        write_nodes(every, model.nodes),
        solids, cohesive_elems,
        boundary_sets(model, ccx=False),
        orientation_cards(model, abaqus=True),
        "*Section Controls, name=TOW_CONTROLS, distortion control=YES\n",
        "".join(f"*Solid Section, elset={tow_set(model, t)}, material=MAT_TOW, orientation=ORI_TOWS, controls=TOW_CONTROLS\n,\n"
                for t in range(len(model.tow_names))),
        "*Solid Section, elset=MATRIX, material=MAT_MATRIX\n,\n",
        f"*Material, name=MAT_TOW\n*Density\n{float(tow['density']):.6g},\n",
        _depvar(DEPVAR_NAMES, delete=True),
        "*Characteristic Length, definition=USER, components=3\n",
        user_material_lines(compdam_tow_constants(tow, tow_thickness(model))),
        f"*Material, name=MAT_MATRIX\n*Density\n{float(matrix['density']):.6g},\n",
        f"*Elastic\n{float(matrix['E']):.8g}, {float(matrix['nu']):.8g}\n",
        "*Plastic\n" + "".join(f"{float(s):.8g}, {float(e):.8g}\n" for s, e in matrix["plastic"]),
        cohesive_cards,
        _ties(model),
        _initial_solution("TOWS", -999.0),
        f"*Amplitude, name=SMOOTH, definition=SMOOTH STEP\n0., 0., {duration:.8g}, 1.\n",
        f"*Step, name=LOAD, nlgeom=YES\n*Dynamic, Explicit\n, {duration:.8g}\n",
        f"*Fixed Mass Scaling, dt={float(analysis['target_increment']):.6g}, type=BELOW MIN\n",
        boundary_cards(model, displacement, "SMOOTH"),
        f"*Output, field, number interval={int(outputs['field_interval'])}\n*Node Output\nU, RF\n",
        "*Element Output, elset=TOWS\nS, LE, SDV, STATUS\n",
        "*Element Output, elset=MATRIX\nS, LE, PEEQ\n",
        "*Output, history\n*Energy Output\nALLIE, ALLKE, ALLWK, ALLMW\n",
        "".join(f"*Node Output, nset=LOADED\n{v}{d},\n" for v in history),
        "*End Step\n",
    ]
    return "".join(deck)
