"""Records of several sensors at one instant, each declared once: what the mode-shape
estimators of several sensors read (`driveby.analysis.estimators`, ``record`` naming one).

A sensor array says how many connected vehicles it reads (``vehicles``: a sweep drives
that many, ``spacing`` apart) and makes its record from their tracks (`Measurement`):
time (nt,), acceleration (n_sensors, nt), positions (n_sensors, nt). Registered in one
`Registry` with the methods' and estimators' rules.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..validation import InputError
from ._registry import Registry

__all__ = ["SensorArray", "register_sensor_array", "sensor_arrays"]


@dataclass(frozen=True)
class SensorArray:
    """A record of several sensors at one instant.

    Attributes
    ----------
    name : str
        What an estimator's ``record`` calls it.
    title : str
        Words for reports.
    vehicles : int
        Connected vehicles it reads (rear first, ``spacing`` apart).
    make : callable
        ``make(crossing: Measurement) -> (time, acceleration, positions)``; raises
        `InputError` with the reason when it cannot be made.
    """

    name: str
    title: str
    vehicles: int
    make: Callable = field(repr=False)


_REGISTRY: Registry[SensorArray] = Registry("sensor array")


def register_sensor_array(array: SensorArray) -> SensorArray:
    """Add a sensor array to the records estimators may read (a name used once)."""
    return _REGISTRY.add(array)


def sensor_arrays() -> tuple[SensorArray, ...]:
    """The registered sensor arrays, in registration order."""
    return _REGISTRY.items()


def _on_one_time_base(tracks, what: str) -> np.ndarray:
    t = tracks[0][0]
    if any(r[0].size != t.size or not np.array_equal(r[0], t) for r in tracks):
        raise InputError(f"{what} records are not on one time base")
    return t


def _pair_sensors(crossing):
    """The pair's two contact-point records at one instant, each at its own x, while either
    is on the bridge."""
    from ._contact_point import contact_point_acceleration

    tracks = crossing.connected(2)
    t = _on_one_time_base(tracks, "the pair's")
    try:
        acc = np.stack([contact_point_acceleration(t, a, crossing.vehicle) for _, a, _ in tracks])
    except InputError as exc:
        raise InputError(f"contact-point response: {exc}") from None
    pos = np.stack([x for _, _, x in tracks])
    on = np.any((pos >= 0.0) & (pos <= crossing.bridge_length), axis=0)
    return t[on], acc[:, on], pos[:, on]


def _residual_sensors(crossing):
    """Three connected vehicles' contact-point residuals at one instant
    (`residual_sensors`)."""
    from ._contact_point import contact_point_acceleration
    from ._pair import residual_sensors

    tracks = crossing.connected(3)
    t = _on_one_time_base(tracks, "the three vehicles'")
    try:
        acc = np.stack([contact_point_acceleration(t, a, crossing.vehicle) for _, a, _ in tracks])
        r = residual_sensors(t, np.stack([x for _, _, x in tracks]), acc,
                             crossing.bridge_length)
    except InputError as exc:
        raise InputError(f"residuals: {exc}") from None
    return r.time, r.acceleration, r.position


register_sensor_array(SensorArray("sensors", "two vehicles as sensors", 2, _pair_sensors))
register_sensor_array(SensorArray("residuals", "three vehicles' residuals", 3,
                                  _residual_sensors))
