"""The parts of an identification, each reusable by a new estimator: the validated settings,
the search windows of the expected modes, the estimates in them, and the blind search.

``identify`` / ``identify_batch`` (driveby.analysis._identification) run them in order on a stack of
records' spectra; the definitions (windows, floors, thresholds, shift corrections) are in
that module's docstring and docs/identification.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import InputError, finite_array, positive
from ._detection import CELLS_PER_BIN, ZERO_PAD, blind_floors, floor_rows, threshold_db, thresholds_db

__all__ = ["BlindPeaks", "ModeEstimates", "Settings", "blind_search", "expected_modes",
           "refine_at", "settings", "shift", "vehicle_peak"]


@dataclass(frozen=True)
class Settings:
    """An identification's validated settings, for records on one uniform time base.

    Attributes
    ----------
    duration : float
        The record's duration T, one sample step included (s).
    resolution : float
        1 / T (Hz).
    sampling_rate : float
        Hz.
    speed, bridge_length : float or None
        m/s, m (None: no shift correction, no driving harmonics).
    expected : ndarray
        Expected bridge frequencies (Hz), increasing.
    vehicle_frequency : float or None
        Hz.
    false_alarm : float
        Per mode.
    band : (float, float)
        Blind-search band (Hz).
    search_width : float or None
        Half-width of the search windows (Hz), replacing n v / (2 L) + 2 / T.
    driving_harmonics : int
        Driving harmonics m v / L (m = 0..this) left out of the blind candidates.
    """

    duration: float
    resolution: float
    sampling_rate: float
    speed: float | None
    bridge_length: float | None
    expected: np.ndarray
    vehicle_frequency: float | None
    false_alarm: float
    band: tuple[float, float]
    search_width: float | None
    driving_harmonics: int

    @property
    def floor_half_width(self) -> float:
        """B = max(1.5 Hz, 20 / T): half-width of a floor band (Hz)."""
        return max(1.5, 20 * self.resolution)

    @property
    def vehicle_windows(self) -> list[tuple[float, float]]:
        """The vehicle's window f_v -+ 2 / T, left out of every floor (Hz)."""
        fv, res = self.vehicle_frequency, self.resolution
        return [(fv - 2 * res, fv + 2 * res)] if fv else []

    def windows(self) -> list[tuple[float, float]]:
        """The search window of every expected mode: f_n -+ (n v / (2 L) + 2 / T), or
        -+ ``search_width`` (Hz)."""
        out = []
        for k, fk in enumerate(self.expected):
            half = (self.search_width if self.search_width is not None
                    else shift(k + 1, self.speed, self.bridge_length) + 2 * self.resolution)
            out.append((fk - half, fk + half))
        return out


def shift(mode: int, speed: float | None, bridge_length: float | None) -> float:
    """The shift n v / (2 L) of mode n's pair of lines (Hz); 0 without speed or length."""
    return mode * speed / (2 * bridge_length) if (speed and bridge_length) else 0.0


def _sidebands_in_band(exp: np.ndarray, v: float, ell: float, res: float, fs: float,
                       duration: float) -> None:
    """Refuse a speed whose shifted lines f -+ n v / (2 L) of a mode leave the record."""
    for k, fk in enumerate(exp):
        sh = shift(k + 1, v, ell)
        if fk - sh - 2 * res < 0 or fk + sh + 2 * res > fs / 2:
            raise InputError(f"`speed` {v:g} m/s shifts mode {k + 1}'s lines by n v / (2 L) = "
                             f"+-{sh:.3g} Hz about {fk:g} Hz, outside the record's 0-{fs / 2:g} "
                             f"Hz (a crossing of {ell:g} m takes {ell / v:.3g} s; the record "
                             f"lasts {duration:.3g} s): is the speed right?")


def settings(t: np.ndarray, speed, bridge_length, expected, vehicle_frequency, false_alarm,
             band, search_width, driving_harmonics) -> Settings:
    """Validate an identification's parameters for the uniform time base ``t``."""
    duration = float(t[-1] - t[0] + (t[1] - t[0]))
    res = 1.0 / duration
    fs = 1.0 / (t[1] - t[0])
    v = None if speed is None else positive("speed", speed)
    ell = None if bridge_length is None else positive("bridge_length", bridge_length)
    exp = np.zeros(0) if expected is None else np.atleast_1d(finite_array("expected", expected))
    if exp.ndim != 1:
        raise InputError(f"`expected` must be a flat list of frequencies (Hz), got shape "
                         f"{exp.shape}.")
    if np.any(exp <= 0) or np.any(exp >= fs / 2):
        raise InputError(f"`expected` frequencies must lie in (0, {fs / 2:g}) Hz (Nyquist).")
    if exp.size > 1 and np.any(np.diff(exp) <= 0):
        raise InputError(f"`expected` frequencies must be distinct and increasing (mode 1 "
                         f"first), got {exp.tolist()}.")
    fv = None if vehicle_frequency is None else positive("vehicle_frequency", vehicle_frequency)
    if fv is not None and fv >= fs / 2:
        raise InputError(f"`vehicle_frequency` {fv:g} Hz is above the record's Nyquist "
                         f"frequency {fs / 2:g} Hz.")
    lines = np.sort(np.concatenate([exp, [fv] if fv else []]))
    if lines.size > 1 and np.min(np.diff(lines)) < 2 * res:
        raise InputError(
            f"the record ({duration:.3g} s, resolution {res:.3g} Hz) is too short to separate "
            f"the frequencies asked for (closest pair {np.min(np.diff(lines)):.3g} Hz apart; "
            f"needs >= {2 / np.min(np.diff(lines)):.3g} s)."
        )
    if exp.size and exp.min() < 2 * res:
        raise InputError(f"the record ({duration:.3g} s) is too short for {exp.min():.3g} Hz: "
                         f"needs >= {2 / exp.min():.3g} s.")
    if v and ell:
        _sidebands_in_band(exp, v, ell, res, fs, duration)
    p_fa = float(false_alarm)
    if not 0.0 < p_fa < 1.0:
        raise InputError(f"`false_alarm` must be in (0, 1), got {false_alarm!r}.")
    if band is not None and (np.ndim(band) != 1 or np.size(band) != 2):
        raise InputError(f"`band` must be (low, high) in Hz, got {band!r}.")
    lo_b, hi_b = (float(b) for b in band) if band is not None else (0.5, min(50.0, 0.4 * fs))
    if not 0 <= lo_b < hi_b:
        raise InputError(f"`band` must be (low, high) with 0 <= low < high, got {band!r}.")
    if isinstance(driving_harmonics, bool) or not isinstance(driving_harmonics,
                                                            int | np.integer) \
            or driving_harmonics < 0:
        raise InputError(f"`driving_harmonics` must be an integer >= 0, got "
                         f"{driving_harmonics!r}.")
    if v and ell:  # the harmonics m v / L above the band cannot be taken for anything
        driving_harmonics = min(int(driving_harmonics), int(np.ceil(hi_b * ell / v)) + 1)
    return Settings(duration, res, fs, v, ell, exp, fv, p_fa, (lo_b, hi_b), search_width,
                    driving_harmonics)


def refine_at(f: np.ndarray, amps: np.ndarray, rows: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Peak frequencies of records ``rows`` at bins ``idx``, each refined by a parabola
    through its log amplitudes at bins i-1, i, i+1 (the bin itself at the ends)."""
    rows, idx = np.asarray(rows, dtype=int), np.asarray(idx, dtype=int)
    nf = amps.shape[1]
    j = np.clip(idx, 1, nf - 2)
    y0, y1, y2 = (np.log(np.maximum(amps[rows, j + d], 1e-300)) for d in (-1, 0, 1))
    den = y0 - 2 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.where(den < 0, 0.5 * (y0 - y2) / den, 0.0)
    df = f[1] - f[0]
    inner = (idx > 0) & (idx < nf - 1)
    return np.where(inner, f[idx] + np.clip(off, -0.5, 0.5) * df, f[idx])


def vehicle_peak(f: np.ndarray, amps: np.ndarray, s: Settings) -> np.ndarray:
    """(n_records,) the vehicle's peak within f_v -+ 2 / T (Hz; NaN without f_v)."""
    n_rec = amps.shape[0]
    fv, res = s.vehicle_frequency, s.resolution
    if not fv:
        return np.full(n_rec, np.nan)
    i = np.flatnonzero((f >= fv - 2 * res) & (f <= fv + 2 * res))
    return refine_at(f, amps, np.arange(n_rec), i[np.argmax(amps[:, i], axis=1)])


@dataclass(frozen=True)
class ModeEstimates:
    """(n_records, n_modes) arrays of the expected modes, and the (n_modes,) thresholds."""

    frequencies: np.ndarray  # estimate, NaN where not detected (Hz)
    peak_frequencies: np.ndarray  # the raw peak in the window (Hz)
    visibility: np.ndarray  # dB
    threshold: np.ndarray  # dB: (n_modes,), or (n_records, n_modes) for per-record windows
    uncertainty: np.ndarray  # Hz
    kind: np.ndarray  # "peak", "pair midpoint", "shift-corrected"
    detected: np.ndarray  # bool


def expected_modes(f: np.ndarray, amps: np.ndarray, s: Settings,
                   expected: np.ndarray | None = None) -> ModeEstimates:
    """The peak, visibility, threshold and estimate of every expected mode of every record
    (the shift correction: module docstring of driveby.analysis._identification).

    ``expected`` (n_records, n_modes): each record about its own expected frequencies
    (a campaign's passes at their temperatures; ``s.expected`` only validated the count);
    the records that share a row are searched together, as one stack. The thresholds are
    then (n_records, n_modes) (a window's cells depend on where it falls); default every
    record about ``s.expected`` and (n_modes,) thresholds."""
    n_rec, n_exp = amps.shape[0], s.expected.size
    exp = np.broadcast_to(s.expected, (n_rec, n_exp)) if expected is None else expected
    rows = np.arange(n_rec)
    res, duration = s.resolution, s.duration
    est, peak_f, vis = (np.full((n_rec, n_exp), np.nan) for _ in range(3))
    thr = np.full((n_rec, n_exp), np.nan)
    unc = np.full((n_rec, n_exp), res)
    kinds = np.full((n_rec, n_exp), "peak", dtype=object)
    for k in range(n_exp):
        sh = shift(k + 1, s.speed, s.bridge_length)
        half = s.search_width if s.search_width is not None else sh + 2 * res  # `windows`
        values, where = np.unique(exp[:, k], return_inverse=True)
        i_pk = np.empty(n_rec, dtype=int)
        floor = np.empty(n_rec)
        tops = [np.empty(n_rec, dtype=int), np.empty(n_rec, dtype=int)]
        pair = sh > 0 and 2 * sh >= 2 * res
        for g, fk in enumerate(values):
            # one stack per expected value: all rows at once when they share it (no copy)
            rg: slice | np.ndarray = slice(None) if values.size == 1 else np.flatnonzero(where == g)
            lo, hi = fk - half, fk + half
            # the bins lo <= f <= hi (f increases: by bisection, the same bins)
            b0, b1 = int(np.searchsorted(f, lo, "left")), int(np.searchsorted(f, hi, "right"))
            if b1 <= b0:
                raise InputError(f"no spectral line in the search window of {fk:g} Hz.")
            i_pk[rg] = b0 + np.argmax(amps[rg, b0:b1], axis=1)
            floor[rg], cells = floor_rows(f, amps[rg] if values.size > 1 else amps, float(fk),
                                          s.floor_half_width, [(lo, hi), *s.vehicle_windows])
            thr[rg, k] = threshold_db(s.false_alarm, CELLS_PER_BIN * (hi - lo) * duration, cells)
            if pair:  # each line of the shifted pair within 1/T of its place
                for q, centre in enumerate((fk - sh, fk + sh)):
                    # |f - centre| <= res, tested on the bins bisection brackets it with
                    c0 = max(int(np.searchsorted(f, centre - 2 * res, "left")), 0)
                    c1 = int(np.searchsorted(f, centre + 2 * res, "right"))
                    w = c0 + np.flatnonzero(np.abs(f[c0:c1] - centre) <= res)
                    tops[q][rg] = w[np.argmax(amps[rg, w[0]:w[-1] + 1], axis=1)]
        has_floor = floor > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            vis[:, k] = np.where(has_floor, 20 * np.log10(amps[rows, i_pk] / floor), np.nan)
        peak_f[:, k] = refine_at(f, amps, rows, i_pk)
        value = peak_f[:, k].copy()
        if pair:
            above = np.ones(n_rec, dtype=bool)
            for j in tops:
                with np.errstate(divide="ignore", invalid="ignore"):
                    tv = np.where(has_floor, 20 * np.log10(amps[rows, j] / floor), -np.inf)
                above &= tv >= thr[:, k]
            midpoint = 0.5 * (refine_at(f, amps, rows, tops[0])
                              + refine_at(f, amps, rows, tops[1]))
            corrected = np.where(peak_f[:, k] < exp[:, k], peak_f[:, k] + sh, peak_f[:, k] - sh)
            value = np.where(above, midpoint, corrected)
            kinds[:, k] = np.where(above, "pair midpoint", "shift-corrected")
        else:
            unc[:, k] = res + sh
        est[:, k] = value
    detected = np.nan_to_num(vis, nan=-np.inf) >= thr
    threshold = thr[0].copy() if expected is None else thr
    return ModeEstimates(np.where(detected, est, np.nan), peak_f, vis, threshold, unc, kinds,
                         detected)


@dataclass(frozen=True)
class BlindPeaks:
    """Every peak of the band above the band-wide threshold, of every record: its record
    (row), frequency (Hz), amplitude and visibility (dB)."""

    rows: np.ndarray
    frequency: np.ndarray
    amplitude: np.ndarray
    visibility: np.ndarray

    def of(self, row: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(frequency, amplitude, visibility) of one record's peaks."""
        mine = self.rows == row
        return self.frequency[mine], self.amplitude[mine], self.visibility[mine]


def blind_search(f: np.ndarray, amps: np.ndarray, s: Settings) -> BlindPeaks:
    """Every peak of the band whose visibility over its own floor passes the band-wide
    threshold, for every record at once."""
    from scipy.signal import find_peaks

    lo_b, hi_b = s.band
    b0 = int(np.searchsorted(f, lo_b, side="left"))
    b1 = int(np.searchsorted(f, hi_b, side="right"))
    pad_lo, pad_hi = int(b0 > 0), int(b1 < f.size)  # zeros beside the band, as outside it
    found_rows, found_idx = [], []
    for r in range(amps.shape[0]):
        seg = np.zeros(b1 - b0 + pad_lo + pad_hi)
        seg[pad_lo:seg.size - pad_hi] = amps[r, b0:b1]
        idx, _ = find_peaks(seg, distance=max(1, ZERO_PAD))
        found_idx.append(idx + b0 - pad_lo)
        found_rows.append(np.full(idx.size, r))
    p_rows = np.concatenate(found_rows).astype(int)
    p_idx = np.concatenate(found_idx).astype(int)
    blind_cells = CELLS_PER_BIN * (hi_b - lo_b) * s.duration
    floors, counts = blind_floors(f, amps, p_rows, p_idx, s.floor_half_width,
                                  2 * s.resolution, s.duration, s.vehicle_windows)
    with np.errstate(divide="ignore", invalid="ignore"):
        p_vis = np.where(floors > 0, 20 * np.log10(amps[p_rows, p_idx] / floors), np.nan)
    keep = (floors > 0) & (p_vis >= thresholds_db(s.false_alarm, np.asarray(blind_cells),
                                                  counts))
    p_rows, p_idx, p_vis = p_rows[keep], p_idx[keep], p_vis[keep]
    return BlindPeaks(p_rows, refine_at(f, amps, p_rows, p_idx), amps[p_rows, p_idx], p_vis)
