"""What background traffic does to a drive-by campaign's frequencies (docs/campaigns.md).

The paper's bridge (30 m, 1000 kg/m: 30 t, f_1 = 3.83 Hz) and Case 1 car, ISO 8608 class A
(standard convention, seed 1) or a smooth deck, from a 10 m approach at N(10, 1) m/s
logged at 0.25 m/s, a 200 Hz sensor with 0.01 m/s^2 rms noise; each pass's record the
car's body ("single") or the residual of two cars 3 m apart ("pair"). Traffic: flows of
0-2000 vehicles an hour (both directions, half each way), each a sprung mass of uniform
1.5-20 t with a 2 Hz, 10 %-damped body, at N(15, 2) m/s; arrivals at least 10 m apart.
For each cell, PASSES passes: the share that identified mode 1 within 10 % of the
bridge's frequency, their median shift from it and the spread (half the 16-84 %
range) of those, in percent, and the spread of a 30-pass mean (the spread / sqrt(30)),
against which a frequency change is detected. Prints markdown:

    python docs/campaign-study/traffic.py [PASSES]
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np
from mode1 import summary

import driveby as db
from driveby.campaign import Campaign, Distribution, Traffic, run_campaign

FLOWS = [0.0, 300.0, 1000.0, 2000.0]


def main(passes: int = 200) -> None:
    warnings.simplefilter("ignore")
    bridge, car = db.presets.paper_bridge(), db.presets.case1_vehicle()
    f1 = float(bridge.frequencies(1)[0])
    roads = {"smooth": db.RoadProfile.smooth(),
             "A": db.RoadProfile.iso8608("A", seed=1, convention="iso", reading="standard")}
    print("| road | record | flow (veh/h) | mean traffic on the bridge (vehicles) | "
          "identified | median shift (%) | spread (%) | 30-pass mean's spread (%) | seconds |")
    print("|---|---|---|---|---|---|---|---|---|")
    for rname, road in roads.items():
        for method in ("single", "pair"):
            for flow in FLOWS:
                traffic = Traffic(flow, Distribution.uniform(1500.0, 20000.0, "mass"),
                                  Distribution.normal(15.0, 2.0, "speed")) if flow else None
                c = Campaign(bridge, car, road, passes, Distribution.normal(10.0, 1.0, "speed"),
                             sensor=db.Sensor(200.0, noise_rms=0.01),
                             options={"start": "approach", "approach_length": 10.0},
                             speed_step=0.25, method=method, spacing=3.0, traffic=traffic)
                t0 = time.perf_counter()
                r = run_campaign(c, seed=1)
                wall = time.perf_counter() - t0
                share, mid, spread = summary(r.frequencies[:, 0], f1)
                on_bridge = flow / 3600.0 * bridge.length / 15.0
                print(f"| {rname} | {method} | {flow:g} | {on_bridge:.2f} | "
                      f"{share:.2f} | {mid:+.2f} | {spread:.2f} | "
                      f"{spread / np.sqrt(30):.2f} | {wall:.0f} |", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
