"""Every source file a stage's code imports is covered by that stage's key (no stale cache after an edit)."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from wovenflow.pipeline import STAGES

TASKS = Path(__file__).resolve().parents[2] / "src" / "wovenflow" / "pipeline_tasks.py"
#: Imported by every stage but with no effect on results (messages only).
NEUTRAL = {"wovenflow", "wovenflow.errors", "wovenflow.engines", "wovenflow.graphspec"}


def _entry_modules(stage: str) -> list[str]:
    """The wovenflow modules ``run_<stage>`` in pipeline_tasks imports."""
    tree = ast.parse(TASKS.read_text())
    func = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == f"run_{stage}")
    return sorted({n.module for n in ast.walk(func) if isinstance(n, ast.ImportFrom) and n.module and n.module.startswith("wovenflow")})


def _covered(module: str, sources: tuple[str, ...]) -> bool:
    return any(module == s or module.startswith(s + ".") for s in sources)


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_stage_key_covers_every_module_its_code_imports(stage: str) -> None:
    entries = _entry_modules(stage)
    assert entries, f"run_{stage} imports no stage module"
    code = (
        "import json, sys\n"
        + "".join(f"import {m}\n" for m in entries)
        + "import wovenflow.pipeline_tasks\n"
        + "print(json.dumps(sorted(m for m in sys.modules if m.startswith('wovenflow'))))\n"
    )
    loaded = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)
    sources = STAGES[stage].sources
    # modules the front loads anyway to import pipeline_tasks (config and wiring) are not stage code
    front = {"wovenflow.pipeline_tasks", "wovenflow.data"}
    missing = [m for m in loaded if m not in NEUTRAL and not _covered(m, sources) and not _covered(m, tuple(front))]
    assert not missing, f"stage {stage}: key does not cover {missing}"
