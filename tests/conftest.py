"""Shared pytest setup: strict invariant checks on, no display needed."""

import os

os.environ.setdefault("WOVENFLOW_STRICT", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
