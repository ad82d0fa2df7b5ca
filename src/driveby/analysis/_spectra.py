"""Amplitude spectra and the frequencies to expect in a passing vehicle's response.

Frequencies in Hz throughout. For a vehicle at speed v on a simple span L (paper
Section 6, corrected):

- vehicle: f_v (its own modes on a rigid road);
- shifted bridge: f_b,n - n v / (2 L) and f_b,n + n v / (2 L) (omega_b,n -+ n pi v / L);
- driving: 0 and n v / L for mode n (2 n pi v / L rad/s). The paper's (n +- 1) pi v / L
  (Eqs. 21-24) agrees with this only for n = 1: the load term sin(n pi v t / L) times the
  mode shape at the contact point, sin(n pi v t / L), is a square, whose frequencies are
  0 and 2 n pi v / L;
- roughness: spatial frequency times v, over the profile's band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import InputError, choice, finite_array, positive, positive_int, uniform_step

__all__ = ["ExpectedFrequencies", "Spectrum", "amplitude_spectrum", "expected_frequencies",
           "stacked_spectra"]


@dataclass(frozen=True)
class Spectrum:
    """One-sided amplitude spectrum.

    Attributes
    ----------
    frequency : ndarray
        Frequencies (Hz).
    amplitude : ndarray
        Amplitude in the signal's unit: a sinusoid of amplitude A shows a peak of A (at a
        bin centre; less between bins, by up to 36 % without a window).
    resolution : float
        1 / T (Hz), T the record's duration: the finest separable frequency difference.
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    resolution: float

    def peak(self, fmin: float, fmax: float) -> tuple[float, float]:
        """(frequency, amplitude) of the largest amplitude in [fmin, fmax] Hz."""
        sel = (self.frequency >= fmin) & (self.frequency <= fmax)
        if not np.any(sel):
            raise InputError(f"no spectral line in [{fmin}, {fmax}] Hz.")
        i = np.flatnonzero(sel)[np.argmax(self.amplitude[sel])]
        return float(self.frequency[i]), float(self.amplitude[i])


#: Complex values per FFT call in ``stacked_spectra`` (8 MiB).
_FFT_CHUNK = 2**19


def _fast_length(n: int) -> int:
    import scipy.fft

    return int(scipy.fft.next_fast_len(int(n), real=True))


def amplitude_spectrum(time, signal, *, window: str | None = None, zero_pad: int = 1,
                       detrend: bool = True) -> Spectrum:
    """FFT amplitude spectrum of a uniformly sampled record.

    Parameters
    ----------
    time : array_like
        Sample times (s), uniform.
    signal : array_like
        Record (any unit).
    window : {None, "hann", "hamming", "blackman"}
        Taper; the amplitude is corrected by the window's coherent gain.
    zero_pad : int
        Pad to ``zero_pad`` times the record length (interpolates the spectrum; the
        resolution 1/T does not change). For ``zero_pad > 1`` the padded length is rounded
        up to the next length the FFT handles fast (at most a few per cent more: a record
        of 15 001 samples padded 8 times would otherwise need a slow prime-factor FFT).
    detrend : bool
        Remove the mean first.

    Returns
    -------
    Spectrum
        Frequencies (Hz) from 0 and amplitudes (the signal's unit), resolution 1/T.

    Raises
    ------
    InputError
        Non-uniform or too short times, a signal of another length, an unknown window.

    Examples
    --------
    >>> import numpy as np, driveby as db
    >>> t = np.arange(0, 10, 0.01)
    >>> spec = db.amplitude_spectrum(t, 0.5 * np.sin(2 * np.pi * 3.0 * t), window="hann")
    >>> round(float(spec.peak(2.0, 4.0)[0]), 2)
    3.0
    """
    t = finite_array("time", time, ndim=1)
    y = finite_array("signal", signal, ndim=1)
    if t.size != y.size or t.size < 4:
        raise InputError(f"`time` and `signal` must have one length >= 4, got {t.size}, {y.size}.")
    freq, amp, res = stacked_spectra(t, y[None, :], window=window, zero_pad=zero_pad,
                                     detrend=detrend)
    return Spectrum(freq, amp[0], res)


def stacked_spectra(time, signals, *, window: str | None = None, zero_pad: int = 1,
                    detrend: bool = True) -> tuple[np.ndarray, np.ndarray, float]:
    """Amplitude spectra of records on one time base, in one FFT call.

    The computation of [amplitude_spectrum][driveby.amplitude_spectrum] (which calls
    this with one row), for a stack of records.

    Parameters
    ----------
    time : array_like
        Sample times (s), uniform, shared by every record.
    signals : array_like
        (n_records, n_samples) records (any unit), finite.
    window, zero_pad, detrend
        As for [amplitude_spectrum][driveby.amplitude_spectrum].

    Returns
    -------
    frequency : ndarray
        (n_freq,) Hz.
    amplitude : ndarray
        (n_records, n_freq), the signals' unit.
    resolution : float
        1/T (Hz).

    Raises
    ------
    InputError
        Non-uniform or too short times, records of another length, an unknown window.

    Examples
    --------
    >>> import numpy as np, driveby as db
    >>> t = np.arange(0, 10, 0.01)
    >>> f, amp, res = db.analysis.stacked_spectra(t, [np.sin(2 * np.pi * 3 * t),
    ...                                              np.sin(2 * np.pi * 5 * t)], window="hann")
    >>> [round(float(f[i]), 1) for i in np.argmax(amp, axis=1)], res
    ([3.0, 5.0], 0.1)
    """
    t = finite_array("time", time, ndim=1)
    y = np.asarray(signals, dtype=float)
    if y.ndim != 2 or y.shape[1] != t.size or t.size < 4:
        raise InputError(f"`signals` must be (n_records, {t.size}) with >= 4 samples, got "
                         f"shape {y.shape}.")
    step = uniform_step(t)
    pad = positive_int("zero_pad", zero_pad)
    if detrend:
        y = y - y.mean(axis=1, keepdims=True)
    n = t.size
    if window is None:
        w = np.ones(n)
    else:
        window = choice("window", window, ("hann", "hamming", "blackman"))
        w = getattr(np, window if window != "hann" else "hanning")(n)
    nfft = n if pad == 1 else _fast_length(n * pad)
    amp = np.empty((y.shape[0], nfft // 2 + 1))
    gain = np.sum(w)
    from scipy import fft  # pocketfft as NumPy's, with plans kept: measured 1.7x faster

    # a few records per FFT call: the complex spectra of a whole stack would be many times
    # the records' size and slower to write than to compute
    rows = max(1, _FFT_CHUNK // (nfft // 2 + 1))
    for i in range(0, y.shape[0], rows):
        amp[i:i + rows] = 2.0 * np.abs(fft.rfft(y[i:i + rows] * w, n=nfft, axis=1)) / gain
    amp[:, 0] /= 2.0
    freq = np.fft.rfftfreq(nfft, step)
    return freq, amp, 1.0 / (n * step)


@dataclass(frozen=True)
class ExpectedFrequencies:
    """Frequencies (Hz) expected in a vehicle's response on a simple span.

    Attributes
    ----------
    vehicle : ndarray
        Vehicle natural frequencies on a rigid road.
    bridge : ndarray
        f_b,n, n = 1..n_modes.
    shifted_lower, shifted_upper : ndarray
        f_b,n -+ n v / (2 L).
    driving : ndarray
        (n_modes, 2): 0 and n v / L.
    roughness_band : (float, float)
        Time frequencies spanned by the road's spatial band at speed v ((0, 0) if smooth).
    """

    vehicle: np.ndarray
    bridge: np.ndarray
    shifted_lower: np.ndarray
    shifted_upper: np.ndarray
    driving: np.ndarray
    roughness_band: tuple[float, float]


def expected_frequencies(bridge, vehicles, speed: float, road=None, *,
                         n_modes: int = 3, span: float | None = None) -> ExpectedFrequencies:
    """Frequencies expected in the response of ``vehicles`` crossing ``bridge`` at ``speed``.

    Parameters
    ----------
    bridge : Bridge
    vehicles : Vehicle or sequence of Vehicle
    speed : float
        Vehicle speed v (m/s).
    road : RoadProfile, optional
        Gives the roughness band (spatial band times v); none for a smooth road.
    n_modes : int
        Bridge modes listed.
    span : float, optional
        The span (m) the shift n v / (2 L) refers to (default: the bridge's first span).

    Returns
    -------
    ExpectedFrequencies
        Vehicle, bridge, shifted bridge (f_b,n ± n v / 2L), driving (n v / L) frequencies
        (Hz) and the roughness band (Hz).

    Raises
    ------
    InputError
        A non-positive speed or mode count.

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    >>> exp = db.expected_frequencies(bridge, db.SprungMass(1000.0, 170e3), 2.0)
    >>> [round(float(f), 3) for f in exp.bridge]
    [3.829, 15.315, 34.46]
    """
    v = positive("speed", speed)
    n = positive_int("n_modes", n_modes)
    from ..model import convoy

    fleet = convoy(vehicles)
    fv = np.unique(np.concatenate([veh.frequencies() for veh in fleet]))
    fb = bridge.frequencies(n)
    ell = float(bridge.spans[0]) if span is None else positive("span", span)
    modes = np.arange(1, n + 1)
    shift = modes * v / (2 * ell)
    driving = np.stack([np.zeros(n), modes * v / ell], axis=1)
    band = (0.0, 0.0)
    if road is not None and road.harmonics is not None:
        k = road.harmonics.wavenumber
        band = (float(k.min() * v / (2 * np.pi)), float(k.max() * v / (2 * np.pi)))
    return ExpectedFrequencies(fv, fb, fb - shift, fb + shift, driving, band)
