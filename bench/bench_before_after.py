"""Benchmark: the same cases on two source trees of driveby, interleaved in one run.

Used to show that a refactor keeps the speed: each tree runs in its own subprocess (two
versions of one package cannot share a process), alternately, ``--rounds`` times; the
table gives the best time of each and their ratio.

    python bench/bench_before_after.py BEFORE_SRC AFTER_SRC [--rounds 5]

where *_SRC are ``src`` folders (e.g. of a ``git worktree`` of the older commit).
Cases: the paper's Case 1 on class C (20 elements, 15 s at dt = 1 ms); a 3-span bridge
(3 x 30 m, 60 elements, a quarter car at 10 m/s on class B); simulate_batch of 100 Case 1
roads (per realization); the banded kernels (400 elements, above the modal kernel's DOF
limit: one run, and a batch of 10 roads per realization); a 100-pass campaign
(`bench_campaign.py`'s, the passes kernel's one-contact path) and 20 passes of two quarter
cars (its general path, per pass); a 20-pass campaign with traffic (1500 vehicles/h: the
passes with traffic, each its own contacts). Compile caches are warmed before timing.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

CHILD = r"""
import json, time, warnings
import driveby as db
B = dict(length=30.0, E=27.5e9, I=0.175, mass_per_length=1000.0, area=2.0)
def case1():
    bridge = db.Bridge.simply_supported(n_elements=20, **B)
    road = db.RoadProfile.iso8608("C", seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return db.simulate(bridge, db.SprungMass(1000.0, 170e3), 2.0, road=road, dt=1e-3)
def three_span():
    bridge = db.Bridge.continuous([30.0, 30.0, 30.0], 27.5e9, 0.175, 1000.0, 2.0, 20)
    car = db.QuarterCar(1000.0, 100.0, 170e3, 2e3, 1e6, 100.0)
    return db.simulate(bridge, car, 10.0, road=db.RoadProfile.iso8608("B", seed=1))
def batch():
    bridge = db.Bridge.simply_supported(n_elements=20, **B)
    roads = [db.RoadProfile.iso8608("C", seed=s) for s in range(100)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        db.simulate_batch(bridge, db.SprungMass(1000.0, 170e3), 2.0, roads=roads, dt=1e-3)
def banded():  # 400 elements: above MODAL_LIMIT's DOFs, the banded single-run kernel
    bridge = db.Bridge.simply_supported(n_elements=400, **B)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return db.simulate(bridge, db.SprungMass(1000.0, 170e3), 10.0,
                           road=db.RoadProfile.iso8608("C", seed=1), dt=1e-3)
def batch_banded():  # the banded batch kernel, 10 roads
    bridge = db.Bridge.simply_supported(n_elements=400, **B)
    roads = [db.RoadProfile.iso8608("C", seed=s) for s in range(10)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        db.simulate_batch(bridge, db.SprungMass(1000.0, 170e3), 10.0, roads=roads, dt=1e-3)
def campaign100():  # bench_campaign.py's 100 passes: the passes kernel, one contact
    from driveby.campaign import Campaign, Distribution, Temperature, run_campaign
    c = Campaign(db.presets.paper_bridge(), db.presets.case1_vehicle(), db.RoadProfile.smooth(),
                 100, Distribution.normal(5.0, 0.5, "speed"), sensor=db.Sensor(200.0, noise_rms=0.01),
                 temperature=Temperature(-0.003, Distribution.normal(15.0, 8.0)),
                 speed_step=0.25, temperature_step=2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run_campaign(c, seed=1)
def campaign_traffic():  # 20 passes with traffic (1500 vehicles/h): pass by pass, or one call
    from driveby.campaign import Campaign, Distribution, Traffic, run_campaign
    t = Traffic(1500.0, Distribution.uniform(2000.0, 20000.0, "mass"),
                Distribution.normal(15.0, 2.0, "speed"))
    c = Campaign(db.presets.paper_bridge(), db.presets.case1_vehicle(), db.RoadProfile.smooth(),
                 20, Distribution.normal(10.0, 1.0, "speed"), sensor=db.Sensor(200.0, noise_rms=0.01),
                 traffic=t, speed_step=0.25)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run_campaign(c, seed=1)
def passes_pair():  # simulate_passes of two quarter cars: the passes kernel's general path
    bridge = db.Bridge.simply_supported(n_elements=20, **B)
    car = db.QuarterCar(1000.0, 100.0, 170e3, 2e3, 1e6, 100.0)
    road = db.RoadProfile.iso8608("B", seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from driveby.solver import simulate_passes
        simulate_passes(bridge, [car, car], [4.0 + 0.5 * k for k in range(20)], [0.0, 5.0],
                           [road] * 20)
out = {}
for name, fn, per in (("case1", case1, 1), ("three_span", three_span, 1), ("batch100", batch, 100),
                      ("banded", banded, 1), ("batch_banded10", batch_banded, 10),
                      ("campaign100", campaign100, 1), ("passes_pair20", passes_pair, 20),
                      ("campaign_traffic20", campaign_traffic, 1)):
    fn()
    best = min((lambda t0: (fn(), time.perf_counter() - t0)[1])(time.perf_counter())
               for _ in range(3))
    out[name] = best / per
print(json.dumps(out))
"""


def run(src: str) -> dict:
    env = dict(os.environ, PYTHONPATH=src)
    proc = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True,
                          text=True, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    best: dict[str, dict[str, float]] = {"before": {}, "after": {}}
    for _ in range(args.rounds):
        for label, src in (("before", args.before), ("after", args.after)):
            for k, v in run(src).items():
                best[label][k] = min(v, best[label].get(k, float("inf")))
    print("| case | before (s) | after (s) | after / before |")
    print("|---|---|---|---|")
    for k in best["before"]:
        b, a = best["before"][k], best["after"][k]
        print(f"| {k} | {b:.4f} | {a:.4f} | {a / b:.2f} |")


if __name__ == "__main__":
    main()
