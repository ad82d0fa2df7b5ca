"""Files in and out: atomic writes, CSV and TOML, a run's NetCDF, acceleration records.

Every file driveby writes is written to a temporary name and renamed (`atomic_path`);
a run's histories go to NetCDF with their units (`result_dataset`, `write_dataset`);
records (CSV or NetCDF columns of time and acceleration) are read with their units
checked (`read_record`). The physics never writes files: the result objects write through
here, and the application layer (`driveby.app`) builds on it.
"""

from ._files import atomic_path, make_public_dir, read_toml, write_csv, write_json, write_text
from ._netcdf import result_dataset, write_dataset
from ._records import Record, Track, read_record
from ._schema import (
    CAMPAIGN_SCHEMA,
    IDENTIFICATION_SCHEMA,
    KEY_DOCS,
    SCHEMA,
    TRUCK_PARTS,
    VEHICLE_SCHEMA,
    bridge_from_table,
    check_table,
    field_docs,
    read_csv_columns,
    road_from_table,
    run_options_from_tables,
    sensor_from_table,
    set_field,
    speed_from_table,
    typed,
    vehicle_from_table,
    wrap,
)
from ._variables import COORDINATES, KEEPABLE, VARIABLES, Variable, variable

__all__ = [
    "CAMPAIGN_SCHEMA",
    "COORDINATES",
    "IDENTIFICATION_SCHEMA",
    "KEEPABLE",
    "KEY_DOCS",
    "SCHEMA",
    "TRUCK_PARTS",
    "VARIABLES",
    "VEHICLE_SCHEMA",
    "Record",
    "Track",
    "Variable",
    "atomic_path",
    "bridge_from_table",
    "check_table",
    "field_docs",
    "make_public_dir",
    "read_csv_columns",
    "read_record",
    "read_toml",
    "result_dataset",
    "road_from_table",
    "run_options_from_tables",
    "sensor_from_table",
    "set_field",
    "speed_from_table",
    "typed",
    "variable",
    "vehicle_from_table",
    "wrap",
    "write_csv",
    "write_dataset",
    "write_json",
    "write_text",
]
