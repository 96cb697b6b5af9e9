"""Shared pytest setup: strict invariant checks on, no display needed."""

import os

os.environ.setdefault("WOVENFLOW_STRICT", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

from hypothesis import settings

# The same examples on every run, so that CI is reproducible; HYPOTHESIS_PROFILE=explore draws new ones
# (run it now and then, and pin what it finds with @example or a test of its own).
settings.register_profile("reproducible", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "reproducible"))
