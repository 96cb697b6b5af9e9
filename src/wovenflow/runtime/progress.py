"""Live progress that works under every scheduler: workers write events to the store, the client polls.

dask's local ``ProgressBar`` is silent under distributed; events in the store are seen from any process.
The poller hands a snapshot ``{stage: {"total", "cached", "done", "running", "failed"}}`` to a callback;
rendering is the front's job.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from wovenflow.runtime.graph import Plan
from wovenflow.runtime.store import ArtifactStore

__all__ = ["ProgressPoller", "snapshot"]

Snapshot = dict[str, dict[str, int]]


def snapshot(plan: Plan, events: Sequence[Mapping[str, Any]]) -> Snapshot:
    """Per-stage counts from the plan and the events recorded so far."""
    table: Snapshot = {}
    for node in plan.nodes:
        row = table.setdefault(node.stage, {"total": 0, "cached": 0, "done": 0, "running": 0, "failed": 0})
        row["total"] += 1
        row["cached"] += int(node.cached)
    labels = {node.label for node in plan.nodes}
    started: dict[str, str] = {}
    finished: set[str] = set()
    for event in events:
        stage, label, kind = event.get("stage", ""), event.get("node", ""), event.get("event")
        if stage not in table or label not in labels:
            continue
        if kind == "started":
            started[label] = stage
        elif kind in ("computed", "lost_race", "hit"):
            table[stage]["done"] += 1
            finished.add(label)
        elif kind in ("failed", "skipped"):
            table[stage]["failed"] += 1
            finished.add(label)
    for label, stage in started.items():
        if label not in finished:
            table[stage]["running"] += 1
    return table


class ProgressPoller:
    """Poll a live run's events every ``interval`` seconds and call ``callback(snapshot)``."""

    def __init__(self, store: ArtifactStore, run_id: str, plan: Plan, callback: Callable[[Snapshot], None], interval: float = 0.5) -> None:
        self._store, self._run_id, self._plan, self._callback = store, run_id, plan, callback
        self._interval = interval
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="wovenflow-progress", daemon=True)

    def _loop(self) -> None:
        while not self._stop.wait(self._interval):
            self.poll()

    def poll(self) -> Snapshot:
        """Take one snapshot now and hand it to the callback."""
        snap = snapshot(self._plan, self._store.run_events(self._run_id))
        self._callback(snap)
        return snap

    def __enter__(self) -> ProgressPoller:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        self.poll()
