"""The summary the pass-condition studies print (traffic.py, wander.py): of a campaign's
mode-1 frequencies, the share of passes within 10 % of the bridge's f1, their median
shift from it and their spread (half the 16-84 % range), in percent."""

from __future__ import annotations

import numpy as np


def summary(frequencies: np.ndarray, f1: float) -> tuple[float, float, float]:
    """(share identified, median shift %, spread %) of ``frequencies`` (Hz; NaN: none)."""
    f = np.asarray(frequencies, dtype=float)
    near = np.isfinite(f) & (np.abs(f / f1 - 1) < 0.1)
    shift = 100 * (f[near] / f1 - 1)
    if not shift.size:
        return float(near.mean()), float("nan"), float("nan")
    lo, mid, hi = np.percentile(shift, [16, 50, 84])
    return float(near.mean()), float(mid), float(0.5 * (hi - lo))
