"""Files in and out: atomic writes, CSV and TOML, acceleration records.

Every file driveby writes is written to a temporary name and renamed (`atomic_path`);
records (CSV or NetCDF columns of time and acceleration) are read with their units
checked (`read_record`). The physics never writes files; the result objects write their
NetCDF through here, and the application layer (`driveby.app`) builds on it.
"""

from ._files import atomic_path, make_public_dir, read_toml, write_csv, write_text
from ._records import Record, read_record

__all__ = ["Record", "atomic_path", "make_public_dir", "read_record", "read_toml", "write_csv",
           "write_text"]
