"""Parameter sweeps: every point simulated and identified, rows written as they finish.

A sweep file (TOML) holds a base case and a grid; the sweep is the Cartesian product of
the grid's lists. Each point runs one vehicle alone and the two-vehicle pair (same
vehicle, rear at 0 and front at ``spacing``), optionally through a sensor, and identifies
the bridge frequencies three ways: the single vehicle's body acceleration ("single"), the
subtracted pair ("pair") and the single vehicle's contact-point response ("contact").
Each point reduces to one row. Points run on Dask (a local cluster by default, or an
existing scheduler); finished rows are written in parts (NetCDF, atomic), so a run that is
interrupted resumes where it stopped, and every point is recorded exactly once.

An example file: ``driveby example-sweep`` prints it (`spec.EXAMPLE`, made from the
library's defaults); docs/sweeps.md describes every key.
"""

from .run import connect, evaluate_point, evaluate_points, run_sweep
from .spec import (
    BRIDGE_KEYS,
    DEFAULTS,
    EXAMPLE,
    GRID_KEYS,
    RUN_KEYS,
    VEHICLE_KEYS,
    SweepSpec,
    load_spec,
    parse_spec,
    read_spec,
    spec_json,
)
from .statistics import error_table, identification_table, wilson_interval
from .storage import read_parts, read_rows, write_part

__all__ = [
    "BRIDGE_KEYS",
    "DEFAULTS",
    "EXAMPLE",
    "GRID_KEYS",
    "RUN_KEYS",
    "VEHICLE_KEYS",
    "SweepSpec",
    "connect",
    "error_table",
    "evaluate_point",
    "evaluate_points",
    "identification_table",
    "load_spec",
    "parse_spec",
    "read_parts",
    "read_rows",
    "read_spec",
    "run_sweep",
    "spec_json",
    "wilson_interval",
    "write_part",
]
