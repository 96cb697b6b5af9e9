"""wovenflow: from fabric tow geometry to a finite element model for mesoscale PDA (CompDam).

The public entry points are :func:`run`, :func:`sweep` and :func:`load_workflow`; the command line is ``wovenflow``.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

__all__ = ["__version__", "load_workflow", "run", "sweep"]


def load_workflow(path: Any, overrides: Any = None) -> Any:
    """Load and validate a workflow YAML file; return the frozen :class:`~wovenflow.config.Workflow`."""
    from wovenflow.config.loading import load_workflow as _load

    return _load(path, overrides=overrides)


def run(workflow: Any, **kwargs: Any) -> dict[str, Any]:
    """Run a workflow (path or model) and return its run record; see :func:`wovenflow.api.run`."""
    from wovenflow.api import run as _run

    return _run(workflow, **kwargs)


def sweep(workflow: Any, vary: Any, **kwargs: Any) -> list[dict[str, Any]]:
    """Run every combination of ``vary`` (dotted key -> values); see :func:`wovenflow.api.sweep`."""
    from wovenflow.api import sweep as _sweep

    return _sweep(workflow, vary, **kwargs)
