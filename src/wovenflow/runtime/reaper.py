"""The hard deadline of tasks in worker processes: a tiny separate process that kills its parent.

A watchdog *thread* cannot stop an engine that holds the GIL inside one long C call (pytetwild and
manifold3d do): the thread never gets to run. The reaper is a separate process (started once per worker
process, on the first armed task), so it needs no GIL: :func:`arm` tells it a deadline and the files to
write when it passes (the task's timeout marker and failure event, so the scheduler's retry fails at once
with a clear :class:`~wovenflow.runtime.execute.TaskTimeout`); :func:`disarm` cancels it. At the deadline
it writes those files, unless the marker already exists, and sends ``SIGKILL`` to its parent. It exits
when its parent does (end of its stdin).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from collections.abc import Mapping

__all__ = ["arm", "disarm"]

_CODE = r"""
import json, os, select, signal, sys, time
parent, fd, buffer, armed = int(sys.argv[1]), sys.stdin.fileno(), b"", {}
while True:
    wait = max(0.0, min(d for d, _, _ in armed.values()) - time.time()) if armed else None
    ready, _, _ = select.select([fd], [], [], wait)
    if ready:
        chunk = os.read(fd, 65536)
        if not chunk:
            sys.exit(0)
        buffer += chunk
        while b"\n" in buffer:
            line, buffer = buffer.split(b"\n", 1)
            msg = json.loads(line)
            if msg["op"] == "arm":
                armed[msg["token"]] = (time.time() + msg["seconds"], msg["marker"], msg["files"])
            else:
                armed.pop(msg["token"], None)
        continue
    for token, (deadline, marker, files) in list(armed.items()):
        if deadline <= time.time():
            try:
                if marker and not os.path.exists(marker):
                    for path, text in files.items():
                        os.makedirs(os.path.dirname(path), exist_ok=True)
                        with open(path + ".part", "w", encoding="utf-8") as handle:
                            handle.write(text)
                        os.replace(path + ".part", path)
            finally:
                os.kill(parent, signal.SIGKILL)
                sys.exit(0)
"""

_LOCK = threading.Lock()
_PROC: subprocess.Popen[bytes] | None = None


def _send(message: Mapping[str, object]) -> bool:
    global _PROC
    with _LOCK:
        try:
            if _PROC is None or _PROC.poll() is not None:
                _PROC = subprocess.Popen([sys.executable, "-c", _CODE, str(os.getpid())], stdin=subprocess.PIPE,
                                         close_fds=True, start_new_session=True)
            assert _PROC.stdin is not None
            _PROC.stdin.write((json.dumps(message) + "\n").encode())
            _PROC.stdin.flush()
        except (OSError, ValueError):
            return False
    return True


def arm(token: str, seconds: float, marker: str | None = None, files: Mapping[str, str] | None = None) -> bool:
    """Kill this process in ``seconds`` unless :func:`disarm` is called; False if no reaper could start.

    ``files`` (path -> text) are written first, unless ``marker`` exists by then.
    """
    return _send({"op": "arm", "token": token, "seconds": float(seconds), "marker": marker, "files": dict(files or {})})


def disarm(token: str) -> None:
    """Cancel the deadline ``token``."""
    _send({"op": "disarm", "token": token})
