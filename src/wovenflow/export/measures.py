"""Element volumes, directional moduli and the Voigt / Reuss estimates of the effective modulus."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from wovenflow.data.elements import HEX_TETS, hex_corner_jacobians, hex_volumes, tet_volumes
from wovenflow.data.model import AssembledModel
from wovenflow.export.materials import engineering_constants

__all__ = ["HEX_TETS", "WEDGE_TETS", "bounds", "directional_modulus", "hex_volumes", "tet_mean_ratio", "wedge_volumes"]

#: Three positive tetrahedra of a wedge.
WEDGE_TETS = np.array([[0, 1, 2, 3], [1, 2, 3, 4], [2, 3, 4, 5]])


def wedge_volumes(points: np.ndarray, wedges: np.ndarray) -> np.ndarray:
    """(w,) volumes of wedges (sum of three tetrahedra)."""
    if not len(wedges):
        return np.zeros(0)
    return tet_volumes(points, wedges[:, WEDGE_TETS].reshape(-1, 4)).reshape(-1, 3).sum(axis=1)


def tet_mean_ratio(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """(t,) mean-ratio quality of the corner tetrahedra: 1 for a regular tet, 0 degenerate."""
    p = points[tets[:, :4]]
    vol = tet_volumes(points, tets)
    pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    sq = sum(np.einsum("ij,ij->i", p[:, a] - p[:, b], p[:, a] - p[:, b]) for a, b in pairs)
    return 12.0 * (3.0 * np.abs(vol)) ** (2.0 / 3.0) / np.where(sq > 0, sq, 1.0) * np.sign(vol)


def hex_quality(points: np.ndarray, hexahedra: np.ndarray) -> np.ndarray:
    """(h,) minimum corner scaled Jacobian."""
    if not len(hexahedra):
        return np.zeros(0)
    return hex_corner_jacobians(points, hexahedra).min(axis=1)


def directional_modulus(tow: Mapping[str, Any], orientations: np.ndarray, axis: int) -> np.ndarray:
    """(m,) Young's modulus of each tow element along global ``axis`` from its material axes (MPa)."""
    e1, e2, e3, nu12, nu13, nu23, g12, g13, g23 = engineering_constants(tow)
    m = orientations[:, :, axis]  # components of the load direction on material axes 1, 2, 3
    m1, m2, m3 = m[:, 0] ** 2, m[:, 1] ** 2, m[:, 2] ** 2
    compliance = (m1**2 / e1 + m2**2 / e2 + m3**2 / e3 + m1 * m2 * (1 / g12 - 2 * nu12 / e1)
                  + m1 * m3 * (1 / g13 - 2 * nu13 / e1) + m2 * m3 * (1 / g23 - 2 * nu23 / e2))
    return 1.0 / compliance


def bounds(model: AssembledModel, materials: Mapping[str, Any]) -> dict[str, float]:
    """Voigt and Reuss estimates of the modulus along the load axis, from element volumes and orientations.

    Returns ``voigt``, ``reuss`` (MPa), ``tow_volume_fraction``, ``fiber_volume_fraction``, ``tow_volume``,
    ``matrix_volume``, ``rule_of_mixtures`` (Vt E1 + (1 - Vt) Em, the iso-strain value along the fiber).
    """
    axis = int(model.settings["load"]["axis"])
    vol_tow = np.concatenate([hex_volumes(model.nodes, model.hexahedra), wedge_volumes(model.nodes, model.wedges)])
    vol_matrix = float(tet_volumes(model.nodes, model.tets).sum())
    e_tow = directional_modulus(materials["tow"], model.orientations, axis)
    em = float(materials["matrix"]["E"])
    total = float(vol_tow.sum()) + vol_matrix
    vt = float(vol_tow.sum()) / total if total > 0 else 0.0
    voigt = (float((vol_tow * e_tow).sum()) + vol_matrix * em) / total
    reuss = total / (float((vol_tow / e_tow).sum()) + vol_matrix / em)
    return {
        "voigt": voigt, "reuss": reuss, "tow_volume_fraction": vt,
        "fiber_volume_fraction": vt * float(materials["tow_fiber_volume_fraction"]),
        "tow_volume": float(vol_tow.sum()), "matrix_volume": vol_matrix,
        "rule_of_mixtures": vt * float(materials["tow"]["E1"]) + (1.0 - vt) * em,
    }
