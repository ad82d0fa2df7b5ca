"""Benchmark: the blind search's noise floors of every peak, for records of growing length.

16 records of white noise sampled at 200 Hz, 15 s, 60 s and 300 s; every peak below 40 Hz
(``find_peaks``, one ZERO_PAD apart) gets its floor (`driveby.analysis._detection.blind_floors`,
half-band max(1.5 Hz, 20/T), own line 2/T, one excluded window). Each source tree runs in
its own subprocess; best of 5:

    python bench/bench_floors.py [SRC ...]      # default: this tree's src
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

CODE = r"""
import time, numpy as np
from scipy.signal import find_peaks
from driveby.analysis._detection import ZERO_PAD, blind_floors
from driveby.analysis._spectra import stacked_spectra
out = []
for T in (15, 60, 300):
    rng = np.random.default_rng(8)
    t = np.arange(0, T, 0.005)
    f, amps, _ = stacked_spectra(t, rng.normal(size=(16, t.size)), window="hann",
                                 zero_pad=ZERO_PAD)
    top = int(np.searchsorted(f, 40.0))
    found = [find_peaks(amps[r, :top], distance=ZERO_PAD)[0] for r in range(16)]
    idx = np.concatenate(found)
    rows = np.concatenate([np.full(i.size, r) for r, i in enumerate(found)])
    args = (f, amps, rows, idx, max(1.5, 20 / T), 2 / T, T, [(2.0, 2.2)])
    blind_floors(*args)
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter(); blind_floors(*args); best = min(best, time.perf_counter() - t0)
    out.append(f"{T} {idx.size} {best / 16}")
print(";".join(out))
"""


def main() -> None:
    srcs = sys.argv[1:] or [str(Path(__file__).resolve().parents[1] / "src")]
    print("| source | record (s) | peaks (16 records) | floors, per record (ms) |")
    print("|---|---|---|---|")
    for src in srcs:
        env = dict(os.environ, PYTHONPATH=src)
        res = subprocess.run([sys.executable, "-c", CODE], env=env, capture_output=True,
                             text=True, check=True).stdout.strip().splitlines()[-1]
        for item in res.split(";"):
            T, n, t = item.split()
            print(f"| {src} | {T} | {n} | {float(t) * 1e3:.3f} |")


if __name__ == "__main__":
    main()
