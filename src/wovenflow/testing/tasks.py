"""Task functions for scheduler tests; importable by the spawned workers of the processes scheduler."""

from __future__ import annotations

import os
import time

__all__ = ["fail_with", "sleep_then_pid", "sleep_then_touch"]


def sleep_then_pid(name: str, seconds: float) -> tuple[str, int, float, float]:
    """Sleep ``seconds``; return ``(name, worker pid, start, end)`` with start and end in epoch seconds."""
    start = time.time()
    time.sleep(seconds)
    return name, os.getpid(), start, time.time()


def sleep_then_touch(path: str, seconds: float) -> str:
    """Sleep ``seconds``, then create the file ``path``; return it."""
    time.sleep(seconds)
    with open(path, "w", encoding="utf-8") as handle:
        handle.write("done\n")
    return path


def fail_with(message: str) -> None:
    """Raise ``ValueError(message)`` at once."""
    raise ValueError(message)
