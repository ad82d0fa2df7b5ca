"""A model field declared once: its unit, meaning and check on the dataclass field itself.

``mass: float = quantity("kg", "sprung mass", positive)`` states what files, their error
messages and the generated key reference of docs/files.md read (`driveby.io` derives a
vehicle table's keys and types from `file_keys`), and what the model's own
``__post_init__`` checks (`check_fields`). A field whose annotation admits a pair
(``float | tuple[float, float]``) takes one value for both ends or a (front, rear) pair.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from ..validation import InputError

__all__ = ["check_fields", "file_keys", "quantity"]

_MISSING: Any = dataclasses.MISSING


def quantity(unit: str, meaning: str, check: Callable[[str, Any], Any] | None = None,
             default: Any = _MISSING, *, table: str | None = None,
             kind: type | None = None) -> Any:
    """A dataclass field of a model quantity: its ``unit`` ("" for none), its ``meaning``
    in a few words, and the ``check(name, value) -> value`` that validates it; ``table``
    the file table that sets it where it is not the class's own (`RunOptions`' fields
    stand in [motion] and [solver]); ``kind`` what a file gives where the annotation does
    not say (a ``Literal`` alias: str)."""
    meta = {"unit": unit, "meaning": meaning, "check": check, "table": table, "kind": kind}
    if default is _MISSING:
        return dataclasses.field(metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _is_pair(annotation: Any) -> bool:
    return "tuple" in str(annotation)


def _file_type(annotation: Any) -> type | tuple:
    """What a file gives for a field of this annotation (a TOML number, list, ...)."""
    text = str(annotation)
    if _is_pair(text):
        return (float, list)
    for name, kind in (("bool", bool), ("int", int), ("str", str)):
        if text == name:
            return kind
    return float


def file_keys(cls, table: str | None = None) -> dict[str, tuple[type | tuple, str, str]]:
    """A model dataclass's quantities: name -> (file type, unit, meaning), in field order
    (those of file table ``table`` only, where given)."""
    return {f.name: (f.metadata.get("kind") or _file_type(f.type), f.metadata["unit"],
                     f.metadata["meaning"])
            for f in dataclasses.fields(cls) if f.init and "unit" in f.metadata
            and (table is None or f.metadata.get("table") == table)}


def _pair(name: str, value, check) -> tuple[float, float]:
    import numpy as np

    vals = (value, value) if np.ndim(value) == 0 else tuple(value)
    if len(vals) != 2:
        raise InputError(f"`{name}` must be a number or a (front, rear) pair, got {value!r}.")
    return check(f"{name}[0]", vals[0]), check(f"{name}[1]", vals[1])


def check_fields(obj) -> None:
    """Run every declared check of a frozen dataclass instance, in field order, storing the
    checked values (a pair field as a (front, rear) tuple)."""
    for f in dataclasses.fields(obj):
        check = f.metadata.get("check")
        if check is None:
            continue
        value = getattr(obj, f.name)
        checked = _pair(f.name, value, check) if _is_pair(f.type) else check(f.name, value)
        object.__setattr__(obj, f.name, checked)
