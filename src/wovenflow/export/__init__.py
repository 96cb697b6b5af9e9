"""Stage ``export``: the Abaqus/CompDam deck, the CalculiX check deck, the VTU view, the summary, verification."""

from wovenflow.export.files import export_files
from wovenflow.export.verify import summary_table, verify_with_calculix

__all__ = ["export_files", "summary_table", "verify_with_calculix"]
