"""Task functions for scheduler tests; importable by the spawned workers of the processes scheduler."""

from __future__ import annotations

import os
import time

__all__ = ["sleep_then_pid"]


def sleep_then_pid(name: str, seconds: float) -> tuple[str, int, float, float]:
    """Sleep ``seconds``; return ``(name, worker pid, start, end)`` with start and end in epoch seconds."""
    start = time.time()
    time.sleep(seconds)
    return name, os.getpid(), start, time.time()
