"""NetCDF out: a run's histories as an xarray Dataset with units, written atomically.

The variables and attributes are those driveby has always written (files of earlier
versions read back, `driveby.io.read_record`): body acceleration and displacement per
vehicle, every contact's x, force, displacement, acceleration and road elevation, every
vehicle DOF by name, and with the bridge histories the midspan displacement, acceleration
and bending moment and the support reactions.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._files import atomic_path

__all__ = ["result_dataset", "write_dataset"]


def result_dataset(result: Any):
    """An `xarray.Dataset` of a `SimulationResult`: every history, units in the attributes."""
    import xarray as xr

    t = {"time": ("time", result.time, {"units": "s"})}
    data: dict[str, Any] = {
        "vehicle_acceleration": (("vehicle", "time"), result.vehicle_acceleration,
                                 {"units": "m s-2", "long_name": "body acceleration, up"}),
        "vehicle_displacement": (("vehicle", "time"), result.vehicle_displacement,
                                 {"units": "m", "long_name": "body displacement, up"}),
        "contact_x": (("contact", "time"), result.contact_x, {"units": "m"}),
        "front_contact_x": (("vehicle", "time"), result.front_contact_x,
                            {"units": "m", "long_name": "x of each vehicle's front contact"}),
        "contact_force": (("contact", "time"), result.contact_force,
                          {"units": "N", "long_name": "force on the surface, up"}),
        "contact_displacement": (("contact", "time"), result.contact_displacement,
                                 {"units": "m"}),
        "contact_acceleration": (("contact", "time"), result.contact_acceleration,
                                 {"units": "m s-2"}),
        "road_elevation": (("contact", "time"), result.road_elevation, {"units": "m"}),
        "contact_vehicle": ("contact", result.contact_vehicle.astype(np.int32)),
    }
    for i, veh in enumerate(result.vehicles):
        states = result.vehicle_states[i]
        dim = f"dof_{i}"
        data[f"vehicle_{i}_displacement"] = ((dim, "time"), states.displacement,
                                             {"units": "m or rad"})
        data[f"vehicle_{i}_acceleration"] = ((dim, "time"), states.acceleration,
                                             {"units": "m s-2 or rad s-2"})
        data[f"vehicle_{i}_dof_names"] = (dim, np.array(veh.dof_names))
    coords: dict[str, Any] = dict(t)
    if not result.rigid_bridge and result.bridge_dof_displacement is not None:
        mids = result.bridge.midspans
        coords["midspan_x"] = ("span", mids, {"units": "m"})
        data["midspan_displacement"] = (("span", "time"), result.midspan_displacement,
                                        {"units": "m"})
        data["midspan_acceleration"] = (("span", "time"),
                                        np.atleast_2d(result.bridge_acceleration(mids)),
                                        {"units": "m s-2"})
        data["midspan_bending_moment"] = (
            ("span", "time"), np.array([result.bending_moment(m) for m in mids]),
            {"units": "N m", "long_name": "bending moment, sagging positive"})
        coords["support_x"] = ("support", np.asarray(result.bridge.support_positions),
                               {"units": "m"})
        data["support_reaction"] = (("support", "time"), result.support_reactions,
                                    {"units": "N", "long_name": "support force, up"})
    attrs = {k: (str(v) if isinstance(v, list) else v) for k, v in result.parameters().items()}
    attrs["conventions"] = "SI units; displacements and forces positive upward"
    return xr.Dataset(data, coords=coords, attrs=attrs)

def write_dataset(dataset, path) -> None:
    """Write an `xarray.Dataset` to a NetCDF file atomically (temporary file, rename)."""
    with atomic_path(path) as tmp:
        dataset.to_netcdf(tmp, engine="scipy")
