"""Stage "matrix": the C3D10 matrix mesh around the tows (fTetWild, winding split, boolean trim)."""

from wovenflow.matrix.build import PARAMS, matrix_mesh

__all__ = ["PARAMS", "matrix_mesh"]
