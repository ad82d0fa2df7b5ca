"""The main job for now: the paper's Case 1 (Section 4.1) on road classes A, B and C.

Bridge: L = 30 m, E = 27.5 GPa, I = 0.175 m^4, mbar = 1000 kg/m, A = 2 m^2, 20 elements.
Vehicle: sprung mass m_v = 1000 kg, k_v = 170 kN/m, undamped, v = 2 m/s, start
convention "on-bridge". Road: the paper's preset (G_d* of Section 2, band 1-100 cycle/m,
dn = 0.04 cycle/m) read *literally* (cos(n x + theta), Eq. 3 as printed), seed 1 for
every class. Time step: driveby's accuracy rule.

The summary's ``prominence_db`` is a provisional measure (peak over the median of the
spectrum within +-2 Hz, in dB); the identification issue defines the documented
visibility and detection threshold.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis import Spectrum, expected_frequencies
from ..io import write_json, write_text
from ..model import RoadProfile
from ..model.presets import PAPER_SPEED, case1_vehicle, paper_bridge
from ..solver import simulate

__all__ = ["PAPER_CASE1", "SEED", "SPEED", "case1", "run"]

SPEED = PAPER_SPEED
SEED = 1
#: What the paper reports for Case 1 (Section 4.1, Fig. 3).
PAPER_CASE1 = {
    "A": "f_v = 2.067 Hz and the first three bridge frequencies 3.867, 15.27, 34.3 Hz visible",
    "B": "f_v and the first bridge frequency visible",
    "C": "only f_v visible; all bridge frequencies hidden",
}


def _prominence_db(spec: Spectrum, f: float, half_width: float) -> tuple[float, float, float]:
    """(peak frequency, peak amplitude, peak / local median in dB) near f."""
    fp, amp = spec.peak(f - half_width, f + half_width)
    near = (np.abs(spec.frequency - f) <= 2.0) & (np.abs(spec.frequency - fp) > half_width)
    floor = float(np.median(spec.amplitude[near])) if np.any(near) else np.nan
    return fp, amp, float(20 * np.log10(amp / floor)) if floor > 0 else np.inf


def case1(road_class: str):
    """Run Case 1 on one class; returns (result, spectrum, expected frequencies)."""
    bridge = paper_bridge()
    car = case1_vehicle()
    road = RoadProfile.iso8608(road_class, seed=SEED, convention="paper", reading="literal")
    res = simulate(bridge, car, SPEED, road=road)
    spec = res.spectrum(0)
    exp = expected_frequencies(bridge, car, SPEED, road)
    return res, spec, exp


def run(out_dir: Path, *, progress=None) -> dict:
    """Write the Case 1 figures, NetCDF results and summary into ``out_dir``."""
    from .plotting import response_figure, save

    out_dir.mkdir(parents=True, exist_ok=True)
    summary: dict = {"case": "paper Case 1 (Section 4.1)", "speed_m_per_s": SPEED,
                     "road_convention": "paper preset, literal reading of Eq. (3)",
                     "seed": SEED, "classes": {}}
    for road_class in "ABC":
        if progress:
            progress(f"Case 1, class {road_class}")
        res, spec, exp = case1(road_class)
        half = spec.resolution * 1.5
        lines = {"vehicle": _prominence_db(spec, float(exp.vehicle[0]), half)}
        for n, (lo, hi) in enumerate(zip(exp.shifted_lower, exp.shifted_upper, strict=True)):
            lines[f"bridge_{n + 1}"] = _prominence_db(spec, 0.5 * (lo + hi), 0.5 * (hi - lo) + half)
        summary["classes"][road_class] = {
            "road": res.road.description,
            "dt_s": res.dt,
            "max_abs_acceleration_m_per_s2": float(np.max(np.abs(res.vehicle_acceleration[0]))),
            "expected_hz": {"vehicle": float(exp.vehicle[0]),
                            "bridge": exp.bridge.tolist(),
                            "shifted_lower": exp.shifted_lower.tolist(),
                            "shifted_upper": exp.shifted_upper.tolist()},
            "peaks": {k: {"frequency_hz": v[0], "amplitude_m_per_s2": v[1],
                          "prominence_db": v[2]} for k, v in lines.items()},
            "paper_reports": PAPER_CASE1[road_class],
        }
        fig = response_figure(res, spec, exp, title=f"Case 1, class {road_class} "
                              "(paper preset, literal reading), v = 2 m/s")
        save(fig, out_dir / f"case1_class_{road_class}.png")
        res.to_netcdf(out_dir / f"case1_class_{road_class}.nc")
    write_json(out_dir / "summary.json", summary)
    write_text(out_dir / "summary.txt", _summary_text(summary))
    return summary


def _summary_text(summary: dict) -> str:
    rows = ["driveby demo: the paper's Case 1 (v = 2 m/s, f_v = 2.08 Hz) on classes A-C",
            "peak frequency (Hz) and prominence over the local median (dB; provisional)",
            f"{'class':6}{'line':10}{'expected':>10}{'peak':>10}{'dB':>8}"]
    for c, data in summary["classes"].items():
        exp = data["expected_hz"]
        expect = {"vehicle": exp["vehicle"], **{f"bridge_{n + 1}": f for n, f in
                                                  enumerate(exp["bridge"])}}
        for name, p in data["peaks"].items():
            rows.append(f"{c:6}{name:10}{expect[name]:10.3f}{p['frequency_hz']:10.3f}"
                        f"{p['prominence_db']:8.1f}")
        rows.append(f"{'':6}paper: {data['paper_reports']}")
    return "\n".join(rows) + "\n"
