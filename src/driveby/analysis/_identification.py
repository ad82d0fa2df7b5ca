"""Identification of bridge frequencies from an acceleration record.

Definitions (docs/identification.md has the reasoning):

Spectrum
    Hann-windowed amplitude spectrum, zero-padded 8x (interpolation only: the resolution
    stays 1/T, T the record's duration).
Visibility of bridge mode n (dB)
    20 log10(A_n / m_n): A_n is the largest amplitude in the search window
    W_n = f_n -+ (n v / (2 L) + 2 / T) (the shifted pair plus the Hann main lobe); m_n is the
    median amplitude over the floor band f_n -+ B, B = max(1.5 Hz, 20 / T), outside W_n and
    outside the vehicle's window.
Decision
    Mode n is identified when its visibility exceeds a threshold set from the false-alarm
    probability P_fa. For noise, the power |X|^2 of a resolution cell is exponential with
    mean mu; the floor estimates mu as median(|X|^2) / ln 2 from K cells, which is as noisy
    as a mean of K / 2.08 cells, so the ratio |X|^2 / mu_hat follows F(2, 2 K_e) with
    K_e = K / 2.08 and exceeds x with probability (1 + x / K_e)^-K_e. The window holds
    M = 2 width T cells (factor 2: the maximum of the interpolated spectrum lies between
    cells), so a cell may exceed x with p = 1 - (1 - P_fa)^(1/M):
    x = K_e (p^(-1/K_e) - 1), threshold = 10 log10(x / ln 2) dB. K counts floor bins 1/T
    apart divided by 1.5 (the Hann window correlates neighbours).
Blind search
    Every peak of the band whose visibility over its own floor passes the band-wide
    threshold; that floor is the median over the grid of independent cells (every
    ``ZERO_PAD``-th bin, ~1/T apart) within B of the peak, its own line (2/T either side)
    and the vehicle's window left out, K counting those cells.
Estimate
    The peak frequency, refined by a parabola through the log amplitudes of the padded
    spectrum; ``frequencies`` corrects it for the shift: the midpoint when both lines of
    the shifted pair are found, the peak -+ n v / (2 L) when one is found and the pair is
    resolvable (n v / L >= 2 / T), the peak itself when the pair merges (``kind``).
    Uncertainty: the resolution 1/T, plus the shift n v / (2 L) for a merged pair (its peak
    can sit anywhere between the two lines, depending on their relative phase).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..validation import InputError, steps_uniform
from ._detection import (
    CELLS_PER_BIN,
    FALSE_ALARM,
    HANN_CORRELATION,
    MEDIAN_EFFICIENCY,
    ZERO_PAD,
    threshold_db,
)
from ._search import (
    BlindPeaks,
    ModeEstimates,
    Settings,
    blind_search,
    expected_modes,
    settings,
    shift,
    vehicle_peak,
)
from ._spectra import Spectrum, stacked_spectra

__all__ = [
    "CELLS_PER_BIN",
    "HANN_CORRELATION",
    "MAX_ABS_ACCELERATION",
    "MEDIAN_EFFICIENCY",
    "STACK_VALUES",
    "ZERO_PAD",
    "Identification",
    "Peak",
    "check_record",
    "identified_frequencies",
    "identify",
    "identify_batch",
    "records_per_stack",
    "threshold_db",
]

#: Most spectral values (records x padded length) that ``identify_batch`` holds at once
#: (2^23: 64 MiB of amplitudes).
STACK_VALUES = 2**23


@dataclass(frozen=True)
class Peak:
    """A spectral peak: frequency (Hz), amplitude, visibility (dB over its local floor)
    and, when the bridge and vehicle are known, its family and mode."""

    frequency: float
    amplitude: float
    visibility: float
    family: str = "unknown"
    mode: int = 0


@dataclass(frozen=True, eq=False)
class Identification:
    """Result of [identify][driveby.identify] (frequencies in Hz, visibilities in dB).

    Attributes
    ----------
    frequencies : ndarray
        Bridge-frequency estimate for each expected mode (shift-corrected, see ``kind``);
        NaN where not identified.
    peak_frequencies : ndarray
        The raw (interpolated) peak in each search window, identified or not.
    kind : tuple of str
        "peak", "shift-corrected" or "pair midpoint" per mode.
    visibility : ndarray
        Visibility of each expected mode (dB).
    threshold : ndarray
        Visibility needed for identification at the false-alarm probability (dB).
    identified : ndarray of bool
    uncertainty : ndarray
        Per mode (Hz): 1/T, plus n v / (2 L) where the shifted pair merges ("peak").
    resolution : float
        1/T (Hz).
    vehicle_frequency : float
        Peak near the given vehicle frequency (NaN if none was given).
    candidates : ndarray
        Blind search: candidate bridge frequencies, strongest first, at least 2/T apart.
    candidate_visibility : ndarray
        Their visibilities (dB).
    peaks : tuple of Peak
        Every peak above the blind threshold, classified when possible.
    spectrum : Spectrum
    false_alarm : float
        The false-alarm probability used (per mode and for the blind search).
    """

    frequencies: np.ndarray
    peak_frequencies: np.ndarray
    kind: tuple[str, ...]
    visibility: np.ndarray
    threshold: np.ndarray
    identified: np.ndarray
    uncertainty: np.ndarray
    resolution: float
    vehicle_frequency: float
    candidates: np.ndarray
    candidate_visibility: np.ndarray
    peaks: tuple[Peak, ...]
    spectrum: Spectrum
    false_alarm: float
    expected: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def mode_rows(self) -> list[dict[str, Any]]:
        """One plain dict per expected mode (the one flat form of an identification, used
        by the command line, the reproduction and the sweeps).

        Keys: ``mode`` (1-based), ``expected_hz``, ``frequency_hz`` (NaN if not
        identified), ``peak_hz``, ``kind``, ``uncertainty_hz``, ``visibility_db``,
        ``threshold_db``, ``identified``.
        """
        return [{"mode": k + 1, "expected_hz": float(self.expected[k]),
                 "frequency_hz": float(self.frequencies[k]),
                 "peak_hz": float(self.peak_frequencies[k]), "kind": self.kind[k],
                 "uncertainty_hz": float(self.uncertainty[k]),
                 "visibility_db": float(self.visibility[k]),
                 "threshold_db": float(self.threshold[k]), "identified": bool(self.identified[k])}
                for k in range(self.expected.size)]


#: Largest |acceleration| accepted (any unit): far beyond any record, far below overflow
#: of the squared spectrum.
MAX_ABS_ACCELERATION = 1e100
#: Longest interval between time stamps (in median steps) that resampling bridges; a longer
#: one is a gap in the record, not jitter.
MAX_RESAMPLED_GAP = 10


def _real(name: str, values) -> np.ndarray:
    """``values`` as a float array, refusing what is not a real number (complex, bool,
    text, objects) and masked arrays (their masked samples would be read as data)."""
    if np.ma.isMaskedArray(values):
        raise InputError(f"`{name}` is a masked array: drop or fill the masked samples first.")
    try:
        arr = np.asarray(values)
    except ValueError:  # ragged rows
        raise InputError(f"`{name}` must be a regular array (rows of one length).") from None
    if arr.dtype.kind not in "iuf":
        raise InputError(f"`{name}` must hold real numbers, got dtype {arr.dtype}.")
    return arr.astype(float)


def check_record(time, acceleration, *, resample: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Validate a record: same lengths, no NaN, uniform time stamps (or resample)."""
    t = _real("time", time)
    a = _real("acceleration", acceleration)
    if t.ndim != 1 or a.ndim != 1 or t.size != a.size:
        raise InputError(f"`time` and `acceleration` must be 1-D of one length, got shapes "
                         f"{t.shape} and {a.shape}.")
    if t.size < 16:
        raise InputError(f"the record must have at least 16 samples, got {t.size}.")
    _refuse_gaps("time", t, "record")
    _refuse_gaps("acceleration", a, "record")
    peak = float(np.max(np.abs(a)))
    if peak > MAX_ABS_ACCELERATION:
        raise InputError(f"`acceleration` reaches {peak:.3g}: beyond {MAX_ABS_ACCELERATION:g} "
                         "its spectrum overflows; is the record in m/s^2?")
    tu = _uniform_grid(t, resample)
    return (t, a) if tu is None else (tu, np.interp(tu, t, a))


def _refuse_gaps(name: str, values: np.ndarray, what: str) -> None:
    """A one-line error naming the first NaN or inf of 1-D ``values``."""
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise InputError(f"`{name}` has NaN or inf at sample {bad[0]} ({bad.size} in all): a "
                         f"gap; cut the {what} or fill the gap before identifying.")


def _uniform_grid(t: np.ndarray, resample: bool) -> np.ndarray | None:
    """None if the time stamps ``t`` (finite) are uniform; else, with ``resample``, the
    uniform grid to interpolate the record onto (refused without)."""
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise InputError("`time` must increase strictly.")
    if not steps_uniform(dt):  # uniform up to the jitter of text-formatted stamps
        gap = int(np.argmax(dt))
        if dt[gap] > MAX_RESAMPLED_GAP * np.median(dt):
            raise InputError(f"`time` has a gap of {dt[gap]:.3g} s after t = {t[gap]:.6g} s "
                             f"({dt[gap] / np.median(dt):.0f} steps): resampling would invent "
                             "the samples; identify the parts either side apart.")
        if not resample:
            raise InputError("`time` stamps are not uniform (spread of the step "
                             f"{np.ptp(dt):.3g} s); pass resample=True to interpolate onto a "
                             "uniform grid.")
        step = float(np.median(dt))
        tu = np.arange(t[0], t[-1] + 0.5 * step, step)
        return tu[tu <= t[-1]]
    return None


def _check_stack(time, accelerations, resample: bool) -> tuple[np.ndarray, np.ndarray]:
    """``check_record`` for records (rows of ``accelerations``) on one time base."""
    t = _real("time", time)
    a = _real("accelerations", accelerations)
    if t.ndim != 1 or a.ndim != 2 or a.shape[1] != t.size or a.shape[0] < 1:
        raise InputError(f"`accelerations` must be (n_records, n_samples) on the 1-D `time` "
                         f"({t.size} samples), got shapes {a.shape} and {t.shape}.")
    if t.size < 16:
        raise InputError(f"the record must have at least 16 samples, got {t.size}.")
    _refuse_gaps("time", t, "records")
    bad = ~np.isfinite(a)
    if bad.any():
        r, i = np.argwhere(bad)[0]
        raise InputError(f"`accelerations` row {r} has NaN or inf at sample {i} "
                         f"({np.count_nonzero(bad[r])} in that row): a gap; cut the records or "
                         "fill the gap before identifying.")
    peak = float(np.max(np.abs(a)))
    if peak > MAX_ABS_ACCELERATION:
        raise InputError(f"`accelerations` reach {peak:.3g}: beyond {MAX_ABS_ACCELERATION:g} "
                         "their spectra overflow; are the records in m/s^2?")
    tu = _uniform_grid(t, resample)
    if tu is None:
        return t, a
    return tu, np.stack([np.interp(tu, t, row) for row in a])


def records_per_stack(n_samples: int) -> int:
    """How many records of ``n_samples`` ``identify_batch`` identifies at a time: a stack's
    padded spectra (and each result's own copy) are ``ZERO_PAD`` times its records, so at
    most ``STACK_VALUES`` spectral values are held however many records come."""
    return max(1, STACK_VALUES // (ZERO_PAD * int(n_samples)))


def identify(time, acceleration, speed: float | None = None, bridge_length: float | None = None,
             expected=None, vehicle_frequency: float | None = None, *,
             false_alarm: float = FALSE_ALARM, band: tuple[float, float] | None = None,
             search_width: float | None = None, resample: bool = False,
             driving_harmonics: int = 10) -> Identification:
    """Bridge frequencies in a vehicle's acceleration record (see the module docstring).

    Parameters
    ----------
    time, acceleration : array_like
        The record (s, m/s^2), uniformly sampled.
    speed : float, optional
        Vehicle speed v (m/s); with ``bridge_length`` it gives the shift n v / (2 L) and the
        driving frequencies n v / L excluded from blind candidates.
    bridge_length : float, optional
        Span L (m).
    expected : array_like, optional
        Approximate bridge frequencies (Hz) to look near (mode n = position + 1).
    vehicle_frequency : float, optional
        The vehicle's frequency (Hz): measured and never a bridge candidate.
    false_alarm : float
        Probability that noise alone is declared a bridge frequency, per expected mode
        and for the blind search as a whole.
    band : (float, float), optional
        Blind search band (Hz); default 0.5 Hz to 0.4 x the sampling rate (at most 50 Hz).
    search_width : float, optional
        Half-width (Hz) of the search windows, replacing n v / (2 L) + 2 / T.
    resample : bool
        Interpolate non-uniform time stamps onto a uniform grid instead of refusing them.

    Returns
    -------
    Identification
        Per expected mode: estimate, visibility, threshold, identified; blind candidates.

    Raises
    ------
    InputError
        A record that is too short, not finite, not uniformly sampled (unless
        ``resample``), or parameters out of range (named in the message).

    Examples
    --------
    >>> import numpy as np, driveby as db
    >>> t = np.arange(0, 15, 0.005)
    >>> rng = np.random.default_rng(1)
    >>> a = np.sin(2 * np.pi * 3.9 * t) + 0.1 * rng.normal(size=t.size)
    >>> idn = db.identify(t, a, expected=[3.9])
    >>> bool(idn.identified[0]), round(float(idn.frequencies[0]), 1)
    (True, 3.9)
    """
    t, a = check_record(time, acceleration, resample=resample)
    return _identify_stack(t, a[None, :], speed, bridge_length, expected, vehicle_frequency,
                           false_alarm, band, search_width, driving_harmonics)[0]


def identify_batch(time, accelerations, speed: float | None = None,
                   bridge_length: float | None = None, expected=None,
                   vehicle_frequency: float | None = None, *, false_alarm: float = FALSE_ALARM,
                   band: tuple[float, float] | None = None, search_width: float | None = None,
                   resample: bool = False, driving_harmonics: int = 10) -> list[Identification]:
    """[identify][driveby.identify] for many records on one time base, at once.

    The records are stacked: one FFT call for all, and the windows, floors, thresholds and
    estimates computed over arrays. Each result equals what ``identify`` gives for that
    record (``identify`` is this with one record).

    Parameters
    ----------
    time : array_like
        Sample times (s), uniform, shared by every record.
    accelerations : array_like
        (n_records, n_samples) records (m/s^2).
    speed, bridge_length, expected, vehicle_frequency, false_alarm, band, search_width, \
resample, driving_harmonics
        As for [identify][driveby.identify], the same for every record.

    Returns
    -------
    list of Identification
        One per record, in order.

    Raises
    ------
    InputError
        As ``identify``; a record with NaN or inf is named by its row.

    Examples
    --------
    >>> import numpy as np, driveby as db
    >>> t = np.arange(0, 15, 0.005)
    >>> rng = np.random.default_rng(1)
    >>> a = [np.sin(2 * np.pi * f * t) + 0.1 * rng.normal(size=t.size) for f in (3.8, 4.0)]
    >>> [round(float(i.frequencies[0]), 1) for i in db.identify_batch(t, a, expected=[3.9])]
    [3.8, 4.0]
    """
    t, a = _check_stack(time, accelerations, resample)
    per = records_per_stack(t.size)
    out: list[Identification] = []
    for i in range(0, a.shape[0], per):
        out += _identify_stack(t, a[i:i + per], speed, bridge_length, expected,
                               vehicle_frequency, false_alarm, band, search_width,
                               driving_harmonics)
    return out


def identified_frequencies(time, accelerations, speed: float | None, bridge_length: float | None,
                           expected, vehicle_frequency: float | None = None, *,
                           false_alarm: float = FALSE_ALARM) -> np.ndarray:
    """The expected modes' frequencies of many records on one time base, each record
    looking about its own expected frequencies: ``identify_batch``'s ``frequencies``
    where ``identified`` (NaN elsewhere), without the blind search.

    Parameters
    ----------
    time, accelerations, speed, bridge_length, vehicle_frequency, false_alarm
        As for [identify_batch][driveby.identify_batch].
    expected : array_like
        (n_records, n_modes) each record's expected bridge frequencies (Hz), e.g. the
        bridge's at each pass's temperature.

    Returns
    -------
    ndarray
        (n_records, n_modes) Hz, NaN where a mode was not identified. Row r equals
        ``identify_batch(time, [accelerations[r]], ..., expected[r])``'s.

    Raises
    ------
    InputError
        As ``identify_batch``; ``expected`` not one row per record.
    """
    t, a = _check_stack(time, accelerations, False)
    exp = np.asarray(expected, dtype=float)
    if exp.ndim != 2 or exp.shape[0] != a.shape[0]:
        raise InputError(f"`expected` must be (n_records, n_modes) with one row per record "
                         f"({a.shape[0]}), got shape {exp.shape}.")
    s = settings(t, speed, bridge_length, exp[0], vehicle_frequency, false_alarm, None, None,
                 10)
    # every row as `settings` checks one (the first that fails is named by it)
    with np.errstate(invalid="ignore"):
        lines = np.sort(np.concatenate([exp, np.full((exp.shape[0], 1 if s.vehicle_frequency
                                                       else 0), s.vehicle_frequency or 0.0)],
                                       axis=1), axis=1)
        ok = (np.all(np.isfinite(exp), axis=1) & np.all(exp > 0, axis=1)
              & np.all(exp < s.sampling_rate / 2, axis=1)
              & np.all(np.diff(exp, axis=1) > 0, axis=1)
              & np.all(np.diff(lines, axis=1) >= 2 * s.resolution, axis=1)
              & (np.min(exp, axis=1) >= 2 * s.resolution))
    if not np.all(ok):
        settings(t, speed, bridge_length, exp[int(np.argmin(ok))], vehicle_frequency,
                 false_alarm, None, None, 10)
    out = np.empty(exp.shape)
    per = records_per_stack(t.size)
    for lo in range(0, a.shape[0], per):
        f, amps, _ = stacked_spectra(t, a[lo:lo + per], window="hann", zero_pad=ZERO_PAD)
        out[lo:lo + per] = expected_modes(f, amps, s, exp[lo:lo + per]).frequencies
    return out


def _identify_stack(t: np.ndarray, accelerations: np.ndarray, speed, bridge_length, expected,
                    vehicle_frequency, false_alarm, band, search_width,
                    driving_harmonics) -> list[Identification]:
    """The identification of every row of ``accelerations`` (checked records on the
    uniform time base ``t``), in the parts of driveby.analysis._search: settings, the vehicle's
    peak, the expected modes, the blind search; then each record's result."""
    s = settings(t, speed, bridge_length, expected, vehicle_frequency, false_alarm, band,
                 search_width, driving_harmonics)
    f, amps, spec_res = stacked_spectra(t, accelerations, window="hann", zero_pad=ZERO_PAD)
    f_vehicle = vehicle_peak(f, amps, s)
    modes = expected_modes(f, amps, s)
    blind = blind_search(f, amps, s)
    return [_one(s, r, f, amps, spec_res, f_vehicle[r], modes, blind)
            for r in range(amps.shape[0])]


def _one(s: Settings, r: int, f, amps, spec_res, f_vehicle: float, modes: ModeEstimates,
         blind: BlindPeaks) -> Identification:
    """Record ``r``'s identification: its modes, and its blind peaks classified and
    reduced to candidates (driving harmonics and the vehicle left out, one per line)."""
    v, ell, res, fv = s.speed, s.bridge_length, s.resolution, s.vehicle_frequency
    excluded = list(s.vehicle_windows)
    if v and ell:
        excluded += [(m * v / ell - 1.5 * res, m * v / ell + 1.5 * res)
                     for m in range(0, s.driving_harmonics + 1)]
    peaks = tuple(_classify(float(fr), float(am), float(vi), s.expected, fv, v, ell, res)
                  for fr, am, vi in zip(*blind.of(r), strict=True))
    cand = [(p.frequency, p.visibility) for p in peaks
            if not any(lo <= p.frequency <= hi for lo, hi in excluded)]
    cand.sort(key=lambda c: -c[1])
    # one candidate per line: drop peaks within 2/T of a stronger one (side lobes, the
    # other line of a shifted pair)
    kept: list[tuple[float, float]] = []
    for c in cand:
        if all(abs(c[0] - q[0]) > 2 * res for q in kept):
            kept.append(c)
    amp_r = amps[r] if amps.shape[0] == 1 else amps[r].copy()  # a result keeps its own row
    return Identification(
        frequencies=modes.frequencies[r], peak_frequencies=modes.peak_frequencies[r],
        kind=tuple(modes.kind[r]), visibility=modes.visibility[r],
        threshold=modes.threshold.copy(), identified=modes.detected[r],
        uncertainty=modes.uncertainty[r], resolution=res, vehicle_frequency=float(f_vehicle),
        candidates=np.array([c[0] for c in kept]),
        candidate_visibility=np.array([c[1] for c in kept]), peaks=peaks,
        spectrum=Spectrum(f, amp_r, spec_res), false_alarm=s.false_alarm, expected=s.expected,
    )


def _classify(fr, am, vi, exp, fv, v, ell, res) -> Peak:
    """Family of a peak: vehicle, shifted bridge, driving, or unknown (tolerance 2/T)."""
    tol = 2 * res
    if fv and abs(fr - fv) <= tol:
        return Peak(fr, am, vi, "vehicle")
    for k, fk in enumerate(exp):
        if abs(fr - fk) <= shift(k + 1, v, ell) + tol:
            return Peak(fr, am, vi, "shifted bridge", k + 1)
    if v and ell:
        n = round(fr * ell / v)
        if n >= 1 and abs(fr - n * v / ell) <= 1.5 * res:
            return Peak(fr, am, vi, "driving", n)
    return Peak(fr, am, vi, "unknown")
