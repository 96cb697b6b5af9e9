"""The one task function every node runs in a worker: load inputs, call the stage, commit the result.

Tasks pass keys, not arrays: each task reads its inputs from the store and returns its own key (or a
failure marker under ``keep_going``). Caching and event recording wrap the stage call; the stage itself
knows nothing of them.
"""

from __future__ import annotations

import importlib
import signal
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Mapping
from contextlib import contextmanager
from typing import Any

from wovenflow.data.payload import decode, encode
from wovenflow.errors import WovenflowError
from wovenflow.runtime.store import ArtifactStore

__all__ = ["FAILED", "execute_node", "resolve"]

#: Key of the marker dict a failed or skipped node returns under keep_going.
FAILED = "__wovenflow_failed__"

_STORES: dict[str, ArtifactStore] = {}


def _store(root: str) -> ArtifactStore:
    store = _STORES.get(root)
    if store is None:
        store = _STORES[root] = ArtifactStore(root)
    return store


def resolve(path: str) -> Callable[..., Any]:
    """Import ``"module:function"``."""
    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)  # type: ignore[no-any-return]


class TaskTimeout(WovenflowError):
    """A task ran longer than ``runtime.task_timeout``."""


@contextmanager
def _deadline(seconds: float | None, label: str) -> Any:
    usable = seconds and threading.current_thread() is threading.main_thread() and hasattr(signal, "SIGALRM")
    if not usable:
        yield
        return

    def _raise(signum: int, frame: Any) -> None:
        raise TaskTimeout(f"node {label} exceeded runtime.task_timeout = {seconds} s")

    previous = signal.signal(signal.SIGALRM, _raise)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))  # type: ignore[arg-type]
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def execute_node(
    store_root: str,
    run_id: str,
    node: Mapping[str, Any],
    options: Mapping[str, Any],
    *upstream: Any,
) -> Any:
    """Run one node; return its key, or a failure marker dict when ``options["keep_going"]``.

    ``upstream`` are the results of the nodes this one depends on within the same run (keys or failure
    markers); they order the graph, the data itself is read from the store.
    """
    store = _store(store_root)
    label, stage, key = node["label"], node["stage"], node["key"]
    base = {"run_id": run_id, "node": label, "stage": stage, "key": key, "tow": node.get("tow")}
    failed_up = [u for u in upstream if isinstance(u, Mapping) and FAILED in u]
    if failed_up:
        store.record_event(run_id, {**base, "event": "skipped", "why": f"upstream {failed_up[0][FAILED]} failed"})
        return {FAILED: failed_up[0][FAILED], "skipped": label}
    if store.has(stage, key):  # another run committed it meanwhile
        store.record_event(run_id, {**base, "event": "hit", "why": "committed by a concurrent run"})
        return key
    store.record_event(run_id, {**base, "event": "started"})
    start = time.perf_counter()
    try:
        with _deadline(options.get("task_timeout"), label):
            func = resolve(node["func"])  # first: importing the stage registers its container types
            inputs = {
                name: [decode(*store.read(s, k)) for s, k in entries] for name, entries in node["inputs"].items()
            }
            with tempfile.TemporaryDirectory(prefix=f"wf-{stage}-") as scratch:
                context = {"scratch_dir": scratch, "label": label, "tow": node.get("tow"), "files": dict(node.get("files", {}))}
                result = func(inputs, node["params"], context)
            arrays, attrs = encode(result)
            seconds = time.perf_counter() - start
            outcome = store.commit(stage, key, arrays, attrs, {**node["manifest"], "seconds": seconds})
    except Exception as exc:
        seconds = time.perf_counter() - start
        message = str(exc) if isinstance(exc, WovenflowError) else f"{type(exc).__name__}: {exc}"
        store.record_event(
            run_id,
            {**base, "event": "failed", "why": message, "seconds": seconds, "error_type": type(exc).__name__,
             "traceback": traceback.format_exc(limit=20)},
        )
        if options.get("keep_going"):
            return {FAILED: label, "error": message, "error_type": type(exc).__name__}
        raise
    store.record_event(run_id, {**base, "event": str(outcome), "seconds": seconds})
    return key
