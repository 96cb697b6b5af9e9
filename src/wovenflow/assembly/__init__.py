"""Stage ``assembly``: cohesive layers, ties and boundary sets -> :class:`~wovenflow.data.model.AssembledModel`."""

from wovenflow.assembly.model import assemble

__all__ = ["assemble"]
