"""Workflow configuration: frozen pydantic models, YAML loading with clear errors, schema export."""

from wovenflow.config.loading import apply_overrides, load_workflow, load_workflow_file
from wovenflow.config.models import Workflow

__all__ = ["Workflow", "apply_overrides", "load_workflow", "load_workflow_file"]
