"""Load a workflow YAML file into the frozen :class:`~wovenflow.config.models.Workflow`.

Errors name the file, the field (dotted path) and the bad value, as :class:`wovenflow.errors.InputError`.
Overrides (``--set tows.fiber_element_size=0.3``) are applied to the raw mapping before validation, the
value parsed as YAML (so ``0.3`` is a number, ``[1, 2]`` a list, ``true`` a bool).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from wovenflow.config.models import Workflow
from wovenflow.errors import InputError

__all__ = ["apply_overrides", "load_workflow", "load_workflow_file", "parse_override", "validate_mapping"]


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``dotted.key=value`` and parse the value as YAML."""
    if "=" not in text:
        raise InputError(f"override {text!r} must look like dotted.key=value", field=text)
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise InputError(f"override {text!r} has an empty key part", field=key)
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError as exc:
        raise InputError(f"value {raw!r} is not valid YAML: {exc}", field=key) from None
    return key, value


def apply_overrides(raw: Mapping[str, Any], overrides: Iterable[str | tuple[str, Any]]) -> dict[str, Any]:
    """Return a deep copy of ``raw`` with each ``dotted.key=value`` override set."""
    result: dict[str, Any] = _deep_copy(raw)
    for item in overrides:
        key, value = parse_override(item) if isinstance(item, str) else item
        node: dict[str, Any] = result
        parts = key.split(".")
        for part in parts[:-1]:
            child = node.get(part)
            if child is None:
                child = {}
                node[part] = child
            if not isinstance(child, dict):
                raise InputError(f"cannot set {key}: {part} is not a section", field=key)
            node = child
        node[parts[-1]] = value
    return result


def _deep_copy(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _deep_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    return value


def validate_mapping(raw: Mapping[str, Any], file: Path | str | None = None) -> Workflow:
    """Validate a raw mapping; on failure raise one :class:`InputError` listing every bad field."""
    try:
        return Workflow.model_validate(raw)
    except ValidationError as exc:
        problems = []
        first_field = None
        for error in exc.errors():
            loc = ".".join(str(p) for p in error["loc"] if not isinstance(p, int) or True)
            first_field = first_field or loc
            value = error.get("input")
            shown = "" if isinstance(value, Mapping) else f" (got {value!r})"
            problems.append(f"{loc or '<top>'}: {error['msg']}{shown}")
        raise InputError("invalid workflow: " + "; ".join(problems), file=file, field=first_field) from None


def load_workflow_file(
    path: Path | str, overrides: Iterable[str | tuple[str, Any]] | None = None
) -> tuple[Workflow, Path, dict[str, Any]]:
    """Read, override and validate a workflow file.

    Returns ``(workflow, base_dir, raw)``: the model, the folder relative paths are resolved against (the
    file's folder) and the raw mapping after overrides.
    """
    file = Path(path)
    if not file.is_file():
        raise InputError("workflow file not found", file=file)
    try:
        raw = yaml.safe_load(file.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise InputError(f"not a valid YAML file: {exc}", file=file) from None
    if not isinstance(raw, Mapping):
        raise InputError(f"a workflow must be a YAML mapping, got {type(raw).__name__}", file=file)
    raw = apply_overrides(raw, overrides or ())
    return validate_mapping(raw, file), file.resolve().parent, raw


def load_workflow(path: Path | str, overrides: Iterable[str | tuple[str, Any]] | None = None) -> Workflow:
    """Load and validate a workflow file; return the frozen model."""
    return load_workflow_file(path, overrides)[0]
