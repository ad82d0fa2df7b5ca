"""NetCDF out: a run's histories as an xarray Dataset with units, written atomically.

The variables are the declared ones (`driveby.io._variables.VARIABLES`: body
acceleration and displacement per vehicle, every contact's x, force, displacement,
acceleration and road elevation, and with the bridge histories the midspan displacement,
acceleration and bending moment and the support reactions) and every vehicle DOF by name;
the names and attributes are those driveby has always written (files of earlier versions
read back, `driveby.io.read_record`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._files import atomic_path

__all__ = ["result_dataset", "write_dataset"]


def result_dataset(result: Any):
    """An `xarray.Dataset` of a `SimulationResult`: every declared history (`VARIABLES`,
    units in the attributes) and every vehicle DOF by name."""
    import xarray as xr

    from ._variables import COORDINATES, VARIABLES

    coords: dict[str, Any] = {"time": ("time", result.time, {"units": "s"})}
    data: dict[str, Any] = {}
    for var in VARIABLES:
        values = var.of(result)
        if values is None:
            continue
        data[var.name] = (var.dims, values, {"units": var.unit, "long_name": var.meaning})
        for dim in var.dims:
            if dim in COORDINATES and COORDINATES[dim][0] not in coords:
                name, get, unit = COORDINATES[dim]
                coords[name] = (dim, get(result), {"units": unit})
    data["contact_vehicle"] = ("contact", result.contact_vehicle.astype(np.int32))
    for i, veh in enumerate(result.vehicles):
        states = result.vehicle_states[i]
        dim = f"dof_{i}"
        data[f"vehicle_{i}_displacement"] = ((dim, "time"), states.displacement,
                                             {"units": "m or rad"})
        data[f"vehicle_{i}_acceleration"] = ((dim, "time"), states.acceleration,
                                             {"units": "m s-2 or rad s-2"})
        data[f"vehicle_{i}_dof_names"] = (dim, np.array(veh.dof_names))
    attrs = {k: (str(v) if isinstance(v, list) else v) for k, v in result.parameters().items()}
    attrs["conventions"] = "SI units; displacements and forces positive upward"
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_dataset(dataset, path) -> None:
    """Write an `xarray.Dataset` to a NetCDF file atomically (temporary file, rename)."""
    with atomic_path(path) as tmp:
        dataset.to_netcdf(tmp, engine="scipy")
