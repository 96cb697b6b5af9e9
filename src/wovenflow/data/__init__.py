"""Frozen containers that flow between the pipeline stages.

Every container is a frozen dataclass whose array fields are read-only numpy arrays with the dtype and
shape given in its docstring; a transform returns a new object (``with_*`` methods). Each registers itself
in :mod:`wovenflow.data.payload` so the store can write and read it without knowing what it holds.
"""

from wovenflow.data.contact import TowTouch
from wovenflow.data.files import FileBundle
from wovenflow.data.matrix import MatrixMesh
from wovenflow.data.model import AssembledModel
from wovenflow.data.neighbours import NeighbourGraph
from wovenflow.data.payload import ARTIFACT_TYPES, decode, encode
from wovenflow.data.profiles import TowProfiles
from wovenflow.data.skins import TowSkins
from wovenflow.data.surfaces import DomainSurface, TowSurface
from wovenflow.data.towmesh import TowMesh

__all__ = [
    "ARTIFACT_TYPES",
    "AssembledModel",
    "DomainSurface",
    "FileBundle",
    "MatrixMesh",
    "NeighbourGraph",
    "TowMesh",
    "TowProfiles",
    "TowSkins",
    "TowSurface",
    "TowTouch",
    "decode",
    "encode",
]
