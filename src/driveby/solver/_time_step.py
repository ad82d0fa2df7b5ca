"""driveby's accuracy rule for the time step of a VBI run.

``dt = min(bridge, vehicle, road)``: ``bridge`` keeps Newmark's period error below
`PERIOD_ERROR_TOLERANCE` for the highest bridge mode of interest; ``vehicle`` and
``road`` give `STEPS_PER_PERIOD` steps per period of the fastest vehicle mode and of
the highest roughness frequency (the road's spatial band times the highest speed).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..model import Bridge, RoadProfile, Vehicle, max_omega_dt

__all__ = ["PERIOD_ERROR_TOLERANCE", "STEPS_PER_PERIOD", "TimeStepRule", "time_step_rule"]

#: Accuracy rule: period error of the highest bridge mode of interest (relative).
PERIOD_ERROR_TOLERANCE = 1e-3
#: Accuracy rule: steps per period of vehicle modes and of the highest roughness frequency.
STEPS_PER_PERIOD = 20


@dataclass(frozen=True)
class TimeStepRule:
    """driveby's default time step and what sets it (all in s).

    ``dt = min(bridge, vehicle, road)`` where ``bridge`` keeps Newmark's period error below
    0.1 % for the highest bridge mode of interest and ``vehicle``, ``road`` give 20 steps
    per period of the fastest vehicle mode and of the highest roughness frequency (spatial
    band times the highest speed).
    """

    dt: float
    bridge: float
    vehicle: float
    road: float


def time_step_rule(bridge: Bridge, vehicles: Sequence[Vehicle], max_speed: float,
                   road: RoadProfile, *, n_modes: int = 3, rigid_bridge: bool = False,
                   ) -> TimeStepRule:
    """The accuracy rule for the time step (see [TimeStepRule][driveby.solver.TimeStepRule]).

    Parameters
    ----------
    bridge : Bridge
    vehicles : sequence of Vehicle
    max_speed : float
        Highest speed of the run (m/s).
    road : RoadProfile
        The roughest road of the run (its highest spatial frequency).
    n_modes : int
        Bridge modes of interest: the highest sets the bridge limit.
    rigid_bridge : bool
        No bridge limit.

    Returns
    -------
    TimeStepRule
        ``dt`` and the three limits (s).

    Raises
    ------
    InputError
        A bad mode count.

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    >>> rule = db.time_step_rule(bridge, [db.SprungMass(1000.0, 170e3)], 2.0,
    ...                          db.RoadProfile.smooth())
    >>> rule.dt == min(rule.bridge, rule.vehicle, rule.road)
    True
    """
    if rigid_bridge:
        dt_b = np.inf
    else:
        n = min(n_modes, bridge.flexural_dofs.size)
        omega = bridge.modal_analysis(n).angular_frequencies[-1]
        dt_b = max_omega_dt(PERIOD_ERROR_TOLERANCE) / omega
    f_v = max(float(np.max(v.frequencies())) for v in vehicles)
    dt_v = 1.0 / (STEPS_PER_PERIOD * f_v)
    f_r = road.max_spatial_frequency / (2 * np.pi) * max_speed
    dt_r = 1.0 / (STEPS_PER_PERIOD * f_r) if f_r > 0 else np.inf
    return TimeStepRule(float(min(dt_b, dt_v, dt_r)), float(dt_b), float(dt_v), float(dt_r))
