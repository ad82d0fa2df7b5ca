"""One registry for what sweeps and reports read by name: identification methods
(`driveby.analysis.register`) and modal-state estimators (`register_estimator`).

Each kind keeps its declarations in registration order under names used once (Python
identifiers: they prefix columns, ``{name}_{quantity}_{mode}``).
"""

from __future__ import annotations

from typing import Generic, TypeVar

from ..validation import InputError

__all__ = ["Registry", "column_name"]

T = TypeVar("T")


def column_name(name: str, quantity: str, mode: int | None = None) -> str:
    """A declaration's column: ``{name}_{quantity}``, or ``{name}_{quantity}_{mode}`` for a
    mode (1-based)."""
    return f"{name}_{quantity}" if mode is None else f"{name}_{quantity}_{mode}"


class Registry(Generic[T]):
    """Declarations of one ``kind`` ("method", "estimator") by their ``name`` attribute."""

    def __init__(self, kind: str):
        self.kind = kind
        self._items: dict[str, T] = {}

    def add(self, item: T) -> T:
        """Register ``item`` under its name (a new identifier), and return it."""
        name = getattr(item, "name", None)
        if not isinstance(name, str) or not name.isidentifier() or name in self._items:
            raise InputError(f"{self.kind} name {name!r} must be a new identifier; taken: "
                             f"{sorted(self._items)}.")
        self._items[name] = item
        return item

    def remove(self, name: str) -> None:
        """Forget ``name`` (a test's toy declaration); nothing if it is not registered."""
        self._items.pop(name, None)

    def get(self, name: str) -> T | None:
        return self._items.get(name)

    def items(self) -> tuple[T, ...]:
        """The declarations, in registration order."""
        return tuple(self._items.values())
