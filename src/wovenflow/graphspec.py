"""What the pipeline asks the runtime to run: stage declarations and node requests (plain data).

The wiring (:mod:`wovenflow.pipeline`) describes nodes with these frozen records; the runtime turns them
into keyed dask tasks. Neither side needs the other's internals: a node names its stage function by an
import path (``"wovenflow.pipeline_tasks:run_tow_mesh"``) that the worker resolves.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["NodeRequest", "StageSpec"]


@dataclass(frozen=True)
class StageSpec:
    """A pipeline stage.

    Attributes
    ----------
    name : str
        Stage name, also the store folder (``cas/<name>/``).
    version : int
        Bump when the stage's output changes meaning; the key also covers the source digest.
    sources : tuple of str
        Modules/packages whose source files are digested into every key of this stage.
    engines : tuple of str
        Distributions whose installed versions are keyed (``"pytetwild"``, ``"manifold3d"`` ...).
    func : str
        ``"module:function"`` called in the worker as ``func(inputs, params, context)``, where ``inputs``
        maps each input name to the list of decoded upstream artifacts and ``context`` holds
        ``scratch_dir`` (a per-task temporary folder) and ``label``; returns a registered container.
    per_tow : bool
        One node per tow (True) or a global node.

    """

    name: str
    version: int
    sources: tuple[str, ...]
    engines: tuple[str, ...]
    func: str
    per_tow: bool = True


@dataclass(frozen=True)
class NodeRequest:
    """One node to run (or find cached).

    Attributes
    ----------
    stage : StageSpec
    label : str
        Unique, human-readable node name, e.g. ``tow_mesh[warp_0]``.
    params : Mapping
        The config slice the stage reads (JSON-able); part of the key.
    inputs : Mapping[str, tuple[str, ...]]
        Input name -> labels of the upstream nodes, in order.
    files : Mapping[str, str]
        Logical name -> path of an input file whose content digest enters the key.
    tow : str or None
        The tow this node belongs to (None for global nodes).

    """

    stage: StageSpec
    label: str
    params: Mapping[str, Any]
    inputs: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    files: Mapping[str, str] = field(default_factory=dict)
    tow: str | None = None
