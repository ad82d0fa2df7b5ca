"""How many passes a drive-by campaign needs to see a stiffness loss (docs/campaigns.md).

Two bridges (the paper's 30 m span, f_1 = 3.83 Hz; VBI-2D's 25 m concrete span, f_1 =
4.09 Hz), two vehicles (the paper's Case 1 sprung mass; the example three-axle rigid truck
of 26 t, not a literature vehicle), ISO 8608 classes A-C (standard convention, seed 1: the
one road every pass drives over, from a 10 m approach), speeds N(v0, 0.1 v0) logged at
0.25 m/s, v0 = 10 m/s, a 200 Hz sensor with 0.01 m/s^2 rms noise, with and without a
temperature law (E falling 0.3 % per deg C, seasons N(15, 8) deg C logged at 2 deg C). The
damage: a 10 %-of-span zone at midspan losing a fraction of its EI. Each pass's record:
the vehicle's body ("single") or the residual of two such vehicles 3 m apart, gap
between them ("pair").
For each case, `detection_curve` over REPEATS campaign pairs: P(detect) at 5 % false
alarms for each severity and pass count, and the minimum detectable damage (P >= 0.9).
Prints markdown:

    python docs/campaign-study/study.py [REPEATS] [BRIDGE] [VEHICLE]

(BRIDGE, VEHICLE: 0 or 1, one of the two only: processes share the work.)
"""

from __future__ import annotations

import sys
import time
import warnings

import driveby as db
from driveby.campaign import Campaign, Distribution, Temperature, detection_curve
from driveby.model import StiffnessLoss, damaged

SEVERITIES = [0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5]
PASSES = [3, 10, 30, 100]


def main(repeats: int = 50, only: int | None = None, vehicle_only: int | None = None) -> None:
    warnings.simplefilter("ignore")
    bridges = {"paper 30 m": db.presets.paper_bridge(), "VBI-2D 25 m": db.presets.v01_bridge(20)}
    vehicles = {"Case 1 sprung mass": db.presets.case1_vehicle(),
                "example 3-axle truck": db.Truck.preset("example-rigid-3axle-26t")}
    law = Temperature(-0.003, Distribution.normal(15.0, 8.0, "temperature"))
    print("| bridge | vehicle | record | class | temperature | false alarms (3/10/30/100 "
          "passes) | minimum detectable damage (3/10/30/100 passes) | seconds |")
    print("|---|---|---|---|---|---|---|---|")
    for k, (bname, bridge) in enumerate(bridges.items()):
        if only is not None and k != only:
            continue
        zone = StiffnessLoss(bridge.length / 2, 0.1 * bridge.length, 0.5)
        for m, (vname, vehicle) in enumerate(vehicles.items()):
            if vehicle_only is not None and m != vehicle_only:
                continue
            for cls in ("A", "B", "C"):
                road = db.RoadProfile.iso8608(cls, seed=1, convention="iso", reading="standard")
                for method, temp in ((m, tl) for m in ("single", "pair") for tl in (None, law)):
                    c = Campaign(bridge, vehicle, road, 1, Distribution.normal(10.0, 1.0, "speed"),
                                 sensor=db.Sensor(200.0, noise_rms=0.01), temperature=temp,
                                 options={"start": "approach", "approach_length": 10.0},
                                 speed_step=0.25, temperature_step=2.0, method=method,
                                 spacing=vehicle.length + 3.0)
                    t0 = time.perf_counter()
                    curve = detection_curve(
                        c, lambda s, b=bridge, z=zone: damaged(b, StiffnessLoss(
                            z.location, z.length, s)), SEVERITIES, PASSES, repeats, seed=1)
                    fa = "/".join(f"{r.rate:.2f}" for r in curve.false_alarms)
                    mdd = "/".join("> 0.5" if m != m else f"{m:g}" for m in curve.minimum)
                    print(f"| {bname} | {vname} | {method} | {cls} | "
                          f"{'yes' if temp else 'no'} | {fa} | {mdd} | "
                          f"{time.perf_counter() - t0:.0f} |", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 50,
         int(sys.argv[2]) if len(sys.argv) > 2 else None,
         int(sys.argv[3]) if len(sys.argv) > 3 else None)
