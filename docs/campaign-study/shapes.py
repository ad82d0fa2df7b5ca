"""Do mode shapes over passes add anything to a campaign's frequencies? (docs/campaigns.md)

The paper's bridge and Case 1 cars, ISO 8608 class A (standard convention, seed 1), from
a 10 m approach at N(5, 0.5) m/s logged at 0.25 m/s, a 200 Hz sensor with 0.01 m/s^2 rms
noise; each pass three connected cars 3 m apart, mode 1's shape from their residuals
(STFDD). PAIRS campaign pairs of 30 passes: a healthy baseline against a healthy test and
against a 30 % loss over 3 m at midspan. Prints the shape detector's alarms, the located
zone, each pass's 1 - MAC against the FE shape and the 30-pass mean's, beside the FE
change the damage makes and the frequency detector's alarms on the pair residual of the
same passes:

    python docs/campaign-study/shapes.py [PAIRS]
"""

from __future__ import annotations

import sys
import warnings
from dataclasses import replace

import numpy as np

import driveby as db
from driveby.campaign import (
    Campaign,
    Distribution,
    campaign_shapes,
    detect,
    detect_shape,
    locate_change,
    run_campaign,
)
from driveby.campaign._shapes import one_minus_mac
from driveby.model import StiffnessLoss, damaged


def main(pairs: int = 10) -> None:
    warnings.simplefilter("ignore")
    bridge, car = db.presets.paper_bridge(), db.presets.case1_vehicle()
    hurt = damaged(bridge, StiffnessLoss(15.0, 3.0, 0.3))
    road = db.RoadProfile.iso8608("A", seed=1, convention="iso", reading="standard")
    c = Campaign(bridge, car, road, 30, Distribution.normal(5.0, 0.5, "speed"),
                 sensor=db.Sensor(200.0, noise_rms=0.01),
                 options={"start": "approach", "approach_length": 10.0}, speed_step=0.25,
                 method="pair", spacing=3.0)
    x = np.linspace(0.0, bridge.length, 101)

    def fe(b):
        m = b.modal_analysis(1)
        return np.interp(x, m.node_positions, m.vertical_shapes[0])

    runs: dict = {}
    alarms = {"healthy": 0, "damaged": 0}
    f_alarms = {"healthy": 0, "damaged": 0}
    located, per_pass, means = [], [], []
    for r in range(pairs):
        base = campaign_shapes(c, seed=2 * r, runs=runs)
        per_pass.append(np.median(one_minus_mac(base.shapes[:, 0], fe(bridge))))
        means.append(one_minus_mac(base.mean[0][None], fe(bridge))[0])
        fb = run_campaign(c, seed=2 * r, runs=runs)
        for name, b in (("healthy", bridge), ("damaged", hurt)):
            test = campaign_shapes(replace(c, bridge=b), seed=2 * r + 1, runs=runs)
            alarms[name] += detect_shape(base, test).alarm
            f_alarms[name] += detect(fb, run_campaign(replace(c, bridge=b), seed=2 * r + 1,
                                                      runs=runs)).alarm
            if name == "damaged":
                located.append(locate_change(base, test)[0])
    print(f"FE 1 - MAC of the damage: {one_minus_mac(fe(hurt)[None], fe(bridge))[0]:.2e}")
    print(f"per pass 1 - MAC (median of each campaign's median): {np.median(per_pass):.2e}"
          f" [{np.min(per_pass):.2e}, {np.max(per_pass):.2e}]")
    print(f"30-pass mean shape 1 - MAC: {np.median(means):.2e} [{np.min(means):.2e}, "
          f"{np.max(means):.2e}]")
    print(f"shape detector alarms: healthy {alarms['healthy']}/{pairs}, damaged "
          f"{alarms['damaged']}/{pairs}")
    print(f"frequency detector alarms (pair residual): healthy {f_alarms['healthy']}/{pairs}, "
          f"damaged {f_alarms['damaged']}/{pairs}")
    print(f"located (true 15 m): {np.round(located, 1).tolist()}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
