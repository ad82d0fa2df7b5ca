"""Noise floors and false-alarm thresholds of spectral lines: when is a peak a line.

The statistics behind [identify][driveby.identify] (its module docstring states them):
a spectrum is Hann-windowed and zero-padded ``ZERO_PAD`` times; a floor is a median of
amplitudes around a line; for Gaussian noise the power of a resolution cell is
exponential, the median-based floor is as noisy as a mean of K / 2.08 cells, so a cell's
power over the floor follows F(2, 2 K / 2.08) and ``threshold_db`` is the visibility that
``cells`` cells all stay below with probability 1 - P_fa. Frequencies in Hz.
"""

from __future__ import annotations

import functools

import numpy as np

from ..validation import InputError

__all__ = ["CELLS_PER_BIN", "FALSE_ALARM", "HANN_CORRELATION", "MEDIAN_EFFICIENCY", "ZERO_PAD",
           "blind_floors", "floor_rows", "threshold_db", "thresholds_db"]

#: False-alarm probability per mode unless told otherwise (identify, the command line,
#: sweeps, reproduce).
FALSE_ALARM = 0.01

ZERO_PAD = 8
#: Cells per resolution bandwidth in the false-alarm count (see the module docstring).
CELLS_PER_BIN = 2.0
#: Variance of the median of exponential power over that of the mean (pi^2-free: 1/ln2^2).
MEDIAN_EFFICIENCY = 1.0 / np.log(2.0) ** 2
#: Hann-windowed bins 1/T apart are correlated: this many count as one independent cell.
HANN_CORRELATION = 1.5


def threshold_db(false_alarm: float, cells: float, floor_cells: float = np.inf) -> float:
    """Visibility (dB over the median floor) that ``cells`` cells of Gaussian noise all
    stay below with probability 1 - ``false_alarm``, the floor being the median of
    ``floor_cells`` independent cells (module docstring).

    Parameters
    ----------
    false_alarm : float
        P_fa, in (0, 1).
    cells : float
        Resolution cells searched (at least 1 counts).
    floor_cells : float
        Independent cells under the median floor (inf: a floor known exactly).

    Returns
    -------
    float
        The threshold (dB).

    Raises
    ------
    InputError
        ``false_alarm`` outside (0, 1).

    Examples
    --------
    >>> from driveby.analysis._detection import threshold_db
    >>> round(threshold_db(0.01, 10, 30), 1), round(threshold_db(0.5, 1), 2)
    (11.1, 0.0)
    """
    p = float(false_alarm)
    if not 0.0 < p < 1.0:
        raise InputError(f"`false_alarm` must be in (0, 1), got {false_alarm!r}.")
    return _threshold(p, float(cells), float(floor_cells))


@functools.lru_cache(maxsize=4096)
def _threshold(p: float, cells: float, floor_cells: float) -> float:
    """`threshold_db` of checked numbers, computed once per triple (the windows of a
    campaign's stacks repeat the same few cell counts)."""
    return float(thresholds_db(p, np.asarray(cells), np.asarray(floor_cells)))


def thresholds_db(p: float, cells: np.ndarray, floor_cells: np.ndarray) -> np.ndarray:
    """``threshold_db`` over arrays of ``cells`` and ``floor_cells`` (``p`` in (0, 1),
    checked by the caller)."""
    m = np.maximum(cells, 1.0)
    p_cell = -np.expm1(np.log1p(-p) / m)
    k_e = np.maximum(floor_cells, 2.0) / MEDIAN_EFFICIENCY
    with np.errstate(invalid="ignore"):
        x = np.where(np.isfinite(k_e), k_e * np.expm1(-np.log(p_cell) / k_e), -np.log(p_cell))
    return 10 * np.log10(x / np.log(2.0))


def floor_rows(f: np.ndarray, amps: np.ndarray, centre: float, half_band: float,
               exclude: list[tuple[float, float]]) -> tuple[np.ndarray, float]:
    """Median amplitude of every record within ``half_band`` of ``centre`` (f > 0), the
    ``exclude`` windows left out, and the number of independent cells it rests on (the
    same for every record: the selection depends on the frequencies only).

    Only the slice [centre - half_band, centre + half_band] is looked at (found by
    bisection in the sorted frequencies): O(window), not O(record)."""
    i0 = int(np.searchsorted(f, centre - half_band, side="left"))
    i1 = int(np.searchsorted(f, centre + half_band, side="right"))
    fw = f[i0:i1]
    sel = (np.abs(fw - centre) <= half_band) & (fw > 0)
    for lo, hi in exclude:
        sel &= ~((fw >= lo) & (fw <= hi))
    count = np.count_nonzero(sel)
    if count < 8:
        return np.full(amps.shape[0], np.nan), 0.0
    cells = count / ZERO_PAD / HANN_CORRELATION
    return median_rows(amps[:, i0:i1][:, sel]), cells


def median_rows(values: np.ndarray) -> np.ndarray:
    """``np.median(values, axis=1)`` of finite values, by one partition (the same numbers:
    the middle value, or the mean of the middle two)."""
    n = values.shape[1]
    half = n // 2
    if n % 2:
        return np.partition(values, half, axis=1)[:, half]
    part = np.partition(values, [half - 1, half], axis=1)
    return (part[:, half - 1] + part[:, half]) / 2.0


def blind_floors(f: np.ndarray, amps: np.ndarray, rows: np.ndarray, idx: np.ndarray,
                 half_band: float, own: float, duration: float,
                 exclude: list[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    """Floors of the blind search's peaks (record ``rows``, bin ``idx`` each), all at once.

    A peak's floor is the median amplitude on the grid of independent cells -- every
    ``ZERO_PAD``-th bin of the padded spectrum, ~1/T apart -- within ``half_band`` of the
    peak, its own line (``own`` either side) and the ``exclude`` windows left out; its
    cell count is the number of grid bins times their spacing over 1/T, over the Hann
    correlation. The window slides along each record's peaks in frequency order, its
    members kept in rank order (`driveby.analysis._detection_kernel.window_medians`): O(n log n) a
    record of n cells, however long the record and its windows.
    """
    from ._detection_kernel import window_medians

    if idx.size == 0:
        return np.zeros(0), np.zeros(0)
    g = f[::ZERO_PAD]
    dg = float(g[1] - g[0])
    # only the cells some window can reach (a cell to spare at each end)
    centres = f[idx]
    j0 = max(int(np.searchsorted(g, centres.min() - half_band, side="left")) - 1, 0)
    j1 = min(int(np.searchsorted(g, centres.max() + half_band, side="right")) + 1, g.size)
    g = np.ascontiguousarray(g[j0:j1])
    grid = np.ascontiguousarray(amps[:, ::ZERO_PAD][:, j0:j1])
    valid = g > 0
    for lo, hi in exclude:
        valid &= ~((g >= lo) & (g <= hi))
    order = np.lexsort((idx, rows))
    median = np.empty(idx.size)
    count = np.empty(idx.size, dtype=np.int64)
    sorted_median = np.empty(idx.size)
    sorted_count = np.empty(idx.size, dtype=np.int64)
    window_medians(grid, g, np.ascontiguousarray(rows[order], dtype=np.int64),
                   np.ascontiguousarray(centres[order]), float(half_band), float(own), valid,
                   sorted_median, sorted_count)
    median[order], count[order] = sorted_median, sorted_count
    ok = count >= 8
    return (np.where(ok, median, np.nan),
            np.where(ok, count * dg * duration / HANN_CORRELATION, 0.0))
