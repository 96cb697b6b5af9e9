"""Cache keys: BLAKE2b over our own canonical JSON (DESIGN.md §4).

Never ``dask.base.tokenize``, ``hash()`` or pickle bytes: those change with the installed hash library,
miss edits of function bodies, or follow ``PYTHONHASHSEED``. A key covers the key-schema salt, the stage
name and version, a digest of the stage's source files, the versions of the engines it declares, its own
config slice, the content digests of the artifacts it reads (not their keys: early cutoff) and of its source files. Keys are 64 hex characters.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import json
import math
from collections.abc import Iterable, Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "KEY_SALT",
    "array_digest",
    "canonical_json",
    "digest_bytes",
    "engine_versions",
    "file_digest",
    "node_key",
    "source_digest",
]

#: Bump to invalidate every key at once (a change of this recipe).
KEY_SALT = "wovenflow-key-v1"


def digest_bytes(data: bytes) -> str:
    """64-hex BLAKE2b-256 of ``data``."""
    return hashlib.blake2b(data, digest_size=32).hexdigest()


def array_digest(array: np.ndarray) -> str:
    """Digest of an array's values, independent of memory order: dtype + shape + C-order LE bytes."""
    a = np.asarray(array)
    if a.dtype.hasobject:
        raise TypeError("object arrays cannot be hashed canonically")
    little = np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("<"))
    h = hashlib.blake2b(digest_size=32)
    h.update(f"{little.dtype.str}|{list(a.shape)}|".encode())
    # the array's own buffer (C order): no copy of a large array's bytes, same digest as ``tobytes()``
    h.update(little.data.cast("B") if little.size else b"")
    return h.hexdigest()


def _canonical(value: Any, where: str) -> Any:
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        if not math.isfinite(f):
            raise ValueError(f"cannot key a non-finite number at {where or '<root>'}: {f}")
        return int(f) if f.is_integer() and abs(f) < 2**53 else f
    if isinstance(value, np.ndarray):
        return {"__array__": array_digest(value), "dtype": value.dtype.str, "shape": list(value.shape)}
    if isinstance(value, Mapping):
        return {str(k): _canonical(v, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, (set, frozenset)):
        items = [_canonical(v, where) for v in value]
        return sorted(items, key=lambda v: json.dumps(v, sort_keys=True))
    if isinstance(value, (list, tuple)):
        return [_canonical(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot key a value of type {type(value).__name__} at {where or '<root>'}")


def canonical_json(value: Any) -> bytes:
    """Canonical JSON bytes: sorted keys, no whitespace, no NaN/inf, sets sorted, arrays by digest.

    Floats that are whole numbers are written as integers so ``1`` and ``1.0`` key alike (YAML and
    pydantic may give either for the same setting).
    """
    return json.dumps(
        _canonical(value, ""), sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False
    ).encode("ascii")


def file_digest(path: Path | str, chunk: int = 1 << 20) -> str:
    """BLAKE2b of a file's content, streamed."""
    h = hashlib.blake2b(digest_size=32)
    with open(path, "rb") as handle:
        while block := handle.read(chunk):
            h.update(block)
    return h.hexdigest()


@lru_cache(maxsize=256)
def source_digest(packages: tuple[str, ...]) -> str:
    """Digest of the ``.py`` sources of the given modules or packages (path relative to the package).

    A package contributes every ``.py`` file below it, sorted; editing any of them changes the digest, so
    a forgotten version bump cannot serve stale results.
    """
    h = hashlib.blake2b(digest_size=32)
    for name in sorted(set(packages)):
        spec = importlib.util.find_spec(name)
        if spec is None:
            raise ModuleNotFoundError(f"cannot find module {name} to digest its source")
        if spec.submodule_search_locations:
            files = sorted(
                p for root in spec.submodule_search_locations for p in Path(root).rglob("*.py")
            )
            base = Path(next(iter(spec.submodule_search_locations)))
        elif spec.origin:
            files = [Path(spec.origin)]
            base = Path(spec.origin).parent
        else:  # pragma: no cover - namespace oddities
            raise ModuleNotFoundError(f"module {name} has no source files")
        for file in files:
            h.update(f"{name}:{file.relative_to(base).as_posix()}\n".encode())
            h.update(file.read_bytes())
    return h.hexdigest()


@lru_cache(maxsize=64)
def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "absent"


def engine_versions(engines: Iterable[str]) -> dict[str, str]:
    """Installed versions of the named distributions (``"absent"`` when not installed)."""
    return {name: _version(name) for name in sorted(set(engines))}


def node_key(
    *,
    stage: str,
    version: int,
    source: str,
    engines: Mapping[str, str],
    params: Any,
    inputs: Mapping[str, Iterable[str]],
    files: Mapping[str, str] | None = None,
) -> str:
    """The store key of one node: BLAKE2b of the canonical JSON of its recipe.

    ``inputs`` maps an input name to the ordered keys it reads; ``files`` maps a logical file name to the
    digest of its content.
    """
    recipe = {
        "salt": KEY_SALT,
        "stage": stage,
        "version": int(version),
        "source": source,
        "engines": dict(engines),
        "params": params,
        "inputs": {name: list(keys) for name, keys in inputs.items()},
        "files": dict(files or {}),
    }
    return digest_bytes(canonical_json(recipe))
