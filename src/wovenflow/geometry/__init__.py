"""Fabric geometry: tow sources (surface files, section series, TexGen, built-in weaves) to tow surfaces.

The pipeline calls :func:`plan_tow_sources` on the client, then :func:`load_domain`,
:func:`load_tow_surface` per tow, :func:`neighbour_graph` and :func:`tow_table`.
"""

from wovenflow.geometry.checks import domain_summary, tow_table
from wovenflow.geometry.neighbours import neighbour_graph
from wovenflow.geometry.sources import TowSource, load_domain, load_tow_surface, plan_tow_sources

__all__ = [
    "TowSource",
    "domain_summary",
    "load_domain",
    "load_tow_surface",
    "neighbour_graph",
    "plan_tow_sources",
    "tow_table",
]
