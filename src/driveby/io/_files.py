"""Atomic file output: write to a temporary file beside the target, then rename."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "make_public_dir", "read_toml", "write_csv", "write_text"]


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
