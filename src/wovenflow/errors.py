"""Error types of wovenflow.

Library code raises these; only :mod:`wovenflow.cli` turns them into a message and an exit code.

Hierarchy::

    WovenflowError
    ├── InputError(ValueError)   bad user input: carries ``file``, ``tow``, ``field`` and ``what``
    ├── GeometryError            geometry that cannot be processed (carries ``tow`` and ``what``)
    ├── MeshQualityError         a mesh that breaks an invariant (inverted element, open boundary)
    ├── EngineError              a missing or failing external engine (pytetwild, manifold3d, ccx)
    └── StoreError               the artifact store is unreadable, corrupt or not writable
"""

from __future__ import annotations

__all__ = [
    "EngineError",
    "GeometryError",
    "InputError",
    "MeshQualityError",
    "StoreError",
    "WovenflowError",
]


def _restore(cls: type, args: tuple[object, ...], state: dict[str, object]) -> Exception:
    error = Exception.__new__(cls)
    error.args = args
    error.__dict__.update(state)
    return error  # type: ignore[no-any-return]


class WovenflowError(Exception):
    """Base class of every error wovenflow raises on purpose (picklable across processes)."""

    def __reduce__(self) -> tuple[object, ...]:
        return (_restore, (type(self), self.args, dict(self.__dict__)))


def _compose(what: str, **where: object) -> str:
    parts = [f"{key} {value!s}" for key, value in where.items() if value not in (None, "")]
    return f"{', '.join(parts)}: {what}" if parts else what


class InputError(WovenflowError, ValueError):
    """Bad input from the user: a file, a tow or a workflow field that cannot be used.

    Attributes
    ----------
    file, tow, field : str or None
        Where the problem is; any may be ``None``.
    what : str
        What is wrong, in words a user understands.

    """

    def __init__(
        self,
        what: str,
        *,
        file: object | None = None,
        tow: str | None = None,
        field: str | None = None,
    ) -> None:
        self.what = what
        self.file = None if file is None else str(file)
        self.tow = tow
        self.field = field
        super().__init__(_compose(what, file=self.file, tow=tow, field=field))


class GeometryError(WovenflowError):
    """Geometry that a stage cannot process (e.g. a profile plane that misses the tow)."""

    def __init__(self, what: str, *, tow: str | None = None, where: str | None = None) -> None:
        self.what = what
        self.tow = tow
        self.where = where
        super().__init__(_compose(what, tow=tow, at=where))


class MeshQualityError(WovenflowError):
    """A mesh that breaks an invariant checked in strict mode."""

    def __init__(self, what: str, *, tow: str | None = None) -> None:
        self.what = what
        self.tow = tow
        super().__init__(_compose(what, tow=tow))


class EngineError(WovenflowError):
    """An external engine (pytetwild, manifold3d, libigl, ccx) is missing or failed."""


class StoreError(WovenflowError):
    """The artifact store cannot be read or written, or holds a corrupt entry."""
