"""``python -m wovenflow``."""

from wovenflow.cli.main import entry

entry()
