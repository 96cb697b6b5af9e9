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
        raise InputError(f"value {raw!r} is not valid YAML: {_yaml_problem(exc)}", field=key) from None
    return key, value


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """One line: what the YAML parser found and where (1-based line and column)."""
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    mark = getattr(exc, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return f"{where}{problem}"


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
        errors = [(_user_loc(raw, error["loc"]), error) for error in exc.errors()]
        specific = {loc for loc, error in errors if not str(error["type"]).endswith("_type")}
        problems: list[str] = []
        first_field = None
        for loc, error in errors:
            if loc in specific and str(error["type"]).endswith("_type"):
                continue  # a union member that does not apply (e.g. "not a string" for a box domain)
            first_field = first_field or loc
            value = error.get("input")
            shown = "" if isinstance(value, Mapping) else f" (got {value!r})"
            line = f"{loc or '<top>'}: {error['msg']}{shown}".replace("\n", "\\n")
            if line not in problems:
                problems.append(line)
        raise InputError("invalid workflow: " + "; ".join(problems), file=file, field=first_field) from None


def _user_loc(raw: Any, loc: Iterable[int | str]) -> str:
    """The dotted path of an error as the user wrote it: pydantic's union-member tags are dropped."""
    parts: list[str] = []
    node = raw
    for part in loc:
        inside_mapping = isinstance(node, Mapping) and part in node
        inside_list = isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        if inside_mapping or inside_list:
            node = node[part]  # type: ignore[index]
        elif _is_tag(str(part)):
            continue
        else:
            node = None  # a missing or unknown key: keep its name, nothing below it exists
        text = str(part)
        parts.append(text if text.isprintable() and text.strip() == text and text else repr(text))
    return ".".join(parts)


def _is_tag(part: str) -> bool:
    return part in ("str", "int", "float", "bool", "list", "dict", "none") or "[" in part or "-" in part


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
    except yaml.YAMLError as exc:
        raise InputError(f"not a valid YAML file: {_yaml_problem(exc)}", file=file) from None
    except (UnicodeDecodeError, OSError) as exc:
        raise InputError(f"cannot read the workflow file: {exc}", file=file) from None
    if not isinstance(raw, Mapping):
        raise InputError(f"a workflow must be a YAML mapping, got {type(raw).__name__}", file=file)
    raw = apply_overrides(raw, overrides or ())
    return validate_mapping(raw, file), file.resolve().parent, raw


def load_workflow(path: Path | str, overrides: Iterable[str | tuple[str, Any]] | None = None) -> Workflow:
    """Load and validate a workflow file; return the frozen model."""
    return load_workflow_file(path, overrides)[0]
