"""Atomic file output: write to a temporary file beside the target, then rename."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "json_safe", "make_public_dir", "read_toml", "write_csv", "write_json",
           "write_text"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(target: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; on success it replaces ``target``.

    On any error the temporary file is removed and ``target`` is left as it was. The
    file gets the usual permissions (0666 less the umask), not mkstemp's 0600.
    """
    target = Path(target)
    fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(target: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text)


def json_safe(value):
    """``value`` with every non-finite float (NaN, inf) as None and numpy scalars and
    arrays as Python numbers and lists: what strict JSON can hold."""
    import math

    import numpy as np

    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(target: str | os.PathLike, data, *, default=None) -> None:
    """Write ``data`` as strict JSON (no NaN literals: a value that is not a finite number
    is ``null``), indented, atomically; ``default`` as for `json.dumps`."""
    import json

    write_text(target, json.dumps(json_safe(data), indent=2, allow_nan=False,
                                  default=default) + "\n")


def write_csv(target: str | os.PathLike, header, rows, fmt=str) -> None:
    """Write a CSV table atomically (the one CSV writer of driveby's outputs): the
    ``header`` line, then each row of ``rows`` with every value through ``fmt`` (e.g.
    ``"{:.10g}".format``); fields with commas or quotes are quoted."""
    import csv

    with atomic_path(target) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        out = csv.writer(fh, lineterminator="\n")
        out.writerow(header)
        out.writerows(map(fmt, row) for row in rows)


def make_public_dir(path: Path) -> None:
    """Give a directory made by mkdtemp (0700) the usual permissions."""
    os.chmod(path, 0o777 & ~_umask())


def read_toml(path, what: str) -> dict:
    """Parse a TOML file, with one-line errors naming ``what`` it is (e.g. "sweep file")."""
    import tomllib

    from ..validation import InputError

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{what} {str(p)!r} does not exist.")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8-sig"))  # a byte-order mark is fine
    except OSError as exc:
        raise InputError(f"{what} {str(p)!r} cannot be read: {exc.strerror}.") from None
    except UnicodeDecodeError:
        raise InputError(f"{what} {str(p)!r} is not UTF-8 text (a binary file?).") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{what} {str(p)!r} is not valid TOML: {exc}.") from None
    except RecursionError:  # arrays or tables nested hundreds deep
        raise InputError(f"{what} {str(p)!r} nests arrays or tables too deeply to read (no "
                         "driveby file nests more than a few levels).") from None
