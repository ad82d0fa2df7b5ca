"""``driveby reproduce``: the paper's figures and tables from seeded runs, beside the paper.

Conventions (stated again in the report): paper bridge (20 elements) and vehicles, paper
road preset with the literal reading of Eq. (3), seed 1 for single figures, start
"on-bridge", driveby's time-step rule, Hann-windowed spectra over the time on the bridge,
identification at a false-alarm probability of 0.01 per mode.
"""

from __future__ import annotations

import html
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis import PairWarning, identify, spacing_factor, subtract_pair
from ..model import RoadProfile, SprungMass, vehicle_on_bridge
from ..model.presets import (
    CASE1_VEHICLE,
    CASE2_VEHICLE,
    EXAMPLE3_LIGHT_VEHICLE,
    paper_bridge,
)
from ..solver import separate_sources, simulate

__all__ = [
    "AMBIGUITIES", "CONVENTIONS", "READINGS", "SEED", "TABLE2",
    "VISIBLE_DB", "Section", "V", "build", "example4", "fig2", "fig5", "grade", "graded_verdict",
    "identifiability", "modes", "readings", "realistic", "write",
]

V = 2.0
SEED = 1
TABLE2 = {3: (3.83, 15.37, 34.53, 2.07), 6: (3.80, 15.37, 34.37, 2.07),
          9: (3.77, 15.37, 34.33, 2.07), 12: (3.90, 15.30, 34.33, 2.07),
          15: (3.90, 15.30, 34.33, 2.07)}


@dataclass
class Section:
    """One figure or table of the report."""

    key: str
    title: str
    paper: str
    images: list[str] = field(default_factory=list)
    numbers: dict = field(default_factory=dict)
    verdicts: list[tuple[str, str, str]] = field(default_factory=list)  # claim, verdict, why
    table: list[list[str]] | None = None


def _road(c: str, seed: int = SEED) -> RoadProfile:
    return RoadProfile.iso8608(c, seed=seed, convention="paper", reading="literal")


def _png(fig) -> str:
    from .plotting import png_base64

    return png_base64(fig)


def _ident(t, a, bridge, fv):
    return identify(t, a, V, bridge.length, bridge.frequencies(3), fv)


def _numbers(idn) -> dict:
    rows = idn.mode_rows()
    return {"frequencies_hz": [None if np.isnan(r["frequency_hz"]) else round(r["frequency_hz"], 4)
                               for r in rows],
            "visibility_db": [round(r["visibility_db"], 2) for r in rows],
            "threshold_db": [round(r["threshold_db"], 2) for r in rows],
            "identified": [r["identified"] for r in rows],
            "grade": [grade(r) for r in rows],
            "vehicle_frequency_hz": round(float(idn.vehicle_frequency), 4)}


#: A bridge line a reader sees in a figure: twice the local floor (6 dB) or more.
VISIBLE_DB = 6.0


def grade(mode: dict) -> str:
    """What is seen of a mode, in three grades: "identified" (above the false-alarm
    threshold), "visible" (at least ``VISIBLE_DB`` over the local floor, below the
    threshold: a reader sees the peak, the statistics cannot vouch for it), "hidden"."""
    if mode["identified"]:
        return "identified"
    return "visible" if mode["visibility_db"] >= VISIBLE_DB else "hidden"


def graded_verdict(grades: list[str]) -> str:
    """A "visible" claim of the paper judged on the grades of its modes: "holds" if every
    mode is identified, "holds by eye" if every mode is at least visible, else "does not
    hold"."""
    if all(g == "identified" for g in grades):
        return "holds"
    if all(g in ("identified", "visible") for g in grades):
        return "holds by eye"
    return "does not hold"


def _spectrum_axes(ax, idn, bridge, fv, title):
    from .plotting import spectrum_axes

    lines = [(f, f"f_b,{k + 1} {f:.2f} Hz, {idn.visibility[k]:.0f} dB", "C2")
             for k, f in enumerate(bridge.frequencies(3))] + [(fv, f"f_v {fv:.2f} Hz", "C3")]
    spectrum_axes(ax, idn.spectrum, lines, fmax=40.0, title=title)


def _case(bridge, vehicle: dict, key: str, title: str, paper: str) -> Section:
    import matplotlib.pyplot as plt

    sec = Section(key, title, paper)
    car = SprungMass(**vehicle)
    fig, axes = plt.subplots(3, 2, figsize=(10, 8), constrained_layout=True)
    for row, c in enumerate("ABC"):
        res = simulate(bridge, car, V, road=_road(c))
        idn = _ident(res.time, res.vehicle_acceleration[0], bridge, car.frequency)
        sec.numbers[c] = _numbers(idn)
        axes[row, 0].plot(res.time, res.vehicle_acceleration[0], lw=0.5)
        axes[row, 0].set_xlabel("time t (s)")
        axes[row, 0].set_ylabel("acceleration (m/s²)")
        axes[row, 0].set_title(f"class {c}", fontsize=9)
        _spectrum_axes(axes[row, 1], idn, bridge, car.frequency, f"class {c}: spectrum")
    sec.images.append(_png(fig))
    return sec


def fig2() -> Section:
    import matplotlib.pyplot as plt

    sec = Section("fig2", "Fig. 2: road profile segments, classes A-C",
                  "A segment of the generated profile for each class.")
    fig, ax = plt.subplots(figsize=(9, 3.5), constrained_layout=True)
    x = np.linspace(0, 30, 3001)
    for c in "ABC":
        road = _road(c)
        ax.plot(x, road.elevation(x) * 1e3, lw=0.7, label=f"class {c}")
        sec.numbers[c] = {"std_mm": round(float(np.sqrt(road.variance()) * 1e3), 4)}
    ax.set_xlabel("position x (m)")
    ax.set_ylabel("elevation r (mm)")
    ax.legend()
    sec.images.append(_png(fig))
    return sec


#: Decades shown below the bridge-only spectrum's peak in Fig. 5.
FIG5_DECADES = 4


def fig5(bridge) -> Section:
    import matplotlib.pyplot as plt

    sec = Section("fig5", "Fig. 5: the two excitation sources apart (class C)",
                  "The vehicle is excited much more by the roughness than by the bridge.")
    car = SprungMass(**CASE1_VEHICLE)
    sep = separate_sources(bridge, car, V, _road("C"))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    peaks = []
    for res, spec, label in ((sep.road_only, sep.road_spectrum, "rough road, rigid bridge"),
                             (sep.bridge_only, sep.bridge_spectrum, "smooth road, bridge")):
        a1.plot(res.time, res.vehicle_acceleration[0], lw=0.5, label=label)
        sel = spec.frequency <= 40
        a2.semilogy(spec.frequency[sel], spec.amplitude[sel], lw=0.7, label=label)
        peaks.append(float(np.max(spec.amplitude[sel])))
    # the data's dynamic range: each curve's peak and the FIG5_DECADES below the smaller
    # (the smooth road's spectrum falls to round-off, 1e-21, far above 40 Hz's band)
    a2.set_ylim(min(peaks) * 10.0 ** -FIG5_DECADES, max(peaks) * 3)
    for a, xl, yl in ((a1, "time t (s)", "acceleration (m/s²)"),
                      (a2, "frequency f (Hz)", "amplitude (m/s²)")):
        a.set_xlabel(xl)
        a.set_ylabel(yl)
    fig.legend(*a1.get_legend_handles_labels(), loc="outside upper center", ncols=2,
               fontsize=8)  # above the plots, covering neither
    ratio = float(np.max(np.abs(sep.road_only.vehicle_acceleration))
                  / np.max(np.abs(sep.bridge_only.vehicle_acceleration)))
    sec.numbers = {"peak_ratio_road_over_bridge": round(ratio, 2)}
    sec.verdicts.append(("roughness excites the vehicle more than the bridge",
                         "holds" if ratio > 1 else "does not hold",
                         f"peak acceleration ratio {ratio:.0f}"))
    sec.images.append(_png(fig))
    return sec


def _pair_figure(bridge, cars, c, key, title, paper, seeds=range(1, 11)) -> Section:
    import matplotlib.pyplot as plt

    sec = Section(key, title, paper)
    gains, found = [], []
    for seed in seeds:
        res = simulate(bridge, cars, V, offsets=[0.0, 3.0], road=_road(c, seed))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PairWarning)
            pair = subtract_pair(res)
        on = res.on_bridge(0)
        single = _ident(res.time[on], res.vehicle_acceleration[0][on], bridge, 2.075)
        sub = _ident(pair.time, pair.acceleration, bridge, 2.075)
        gains.append(sub.visibility[0] - single.visibility[0])
        found.append((single.identified.tolist(), sub.identified.tolist()))
        if seed == seeds[0]:
            fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.5), constrained_layout=True)
            _spectrum_axes(a1, single, bridge, 2.075, "(a) original, rear vehicle")
            _spectrum_axes(a2, sub, bridge, 2.075, "(b) subtracted")
            sec.images.append(_png(fig))
            sec.numbers["seed_1"] = {"original": _numbers(single), "subtracted": _numbers(sub)}
    raised = int(sum(g > 0 for g in gains))
    sec.numbers["seeds"] = len(gains)
    sec.numbers["f_b1_visibility_raised"] = raised
    sec.numbers["all_three_identified_after"] = int(sum(all(s) for _, s in found))
    sec.verdicts.append(("subtraction raises the visibility of f_b,1",
                         "holds" if raised > len(gains) / 2 else "does not hold",
                         f"raised in {raised} of {len(gains)} seeds"))
    return sec


def example4(bridge) -> Section:
    import matplotlib.pyplot as plt

    sec = Section("fig11", "Fig. 11 and Tables 1-2: Example 4, spacing 3-15 m (class A)",
                  "Spacing is not a key parameter; Table 2 lists the frequencies identified.")
    car = SprungMass(**CASE1_VEHICLE)
    fb = bridge.frequencies(3)
    fig, axes = plt.subplots(1, 5, figsize=(15, 3.2), constrained_layout=True)
    rows = [["case", "s (m)", "s/L (%)", "T (s)", "spacing factor f_b,1..3",
             "driveby f_b,1..3 (Hz)", "Table 2 f_b,1..3 (Hz)", "driveby f_v", "Table 2 f_v"]]
    for i, s in enumerate(sorted(TABLE2)):
        res = simulate(bridge, [car, car], V, offsets=[0.0, float(s)], road=_road("A"))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PairWarning)
            pair = subtract_pair(res)
        idn = _ident(pair.time, pair.acceleration, bridge, car.frequency)
        _spectrum_axes(axes[i], idn, bridge, car.frequency, f"case {i + 1}: s = {s} m")
        factor = spacing_factor(fb, s, V)
        found = ", ".join("–" if np.isnan(f) else f"{f:.3f}" for f in idn.frequencies)
        rows.append([str(i + 1), str(s), str(round(100 * s / 30)),
                     f"{pair.time[-1] - pair.time[0]:.1f}",
                     ", ".join(f"{x:.2f}" for x in factor), found,
                     ", ".join(f"{x:.2f}" for x in TABLE2[s][:3]),
                     f"{idn.vehicle_frequency:.3f}", f"{TABLE2[s][3]:.2f}"])
        sec.numbers[str(s)] = _numbers(idn) | {"spacing_factor": factor.round(3).tolist()}
    sec.table = rows
    sec.images.append(_png(fig))
    f1 = [sec.numbers[str(s)]["identified"][0] for s in sorted(TABLE2)]
    sec.verdicts.append(("spacing is not a key parameter (Example 4)",
                         "holds" if all(f1) else "does not hold",
                         f"f_b,1 identified at every spacing: {f1}; but the spacing factor of "
                         "f_b,1 is 0.17 at s = 12 m, which matters once there is sensor noise "
                         "(realistic variant)"))
    return sec


READINGS: list[tuple[str, str, dict[str, Any], dict[str, Any]]] = [
    # (label, hypothesis stated before running, road kwargs, start kwargs)
    ("as run above: paper value 0.001e-6, literal reading, start (a)",
     "baseline: the reading used for Figs. 3 and 8 here", {}, {}),
    ("(i) ISO class A geometric mean 16e-6",
     "if Section 8 used ISO's class A value, Example 1's original spectrum hides f_b,1..3 as in "
     "Fig. 8(a), and subtraction reveals them", {"gd0": 16e-6}, {}),
    ("(i') its square root, 4e-6",
     "the square-root rule applied to class A: the same, to a lesser degree", {"gd0": 4e-6}, {}),
    ("(ii) standard 2 pi reading of Eq. (3)",
     "roughness spread over 2-200 Hz instead of 0.3-32 Hz: fewer harmonics under each bridge line; "
     "does not by itself hide them at 0.001e-6", {"reading": "standard"}, {}),
    ("(iii) approach start (b), 10 m",
     "no sudden weight on the bridge at t = 0: the bridge rings less, its lines are weaker; "
     "with 0.001e-6 they may sink toward the floor", {}, {"start": "approach", "approach_length": 10.0}),
]


def readings(bridge, seeds=range(1, 6)) -> Section:
    """The readings that might explain Fig. 8(a) (Example 1's hidden peaks)."""
    sec = Section("readings", "Section 8's class A: the readings tested",
                  "Fig. 8(a) (Example 1, class A) shows only f_v, whereas Fig. 3(a) (Case 1, class A) "
                  "shows f_b,1..3. Each reading is stated before it is run; nothing else is changed.")
    car = SprungMass(**CASE1_VEHICLE)
    rows = [["reading", "stated expectation",
             "original: f_b,1 / f_b,2 / f_b,3 identified (of 5 seeds)",
             "subtracted: f_b,1 / f_b,2 / f_b,3 identified",
             "mean visibility f_b,1 original -> subtracted (dB)"]]
    for label, hypothesis, road_kw, start_kw in READINGS:
        orig, sub, vis0, vis1 = np.zeros(3, int), np.zeros(3, int), [], []
        for seed in seeds:
            kw: dict[str, Any] = {"convention": "paper", "reading": "literal"} | road_kw
            road = RoadProfile.iso8608("A", seed=seed, **kw)
            res = simulate(bridge, [car, car], V, offsets=[0.0, 3.0], road=road, **start_kw)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PairWarning)
                pair = subtract_pair(res)
            on = res.on_bridge(0)
            a = _ident(res.time[on], res.vehicle_acceleration[0][on], bridge, car.frequency)
            b = _ident(pair.time, pair.acceleration, bridge, car.frequency)
            orig += a.identified
            sub += b.identified
            vis0.append(a.visibility[0])
            vis1.append(b.visibility[0])
        rows.append([label, hypothesis, " / ".join(map(str, orig)), " / ".join(map(str, sub)),
                     f"{np.mean(vis0):.1f} -> {np.mean(vis1):.1f}"])
        sec.numbers[label] = {"original_identified": orig.tolist(),
                              "subtracted_identified": sub.tolist(),
                              "visibility_f_b1_original_db": round(float(np.mean(vis0)), 2),
                              "visibility_f_b1_subtracted_db": round(float(np.mean(vis1)), 2)}
        hides = orig.sum() == 0
        sec.verdicts.append((f"{label}: original spectrum hides f_b,1..3 (Fig. 8a)",
                             "holds" if hides else "does not hold",
                             f"identified in the original {orig.tolist()} of {len(seeds)} seeds"))
    sec.table = rows
    return sec


def realistic(bridge, seeds=range(1, 6)) -> Section:
    """Examples 1-2 off the idealisation: approach start, with and without suspension
    damping, sensor noise."""
    from ..analysis import subtract_records
    from ..model import Sensor

    sec = Section("realistic", "Examples 1-2, realistic variant",
                  "Not in the paper: approach start (10 m), suspension damping 0 or 5 kN s/m "
                  "(about 6 %), a 200 Hz accelerometer with 1e-3 m/s^2 rms noise, s = 3 m.")
    sensor = Sensor(sampling_rate=200.0, noise_rms=1e-3)
    factor = ", ".join(f"{x:.2f}" for x in spacing_factor(bridge.frequencies(3), 3.0, V))
    rows = [["class", "damping (N s/m)", "original identified f_b,1..3 (of 5)",
             "subtracted identified f_b,1..3", "spacing factor f_b,1..3 (s = 3 m)"]]
    for c in "AC":
        for damping in (0.0, 5e3):
            car = SprungMass(damping=damping, **CASE1_VEHICLE)
            orig, sub = np.zeros(3, int), np.zeros(3, int)
            for seed in seeds:
                res = simulate(bridge, [car, car], V, offsets=[0.0, 3.0], road=_road(c, seed),
                               start="approach", approach_length=10.0)
                rng = np.random.default_rng(seed)
                rec = [sensor.record(res.time, res.vehicle_acceleration[i], seed=rng)
                       for i in (0, 1)]
                xs = [np.interp(rec[i][0], res.time, res.front_contact_x[i]) for i in (0, 1)]
                pair = subtract_records(rec[0][0], xs[0], rec[0][1], rec[1][0], xs[1], rec[1][1],
                                        window=(0.0, bridge.length))
                on = vehicle_on_bridge(xs[0], xs[0] - car.length, bridge.length)
                orig += _ident(rec[0][0][on], rec[0][1][on], bridge, car.frequency).identified
                sub += _ident(pair.time, pair.acceleration, bridge, car.frequency).identified
            rows.append([c, f"{damping:g}", " / ".join(map(str, orig)),
                         " / ".join(map(str, sub)), factor])
            sec.numbers[f"{c}, c = {damping:g}"] = {"original_identified": orig.tolist(),
                                                    "subtracted_identified": sub.tolist()}
    sec.table = rows
    return sec


CONVENTIONS = [
    "Roughness: ISO 8608 form G_d(n) = G_d(n0) (n/n0)^-2, n0 = 0.1 cycle/m, the paper's values "
    "G_d*(n0) = 0.001e-6 (A), 8e-6 (B), 16e-6 (C) m^3, band 1-100 cycle/m, dn = 0.04, harmonics at "
    "bin centres, amplitudes sqrt(2 G_d dn), Eq. (3) read literally (cos(n x + theta)); seed 1 "
    "unless a seed count is given.",
    "Bridge: 20 Euler-Bernoulli frame elements (3 DOF per node), consistent mass, pin + roller, "
    "undamped; L = 30 m, E = 27.5 GPa, I = 0.175 m^4, 1000 kg/m, A = 2 m^2.",
    "Vehicles: sprung masses, undamped (Case 1: 1000 kg, 170 kN/m; Case 2: 3.947 MN/m), v = 2 m/s.",
    "Start (a) 'on-bridge': at t = 0 the rear vehicle at x = 0, the bridge at rest, vehicles at "
    "flat-road equilibrium (road at t = 0 not compensated). Time step: driveby's rule "
    "(0.1 % period error on mode 3: 0.506 ms).",
    "Spectra: Hann window over the time on the bridge, zero padding x8 (resolution 1/T); "
    "identification at a false-alarm probability of 0.01 per mode (threshold ~11 dB).",
]
AMBIGUITIES = [
    "Eq. (3) lacks the 2 pi of the standard form: the literal reading is used; the standard "
    "reading is tested below (readings).",
    "Eq. (4)'s bridge-row damping term lacks v: restored (-c_v v r' N).",
    "Eqs. (21)-(24): driving frequencies are 0 and 2 n pi v / L, not (n -+ 1) pi v / L; A_3,n from "
    "the zero initial conditions; Eq. (21)'s denominator is w_v^2 - (n v)^2.",
    "Section 8's class A hides the bridge in Fig. 8(a) but not in Fig. 3(a): three readings tested "
    "below, none reproduces it.",
    "Table 2's values are multiples of 1/30 Hz (30 s records or zero padding); driveby's subtracted "
    "records span (L - s)/v.",
    "The square-root rule of Section 2 is extended to classes D-H (not used here).",
]


#: P(f_b,1 identified) on classes B and C at 2 m/s in the 288-point sweep of
#: docs/sweep-paper-preset (f_v above / below f_b,1), quoted beside the small study.
SWEEP_288_HIGH, SWEEP_288_LOW = "0.44", "0.06"


def identifiability(seeds=range(1, 5)) -> Section:
    """A small study: single / pair / contact over classes, vehicle frequency and seeds."""
    from ..analysis import methods
    from .report import map_figure
    from .sweep import evaluate_point, parse_spec

    sec = Section("study", "A small identifiability study (48 seeded runs)",
                  "The paper's advice: use a vehicle with a frequency above f_b,1, and two vehicles "
                  "on rough roads. Full maps: driveby sweep + driveby report.")
    spec = parse_spec({"vehicle": dict(CASE1_VEHICLE), "run": {"convention": "paper", "reading": "literal"},
                       "grid": {"road_class": ["A", "B", "C"], "vehicle_frequency": [2.07, 6.0],
                                "speed": [V], "seed": list(seeds)}})
    import pandas as pd

    rows = pd.DataFrame([evaluate_point(spec, p) for p in spec.points()])
    sec.images.append(_png(map_figure(rows, ("road_class", "frequency_ratio"))))
    single, pair = (next(m for m in methods() if m.name == n) for n in ("single", "pair"))
    rough = rows[rows.road_class != "A"]
    hit = single.column("identified", 1)
    low = rough[rough.vehicle_frequency < 3][hit].mean()
    high = rough[rough.vehicle_frequency > 3][hit].mean()
    p_pair = rough[pair.column("identified", 1)].mean()
    p_single = rough[hit].mean()
    wrong = rough[single.column("misidentified", 1)].mean()
    sec.numbers = {"classes_BC_single_f_b1_low_fv": float(low),
                   "classes_BC_single_f_b1_high_fv": float(high),
                   "classes_BC_pair_f_b1": float(p_pair),
                   "classes_BC_single_f_b1_misidentified": float(wrong), "runs": len(rows)}
    from .sweep import wilson_interval

    n_low = int((rough.vehicle_frequency < 3).sum())
    n_high = int((rough.vehicle_frequency > 3).sum())
    ci_low = wilson_interval(round(low * n_low), n_low)
    ci_high = wilson_interval(round(high * n_high), n_high)
    sec.verdicts += [
        ("a vehicle frequency above f_b,1 identifies f_b,1 more often (classes B, C)",
         "holds" if high > low else "does not hold",
         f"{high:.2f} [{ci_high[0]:.2f}, {ci_high[1]:.2f}] (n = {n_high}) vs {low:.2f} "
         f"[{ci_low[0]:.2f}, {ci_low[1]:.2f}] (n = {n_low}) identified within tolerance of the "
         f"coupled frequency: a small sample; the 288-point sweep (docs/sweeps.md, 8 seeds, "
         f"3 speeds) gives {SWEEP_288_HIGH} vs {SWEEP_288_LOW} at this speed"),
        ("two vehicles identify f_b,1 more often on rough roads (classes B, C)",
         "holds" if p_pair > p_single else "does not hold",
         f"pair {p_pair:.2f} vs single {p_single:.2f} of runs identified (single "
         f"misidentified: {wrong:.2f})"),
    ]
    return sec


def modes() -> Section:
    """Beyond the paper: the bridge's mode shapes and damping from the vehicle (the
    authors' 2014 follow-up), from the paper's Case 1 on its bridge with 1 % Rayleigh
    damping, smooth road and the paper's class A preset, 2 and 10 m/s."""
    from ..analysis import (
        connected_residuals,
        contact_point_acceleration,
        coupled_damping,
        damping_ratios,
        mac,
        mode_shapes,
    )
    from .plotting import shapes_figure

    sec = Section("modes", "Beyond the paper: the bridge's modes from the vehicle",
                  "Yang, Li and Chang (2014): the mode shapes can be constructed from a "
                  "passing vehicle's response, best at low speed; roughness hampers it.")
    bridge = paper_bridge(damping_ratio=0.01)
    car = SprungMass(**CASE1_VEHICLE)
    fb = bridge.frequencies(2)
    modal = bridge.modal_analysis(2)

    def fe_at(x):
        out = np.array([np.interp(x, modal.node_positions, s) for s in modal.vertical_shapes])
        return out / np.max(np.abs(out), axis=1, keepdims=True)

    def state(v, road=None, method="demodulation"):
        res = simulate(bridge, car, v, road=road)
        on = res.on_bridge(0)
        t = res.time[on]
        a = contact_point_acceleration(t, res.vehicle_acceleration[0][on], car)
        d = damping_ratios(t, a, v, bridge.length, fb)
        return mode_shapes(t, a, v, bridge.length, fb, damping=d, method=method), d

    smooth, d_smooth = state(V)
    fe = fe_at(smooth.x)
    sec.images.append(_png(shapes_figure(smooth, fe)))
    macs = [mac(smooth.shapes[k], fe[k]) for k in range(2)]
    slow_h = mac(state(V, method="hilbert")[0].shapes[0], fe[0])
    fast_h = mac(state(10.0, method="hilbert")[0].shapes[0], fe[0])
    fast_d = mac(state(10.0)[0].shapes[0], fe[0])
    fastest_h = mac(state(20.0, method="hilbert")[0].shapes[0], fe[0])
    rough, _ = state(V, _road("A"))
    rough_mac = mac(rough.shapes[0], fe[0])
    three = simulate(bridge, [car] * 3, V, offsets=[0.0, 7.0, 14.0], road=_road("A"),
                     start="approach", approach_length=10.0)
    r = connected_residuals(three)
    trio = mode_shapes(r.time, r.acceleration, V, bridge.length, fb, positions=r.position,
                       method="stfdd")
    trio_mac = mac(trio.shapes[0], fe_at(trio.x)[0])
    coupled = float(np.mean([coupled_damping(bridge, car, [x], 1)[0][0]
                             for x in np.linspace(3.0, 27.0, 9)]))
    sec.numbers = {"mac_smooth_2mps": macs, "mac_hilbert_2mps": slow_h,
                   "mac_hilbert_10mps": fast_h, "mac_hilbert_20mps": fastest_h,
                   "mac_demodulation_10mps": fast_d, "mode2_reason": d_smooth.reason[1],
                   "mac_class_A_contact": rough_mac, "mac_class_A_three_residuals": trio_mac,
                   "damping_mode1": float(d_smooth.ratio[0]), "damping_coupled": coupled}
    sec.verdicts += [
        ("mode 1's shape can be constructed from the vehicle at low speed (smooth road)",
         "holds" if macs[0] >= 0.99 else "does not hold",
         f"MAC {macs[0]:.4f} at {V:g} m/s from the contact point, the decay modelled with the "
         f"damping found on the same record; mode 2: {macs[1]:.3f}, because on this 1 % "
         f"bridge {d_smooth.reason[1] or 'its free vibration is weak'}"),
        ("the 2014 method (band-pass and Hilbert envelope) is best at low speed",
         "holds" if slow_h > max(fast_h, fastest_h) else "does not hold",
         f"mode 1 MAC {slow_h:.4f} at {V:g} m/s, {fast_h:.4f} at 10 m/s, {fastest_h:.4f} at "
         f"20 m/s: it falls only at 20 m/s (1.5 s on the bridge), not between 2 and 10; "
         f"driveby's demodulation keeps {fast_d:.4f} at 10 m/s"),
        ("roughness hampers the shapes",
         "holds" if rough_mac < 0.99 else "does not hold",
         f"paper class A preset: mode 1 MAC {rough_mac:.3f} from one vehicle's contact point; "
         f"three connected vehicles' residuals (7 m apart, 10 m approach; their short-time "
         f"FDD) restore {trio_mac:.4f}"),
        ("the damping of mode 1 from the vehicle (not in the paper)",
         "holds" if abs(d_smooth.ratio[0] - coupled) <= 0.002 else "does not hold",
         f"{100 * d_smooth.ratio[0]:.3f} % against the coupled system's {100 * coupled:.3f} % "
         "(bridge 1 %): within the 0.2 points asked"),
    ]
    return sec


def build(progress=None) -> list[Section]:
    """Every section of the report (runs the simulations); ``progress(label, done,
    total)`` is called before each section with the sections done so far, and once at the
    end with ``done == total``."""
    bridge = paper_bridge()  # the paper's mesh, 20 elements
    steps = [
        ("Fig. 2", fig2),
        ("Fig. 3", lambda: _case(bridge, dict(CASE1_VEHICLE), "fig3",
                                 "Fig. 3: Case 1 (f_v = 2.07 Hz < f_b,1)",
                                 "A: f_v and f_b,1..3 identified; B: f_v and f_b,1; C: f_v only.")),
        ("Fig. 4", lambda: _case(bridge, dict(CASE2_VEHICLE), "fig4",
                                 "Fig. 4: Case 2 (f_v = 10 Hz > f_b,1)",
                                 "f_b,1 and f_b,2 visible for all classes; f_b,3 hidden for B, C.")),
        ("Fig. 5", lambda: fig5(bridge)),
        ("Fig. 8", lambda: _pair_figure(bridge, [SprungMass(**CASE1_VEHICLE)] * 2, "A", "fig8",
                                        "Fig. 8: Example 1 (class A, s = 3 m)",
                                        "(a) only f_v; (b) f_b,1 and f_b,2 after subtraction.")),
        ("Fig. 9", lambda: _pair_figure(bridge, [SprungMass(**CASE1_VEHICLE)] * 2, "C", "fig9",
                                        "Fig. 9: Example 2 (class C, s = 3 m)",
                                        "f_b,1..3 clearly identified after subtraction.")),
        ("Fig. 10", lambda: _pair_figure(bridge, [SprungMass(**CASE1_VEHICLE),
                                                  SprungMass(**EXAMPLE3_LIGHT_VEHICLE)],
                                         "C", "fig10", "Fig. 10: Example 3 (mixed pair, class C)",
                                         "Roughness largely reduced by subtraction.")),
        ("Fig. 11", lambda: example4(bridge)),
        ("readings", lambda: readings(bridge)),
        ("realistic variant", lambda: realistic(bridge)),
        ("identifiability study", identifiability),
        ("the bridge's modes", modes),
    ]
    out = []
    for done, (label, make) in enumerate(steps):
        if progress:
            progress(label, done, len(steps))
        out.append(make())
    if progress:
        progress("done", len(steps), len(steps))
    _case_verdicts(out)
    return out


def _case_verdicts(sections: list[Section]) -> None:
    by = {s.key: s for s in sections}
    c1, c2 = by["fig3"].numbers, by["fig4"].numbers
    # the paper says "visible" (seen in its figures): each claim is judged on the grades
    claims = [
        (c1, "A", [0, 1, 2], "Case 1 class A: f_b,1..3 visible"),
        (c1, "B", [0], "Case 1 class B: f_b,1 visible"),
        (c2, "A", [0, 1], "Case 2 class A: f_b,1 and f_b,2 visible"),
        (c2, "B", [0, 1], "Case 2 class B: f_b,1 and f_b,2 visible"),
        (c2, "C", [0, 1], "Case 2 class C: f_b,1 and f_b,2 visible"),
    ]
    for nums, c, modes, claim in claims:
        grades = [nums[c]["grade"][m] for m in modes]
        vis = ", ".join(f"{nums[c]['visibility_db'][m]:.1f}" for m in modes)
        thr = ", ".join(f"{nums[c]['threshold_db'][m]:.1f}" for m in modes)
        sec = by["fig3"] if nums is c1 else by["fig4"]
        verdict = graded_verdict(grades)
        why = "" if verdict == "holds" else (
            ": seen by eye but below the false-alarm threshold" if verdict == "holds by eye"
            else ": the roughness spectrum near the mode is as strong as the bridge line "
                 "(seed 1; over seeds see the identifiability study and docs/sweeps.md)")
        sec.verdicts.append((claim, verdict, f"visibility {vis} dB, threshold {thr} dB, "
                                             f"visible from {VISIBLE_DB:g} dB; grades "
                                             f"{', '.join(grades)}{why}"))
    hidden = not any(g in ("identified", "visible") for g in c1["C"]["grade"])
    why = "" if hidden else (" — in the literal reading the roughness band ends at "
                             "100 rad/m x v / 2 pi = 31.8 Hz, below f_b,3 = 34.5 Hz")
    by["fig3"].verdicts.append(("Case 1 class C: all bridge frequencies hidden",
                                "holds" if hidden else "does not hold",
                                f"grades: {', '.join(c1['C']['grade'])}{why}"))


def write(sections: list[Section], out_dir: Path) -> dict:
    """report.html, summary.json and table2.csv into ``out_dir``."""
    from ..io import write_csv, write_json, write_text

    summary = {s.key: {"title": s.title, "numbers": s.numbers,
                       "verdicts": [{"claim": c, "verdict": v, "numbers": w}
                                    for c, v, w in s.verdicts]} for s in sections}
    write_json(out_dir / "summary.json", summary)
    table = next(s.table for s in sections if s.key == "fig11") or []
    write_csv(out_dir / "table2.csv", table[0] if table else [], table[1:])
    parts = ["<h1>driveby: the paper reproduced</h1><h2>Conventions</h2><ul>"
             + "".join(f"<li>{html.escape(c)}</li>" for c in CONVENTIONS)
             + "</ul><h2>The paper's ambiguities and the choices made</h2><ul>"
             + "".join(f"<li>{html.escape(c)}</li>" for c in AMBIGUITIES)
             + "</ul><p>Details: docs/conventions.md and docs/identification.md.</p>"]
    from .html_page import figure_png

    for s in sections:
        parts.append(f"<h2>{html.escape(s.title)}</h2><p><b>Paper:</b> {html.escape(s.paper)}</p>")
        for img in s.images:
            parts.append(figure_png(img, s.title))
        if s.verdicts:
            parts.append("<table><tr><th>claim</th><th>driveby</th><th>numbers</th></tr>" + "".join(
                f"<tr><td>{html.escape(c)}</td><td>{v}</td><td>{html.escape(w)}</td></tr>"
                for c, v, w in s.verdicts) + "</table>")
        if s.table:
            parts.append("<table>" + "".join(
                "<tr>" + "".join(f"<td>{html.escape(x)}</td>" for x in row) + "</tr>"
                for row in s.table) + "</table>")
    from .html_page import page

    write_text(out_dir / "report.html", page("driveby reproduction", parts))
    return summary
