"""Write the example input files under workflows/data/ (run once; the outputs are committed).

* ``surfaces/``: a 2x2 plain weave unit cell (from the built-in generator) as one binary STL per tow plus
  ``domain.stl``, with deliberate small imperfections the loader must repair:
  ``warp_0.stl`` near-duplicate vertices (STL repeats every vertex anyway), ``weft_0.stl`` one flipped
  triangle, ``warp_1.stl`` a tiny hole (one triangle missing), ``weft_1.stl`` open ends where the domain
  cut it (its flat end caps removed).
* ``sections/``: the same unit cell as cross-section series, ``warp_*.json`` and ``weft_*.csv``, with a
  varying number of points per section, shifted start points and alternating direction, so the
  loader's resampling and alignment are exercised.

Usage: ``python workflows/data/make_examples.py`` from the repository root.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh

from wovenflow.data.surfaces import DomainSurface
from wovenflow.engines.manifold import intersect_meshes
from wovenflow.geometry.generators import build_from_spec, generator_domain, generator_specs
from wovenflow.geometry.sweep import rmf_frames, section

HERE = Path(__file__).resolve().parent
GEOMETRY = {
    "generator": {"kind": "plain_weave", "preset": None, "params": {"points_per_spacing": 6},
                  "tessellate": [1, 1], "moves": {}, "resolution": 16, "path_points": 0},
}


def _write_stl(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.Trimesh(vertices, faces, process=False).export(str(path), file_type="stl")


def make_surfaces(rng: np.random.Generator) -> None:
    """Write surfaces/domain.stl and surfaces/tows/*.stl (with the imperfections listed above)."""
    out = HERE / "surfaces"
    box = generator_domain(GEOMETRY)
    domain = DomainSurface.from_box(box[0], box[1])
    _write_stl(out / "domain.stl", domain.vertices, domain.faces)
    for spec in generator_specs(GEOMETRY):
        v, f = intersect_meshes(build_from_spec(spec), (domain.vertices, domain.faces))
        name = spec["name"]
        if name == "warp_0":  # near-duplicate vertices: unshare and jitter far below the merge tolerance
            v, f = v[f].reshape(-1, 3), np.arange(3 * len(f)).reshape(-1, 3)
            v = v + rng.normal(scale=1e-9, size=v.shape)
        elif name == "weft_0":  # one flipped triangle
            f = f.copy()
            f[len(f) // 3] = f[len(f) // 3][::-1]
        elif name == "warp_1":  # a tiny hole: one side triangle missing
            f = np.delete(f, len(f) // 2, axis=0)
        elif name == "weft_1":  # open ends on the domain boundary (y = 0 and y = y1)
            centres = v[f].mean(axis=1)
            on_end = (np.abs(centres[:, 1] - box[0, 1]) < 1e-9) | (np.abs(centres[:, 1] - box[1, 1]) < 1e-9)
            f = f[~on_end]
        _write_stl(out / "tows" / f"{name}.stl", v, f)


def make_sections(rng: np.random.Generator) -> None:
    """Write sections/tows/warp_*.json and weft_*.csv."""
    out = HERE / "sections" / "tows"
    out.mkdir(parents=True, exist_ok=True)
    for spec in generator_specs(GEOMETRY):
        path = np.asarray(spec["path"])
        _, u, v = rmf_frames(path, np.asarray(spec["up"]))
        rings = []
        for k in range(len(path)):
            n = int(rng.integers(14, 23))
            uv = section(spec["section"], spec["a"], spec["b"], n)
            ring = path[k] + uv[:, :1] * u[k] + uv[:, 1:] * v[k]
            ring = np.roll(ring, int(rng.integers(n)), axis=0)
            rings.append(ring[::-1] if k % 2 else ring)
        if spec["role"] == "warp":
            doc = {"units": "mm", "sections": [r.round(6).tolist() for r in rings]}
            (out / f"{spec['name']}.json").write_text(json.dumps(doc, separators=(",", ":")) + "\n")
        else:
            lines = ["# units: mm", "section,x,y,z"]
            for k, ring in enumerate(rings):
                lines += [f"{k},{x:.6f},{y:.6f},{z:.6f}" for x, y, z in ring]
            (out / f"{spec['name']}.csv").write_text("\n".join(lines) + "\n")


def main() -> None:
    """Write every example with a fixed seed (the outputs are reproducible)."""
    rng = np.random.default_rng(20261212)
    make_surfaces(rng)
    make_sections(rng)


if __name__ == "__main__":
    main()
