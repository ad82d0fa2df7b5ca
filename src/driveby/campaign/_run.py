"""Running a campaign: each pass simulated over the campaign's road, recorded, identified.

A pass is one `simulate` of the vehicle over the bridge (its stiffness at the pass's
temperature) at the pass's speed, through the sensor (its noise from the pass's own seed),
then `identify` of the record on the bridge near the bridge's frequencies at the pass's
temperature. Passes whose conditions coincide (a fixed speed, no temperature law) share
one run and one sensor filtering, their noise drawn apart, and are identified together
(`identify_batch`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..validation import InputError, as_generator
from ._spec import Campaign

__all__ = ["CampaignResult", "run_campaign"]


@dataclass(frozen=True, eq=False)
class CampaignResult:
    """What a campaign's passes found.

    Attributes
    ----------
    speed : ndarray
        (n_passes,) each pass's speed (m/s).
    temperature : ndarray
        (n_passes,) each pass's temperature (deg C; NaN without a temperature law).
    frequencies : ndarray
        (n_passes, n_modes) the identified bridge frequencies (Hz), NaN where the mode was
        not identified (nothing detected above the false-alarm threshold).
    expected : ndarray
        (n_passes, n_modes) the bridge's frequencies at each pass's temperature (Hz):
        where each pass looked.
    """

    speed: np.ndarray
    temperature: np.ndarray
    frequencies: np.ndarray
    expected: np.ndarray

    @property
    def n_passes(self) -> int:
        return int(self.speed.size)

    @property
    def identified(self) -> np.ndarray:
        """(n_modes,) the number of passes that identified each mode."""
        return np.sum(np.isfinite(self.frequencies), axis=0)

    @property
    def pooled(self) -> np.ndarray:
        """(n_modes,) the mean identified frequency over the passes that identified it (Hz;
        NaN where none did)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmean(self.frequencies, axis=0)

    @property
    def pooled_error(self) -> np.ndarray:
        """(n_modes,) the standard error of `pooled` (Hz): the passes' spread / sqrt(n)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanstd(self.frequencies, axis=0, ddof=1) / np.sqrt(self.identified)


def run_campaign(campaign: Campaign, seed=None) -> CampaignResult:
    """Run every pass of ``campaign`` (module docstring).

    Parameters
    ----------
    campaign : Campaign
    seed : int or numpy.random.Generator, optional
        Draws the passes' speeds and temperatures, then each pass's sensor noise.

    Returns
    -------
    CampaignResult

    Raises
    ------
    InputError
        A drawn speed <= 0 (a distribution that reaches it), a temperature law that gives a
        non-positive stiffness.
    """
    from ..analysis._identification import identify_batch
    from ..solver import simulate

    rng = as_generator(seed)
    n = campaign.n_passes
    speeds = campaign.speed.draw(rng, n)
    if np.any(speeds <= 0):
        raise InputError(f"`speed` drew {float(np.min(speeds)):.3g} m/s: a pass needs a speed > 0 "
                         "(narrow the distribution).")
    law = campaign.temperature
    temps = law.season.draw(rng, n) if law is not None else np.full(n, np.nan)
    factors = law.factor(temps) if law is not None else np.ones(n)
    noise_seeds = rng.integers(0, 2**63 - 1, n)
    k = campaign.n_modes
    found = np.full((n, k), np.nan)
    expected = np.empty((n, k))
    fv = float(campaign.vehicle.frequencies()[0])
    groups: dict[tuple[float, float], list[int]] = {}  # passes with equal conditions
    for i in range(n):
        groups.setdefault((float(speeds[i]), float(factors[i])), []).append(i)
    for (speed, factor), members in groups.items():  # one run each, its passes' noise apart
        bridge = _at(campaign.bridge, factor)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the time-step rule's note
            res = simulate(bridge, campaign.vehicle, speed, road=campaign.road,
                           **campaign.options)
        on = res.on_bridge(0)
        t, a = res.time[on], res.vehicle_acceleration[0][on]
        fb = bridge.frequencies(k)
        expected[members] = fb
        if campaign.sensor is not None:
            t, a = campaign.sensor.sample(t, a)
            records = np.stack([a + campaign.sensor.noise(t.size, np.random.default_rng(
                noise_seeds[i])) for i in members])
        else:
            records = np.repeat(a[None, :], len(members), axis=0)
        for i, idn in zip(members, identify_batch(t, records, speed, bridge.length, fb, fv),
                          strict=True):
            found[i] = np.where(idn.identified, idn.frequencies, np.nan)
    return CampaignResult(speeds, temps, found, expected)


def _at(bridge, factor: float):
    """The bridge with its E scaled by ``factor`` (EI and EA; a uniform change)."""
    if factor == 1.0:
        return bridge
    return bridge.with_rigidity(bridge.flexural_rigidity * factor,
                                bridge.axial_rigidity * factor)
