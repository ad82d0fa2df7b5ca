"""Benchmark: the paper's Case 1 on a class C road, driveby vs the textbook baseline.

Case: 20 elements, sprung mass 1000 kg / 170 kN/m, v = 2 m/s, 15 s at dt = 1 ms,
ISO class C road (synthesis and evaluation included in every timing). All timings in one
process on one machine; ratios are what to compare across machines.

    python bench/bench_case1.py            # prints a markdown table
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import numpy as np
from baseline import simulate_plain

import driveby as db

BRIDGE = dict(length=30.0, E=27.5e9, I=0.175, mass_per_length=1000.0, area=2.0)


def run_driveby(n_elements=20, dt=1e-3, seed=1):
    bridge = db.Bridge.simply_supported(n_elements=n_elements, **BRIDGE)
    road = db.RoadProfile.iso8608("C", seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        return db.simulate(bridge, db.SprungMass(1000.0, 170e3), 2.0, road=road, dt=dt)


def run_baseline(seed=1):
    bridge = db.Bridge.simply_supported(n_elements=20, **BRIDGE)
    road = db.RoadProfile.iso8608("C", seed=seed)
    return simulate_plain(bridge, [1000.0], [170e3], [0.0], 2.0, [0.0], road, 1e-3, 15.0)


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    t0 = time.perf_counter()
    run_driveby()
    first = time.perf_counter() - t0
    # best of several for both: this machine's timings move by up to 2x between minutes
    # (a shared virtual machine); the baseline's 2 s run is as exposed as driveby's 20 ms
    t_db, res = best_of(run_driveby, 20)
    t_base, (_, acc, _) = best_of(run_baseline, 3)
    diff = np.max(np.abs(res.vehicle_acceleration - acc)) / np.max(np.abs(acc))
    print("| case | time (s) | ratio |")
    print("|---|---|---|")
    print(f"| baseline (textbook, dense, reassembled every step; best of 3) | {t_base:.3f} | 1 |")
    print(f"| driveby, first call in process (compiled-kernel cache load) | {first:.3f} | "
          f"{t_base / first:.1f}x faster |")
    print(f"| driveby (best of 20) | {t_db:.4f} | {t_base / t_db:.1f}x faster |")
    t_all, _ = best_of(lambda: run_driveby().bridge_dof_acceleration, 10)
    print(f"| driveby, then the bridge's DOF histories read (a second pass; best of 10) | "
          f"{t_all:.4f} | {t_base / t_all:.1f}x faster |")
    print(f"\nmax relative difference in vehicle acceleration: {diff:.1e}\n")
    print("| scaling | time (s) | time / time(20 el, 1x) |")
    print("|---|---|---|")
    ref = t_db
    for ne in (20, 100, 400):
        t, _ = best_of(lambda ne=ne: run_driveby(n_elements=ne), 3)
        print(f"| {ne} elements, 15 000 steps | {t:.4f} | {t / ref:.2f} |")
    for k in (4, 16):
        t, _ = best_of(lambda k=k: run_driveby(dt=1e-3 / k), 3)
        print(f"| 20 elements, {15000 * k} steps | {t:.4f} | {t / ref:.2f} |")
    monte_carlo(t_db)


def run_batch(n, **kwargs):
    bridge = db.Bridge.simply_supported(n_elements=20, **BRIDGE)
    roads = [db.RoadProfile.iso8608("C", seed=s) for s in range(n)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        return db.simulate_batch(bridge, db.SprungMass(1000.0, 170e3), 2.0, roads=roads,
                                 dt=1e-3, **kwargs)


def monte_carlo(t_single: float) -> None:
    import tracemalloc

    run_batch(2)  # load the compiled kernels
    print("\n| Monte Carlo (roads synthesised and evaluated inside) | time (s) | per realization "
          "(s) | per realization / single run |")
    print("|---|---|---|---|")
    for n in (1, 10, 100, 1000):
        t, _ = best_of(lambda n=n: run_batch(n), {1: 20, 10: 5, 100: 3}.get(n, 1))
        print(f"| {n} | {t:.3f} | {t / n:.4f} | {t / n / t_single:.3f} |")
    print("\n| 1000 realizations, memory | peak traced (MB) |")
    print("|---|---|")
    for label, kw in (("keep vehicle_acceleration (120 MB of results)", {}),
                      ("keep nothing, reduce to peak |a| per chunk", dict(
                          keep=(), reduce=lambda c: np.abs(c.vehicle_acceleration).max(axis=2)))):
        tracemalloc.start()
        run_batch(1000, **kw)
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
        print(f"| {label} | {peak:.0f} |")


if __name__ == "__main__":
    main()
