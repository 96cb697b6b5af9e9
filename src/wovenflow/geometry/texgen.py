"""TexGen models (``source: texgen``, a ``.tg3`` file) through the optional ``pytexgen`` package.

``pytexgen`` is GPL, so it is imported only inside the functions here, never by the core; install it
with ``pip install wovenflow[texgen]``. The plan step (:func:`plan_texgen`) reads the ``.tg3`` XML
directly and needs no TexGen: one tow per yarn, named ``yarn_<index>``, role ``warp`` for TexGen's
X yarns, ``weft`` for its Y yarns, ``binder`` for the binder yarns of 3D weaves, else ``tow``.
Yarn surfaces are exported by TexGen already trimmed to (and closed on) the TexGen domain.
"""

from __future__ import annotations

import contextlib
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from wovenflow.data.surfaces import DomainSurface
from wovenflow.errors import EngineError, InputError

__all__ = ["plan_texgen", "texgen_available", "texgen_domain", "texgen_units", "texgen_yarn_surface"]

_HINT = "TexGen models need the optional pytexgen package: pip install wovenflow[texgen]"
_CACHE: dict[tuple[str, float], dict[str, Any]] = {}


def texgen_available() -> bool:
    """Return True when ``pytexgen`` can be imported."""
    try:
        _module()
    except EngineError:
        return False
    return True


def _module() -> Any:
    try:
        import pytexgen
    except ImportError as exc:
        raise EngineError(f"{_HINT} ({exc})") from exc
    return pytexgen


def _textile_element(path: Path) -> ET.Element:
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError, UnicodeDecodeError) as exc:
        raise InputError(f"not a readable TexGen .tg3 model ({exc})", file=path) from exc
    textile = root.find("Textile")
    if root.tag != "TexGenModel" or textile is None:
        raise InputError("not a TexGen model: no <TexGenModel><Textile> element", file=path)
    return textile


def texgen_units(path: Path) -> str | None:
    """The model's ``GeometryScale`` (e.g. ``"mm"``), or ``None`` when it does not say."""
    return _textile_element(Path(path)).get("GeometryScale")


def plan_texgen(path: Path) -> list[tuple[int, str, str]]:
    """``(yarn index, tow name, role)`` per yarn, read from the XML (no TexGen needed)."""
    textile = _textile_element(Path(path))
    indices = sorted(int(y.get("index", n)) for n, y in enumerate(textile.findall("Yarn")))
    if not indices:
        raise InputError("the TexGen model has no yarns", file=path)
    roles: dict[int, str] = {}
    for tag, role in (("XYarns/XYarn", "warp"), ("YYarns/YYarn", "weft")):
        for el in textile.findall(tag):
            roles[int(el.get("yarnindex", -1))] = role
    for el in textile.iter():
        if "binder" in el.tag.lower() and el.get("yarnindex") is not None:
            roles[int(el.get("yarnindex", -1))] = "binder"
    width = len(str(max(indices)))
    return [(i, f"yarn_{i:0{width}d}", roles.get(i, "tow")) for i in indices]


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence TexGen's C++ messages on the process's stdout."""
    try:
        fd = os.dup(1)
    except OSError:  # no usable stdout
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            try:
                yield
            finally:
                os.dup2(fd, 1)
    finally:
        os.close(fd)


def _mesh_arrays(tg: Any, mesh: Any) -> tuple[np.ndarray, np.ndarray]:
    mesh.ConvertQuadstoTriangles()
    vertices = np.array([[n.x, n.y, n.z] for n in mesh.GetNodes()], dtype=np.float64).reshape(-1, 3)
    faces = np.array(list(mesh.GetIndices(tg.CMesh.TRI)), dtype=np.int64).reshape(-1, 3)
    return vertices, faces


def _load(path: Path) -> dict[str, Any]:
    path = Path(path).resolve()
    key = (str(path), path.stat().st_mtime)
    if key in _CACHE:
        return _CACHE[key]
    tg = _module()
    _textile_element(path)
    with _quiet():
        tg.DeleteTextiles()
        if not tg.ReadFromXML(str(path)):
            raise InputError("TexGen could not read the model", file=path)
        textile = tg.GetTextile()
        if textile is None:
            raise InputError("the TexGen model holds no textile", file=path)
        domain = textile.GetDomain()
        if domain is None:
            raise InputError("the TexGen model has no domain (assign one in TexGen)", file=path)
        yarns = []
        for i in range(textile.GetNumYarns()):
            mesh = tg.CMesh()
            textile.GetYarn(i).AddSurfaceToMesh(mesh, domain)
            yarns.append(_mesh_arrays(tg, mesh))
        domain_arrays = _mesh_arrays(tg, domain.GetMesh())
        tg.DeleteTextiles()
    _CACHE.clear()
    _CACHE[key] = {"yarns": yarns, "domain": domain_arrays}
    return _CACHE[key]


def texgen_yarn_surface(path: Path, yarn: int, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Surface of yarn ``yarn`` trimmed to the TexGen domain: ``(vertices (n, 3), faces (m, 3))``."""
    yarns = _load(path)["yarns"]
    if not 0 <= yarn < len(yarns):
        raise InputError(f"the model has no yarn {yarn}", file=path, tow=name)
    vertices, faces = yarns[yarn]
    if len(faces) == 0:
        raise InputError("TexGen gives no surface for this yarn inside the domain", file=path, tow=name)
    return vertices, faces


def texgen_domain(path: Path) -> DomainSurface:
    """The TexGen model's domain as a closed surface (a box when it is one)."""
    vertices, faces = _load(path)["domain"]
    if len(faces) == 0:
        raise InputError("the TexGen domain has no surface", file=path)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    p = vertices[faces]
    volume = float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)
    if volume < 0:
        faces, volume = faces[:, ::-1], -volume
    if abs(volume - np.prod(hi - lo)) <= 1e-9 * np.prod(hi - lo):
        return DomainSurface.from_box(lo, hi, source=f"texgen:{path}")
    return DomainSurface(vertices, faces, source=f"texgen:{path}")
