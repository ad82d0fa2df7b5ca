"""What a wheel path's lateral wander does to a campaign's frequencies (docs/campaigns.md).

The paper's bridge and Case 1 car over ISO 8608 class A and B (standard convention, seed
1) from a 10 m approach at N(10, 1) m/s logged at 0.25 m/s, a 200 Hz sensor with 0.01
m/s^2 rms noise; each pass's record the body ("single") or the residual of two cars 3 m
apart ("pair"); each pass's wheel path N(0, sd) across the lane on a 5 cm grid
(`Wander`, the isotropic surface beside the road's line). For each cell, PASSES passes:
the share that identified mode 1 within 10 % of the bridge's frequency, their median
shift from it and their spread (half the 16-84 % range), in percent. Prints markdown:

    python docs/campaign-study/wander.py [PASSES]
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np
from mode1 import summary

import driveby as db
from driveby.campaign import Campaign, Distribution, Wander, run_campaign

SDS = [0.0, 0.1, 0.2, 0.3]


def main(passes: int = 200) -> None:
    warnings.simplefilter("ignore")
    bridge, car = db.presets.paper_bridge(), db.presets.case1_vehicle()
    f1 = float(bridge.frequencies(1)[0])
    print("| road | record | wander sd (m) | lines driven | identified | median shift (%) | "
          "spread (%) | seconds |")
    print("|---|---|---|---|---|---|---|---|")
    for cls in ("A", "B"):
        road = db.RoadProfile.iso8608(cls, seed=1, convention="iso", reading="standard")
        for method in ("single", "pair"):
            for sd in SDS:
                wander = Wander(Distribution.normal(0.0, sd, "offset"), seed=1) if sd else None
                c = Campaign(bridge, car, road, passes, Distribution.normal(10.0, 1.0, "speed"),
                             sensor=db.Sensor(200.0, noise_rms=0.01),
                             options={"start": "approach", "approach_length": 10.0},
                             speed_step=0.25, method=method, spacing=3.0, wander=wander)
                t0 = time.perf_counter()
                r = run_campaign(c, seed=1)
                wall = time.perf_counter() - t0
                share, mid, spread = summary(r.frequencies[:, 0], f1)
                print(f"| {cls} | {method} | {sd:g} | {np.unique(r.offset).size} | "
                      f"{share:.2f} | {mid:+.2f} | {spread:.2f} | {wall:.0f} |", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
