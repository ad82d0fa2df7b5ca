"""Mode shapes from three connected vehicles' residuals, mapped over rough roads.

The setting of this folder's sweep.toml (the paper's bridge with 1 % Rayleigh damping, a
damped vehicle, 10 m approach, ISO 8608 classes A-C in the standard convention, a 200 Hz
sensor with 1e-3 m/s^2 rms noise, 2, 5 and 10 m/s), with three such vehicles 7 m apart:
each vehicle's record through the sensor, its contact-point response, the residuals of
consecutive vehicles at one instant (`driveby.residual_sensors`) and their short-time
FDD (`mode_shapes(..., method="stfdd")`). Prints, per cell, the median and 10-90 % of
the MAC against the FE modes 1 and 2, over SEEDS seeds:

    python docs/modal-state-map/three_vehicles.py [SEEDS]
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

import driveby as db
from driveby.analysis import mac


def main(seeds: int = 200) -> None:
    warnings.simplefilter("ignore")  # the time-step rule's and the pair's notes
    bridge = db.presets.paper_bridge(damping_ratio=0.01)
    car = db.SprungMass(1000.0, 170e3, damping=2600.0)
    sensor = db.Sensor(sampling_rate=200.0, noise_rms=1e-3)
    length, fb = bridge.length, bridge.frequencies(2)
    modal = bridge.modal_analysis(2)
    x = np.linspace(0.0, length, 101)
    fe = [np.interp(x, modal.node_positions, s) for s in modal.vertical_shapes]
    print(f"| road class | v (m/s) | mode 1 MAC, median [10 %, 90 %] | mode 2 MAC | seeds |")
    print("|---|---|---|---|---|")
    for cls in ("A", "B", "C"):
        for v in (2.0, 5.0, 10.0):
            macs = []
            for seed in range(seeds):
                road = db.RoadProfile.iso8608(cls, seed=seed, convention="iso",
                                              reading="standard")
                res = db.simulate(bridge, [car, car, car], v, offsets=[0.0, 7.0, 14.0],
                                  road=road, start="approach", approach_length=10.0)
                rng = np.random.default_rng([seed, 17])
                recs, pos = [], []
                for i in range(3):
                    t2, a2 = sensor.record(res.time, res.vehicle_acceleration[i], seed=rng)
                    recs.append(db.contact_point_acceleration(t2, a2, car))
                    pos.append(np.interp(t2, res.time, res.front_contact_x[i]))
                r = db.residual_sensors(t2, np.array(pos), np.array(recs), length)
                ms = db.mode_shapes(r.time, r.acceleration, v, length, fb, positions=r.position,
                                    method="stfdd")
                macs.append([mac(ms.shapes[k], fe[k]) for k in range(2)])
            m = np.array(macs)
            cells = [f"{np.median(m[:, k]):.4f} [{np.percentile(m[:, k], 10):.3f}, "
                     f"{np.percentile(m[:, k], 90):.3f}]" for k in range(2)]
            print(f"| {cls} | {v:g} | {cells[0]} | {cells[1]} | {seeds} |", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
