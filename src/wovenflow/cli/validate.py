"""``wovenflow validate``: load the geometry (phase 1, cached like any run) and tabulate it per tow."""

from __future__ import annotations

import os
from collections.abc import Iterable
from typing import Any

from wovenflow import api
from wovenflow.data import decode
from wovenflow.runtime.store import ArtifactStore


def geometry_table(
    workflow: str | os.PathLike[str], *, store: str | None = None, overrides: Iterable[str] | None = None
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Rows of the per-tow table and the domain summary."""
    from wovenflow.geometry.checks import domain_summary, tow_table

    record = api.run(workflow, store=store, overrides=overrides, scheduler="threads", phases=1, out=os.devnull)
    store_obj = ArtifactStore(record["store"])
    located = store_obj.refs().get(record["workflow"], [])
    by_label = {e[2]: (e[0], e[1]) for e in located}
    tows = [decode(*store_obj.read(*v)) for k, v in sorted(by_label.items()) if k.startswith("tow_surface[")]
    domain = decode(*store_obj.read(*by_label["domain"]))
    neighbours = decode(*store_obj.read(*by_label["neighbours"]))
    rows = tow_table(tows, domain, neighbours)
    return rows, domain_summary(tows, domain)
