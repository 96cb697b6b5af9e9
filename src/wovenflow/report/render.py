"""Headless drawing of shaded surfaces with matplotlib's Agg canvas (no display, no OpenGL).

An orthographic camera projects the faces; back faces of closed, outward surfaces are culled; the rest
are drawn far to near (painter's algorithm) as one 2-D ``PolyCollection`` with flat Lambert shading.
This is much faster than ``mplot3d`` for tens of thousands of faces and needs no GL context.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # matplotlib is imported when a picture is drawn, so that reading a report stays fast
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["Camera", "draw_faces", "new_figure", "png_bytes", "quads_of", "triangles_to_quads"]

#: Faces drawn at most in one picture; more are subsampled with a uniform stride.
MAX_FACES = 150_000


@dataclass(frozen=True)
class Camera:
    """Orthographic camera at azimuth / elevation (degrees, like ``mplot3d``: azimuth from +x toward +y)."""

    azim: float = -60.0
    elev: float = 30.0

    @property
    def basis(self) -> np.ndarray:
        """(3, 3) rows: screen right, screen up, toward the viewer (unit, right-handed)."""
        a, e = np.radians(self.azim), np.radians(self.elev)
        toward = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
        right = np.array([-np.sin(a), np.cos(a), 0.0])
        up = np.cross(toward, right)
        return np.stack([right, up / np.linalg.norm(up), toward])

    def project(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) points -> (n, 3) ``(x, y, depth)``; larger depth is nearer the viewer."""
        return np.asarray(points, dtype=float) @ self.basis.T


def new_figure(width: float = 7.0, height: float = 5.0) -> Figure:
    """A figure on an Agg canvas (never pyplot, so no global state and no display)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def png_bytes(fig: Figure, dpi: int = 100) -> bytes:
    """Render a figure to PNG bytes."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()


def triangles_to_quads(triangles: np.ndarray) -> np.ndarray:
    """(t, 3) -> (t, 4) by repeating the last corner, so mixed faces fit one array."""
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    return np.concatenate([tri, tri[:, 2:3]], axis=1)


def quads_of(quads: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Quads and triangles as one (m, 4) array (triangles padded by :func:`triangles_to_quads`)."""
    return np.concatenate([np.asarray(quads, dtype=np.int64).reshape(-1, 4), triangles_to_quads(triangles)])


def draw_faces(
    ax: Axes,
    points: np.ndarray,
    faces: np.ndarray,
    colors: np.ndarray,
    camera: Camera,
    *,
    cull: bool = True,
    edges: bool | None = None,
    max_faces: int = MAX_FACES,
) -> int:
    """Draw shaded faces on a 2-D axes; return the number of faces drawn.

    Parameters
    ----------
    points : (n, 3) float
    faces : (m, 4) int
        Corner ids, counter-clockwise seen from outside (triangles with a repeated last corner).
    colors : (m, 3) or (m, 4) float in [0, 1]
        Base colour of each face.
    cull : drop faces turned away from the camera (closed, outward surfaces only).
    edges : draw thin dark edges (default: when fewer than 20 000 faces are drawn).

    """
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 4)
    rgba = np.ones((len(faces), 4))
    rgba[:, : np.asarray(colors).shape[1]] = colors
    if not len(faces):
        return 0
    proj = camera.project(points)
    corners = np.asarray(points, dtype=float)[faces]
    normal = np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1])
    normal += np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])  # triangles: last diagonal is degenerate
    length = np.linalg.norm(normal, axis=1)
    ok = length > 0
    unit = np.zeros_like(normal)
    unit[ok] = normal[ok] / length[ok, None]
    facing = unit @ camera.basis[2]
    keep = ok & (facing > 0) if cull else ok
    idx = np.flatnonzero(keep)
    if len(idx) > max_faces:
        idx = idx[:: int(np.ceil(len(idx) / max_faces))]
    depth = proj[faces[idx], 2].mean(axis=1)
    idx = idx[np.argsort(depth, kind="stable")]
    light = camera.basis.T @ np.array([-0.3, 0.5, 1.0])
    light /= np.linalg.norm(light)
    shade = 0.35 + 0.65 * np.abs(unit[idx] @ light)
    face_rgba = rgba[idx].copy()
    face_rgba[:, :3] *= shade[:, None]
    verts = proj[faces[idx]][:, :, :2]
    show_edges = len(idx) < 20_000 if edges is None else edges
    from matplotlib.collections import PolyCollection

    collection = PolyCollection(
        verts, facecolors=face_rgba, edgecolors=(0.15, 0.15, 0.15, 0.3) if show_edges else face_rgba,
        linewidths=0.2 if show_edges else 0.0, antialiased=show_edges,
    )
    ax.add_collection(collection)
    lo, hi = verts.reshape(-1, 2).min(axis=0), verts.reshape(-1, 2).max(axis=0)
    pad = 0.03 * float(max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()
    return len(idx)
