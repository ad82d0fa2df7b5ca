"""The recorded quantities of a crossing, each declared once: name, dimensions, unit and
meaning, where it comes from, and which outputs show it.

A run's NetCDF file (`result_dataset`), its ``result.csv`` columns, the figures of
``driveby simulate``'s report and a batch's keepable histories (`KEEPABLE`) are all read
off `VARIABLES`: a new recorded quantity is its kernel output plus one `Variable` here.
Units are SI (displacements and forces positive upward); dimensions name the leading axis
(``vehicle``: each vehicle's front contact or body, ``contact``: every contact, ``span``:
each span's midpoint, ``support``: each support) before ``time``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["COORDINATES", "KEEPABLE", "VARIABLES", "Variable", "variable"]


def _bridge(get: Callable[[Any], Any]) -> Callable[[Any], Any]:
    """A bridge history: None for a rigid bridge or a run that did not keep the bridge."""
    def read(result):
        if result.rigid_bridge or result.bridge_dof_displacement is None:
            return None
        return get(result)
    return read


@dataclass(frozen=True)
class Variable:
    """One recorded quantity of a crossing.

    Attributes
    ----------
    name : str
        Its NetCDF variable (and the result's attribute where ``get`` is not given).
    dims : tuple of str
        Its dimensions, ``time`` last.
    unit : str
        UDUNITS spelling (``m s-2``).
    meaning : str
        A few words (the NetCDF ``long_name``, the figure's axis).
    get : callable, optional
        ``get(result) -> array or None``: None where the run does not have it.
    csv : str, optional
        Its ``result.csv`` columns, ``{i}`` the row (e.g. ``acceleration_{i}``).
    plot : str, optional
        A figure of the scenario report (its file stem): every row against time.
    batch : bool
        Whether `simulate_batch` can keep it (``keep=``).
    """

    name: str
    dims: tuple[str, ...]
    unit: str
    meaning: str
    get: Callable[[Any], Any] | None = None
    csv: str | None = None
    plot: str | None = None
    batch: bool = False

    def of(self, result) -> Any:
        """Its values in ``result`` (None where the run does not have them)."""
        return self.get(result) if self.get is not None else getattr(result, self.name)


def variable(name: str) -> Variable:
    """The declaration of ``name``."""
    return next(v for v in VARIABLES if v.name == name)


#: Every recorded quantity of a run, in the order files list them.
VARIABLES: tuple[Variable, ...] = (
    Variable("vehicle_acceleration", ("vehicle", "time"), "m s-2", "body acceleration, up",
             csv="acceleration_{i}", batch=True),
    Variable("vehicle_displacement", ("vehicle", "time"), "m", "body displacement, up",
             batch=True),
    Variable("contact_x", ("contact", "time"), "m", "x of every contact"),
    Variable("front_contact_x", ("vehicle", "time"), "m", "x of each vehicle's front contact",
             csv="position_{i}"),
    Variable("contact_force", ("contact", "time"), "N", "force on the surface, up"),
    Variable("contact_displacement", ("contact", "time"), "m",
             "displacement of the surface under every contact, up"),
    Variable("contact_acceleration", ("contact", "time"), "m s-2",
             "acceleration of the surface under every contact, up"),
    Variable("road_elevation", ("contact", "time"), "m", "road elevation under every contact"),
    Variable("midspan_displacement", ("span", "time"), "m", "bridge deflection at midspan, up",
             get=_bridge(lambda r: r.midspan_displacement), plot="bridge_deflection"),
    Variable("midspan_acceleration", ("span", "time"), "m s-2",
             "bridge acceleration at midspan, up",
             get=_bridge(lambda r: np.atleast_2d(r.bridge_acceleration(r.bridge.midspans)))),
    Variable("midspan_bending_moment", ("span", "time"), "N m",
             "bending moment at midspan, sagging positive",
             get=_bridge(lambda r: np.array([r.bending_moment(m) for m in r.bridge.midspans]))),
    Variable("support_reaction", ("support", "time"), "N", "support force, up",
             get=_bridge(lambda r: r.support_reactions)),
)
#: The coordinates of the leading dimensions: name, values, unit.
COORDINATES: dict[str, tuple[str, Callable[[Any], Any], str]] = {
    "span": ("midspan_x", lambda r: r.bridge.midspans, "m"),
    "support": ("support_x", lambda r: np.asarray(r.bridge.support_positions), "m"),
}
#: What `simulate_batch` can keep.
KEEPABLE: tuple[str, ...] = tuple(v.name for v in VARIABLES if v.batch)
