"""Other vehicles on the bridge: traffic crossing at its own speed, in either direction.

A traffic vehicle is a vehicle of the model (any: a sprung mass, a truck) that is not
recorded. It crosses the bridge at a constant speed, in the instrumented vehicle's
direction (+1: increasing x) or the opposite one (-1), on a lane road of its own (or the
run's road), and is integrated with the instrumented convoy in one system: its contacts
load the bridge and the bridge moves under them, exactly as under the convoy's.

Its timing is stated by when its front contact reaches the end of the bridge it enters
from (x = 0 going +1, x = L going -1): ``entry_time`` (s, from the run's t = 0; negative
for a vehicle already on the bridge at t = 0). Its front contact is then at

    x_f(t) = v (t - t_entry)           (direction +1)
    x_f(t) = L - v (t - t_entry)       (direction -1)

and its other contacts trail it, behind in its own direction of travel. Off the bridge a
contact rides the rigid road, as the convoy's do. At t = 0 the vehicle is at rest at its
static equilibrium on a flat road, like the convoy under the "on-bridge" start, or in
static equilibrium on the road beneath it under the "approach" start.

Stochastic traffic (Poisson arrivals, masses and speeds from distributions) is drawn by
`driveby.campaign.Traffic`, which returns these.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..validation import InputError, positive, real
from ._road import RoadProfile
from ._vehicles import Vehicle

__all__ = ["TrafficVehicle", "as_traffic", "traffic_load"]


@dataclass(frozen=True, eq=False)
class TrafficVehicle:
    """One vehicle of the traffic (module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle's model.
    entry_time : float
        When its front contact reaches the bridge end it enters from (s; negative: it is
        on the bridge, or past it, at t = 0).
    speed : float
        Its constant speed (m/s, > 0).
    direction : {1, -1}
        +1 the instrumented vehicle's direction (increasing x), -1 the opposite one.
    road : RoadProfile, optional
        Its lane's road; None: the run's road (the same lane, the same profile).
    """

    vehicle: Vehicle
    entry_time: float
    speed: float
    direction: int = 1
    road: RoadProfile | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.vehicle, Vehicle):
            raise InputError(f"`traffic` vehicle must be a driveby Vehicle, got "
                             f"{type(self.vehicle).__name__}.")
        object.__setattr__(self, "entry_time", real("entry_time", self.entry_time))
        object.__setattr__(self, "speed", positive("speed", self.speed))
        if isinstance(self.direction, bool) or self.direction not in (1, -1):
            raise InputError(f"`direction` must be 1 or -1, got {self.direction!r}.")
        object.__setattr__(self, "direction", int(self.direction))
        if self.road is not None and not isinstance(self.road, RoadProfile):
            raise InputError(f"`road` of a traffic vehicle must be a RoadProfile or None, got "
                             f"{type(self.road).__name__}.")

    def front_x(self, time: np.ndarray, bridge_length: float) -> np.ndarray:
        """x of the front contact at ``time`` (s) on a bridge of ``bridge_length`` (m)."""
        travelled = self.speed * (np.asarray(time, dtype=float) - self.entry_time)
        return travelled if self.direction == 1 else bridge_length - travelled

    def contact_x(self, time: np.ndarray, bridge_length: float) -> np.ndarray:
        """(n_contacts, nt) x of every contact (front first), trailing in its direction."""
        front = self.front_x(time, bridge_length)
        return front[None, :] - self.direction * self.vehicle.contact_offsets[:, None]

    @property
    def velocity(self) -> float:
        """dx/dt of its contacts (m/s): speed times direction."""
        return self.speed * self.direction


def as_traffic(traffic) -> tuple[TrafficVehicle, ...]:
    """``traffic`` (None, one TrafficVehicle or a sequence of them) as a tuple."""
    if traffic is None:
        return ()
    if isinstance(traffic, TrafficVehicle):
        return (traffic,)
    if isinstance(traffic, Sequence) and all(isinstance(t, TrafficVehicle) for t in traffic):
        return tuple(traffic)
    raise InputError(f"`traffic` must be a TrafficVehicle or a sequence of them, got "
                     f"{type(traffic).__name__}.")


def traffic_load(traffic, time, bridge_length: float, weight=None) -> float:
    """The traffic's mean mass on the bridge over ``time`` (kg): at each instant the sum of
    each contact's static load / g on the bridge, times ``weight(x)`` at its position
    (default 1: the mass on the bridge; a mode's squared shape, of max 1: the mass as the
    mode feels it), averaged. 0 without traffic."""
    from ._vehicles import GRAVITY

    t = np.asarray(time, dtype=float)
    total = np.zeros(t.size)
    for tv in as_traffic(traffic):
        x = tv.contact_x(t, bridge_length)
        on = (x >= 0.0) & (x <= bridge_length)
        w = on if weight is None else on * weight(np.clip(x, 0.0, bridge_length))
        total += tv.vehicle.static_contact_loads(GRAVITY) / GRAVITY @ w
    return float(total.mean()) if t.size else 0.0
