"""Measured (or exported) acceleration records in and out: CSV and NetCDF.

CSV: a header line, then columns ``time`` (s) and ``acceleration`` (m/s^2) for one
vehicle, or ``acceleration_0``, ``acceleration_1`` for two (rear first), optionally with
``position`` / ``position_0``, ``position_1`` (m). NetCDF: the same variables, or a file
written by ``SimulationResult.to_netcdf`` (vehicle_acceleration, front_contact_x; the
contact_position of driveby 0.1 files is read too).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..validation import InputError

__all__ = ["Record", "Track", "read_record"]


class Track(NamedTuple):
    """One vehicle's record of a crossing: what every identification method reads.

    A tuple (``t, a, x = track``): ``time`` (nt,) s, ``acceleration`` (nt,) m/s^2 (the
    body's, up, or whichever channel was chosen), ``position`` (nt,) m (its front contact's
    x; None where not recorded).
    """

    time: np.ndarray
    acceleration: np.ndarray
    position: np.ndarray | None


@dataclass(frozen=True, eq=False)
class Record:
    """A crossing's records, one row per vehicle (rear first): what was measured, or a
    view of a simulated crossing (`SimulationResult.record`, `BatchResult.record`,
    `PassesResult.record`).

    Attributes
    ----------
    time : ndarray
        (nt,) s.
    acceleration : ndarray
        (n_vehicles, nt) m/s^2, each vehicle's body acceleration, up.
    position : ndarray or None
        (n_vehicles, nt) m, each vehicle's front-contact x; None where not recorded.
    """

    time: np.ndarray
    acceleration: np.ndarray
    position: np.ndarray | None

    @property
    def n_vehicles(self) -> int:
        return int(np.atleast_2d(self.acceleration).shape[0])

    def track(self, i: int = 0) -> Track:
        """Vehicle ``i``'s `Track`."""
        if not (isinstance(i, (int, np.integer)) and 0 <= i < self.n_vehicles):
            raise InputError(f"vehicle index must be in 0..{self.n_vehicles - 1}, got {i!r}.")
        pos = None if self.position is None else np.atleast_2d(self.position)[i]
        return Track(self.time, np.atleast_2d(self.acceleration)[i], pos)

    def tracks(self) -> tuple[Track, ...]:
        """Every vehicle's `Track`, rear first."""
        return tuple(self.track(i) for i in range(self.n_vehicles))


def read_record(path, column: str | None = None) -> Record:
    """Read a record from CSV or NetCDF (by suffix), validating shapes and values.

    ``column`` picks one column (CSV) or variable (NetCDF) as the acceleration record of a
    single vehicle, e.g. a truck's wheel or pitch written by ``driveby simulate``
    (``v0_wheel_2``, ``v0_tractor_pitch``)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"record {str(p)!r} does not exist.")
    if p.suffix.lower() in (".nc", ".cdf", ".netcdf"):
        cols = _netcdf_columns(p)
    else:
        cols = _csv_columns(p)
    if "time" not in cols:
        raise InputError(f"{str(p)!r} has no 'time' column/variable; it has {sorted(cols)}.")
    if column is not None:
        if column not in cols:
            raise InputError(f"{str(p)!r} has no column {column!r}; it has {sorted(cols)}.")
        acc = np.atleast_2d(cols[column])
        pos = None
        if acc.shape[0] > 1 and column != "vehicle_acceleration":
            raise InputError(f"{str(p)!r}: {column!r} holds {acc.shape[0]} rows (one per contact "
                             "or DOF), not one record; --column takes a one-row variable or "
                             "column (e.g. v0_wheel_2 in the CSV written by simulate).")
    elif "vehicle_acceleration" in cols:
        acc = np.atleast_2d(cols["vehicle_acceleration"])
        pos = cols.get("front_contact_x")
    elif "acceleration" in cols:
        acc = np.atleast_2d(cols["acceleration"])
        pos = np.atleast_2d(cols["position"]) if "position" in cols else None
    elif "acceleration_0" in cols:
        n = 1
        while f"acceleration_{n}" in cols:  # every vehicle in the file, however many
            n += 1
        extra = sorted(c for c in cols if c.startswith("acceleration_")
                       and c not in {f"acceleration_{i}" for i in range(n)})
        if extra:
            raise InputError(f"{str(p)!r} has {extra[0]} but no acceleration_{n}: vehicles are "
                             "numbered 0, 1, ... without gaps.")
        acc = np.stack([cols[f"acceleration_{i}"] for i in range(n)])
        pos = (np.stack([cols[f"position_{i}"] for i in range(n)])
               if all(f"position_{i}" in cols for i in range(n)) else None)
    else:
        raise InputError(f"{str(p)!r} has no 'acceleration' (or acceleration_0/1) column; it has "
                         f"{sorted(cols)}.")
    t = np.asarray(cols["time"], dtype=float)
    for name, arr in (("time", t), ("acceleration", acc)) + ((("position", pos),) if pos is not None else ()):
        if arr.shape[-1] != t.size:
            raise InputError(f"{str(p)!r}: {name} has {arr.shape[-1]} samples, time has {t.size}.")
        bad = np.flatnonzero(~np.isfinite(np.asarray(arr, dtype=float).reshape(-1, t.size)).all(axis=0))
        if bad.size:
            raise InputError(f"{str(p)!r}: {name} has NaN or inf at sample {bad[0]} "
                             f"({bad.size} samples): a gap in the record.")
    if pos is not None and np.atleast_2d(pos).shape[0] != acc.shape[0]:
        raise InputError(f"{str(p)!r}: position has {np.atleast_2d(pos).shape[0]} row(s) and "
                         f"acceleration {acc.shape[0]}: one position row per vehicle.")
    return Record(t, acc.astype(float), None if pos is None else np.asarray(pos, dtype=float))


def read_csv_table(path) -> dict[str, np.ndarray]:
    """Every column of a CSV file with a header line, as float arrays (one-line errors)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"file {str(p)!r} does not exist.")
    return _csv_columns(p)


#: Largest CSV record read (bytes): ~10 million samples; beyond, use NetCDF.
MAX_CSV_BYTES = 256 * 2**20


def _csv_columns(p: Path) -> dict[str, np.ndarray]:
    try:
        size = p.stat().st_size
        if size > MAX_CSV_BYTES:
            raise InputError(f"{str(p)!r} is {size / 2**20:.0f} MiB; CSV records up to "
                             f"{MAX_CSV_BYTES // 2**20} MiB are read (write larger records as "
                             "NetCDF, or resample them).")
        lines = p.read_text(encoding="utf-8-sig").splitlines()
    except UnicodeDecodeError:
        raise InputError(f"{str(p)!r} is not a UTF-8 text file (binary?).") from None
    except OSError as exc:
        raise InputError(f"{str(p)!r} cannot be read: {exc.strerror}.") from None
    if not lines:
        raise InputError(f"{str(p)!r} is empty.")
    header = [h.strip() for h in lines[0].split(",")]
    twice = sorted({h for i, h in enumerate(header) if h in header[:i]})
    if twice:
        raise InputError(f"{str(p)!r}: the header names the column {twice[0]!r} twice (which "
                         "one is meant?); name each column once.")
    rows = []
    for k, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        parts = line.split(",")
        if len(parts) != len(header):
            raise InputError(f"{str(p)!r} line {k}: {len(parts)} fields, the header has "
                             f"{len(header)}: malformed CSV.")
        try:
            rows.append([float(x) for x in parts])
        except ValueError:
            raise InputError(f"{str(p)!r} line {k}: a field is not a number: {line[:60]!r}.") from None
    if not rows:
        raise InputError(f"{str(p)!r} has a header but no data.")
    data = np.array(rows)
    return {name: data[:, i] for i, name in enumerate(header)}


def _netcdf_columns(p: Path) -> dict[str, np.ndarray]:
    import xarray as xr

    try:
        ds = xr.open_dataset(p, engine="scipy")
    except Exception as exc:
        raise InputError(f"{str(p)!r} is not a readable NetCDF file ({type(exc).__name__}).") from None
    with ds:
        out = {str(name): np.asarray(ds[name].values) for name in ds.variables
               if np.issubdtype(ds[name].dtype, np.number)}
    if "front_contact_x" not in out and "contact_position" in out and "contact_vehicle" in out:
        # files of driveby 0.1: contact_position per contact
        owner = out["contact_vehicle"].astype(int)
        front = [int(np.flatnonzero(owner == i)[0]) for i in range(owner.max() + 1)]
        out["front_contact_x"] = out["contact_position"][front]
    return out
