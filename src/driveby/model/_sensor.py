"""A model of an accelerometer and its data logger, for testing identification on what a
real instrument would record: anti-alias filter, sampling, additive noise."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..validation import (
    InputError,
    as_generator,
    finite_array,
    non_negative,
    positive,
    positive_int,
    uniform_step,
)
from ._quantity import quantity

__all__ = ["Sensor"]


#: The largest sensor noise accepted (m/s^2 rms): 100 g, far above any accelerometer's.
MAX_NOISE_RMS = 1e3


@dataclass(frozen=True)
class Sensor:
    """Accelerometer + logger.

    Parameters
    ----------
    sampling_rate : float
        Output rate (Hz).
    noise_rms : float
        Standard deviation of additive white Gaussian noise (m/s^2).
    cutoff : float, optional
        Anti-alias low-pass cut-off (Hz); default 0.4 x ``sampling_rate``.
    filter_order : int
        Order of the Butterworth anti-alias filter (causal, as in hardware).
    """

    sampling_rate: float = quantity("Hz", "the instrument's rate; 0 in a file: the run's own")
    noise_rms: float = quantity("m/s^2", "white noise added to each record", default=0.0)
    cutoff: float | None = quantity("Hz", "anti-alias low-pass cut-off (needs sampling_rate)",
                                    default=None)
    filter_order: int = quantity("", "Butterworth order of the anti-alias filter", default=4)

    def __post_init__(self) -> None:
        fs = positive("sampling_rate", self.sampling_rate)
        if non_negative("noise_rms", self.noise_rms) > MAX_NOISE_RMS:
            raise InputError(f"`noise_rms` {self.noise_rms:g} m/s^2 is above {MAX_NOISE_RMS:g} "
                             "m/s^2 (100 g): an accelerometer's noise is below ~0.1 m/s^2 rms; "
                             "is it in m/s^2?")
        positive_int("filter_order", self.filter_order)
        if self.cutoff is not None and not 0 < self.cutoff < fs / 2:
            raise InputError(f"`cutoff` must be in (0, {fs / 2:g}) Hz (Nyquist), got {self.cutoff}.")

    def record(self, time, acceleration, seed: int | np.random.Generator | None = None):
        """(time, acceleration) as the instrument would log them.

        The input must be sampled faster than ``sampling_rate``; it is low-pass filtered,
        then sampled at ``sampling_rate`` (linear interpolation of the filtered signal),
        then noise is added from ``seed``: ``sample`` then ``noise``.
        """
        out_t, out_a = self.sample(time, acceleration)
        if self.noise_rms > 0:
            out_a = out_a + self.noise(out_t.size, seed)
        return out_t, out_a

    def sample(self, time, acceleration) -> tuple[np.ndarray, np.ndarray]:
        """The instrument without its noise: anti-alias filter, then sampling.

        Parameters
        ----------
        time : array_like
            Sample times (s) of the input, uniform, faster than ``sampling_rate``.
        acceleration : array_like
            The input (m/s^2): one record, or records on ``time`` along the last axis.
            The filter and the sampling are linear, so a sampled sum is the sum of the
            sampled parts.

        Returns
        -------
        time : ndarray
            Output times (s), 1 / ``sampling_rate`` apart from ``time[0]``.
        acceleration : ndarray
            The filtered, sampled record(s), shaped like the input but for the last axis.

        Raises
        ------
        InputError
            Records of another length than ``time``, or a ``sampling_rate`` above the
            input's.

        Examples
        --------
        >>> import numpy as np, driveby as db
        >>> t = np.arange(0, 1, 1e-3)
        >>> t2, a2 = db.Sensor(sampling_rate=100.0).sample(t, np.ones((2, t.size)))
        >>> a2.shape, float(a2[0, -1])
        ((2, 100), 1.0)
        """
        from scipy.signal import sosfilt

        t = finite_array("time", time, ndim=1)
        a = np.asarray(acceleration, dtype=float)
        if a.ndim < 1 or a.shape[-1] != t.size or t.size < 4:
            raise InputError(f"`time` and `acceleration` must have one length >= 4, got {t.size}, "
                             f"{a.shape[-1] if a.ndim else 0}.")
        finite_array("acceleration", a, ndim=a.ndim)
        fs_in = 1.0 / uniform_step(t)
        if self.sampling_rate > fs_in * (1 + 1e-9):
            raise InputError(f"`sampling_rate` {self.sampling_rate:g} Hz exceeds the record's "
                             f"{fs_in:.4g} Hz.")
        fc = 0.4 * self.sampling_rate if self.cutoff is None else self.cutoff
        sos = _butter_lowpass(self.filter_order, float(fc), fs_in).copy()  # sosfilt writes
        start = a[..., :1]
        filtered = sosfilt(sos, a - start, axis=-1) + start
        out_t = np.arange(t[0], t[-1] + 1e-12, 1.0 / self.sampling_rate)
        if a.ndim == 1:
            return out_t, np.interp(out_t, t, filtered)
        rows = [np.interp(out_t, t, row) for row in filtered.reshape(-1, t.size)]
        return out_t, np.stack(rows).reshape(*a.shape[:-1], out_t.size)

    def noise(self, n: int, seed: int | np.random.Generator | None = None) -> np.ndarray:
        """``n`` samples (m/s^2) of the instrument's noise, drawn from ``seed`` (zeros
        without noise)."""
        if self.noise_rms > 0:
            return as_generator(seed).normal(0.0, self.noise_rms, int(n))
        return np.zeros(int(n))


@functools.lru_cache(maxsize=64)
def _butter_lowpass(order: int, cutoff: float, fs: float) -> np.ndarray:
    """The Butterworth low-pass in second-order sections, designed once per (order,
    cut-off (Hz), input rate (Hz)): a sweep records thousands of runs through one sensor."""
    from scipy.signal import butter

    return butter(order, cutoff, btype="low", fs=fs, output="sos")
