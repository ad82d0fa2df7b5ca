"""Files in and out: atomic writes, CSV and TOML, a run's NetCDF, acceleration records.

Every file driveby writes is written to a temporary name and renamed (`atomic_path`);
a run's histories go to NetCDF with their units (`result_dataset`, `write_dataset`);
records (CSV or NetCDF columns of time and acceleration) are read with their units
checked (`read_record`). The physics never writes files: the result objects write through
here, and the application layer (`driveby.app`) builds on it.
"""

from ._files import atomic_path, make_public_dir, read_toml, write_csv, write_text
from ._netcdf import result_dataset, write_dataset
from ._records import Record, read_record

__all__ = ["Record", "atomic_path", "make_public_dir", "read_record", "read_toml",
           "result_dataset", "write_csv", "write_dataset", "write_text"]
