"""The two excitation sources taken apart (paper Section 5, Fig. 5).

(1) the vehicle over the bridge with a smooth road: excited by the bridge alone;
(2) the vehicle over a rigid bridge with the rough road: excited by the roughness alone.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..analysis import Spectrum
from ..model import RoadProfile
from ._response import SimulationResult
from ._simulate import simulate

__all__ = ["SourceSeparation", "separate_sources"]


@dataclass(frozen=True, eq=False)
class SourceSeparation:
    """Both runs and the spectra of vehicle 0's acceleration while on the bridge."""

    bridge_only: SimulationResult
    road_only: SimulationResult
    bridge_spectrum: Spectrum
    road_spectrum: Spectrum


def separate_sources(bridge, vehicles, speed, road: RoadProfile, **kwargs) -> SourceSeparation:
    """The two excitation sources of Section 5, apart: two runs of [simulate][driveby.simulate].

    One run has the smooth road on the real bridge (bridge vibration only), the other the
    rough road on a rigid bridge (roughness only); both share one time base, the finer of
    the two runs' default steps.

    Parameters
    ----------
    bridge : Bridge
    vehicles : Vehicle or sequence of Vehicle
    speed : float or SpeedProfile
        As for [simulate][driveby.simulate] (m/s).
    road : RoadProfile
        The rough road.
    **kwargs
        Passed to both runs (offsets, start, dt, ...).

    Returns
    -------
    SourceSeparation
        The two results and their spectra.

    Raises
    ------
    InputError
        As [simulate][driveby.simulate].

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 10)
    >>> sep = db.separate_sources(bridge, db.SprungMass(1000.0, 170e3), 10.0,
    ...                           db.RoadProfile.iso8608("A", seed=1))
    >>> sep.bridge_only.time.size == sep.road_only.time.size
    True
    """
    rough = simulate(bridge, vehicles, speed, road=road, rigid_bridge=True, **kwargs)
    smooth = simulate(bridge, vehicles, speed, road=RoadProfile.smooth(), **kwargs)
    if "dt" not in kwargs and rough.dt != smooth.dt:
        step = min(rough.dt, smooth.dt)
        if rough.dt > step:
            rough = simulate(bridge, vehicles, speed, road=road, rigid_bridge=True, dt=step, **kwargs)
        else:
            smooth = simulate(bridge, vehicles, speed, road=RoadProfile.smooth(), dt=step, **kwargs)
    return SourceSeparation(smooth, rough, smooth.spectrum(0), rough.spectrum(0))
