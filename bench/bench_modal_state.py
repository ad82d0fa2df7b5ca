"""Benchmark: the modal state of one Case 1 record against one simulate of it.

The record: the paper's Case 1 vehicle at 2 m/s over the paper's bridge with Rayleigh
damping 1 %, on the paper-preset class B road (literal reading), the time-step rule's dt,
on the bridge only; its contact-point response (the vehicle's own frequency removed, as
the estimators are best fed). Timed in one process, best of 10: ``simulate`` of the run,
``damping_ratios`` then ``mode_shapes`` (with the damping found, as ``identify --shapes
--damping`` calls them) for the first three modes, and their ratio (issue 17 asks < 1):

    python bench/bench_modal_state.py
"""

from __future__ import annotations

import time
import warnings

import driveby as db


def best(fn, repeat=10):
    fn()
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main() -> None:
    warnings.simplefilter("ignore", db.TimeStepWarning)
    bridge = db.presets.paper_bridge(damping_ratio=0.01)
    car = db.presets.case1_vehicle()
    road = db.RoadProfile.iso8608("B", seed=1, convention="paper", reading="literal")
    res = db.simulate(bridge, car, 2.0, road=road)
    on = res.on_bridge(0)
    t, a = res.time[on], res.contact_acceleration[0][on]
    fb = bridge.frequencies(3)

    def modal_state():
        d = db.damping_ratios(t, a, 2.0, 30.0, fb)
        db.mode_shapes(t, a, 2.0, 30.0, fb, damping=d)

    t_sim = best(lambda: db.simulate(bridge, car, 2.0, road=road))
    t_damp = best(lambda: db.damping_ratios(t, a, 2.0, 30.0, fb))
    t_both = best(modal_state)
    print(f"record: {t.size} samples, {t[-1] - t[0]:.3g} s, 3 modes\n")
    print("| step | time (s) | / simulate |")
    print("|---|---|---|")
    print(f"| simulate (the run) | {t_sim:.4f} | 1 |")
    print(f"| damping_ratios | {t_damp:.4f} | {t_damp / t_sim:.2f} |")
    print(f"| damping_ratios + mode_shapes (with the damping) | {t_both:.4f} | "
          f"{t_both / t_sim:.2f} |")


if __name__ == "__main__":
    main()
