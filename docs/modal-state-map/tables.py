"""The tables of docs/identification.md's section on the bridge's modes from the vehicle.

Every number there comes from this script (one run; smooth roads unless said; the paper's
bridge, 20 elements; MAC against the FE eigenvector sampled along the path):

1. mode shapes of the paper's Case 1 at 2-20 m/s, body and contact-point records,
   demodulation and Hilbert (the 2014 paper's method);
2. damping of mode 1, Rayleigh 1 % and 2 %, against the coupled system's ratio;
3. trucks' axles as sensors: each axle, the axles demodulated together, their STFDD;
4. connected vehicles (7 m apart) on smooth and ISO A/C roads: one vehicle's contact
   point, the pair residual, the two vehicles as sensors (STFDD), three vehicles'
   residuals (STFDD).

    python docs/modal-state-map/tables.py [--figure]

``--figure`` also writes docs/img/modal_state.png (docs/verification.md): the shapes of
the paper's Case 1 at 2 m/s (smooth road) by both estimators beside the FE modes, and
mode 1 on an ISO class C road from one vehicle and from three vehicles' residuals.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

import driveby as db
from driveby.analysis import coupled_damping, mac

L = 30.0


def fe_shapes(bridge, n, x):
    modal = bridge.modal_analysis(n)
    return [np.interp(x, modal.node_positions, s) for s in modal.vertical_shapes]


def shapes_table() -> None:
    bridge = db.presets.paper_bridge()
    car = db.presets.case1_vehicle()
    print("| v (m/s) | record | mode | demodulation MAC | Hilbert (2014) MAC |")
    print("|---|---|---|---|---|")
    for v in (2.0, 5.0, 10.0, 20.0):
        res = db.simulate(bridge, car, v)
        on = res.on_bridge(0)
        t = res.time[on]
        body = res.vehicle_acceleration[0][on]
        records = {"body": body,
                   "contact point": db.contact_point_acceleration(t, body, car)}
        for name, rec in records.items():
            d = db.mode_shapes(t, rec, v, L, bridge.frequencies(2))
            h = db.mode_shapes(t, rec, v, L, bridge.frequencies(2), method="hilbert")
            fe = fe_shapes(bridge, 2, d.x)
            for k in range(2):
                print(f"| {v:g} | {name} | {k + 1} | {mac(d.shapes[k], fe[k]):.5f} | "
                      f"{mac(h.shapes[k], fe[k]):.5f} |")


def damping_table() -> None:
    car = db.presets.case1_vehicle()
    print("| bridge xi | v (m/s) | estimate (%) | 95 % interval (%) | coupled, crossing mean "
          "(%) | reason |")
    print("|---|---|---|---|---|---|")
    for z in (0.01, 0.02):
        bridge = db.presets.paper_bridge(damping_ratio=z)
        coupled = np.mean([coupled_damping(bridge, car, [x], 1)[0][0]
                           for x in np.linspace(3.0, 27.0, 9)])
        for v in (2.0, 5.0, 10.0, 20.0):
            res = db.simulate(bridge, car, v)
            on = res.on_bridge(0)
            d = db.damping_ratios(res.time[on], res.contact_acceleration[0][on], v, L,
                                  bridge.frequencies(1))
            print(f"| {z:.0%} | {v:g} | {100 * d.ratio[0]:.3f} | {100 * d.low[0]:.3f}-"
                  f"{100 * d.high[0]:.3f} | {100 * coupled:.3f} | {d.reason[0] or '-'} |")


def trucks_table() -> None:
    bridge = db.presets.paper_bridge()
    print("| truck | v (m/s) | each axle (demodulation) | axles together (demodulation) | "
          "axles (STFDD) |")
    print("|---|---|---|---|---|")
    for name in ("vbi2d-2axle-E01", "example-rigid-3axle-26t"):
        truck = db.Truck.preset(name)
        for v in (2.0, 5.0, 10.0):
            res = db.simulate(bridge, truck, v, start="approach", approach_length=1.0)
            front = res.front_contact_x[0]
            grid = np.linspace(front.min(), front.max(), 61)
            path = db.coupled_frequencies(bridge, truck, grid[None, :], 1)[:, 0]
            carrier = np.interp(front, grid, path)[None, :]
            fe = fe_shapes(bridge, 1, np.linspace(0.0, L, 101))[0]
            args = (v, L, bridge.frequencies(1))
            each = [mac(db.mode_shapes(res.time, res.contact_acceleration[j], *args,
                                       positions=res.contact_x[j], carrier=carrier).shapes[0],
                        fe) for j in range(truck.n_contacts)]
            joint = db.mode_shapes(res.time, res.contact_acceleration, *args,
                                   positions=res.contact_x, carrier=carrier)
            st = db.mode_shapes(res.time, res.contact_acceleration, *args,
                                positions=res.contact_x, carrier=carrier, method="stfdd")
            print(f"| {name} | {v:g} | "
                  + ", ".join(f"{m:.3f}" for m in each)
                  + f" | {mac(joint.shapes[0], fe):.3f} | {mac(st.shapes[0], fe):.4f} |")


def connected_table() -> None:
    bridge = db.presets.paper_bridge()
    car = db.presets.case1_vehicle()
    fb = bridge.frequencies(2)
    fe = fe_shapes(bridge, 2, np.linspace(0.0, L, 101))
    s = 7.0
    print("| road | v (m/s) | contact point, one vehicle | pair residual | two vehicles as "
          "sensors (STFDD) | three vehicles' residuals (STFDD) |")
    print("|---|---|---|---|---|---|")
    for cls in (None, "A", "C"):
        road = None if cls is None else db.RoadProfile.iso8608(cls, seed=1, convention="iso",
                                                               reading="standard")
        kw = {} if road is None else {"road": road, "start": "approach",
                                      "approach_length": 10.0}
        for v in (2.0, 5.0, 10.0):
            three = db.simulate(bridge, [car] * 3, v, offsets=[0.0, s, 2 * s], **kw)
            two = db.simulate(bridge, [car] * 2, v, offsets=[0.0, s], **kw)
            one = db.simulate(bridge, car, v, **kw)

            def macs(ms):
                return "/".join(f"{mac(ms.shapes[k], fe[k]):.3f}" for k in range(2))

            on = one.on_bridge(0)
            alone = db.mode_shapes(one.time[on], one.contact_acceleration[0][on], v, L, fb,
                                   positions=one.contact_x[0][on])
            pair = db.subtract_pair(two, response="contact")
            residual = db.mode_shapes(pair.time, pair.acceleration, v, L, fb,
                                      positions=pair.position)
            sensors = db.mode_shapes(two.time, two.contact_acceleration, v, L, fb,
                                     positions=two.contact_x, method="stfdd")
            r = db.analysis.connected_residuals(three)
            trio = db.mode_shapes(r.time, r.acceleration, v, L, fb, positions=r.position,
                                  method="stfdd")
            print(f"| {cls or 'smooth'} | {v:g} | {macs(alone)} | {macs(residual)} | "
                  f"{macs(sensors)} | {macs(trio)} |")


def figure(path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bridge = db.presets.paper_bridge()
    car = db.presets.case1_vehicle()
    res = db.simulate(bridge, car, 2.0)
    on = res.on_bridge(0)
    t, a = res.time[on], res.contact_acceleration[0][on]
    d = db.mode_shapes(t, a, 2.0, L, bridge.frequencies(2))
    h = db.mode_shapes(t, a, 2.0, L, bridge.frequencies(2), method="hilbert")
    # FE signed as the estimates are (the first lobe above 0.5 positive)
    fe = [s / np.max(np.abs(s)) * np.sign(s[np.argmax(np.abs(s) > 0.5 * np.max(np.abs(s)))])
          for s in fe_shapes(bridge, 2, d.x)]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2), constrained_layout=True)
    for k in range(2):
        ax = axes[k]
        ax.plot(d.x, fe[k], "k--", lw=1, label="FE")
        ax.plot(d.x, d.shapes[k], "C0", label=f"demodulation, MAC {mac(d.shapes[k], fe[k]):.5f}")
        ax.plot(h.x, h.shapes[k], "C1", lw=0.9,
                label=f"Hilbert (2014), MAC {mac(h.shapes[k], fe[k]):.5f}")
        ax.set_title(f"Case 1, smooth road, 2 m/s: mode {k + 1}", fontsize=9)
    road = db.RoadProfile.iso8608("C", seed=1, convention="iso", reading="standard")
    kw = {"road": road, "start": "approach", "approach_length": 10.0}
    three = db.simulate(bridge, [car] * 3, 5.0, offsets=[0.0, 7.0, 14.0], **kw)
    r = db.analysis.connected_residuals(three)
    st = db.mode_shapes(r.time, r.acceleration, 5.0, L, bridge.frequencies(1),
                        positions=r.position, method="stfdd")
    on = three.on_bridge(2)
    alone = db.mode_shapes(three.time[on], three.contact_acceleration[2][on], 5.0, L,
                           bridge.frequencies(1), positions=three.contact_x[2][on])
    ax = axes[2]
    ax.plot(st.x, fe[0], "k--", lw=1, label="FE")
    ax.plot(alone.x, alone.shapes[0], "C3", label=f"one vehicle's contact point, MAC "
            f"{mac(alone.shapes[0], fe[0]):.3f}")
    ax.plot(st.x, st.shapes[0], "C2", label=f"three vehicles' residuals (STFDD), MAC "
            f"{mac(st.shapes[0], fe[0]):.5f}")
    ax.set_title("ISO class C, 10 m approach, 5 m/s: mode 1", fontsize=9)
    for ax in axes:
        ax.set_xlabel("x along the bridge (m)")
        ax.axhline(0.0, color="0.7", lw=0.5)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.savefig(path, dpi=90)


def main() -> None:
    warnings.simplefilter("ignore")  # the time-step rule's and the pair's notes
    if "--figure" in sys.argv:
        figure(Path(__file__).resolve().parents[1] / "img" / "modal_state.png")
    for title, table in (("Mode shapes, Case 1", shapes_table), ("Damping", damping_table),
                         ("Trucks", trucks_table), ("Connected vehicles", connected_table)):
        print(f"\n{title} (modes 1/2 where two)\n")
        table()


if __name__ == "__main__":
    main()
