"""Open check of an exported model: CalculiX solves ``model_ccx.inp``; the modulus from reaction forces.

``verify_with_calculix(out_dir)`` copies the deck into a temporary directory, runs ``ccx``, reads the
summed reaction force of the loaded face and the total strain energy from the ``.dat`` file and returns

    modulus = F / (A eps)          strain_energy_modulus = 2 W / (V eps^2)

next to the Voigt and Reuss estimates that ``summary.json`` (written with the deck) holds.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

from wovenflow.data.model import AssembledModel
from wovenflow.errors import EngineError, InputError

__all__ = ["parse_dat", "summary_table", "verify_with_calculix"]

_FLOAT = r"[-+]?\d*\.?\d+(?:[EeDd][-+]?\d+)?"


def parse_dat(text: str) -> dict[str, Any]:
    """Read the last ``total force`` vector and the last total internal energy from a CalculiX ``.dat``."""
    forces = re.findall(rf"total force \(fx,fy,fz\) for set (\S+) and time\s+({_FLOAT})\s+({_FLOAT})\s+({_FLOAT})\s+({_FLOAT})", text)
    energies = re.findall(rf"total internal energy for set (\S+) and time\s+({_FLOAT})\s+({_FLOAT})", text)
    out: dict[str, Any] = {}
    if forces:
        out["force"] = [float(v.replace("D", "E")) for v in forces[-1][2:]]
        out["force_set"] = forces[-1][0]
    if energies:
        out["energy"] = float(energies[-1][2].replace("D", "E"))
    return out


def verify_with_calculix(out_dir: Path, *, ccx: str = "ccx", timeout: float = 1800) -> dict[str, Any]:
    """Solve ``out_dir/model_ccx.inp`` with CalculiX and report the effective modulus (MPa).

    Returns ``modulus``, ``voigt``, ``reuss``, ``direction``, ``strain``, ``reaction_force`` (N), ``area``
    (mm^2), ``strain_energy_modulus``, ``tow_volume_fraction``, ``seconds``, ``solver``, ``ccx_warnings``
    ``untied_slave_nodes`` (tie slaves CalculiX found no master face for within the tolerance) and
    ``untied_slave_ids`` (their node ids, sorted).

    Raises
    ------
    InputError
        ``model_ccx.inp`` or ``summary.json`` missing.
    EngineError
        ``ccx`` not found, failed, timed out, or printed no reaction force.

    """
    out_dir = Path(out_dir)
    deck, summary_path = out_dir / "model_ccx.inp", out_dir / "summary.json"
    for path in (deck, summary_path):
        if not path.is_file():
            raise InputError("not found; export the model first", file=path)
    summary = json.loads(summary_path.read_text())
    check = summary["verification"]
    exe = shutil.which(ccx)
    if exe is None:
        raise EngineError(f"CalculiX executable {ccx!r} not found; install the Debian package calculix-ccx")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="wovenflow-ccx-") as tmp:
        shutil.copy(deck, Path(tmp) / "model_ccx.inp")
        try:
            run = subprocess.run([exe, "-i", "model_ccx"], cwd=tmp, capture_output=True, text=True, timeout=timeout,
                                 check=False, env={**os.environ, "OMP_NUM_THREADS": "1"})
        except subprocess.TimeoutExpired as exc:
            raise EngineError(f"ccx did not finish within {timeout} s") from exc
        dat = Path(tmp) / "model_ccx.dat"
        text = dat.read_text(errors="replace") if dat.is_file() else ""
        log = run.stdout + run.stderr
        if run.returncode != 0 or "total force" not in text:
            tail = "\n".join(log.strip().splitlines()[-15:])
            raise EngineError(f"ccx failed (exit {run.returncode}):\n{tail}")
    seconds = time.perf_counter() - start
    parsed = parse_dat(text)
    untied = sorted({int(n) for n in re.findall(r"no tied MPC\s+generated for node\s+(\d+)", log)})
    axis = "xyz".index(check["direction"])
    strain, area, length = float(check["strain"]), float(check["area"]), float(check["length"])
    force = float(parsed["force"][axis])
    modulus = force / (area * strain)
    volume = area * length
    energy = parsed.get("energy")
    return {
        "modulus": modulus, "voigt": float(check["voigt"]), "reuss": float(check["reuss"]),
        "rule_of_mixtures": float(check["rule_of_mixtures"]), "direction": check["direction"],
        "strain": strain, "reaction_force": force, "area": area,
        "strain_energy_modulus": None if energy is None else 2.0 * energy / (volume * strain**2),
        "tow_volume_fraction": float(check["tow_volume_fraction"]), "seconds": round(seconds, 3),
        "solver": check.get("solver"), "ccx_warnings": log.count("*WARNING"),
        "untied_slave_nodes": len(untied), "untied_slave_ids": untied,
    }


def summary_table(model: AssembledModel) -> list[dict[str, Any]]:
    """Element counts like the paper's: per tow role and type, matrix C3D10, cohesive by class, ties, nodes, DOF.

    Rows are ``{"item": ..., "type": ..., "count": int}``.
    """
    rows: list[dict[str, Any]] = []
    roles = sorted(set(model.tow_roles))
    for role in roles:
        ids = [t for t, r in enumerate(model.tow_roles) if r == role]
        for etype, owners in (("C3D8R", model.hex_tow), ("C3D6", model.wedge_tow)):
            count = int(sum(int((owners == t).sum()) for t in ids))
            if count:
                rows.append({"item": f"{role} tows ({len(ids)})", "type": etype, "count": count})
    rows.append({"item": "matrix", "type": "C3D10", "count": len(model.tets)})
    for etype, partners in (("COH3D8", model.coh8_partner), ("COH3D6", model.coh6_partner)):
        for label, sel in (("tow/matrix cohesive", partners < 0), ("tow/tow cohesive", partners >= 0)):
            if int(sel.sum()):
                rows.append({"item": label, "type": etype, "count": int(sel.sum())})
    rows.append({"item": "tie constraints", "type": "*Tie", "count": len(model.tie_tow)})
    rows.append({"item": "tie constraints (CalculiX deck)", "type": "*Tie", "count": len(model.ccx_tie_tow)})
    rows.append({"item": "elements", "type": "all", "count": model.element_count})
    rows.append({"item": "nodes", "type": "all", "count": len(model.nodes)})
    rows.append({"item": "degrees of freedom", "type": "3 per node", "count": 3 * len(model.nodes)})
    return rows
