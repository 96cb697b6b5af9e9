"""Node orders and face tables of the element types wovenflow writes (0-based, Abaqus order).

C3D8 / C3D8R hexahedron (nodes 0-3 the bottom face counter-clockwise seen from the top, 4-7 above them)::

        7-------6
       /|      /|          faces (outward normals, right-hand rule):
      4-------5 |          S1 bottom (0,3,2,1)   S2 top   (4,5,6,7)
      | 3-----|-2          S3 front  (0,1,5,4)   S4 right (1,2,6,5)
      |/      |/           S5 back   (2,3,7,6)   S6 left  (3,0,4,7)
      0-------1

C3D6 wedge (0-2 bottom triangle counter-clockwise seen from the top, 3-5 above them)::

      S1 (0,2,1)  S2 (3,4,5)  S3 (0,1,4,3)  S4 (1,2,5,4)  S5 (2,0,3,5)

C3D10 quadratic tetrahedron: corners 0-3 with (1-0)x(2-0).(3-0) > 0; midside nodes 4:(0,1) 5:(1,2)
6:(2,0) 7:(0,3) 8:(1,3) 9:(2,3). Faces (corner nodes, outward)::

      S1 (0,2,1)  S2 (0,1,3)  S3 (1,2,3)  S4 (2,0,3)

COH3D8 / COH3D6 cohesive elements take the node order of the hexahedron / wedge whose bottom face is on
the tow skin and whose top face carries the outer (tied) nodes; the thickness direction is 0->4.

Face ``k`` of the tables is Abaqus face label ``S{k+1}``. Abaqus' own face node lists for these labels
are the same node sets; only the cyclic direction is chosen here so normals point out of the element.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "HEX_TETS",
    "hex_volumes",
    "HEX8_FACES",
    "TET10_EDGES",
    "TET4_FACES",
    "WEDGE6_QUAD_FACES",
    "WEDGE6_TRI_FACES",
    "face_nodes",
    "hex_corner_jacobians",
    "tet_volumes",
]

#: (6, 4) outward faces of the C3D8 hexahedron; row k is face S{k+1}.
HEX8_FACES = np.array(
    [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]], dtype=np.int64
)
#: Triangle faces S1, S2 of the C3D6 wedge (face ids 0, 1).
WEDGE6_TRI_FACES = np.array([[0, 2, 1], [3, 4, 5]], dtype=np.int64)
#: Quadrilateral faces S3, S4, S5 of the C3D6 wedge (face ids 2, 3, 4).
WEDGE6_QUAD_FACES = np.array([[0, 1, 4, 3], [1, 2, 5, 4], [2, 0, 3, 5]], dtype=np.int64)
#: (4, 3) outward corner faces of the tetrahedron; row k is face S{k+1}.
TET4_FACES = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]], dtype=np.int64)
#: (6, 2) corner pairs of the C3D10 midside nodes 4..9.
TET10_EDGES = np.array([[0, 1], [1, 2], [2, 0], [0, 3], [1, 3], [2, 3]], dtype=np.int64)

#: For each hex corner: the corner itself and its three neighbours along the local axes, ordered so that
#: (a-c, b-c, d-c) is right-handed for a positively oriented element.
_HEX_CORNER_FRAMES = np.array(
    [
        [0, 1, 3, 4],
        [1, 2, 0, 5],
        [2, 3, 1, 6],
        [3, 0, 2, 7],
        [4, 7, 5, 0],
        [5, 4, 6, 1],
        [6, 5, 7, 2],
        [7, 6, 4, 3],
    ],
    dtype=np.int64,
)


def face_nodes(elements: np.ndarray, element_ids: np.ndarray, face_ids: np.ndarray) -> np.ndarray:
    """Node ids of local faces of hexahedra or wedges/tets given as their own element array.

    ``elements`` (m, 8) hexahedra -> (k, 4) quads; (m, 4) or (m, 10) tets -> (k, 3) triangles.
    For wedges use :data:`WEDGE6_TRI_FACES` / :data:`WEDGE6_QUAD_FACES` directly (mixed face sizes).
    """
    width = elements.shape[1]
    if width == 8:
        table = HEX8_FACES
    elif width in (4, 10):
        table = TET4_FACES
    else:
        raise ValueError(f"face_nodes handles hexahedra (8) and tetrahedra (4/10), got width {width}")
    local = table[np.asarray(face_ids, dtype=np.int64)]
    return np.take_along_axis(elements[np.asarray(element_ids, dtype=np.int64)], local, axis=1)


def hex_corner_jacobians(nodes: np.ndarray, hexahedra: np.ndarray) -> np.ndarray:
    """Scaled Jacobian of each corner of each hexahedron, shape (m, 8), in [-1, 1].

    The scaled Jacobian at a corner is the determinant of the three unit edge vectors leaving it; a
    positively oriented, non-inverted element has all eight values > 0.
    """
    corners = nodes[hexahedra]  # (m, 8, 3)
    frames = corners[:, _HEX_CORNER_FRAMES]  # (m, 8, 4, 3)
    edges = frames[:, :, 1:, :] - frames[:, :, :1, :]
    lengths = np.linalg.norm(edges, axis=-1, keepdims=True)
    unit = edges / np.where(lengths > 0, lengths, 1.0)
    return np.linalg.det(unit)


def tet_volumes(nodes: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Signed volumes (m,) of tetrahedra from their first four (corner) nodes."""
    p = nodes[tets[:, :4]]
    return np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0]) / 6.0


#: Six positive tetrahedra of a hexahedron around its 0-6 diagonal.
HEX_TETS = np.array([[0, 1, 2, 6], [0, 2, 3, 6], [0, 3, 7, 6], [0, 7, 4, 6], [0, 4, 5, 6], [0, 5, 1, 6]])


def hex_volumes(points: np.ndarray, hexahedra: np.ndarray) -> np.ndarray:
    """(h,) volumes of hexahedra (sum of six tetrahedra; exact for planar faces)."""
    if not len(hexahedra):
        return np.zeros(0)
    return tet_volumes(points, hexahedra[:, HEX_TETS].reshape(-1, 4)).reshape(-1, 6).sum(axis=1)
