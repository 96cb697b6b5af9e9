"""Shared fixtures: a small plain weave run on a session store."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PLAIN = ROOT / "workflows" / "plain_weave.yaml"
#: Coarse settings so each full run takes seconds.
FAST = ["matrix.edge_length=0.5", "matrix.epsilon=0.002", "tows.fiber_element_size=0.4", "tows.perimeter_seeds=16"]


@pytest.fixture(scope="session")
def session_store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("store")


@pytest.fixture(scope="session")
def baseline(session_store: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    import wovenflow

    out = tmp_path_factory.mktemp("out")
    return wovenflow.run(PLAIN, store=session_store, out=out, scheduler="sync", overrides=FAST)
