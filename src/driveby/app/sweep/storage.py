"""Sweep rows on disk: NetCDF parts written atomically, checked and read back as one table.

Parts are named ``part-NNNNNN.nc``; a new part takes the number after the highest one on
disk, so a gap (a part deleted by hand) never leads to an existing part being
overwritten. Every part carries the identity of its sweep (``sweep_id``, the SHA-256 of
the sweep's ``sweep.json``) and is listed, with its size and SHA-256, in the directory's
manifest (driveby.app.outputs) before it takes its name. On reading, a part is used only
if it is listed and unchanged (a checksum per part), belongs to this sweep, and holds
points of this sweep that no earlier part holds. Any other part is named with the reason:
the sweep sets it aside (``.unreadable``, ``.foreign``, ``.duplicate``) and recomputes
what is missing; the report refuses, in one line, to draw maps from such a set.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

from ...validation import InputError

__all__ = ["PART_PATTERN", "BadPart", "mark_sweep", "next_part_index", "read_parts", "read_rows",
           "set_aside", "sweep_id", "write_part"]

#: File names of row parts.
PART_PATTERN = re.compile(r"^part-(\d{6,})\.nc$")


@dataclass(frozen=True)
class BadPart:
    """A part that is not used: its path, why (``"unreadable"``: truncated, changed or not
    NetCDF; ``"foreign"``: not written for this sweep; ``"duplicate"``: its points are in
    an earlier part), and the same in words."""

    path: Path
    kind: str
    reason: str


def sweep_id(spec_text: str) -> str:
    """The identity of a sweep: SHA-256 (hex) of its ``sweep.json`` text."""
    return hashlib.sha256(spec_text.encode()).hexdigest()


def mark_sweep(out_dir, spec) -> str:
    """Make ``out_dir`` (existing) this sweep's: its manifest (if it has none) and
    ``sweep.json`` (written atomically and listed, when missing or different); returns the
    sweep's id."""
    from ...io import write_text
    from ..manifest import read_manifest, record_files, write_manifest
    from .spec import spec_json

    out = Path(out_dir)
    if read_manifest(out) is None:
        write_manifest(out, "sweep")
    text = spec_json(spec)
    meta = out / "sweep.json"
    if not meta.is_file() or meta.read_bytes() != text.encode():  # (re)built from the spec
        write_text(meta, text)
        record_files(out, ["sweep.json"])
    return sweep_id(text)


def _parts(out_dir) -> list[Path]:
    return sorted(p for p in Path(out_dir).glob("part-*.nc") if PART_PATTERN.match(p.name))


def next_part_index(out_dir) -> int:
    """One more than the highest part number on disk (0 for none)."""
    numbers = [int(PART_PATTERN.match(p.name).group(1)) for p in _parts(out_dir)]  # type: ignore[union-attr]
    return max(numbers, default=-1) + 1


def _expected(out_dir: Path) -> tuple[str | None, int | None]:
    """The sweep id and number of points of the sweep.json in ``out_dir`` (None where it
    is missing or unreadable)."""
    import json

    meta = out_dir / "sweep.json"
    try:
        text = meta.read_text(encoding="utf-8")
        from .spec import parse_spec

        return sweep_id(text), len(parse_spec(json.loads(text)).points())
    except (OSError, ValueError, UnicodeDecodeError, InputError):
        return None, None


def read_parts(out_dir, *, expected_id: str | None = None, n_points: int | None = None):
    """(rows, bad): a pandas DataFrame of the rows of every good part, and a list of
    `BadPart` for the others.

    A part is good if the manifest lists it with its size and SHA-256 and it still has
    them, it reads as NetCDF, its ``sweep_id`` is ``expected_id`` (default: that of the
    directory's ``sweep.json``; without one, all parts must agree), and its point ids lie
    in ``range(n_points)`` (default: the sweep.json's points) and appear in no earlier part.
    """
    import pandas as pd
    import xarray as xr

    from ..manifest import listed_sha256

    out = Path(out_dir)
    if expected_id is None or n_points is None:
        sid, npts = _expected(out)
        expected_id = expected_id or sid
        n_points = n_points if n_points is not None else npts
    listed = listed_sha256(out)
    frames, bad, seen = [], [], set[int]()
    for part in _parts(out):
        try:
            data = part.read_bytes()
        except OSError as exc:
            bad.append(BadPart(part, "unreadable", f"cannot be read ({exc.strerror})"))
            continue
        if part.name not in listed:
            bad.append(BadPart(part, "foreign", "was not written by this sweep (not in its "
                                                "manifest)"))
            continue
        if hashlib.sha256(data).hexdigest() != listed[part.name]:
            bad.append(BadPart(part, "unreadable", "is damaged (its checksum differs from the "
                                                   "one recorded when it was written)"))
            continue
        try:
            with xr.open_dataset(part, engine="scipy") as ds:
                ds = ds.load()
        except Exception:  # any failure to read is the same fact: the part is unusable
            bad.append(BadPart(part, "unreadable", "is unreadable (truncated?)"))
            continue
        pid = ds.attrs.get("sweep_id")
        if expected_id is None:
            expected_id = pid
        if pid != expected_id:
            bad.append(BadPart(part, "foreign", "belongs to another sweep (its sweep_id differs)"))
            continue
        frame = ds.to_dataframe().reset_index(drop=True)
        ids = set(frame["point"].astype(int)) if "point" in frame else set()
        if "point" not in frame or (n_points is not None and not ids <= set(range(n_points))):
            bad.append(BadPart(part, "foreign", "holds points this sweep does not have"))
            continue
        if len(ids) != len(frame) or ids & seen:
            bad.append(BadPart(part, "duplicate", "repeats points of another part"))
            continue
        seen |= ids
        frames.append(frame)
    rows = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return rows, bad


def read_rows(out_dir):
    """All rows written so far (a pandas DataFrame, one row per finished point).

    Raises
    ------
    InputError
        If a part cannot be used (unreadable, damaged, foreign or a duplicate), naming it.
    """
    rows, bad = read_parts(out_dir)
    if bad:
        raise InputError(f"sweep part {str(bad[0].path)!r} {bad[0].reason}"
                         + (f", and {len(bad) - 1} more" if len(bad) > 1 else "")
                         + "; run `driveby sweep` on the same file again to set it aside and "
                         "recompute its points.")
    return rows


def set_aside(part: BadPart) -> Path:
    """Rename a part that is not used out of the way (``part-N.nc.<kind>``), kept for
    inspection and never read again."""
    dest = part.path.with_name(f"{part.path.name}.{part.kind}")
    n = 1
    while dest.exists():
        dest = part.path.with_name(f"{part.path.name}.{part.kind}.{n}")
        n += 1
    part.path.rename(dest)
    return dest


def write_part(out_dir: Path, rows: list[dict], index: int, *, sweep: str = "") -> Path:
    """Write rows as part ``index`` of the sweep with id ``sweep`` (atomically), listed in
    the manifest before it takes its name; refuses to overwrite an existing part."""
    import numpy as np
    import pandas as pd
    import xarray as xr

    from ...io import atomic_path
    from ..manifest import forget_files, read_manifest, record_files, write_manifest

    out = Path(out_dir)
    target = out / f"part-{index:06d}.nc"
    if target.exists():
        raise FileExistsError(f"sweep part {str(target)!r} exists already")
    if read_manifest(out) is None:
        write_manifest(out, "sweep")
    frame = pd.DataFrame(rows)
    # the layout of Dataset.from_dataframe (dimension "index", numbered from 0), built from
    # the columns directly: from_dataframe aligns every column anew (~0.1 s a part)
    ds = xr.Dataset({name: ("index", frame[name].to_numpy()) for name in frame.columns},
                    coords={"index": np.arange(len(frame))}, attrs={"sweep_id": sweep})
    temporary: list[str] = []
    try:
        with atomic_path(target) as tmp:
            # listed while it is written (a kill leaves a file the manifest names), then
            # with its checksum under its final name before it takes it
            temporary.append(tmp.name)
            record_files(out, [tmp.name], partial=True)
            with _local_write_lock():
                ds.to_netcdf(tmp, engine="scipy")
            record_files(out, {target.name: tmp})
    finally:
        forget_files(out, temporary)
    return target


def _local_write_lock():
    """Make xarray take a lock of this process for the write, not Dask's: with a
    distributed client active it takes a distributed lock, a round trip to the scheduler
    for every variable of every part (~0.9 s a part of 144 rows, most of the command
    line's time in a large sweep). The parts are written by this process alone."""
    try:
        import dask
    except ImportError:  # no Dask, no distributed lock
        import contextlib

        return contextlib.nullcontext()
    return dask.config.set(scheduler="synchronous")
