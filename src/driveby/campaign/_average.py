"""Spectra averaged over a campaign's passes.

Two averages, which keep different things:

- **by frequency**: each pass's power spectrum (Hann window, the record on the bridge),
  averaged on one frequency grid. What stays at one frequency from pass to pass — the
  bridge's modes, the vehicle's own — adds up; what moves with the pass's speed — the
  road's features, at v times their spatial frequency — is smeared over the speeds'
  range. Noise's scatter falls as 1/sqrt(N) (its power is chi-squared with 2N degrees of
  freedom: the mean of N periodograms).
- **by position**: the passes' records resampled onto one grid of positions along the
  bridge and averaged (synchronous averaging), then the spectrum of the average over
  spatial frequency (cycle/m), read as frequency at the passes' mean speed. What is fixed
  in space — the road's response at one speed — adds coherently; what is fixed in time
  drifts in phase across the passes and cancels, unless the passes share one speed.

The contrast between the two tells which a peak is: a bridge mode survives averaging by
frequency across speeds, a road feature survives averaging by position.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import InputError, as_generator, choice, positive
from ._spec import Campaign

__all__ = ["AveragedSpectrum", "averaged_spectrum"]


@dataclass(frozen=True, eq=False)
class AveragedSpectrum:
    """A campaign's passes' spectra averaged (module docstring).

    Attributes
    ----------
    frequency : ndarray
        (n_bins,) Hz (by position: spatial frequency times the mean speed).
    power : ndarray
        (n_bins,) the averaged power ((m/s^2)^2 per bin; by position, of the averaged
        record).
    by : str
        ``"frequency"`` or ``"position"``.
    n_passes : int
    expected : ndarray
        (n_modes,) the bridge's frequencies averaged over the passes' temperatures (Hz).
    peaks : ndarray
        (n_modes,) the highest local maximum of ``power`` within ``window`` of each
        expected frequency (Hz; NaN where the window holds none: the power only rises or
        falls across it, as on the flank of a stronger peak).
    prominence : ndarray
        (n_modes,) that maximum's power over the median power in the window.
    """

    frequency: np.ndarray
    power: np.ndarray
    by: str
    n_passes: int
    expected: np.ndarray
    peaks: np.ndarray
    prominence: np.ndarray


def averaged_spectrum(campaign: Campaign, seed=None, *, by: str = "frequency",
                      window: float = 0.1, runs: dict | None = None) -> AveragedSpectrum:
    """Average the spectra of ``campaign``'s passes (module docstring): the passes drawn
    from ``seed`` as `run_campaign` draws them (the same runs, records and noise).

    Parameters
    ----------
    campaign : Campaign
    seed : int or numpy.random.Generator, optional
    by : {"frequency", "position"}
    window : float
        The half-width of the peak search about each expected frequency, as a fraction of
        it (default 0.1).
    runs : dict, optional
        The run cache shared with `run_campaign`.

    Returns
    -------
    AveragedSpectrum
    """
    from ..analysis import stacked_spectra
    from ._run import declared_method, pass_record, pass_run, plan_passes

    choice("by", by, ("frequency", "position"))
    positive("window", window)
    cache = {} if runs is None else runs
    plan = plan_passes(campaign, as_generator(seed), cache)
    method = declared_method(campaign.method)
    records, positions, expected = [], [], []
    for i in range(plan.n):
        t, a, x, fb = pass_run(plan, i, cache)
        t_rec, rec = pass_record(method, campaign, plan.vehicles[i], t, a, x, plan.noise_seeds[i])
        records.append((t_rec, rec))
        positions.append(np.interp(t_rec, t, x[0]))
        expected.append(fb)
    fb_mean = np.mean(expected, axis=0)
    if by == "frequency":
        df = min(1.0 / (8 * (tr[-1] - tr[0])) for tr, _ in records)
        f_max = min(0.5 / (tr[1] - tr[0]) for tr, _ in records)
        grid = np.arange(0.0, f_max, df)
        power = np.zeros(grid.size)
        for tr, rec in records:
            f, amp, _ = stacked_spectra(tr, rec[None, :], window="hann", zero_pad=8)
            power += np.interp(grid, f, amp[0] ** 2)
        power /= plan.n
    else:
        lo = max(float(np.min(x)) for x in positions)
        hi = min(float(np.max(x)) for x in positions)
        if hi - lo <= 0:
            raise InputError("the passes' records share no stretch of the bridge to average "
                             "by position.")
        dx = min(float(np.min(np.diff(x))) for x in positions)
        xs = np.arange(lo, hi, dx)
        mean = np.mean([np.interp(xs, x, rec) for x, (_, rec) in zip(positions, records,
                                                                      strict=True)], axis=0)
        n, amp, _ = stacked_spectra(xs, mean[None, :], window="hann", zero_pad=8)
        grid, power = n * float(np.mean(plan.speeds)), amp[0] ** 2
    peaks, prominence = np.full(fb_mean.size, np.nan), np.full(fb_mean.size, np.nan)
    for m, f0 in enumerate(fb_mean):
        inside = np.flatnonzero(np.abs(grid / f0 - 1) <= window)
        if inside.size < 3:
            continue
        p = power[inside]
        local = np.flatnonzero((p[1:-1] > p[:-2]) & (p[1:-1] >= p[2:])) + 1
        if local.size:
            k = inside[local[np.argmax(p[local])]]
            peaks[m] = grid[k]
            prominence[m] = power[k] / max(float(np.median(p)), 1e-300)
    return AveragedSpectrum(grid, power, by, plan.n, fb_mean, peaks, prominence)
