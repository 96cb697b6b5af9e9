"""Terminal rendering: the live per-stage progress table and result tables (rich, to stderr)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from rich.console import Console
from rich.live import Live
from rich.table import Table
from rich.text import Text

__all__ = ["LiveProgress", "print_table", "stderr"]

stderr = Console(stderr=True)


def _progress_table(snapshot: Mapping[str, Mapping[str, int]]) -> Table:
    table = Table(title="wovenflow", show_edge=False)
    for column in ("stage", "done", "cached", "running", "failed", "total"):
        table.add_column(column, justify="left" if column == "stage" else "right")
    for stage, row in snapshot.items():
        table.add_row(stage, str(row["done"]), str(row["cached"]), str(row["running"]), str(row["failed"]), str(row["total"]))
    return table


class LiveProgress:
    """Context manager whose ``update(snapshot)`` redraws a per-stage table (done / cached / running)."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self._merged: dict[str, dict[str, int]] = {}
        self._live: Live | None = None

    def __enter__(self) -> LiveProgress:
        if self.enabled:
            self._live = Live(_progress_table({}), console=stderr, refresh_per_second=4, transient=False)
            self._live.__enter__()
        return self

    def update(self, snapshot: Mapping[str, Mapping[str, int]]) -> None:
        """Merge a phase's snapshot and redraw."""
        for stage, row in snapshot.items():
            self._merged[stage] = dict(row)
        if self._live is not None:
            self._live.update(_progress_table(self._merged))

    def __exit__(self, *exc: object) -> None:
        if self._live is not None:
            self._live.__exit__(None, None, None)


def print_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str], title: str = "") -> None:
    """Print rows as a table on stderr."""
    table = Table(title=title or None, show_edge=False)
    for column in columns:
        table.add_column(column)
    for row in rows:
        table.add_row(*[_fmt(row.get(c, "")) for c in columns])
    stderr.print(table)


def _fmt(value: Any) -> Text:
    """Plain text (labels like ``touch[warp_0]`` are not rich markup)."""
    if isinstance(value, float):
        return Text(f"{value:.4g}")
    return Text(str(value))
