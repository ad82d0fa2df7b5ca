"""Benchmark: campaigns against single runs (issue 18, item 6).

1. A 100-pass campaign of the paper's Case 1 over the paper's bridge (smooth road, a
   200 Hz sensor with 1e-2 m/s^2 rms noise), speeds N(5, 0.5) m/s logged at 0.25 m/s and
   temperatures N(15, 8) deg C logged at 2 deg C (E falling 0.3 % per deg C), against one
   `simulate` of a pass, in one process (best of 5). The passes' distinct logged conditions
   are the runs (one `simulate_passes` call); the target is <= 10 single runs. The same
   campaign on every bridge mode (`bridge_modes="all"`, exact) is timed too.
2. A minimum-detectable-damage curve: 8 severities x 4 pass counts x REPEATS campaign
   pairs (a 3 m zone at midspan), with its time and peak memory (target: 200 repeats in
   10 minutes on 2 cores, <= 2 GB).

    python bench/bench_campaign.py [REPEATS]
"""

from __future__ import annotations

import resource
import sys
import time
import warnings
from dataclasses import replace

import driveby as db
from driveby.campaign import Campaign, Distribution, Temperature, detection_curve, run_campaign
from driveby.model import StiffnessLoss, damaged


def best(fn, repeat=3):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main(repeats: int = 200) -> None:
    warnings.simplefilter("ignore")
    bridge = db.presets.paper_bridge()
    car = db.presets.case1_vehicle()
    campaign = Campaign(bridge, car, db.RoadProfile.smooth(), 100,
                        Distribution.normal(5.0, 0.5, "speed"),
                        sensor=db.Sensor(200.0, noise_rms=0.01),
                        temperature=Temperature(-0.003, Distribution.normal(15.0, 8.0)),
                        speed_step=0.25, temperature_step=2.0)
    db.simulate(bridge, car, 5.0)  # compiled
    exact = replace(campaign, bridge_modes="all")
    run_campaign(campaign, seed=1)  # compiled
    run_campaign(exact, seed=1)
    single = best(lambda: db.simulate(bridge, car, 5.0), 5)
    whole = best(lambda: run_campaign(campaign, seed=1), 5)
    every = best(lambda: run_campaign(exact, seed=1), 5)
    r = run_campaign(campaign, seed=1)
    distinct = len({(s, t) for s, t in zip(r.speed, r.temperature, strict=True)})
    print(f"single run {single:.4f} s; 100-pass campaign {whole:.4f} s = {whole / single:.1f} "
          f"single runs ({distinct} distinct logged conditions); on every mode {every:.4f} s "
          f"= {every / single:.1f}")
    t0 = time.perf_counter()
    curve = detection_curve(campaign, lambda s: damaged(bridge, StiffnessLoss(15.0, 3.0, s)),
                            [0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2], [3, 10, 30, 100],
                            repeats, seed=1)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    print(f"curve: 8 severities x 4 pass counts x {repeats} pairs in {wall:.1f} s, peak "
          f"{peak:.2f} GB")
    print("| passes | false alarms | " + " | ".join(f"{s:g}" for s in curve.severities)
          + " | minimum detectable |")
    print("|---|---|" + "---|" * curve.severities.size + "---|")
    for i, n in enumerate(curve.passes):
        fa = curve.false_alarms[i]
        print(f"| {n} | {fa.rate:.3f} | " + " | ".join(f"{r.rate:.2f}" for r in curve.rates[i])
              + f" | {curve.minimum[i]:g} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
