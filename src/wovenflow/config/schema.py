"""Export the JSON Schemas of the workflow, the artifact manifest and the run record to ``data_schemas/``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from wovenflow.config.models import Workflow
from wovenflow.config.records import ArtifactManifest, RunEvent, RunRecord

__all__ = ["SCHEMAS", "render_schemas", "stale_schemas", "write_schemas"]

#: File name -> model whose schema it holds.
SCHEMAS: dict[str, Any] = {
    "workflow.schema.json": Workflow,
    "manifest.schema.json": ArtifactManifest,
    "run.schema.json": RunRecord,
    "run_event.schema.json": RunEvent,
}


def render_schemas() -> dict[str, str]:
    """File name -> schema text (sorted keys, 2-space indent, trailing newline)."""
    out = {}
    for name, model in SCHEMAS.items():
        schema = model.model_json_schema()
        schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
        schema["$id"] = f"wovenflow/{name}"
        out[name] = json.dumps(schema, indent=2, sort_keys=True) + "\n"
    return out


def write_schemas(folder: Path) -> list[Path]:
    """Write every schema into ``folder``; return the paths written."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in render_schemas().items():
        path = folder / name
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written


def stale_schemas(folder: Path) -> list[str]:
    """Names of schema files in ``folder`` that are missing or differ from the models."""
    stale = []
    for name, text in render_schemas().items():
        path = folder / name
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            stale.append(name)
    return stale
