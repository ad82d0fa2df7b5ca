"""Scenario files (TOML) for ``driveby simulate``: one run described without Python.

Errors name the key (``[vehicles][1] mass``) and say what is expected. The example printed
by ``driveby example-scenario`` is `EXAMPLE`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..io import (
    SCHEMA,
    TRUCK_PARTS,
    VEHICLE_SCHEMA,
    bridge_from_table,
    check_table,
    read_csv_columns,
    road_from_table,
    run_options_from_tables,
    sensor_from_table,
    speed_from_table,
    typed,
    vehicle_from_table,
    wrap,
)
from ..model.presets import CASE1_VEHICLE
from ..validation import InputError
from .examples import SCENARIO as EXAMPLE

__all__ = [
    "EXAMPLE", "OUTPUTS_PER_HISTORY", "SCHEMA", "TRUCK_PARTS", "VEHICLE_SCHEMA", "Scenario",
    "load_scenario", "memory_estimate", "parse_scenario", "read_csv_columns", "run_scenario",
    "vehicle_from_table",
]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the model objects and the run's keyword arguments."""

    bridge: Any
    vehicles: tuple
    offsets: tuple[float, ...]
    road: Any
    speed: Any
    options: dict
    output: dict
    #: Every file the scenario reads (the scenario file itself, a road profile's samples):
    #: an output directory may not hold any of them.
    inputs: tuple[Path, ...] = ()
    #: The checked [sensor] table (empty: the exact response is what is identified).
    sensor: dict = field(default_factory=dict)
    #: The [[traffic]] tables' vehicles (`driveby.model.TrafficVehicle`): simulated with
    #: the convoy, not recorded.
    traffic: tuple = ()

    def instrument(self, dt: float):
        """The [sensor] table's instrument for a run of time step ``dt`` (s), or None."""
        return sensor_from_table(self.sensor, dt)

    def recorded(self, res, i: int):
        """Vehicle i's body acceleration on the bridge as the [sensor] records it (a
        `driveby.io.Track`: time, acceleration, front-contact x), the exact response where
        there is no sensor."""
        from ..io import Track

        on = res.on_bridge(i)
        t, a, x = res.track(i)
        t, a, x = t[on], a[on], x[on]
        sensor = self.instrument(res.dt)
        if sensor is None:
            return Track(t, a, x)
        t2, a2 = sensor.record(t, a, seed=np.random.default_rng([self.sensor.get("seed", 1), i]))
        return Track(t2, a2, np.interp(t2, t, x))


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file."""
    from ..io import read_toml

    p = Path(path)
    data = read_toml(p, "scenario file")
    sc = parse_scenario(data, base=p.parent)
    return replace(sc, inputs=(p, *sc.inputs))


def _section(data: dict, name: str) -> dict:
    return check_table(name, data.get(name, {}))


def parse_scenario(data: dict, base: Path = Path(".")) -> Scenario:
    """Build a Scenario from a parsed TOML dict (see `EXAMPLE`)."""
    from .grammar import file_kind

    kind = file_kind(data)
    if kind != "scenario":  # one grammar: its tables say which command reads the file
        table = "[campaign]" if kind == "campaign" else "[grid]"
        raise InputError(f"this file has a {table}: it is a {kind} file (driveby {kind} FILE "
                         "--out DIR); a scenario is one run.")
    for key in data:
        if key in ("identification", "damage", "temperature", "traffic_stream", "wander"):
            whose = "a sweep's or a campaign's" if key == "identification" else "a campaign's"
            raise InputError(f"[{key}] has no effect in a scenario (it is {whose} table: "
                             "docs/files.md).")
        if key not in (*SCHEMA, "vehicles", "traffic"):
            raise InputError(f"unknown section [{key}]; accepted: "
                             f"{sorted([*SCHEMA, 'traffic', 'vehicles'])}.")
    bridge = bridge_from_table(_section(data, "bridge"))
    raw = data.get("vehicles", [{"type": "sprung_mass", **CASE1_VEHICLE}])
    if not isinstance(raw, list) or not raw:
        raise InputError("[[vehicles]] must be one or more tables.")
    vehicles, offsets = [], []
    for i, v in enumerate(raw):
        where = f"[vehicles][{i}]"
        vehicles.append(vehicle_from_table(where, v, extra=("offset",)))
        offsets.append(typed(f"{where} offset", v.get("offset", 0.0), float))
    road, inputs = road_from_table(_section(data, "road"), base)
    m, s = _section(data, "motion"), _section(data, "solver")
    speed = speed_from_table(m)
    options = run_options_from_tables(m, s)
    output = {"netcdf": True, "csv": False, "plots": True} | _section(data, "output")
    sensor = _section(data, "sensor")
    if sensor.get("seed", 1) < 0:
        raise InputError(f"[sensor] seed must be >= 0, got {sensor['seed']}.")
    sensor_from_table(sensor, 1e-6)  # refused now if bad (built again for the run's step)
    return Scenario(bridge, tuple(vehicles), tuple(offsets), road, speed, options, output,
                    tuple(inputs), sensor, _traffic(data.get("traffic", [])))


def _traffic(raw) -> tuple:
    """The [[traffic]] tables: each a vehicle table plus ``entry_time`` (s, when its front
    contact reaches the end it enters from), ``speed`` (m/s) and ``direction`` (1 or -1)."""
    from ..model import TrafficVehicle

    if not isinstance(raw, list):
        raise InputError("[[traffic]] must be one or more tables.")
    out = []
    for i, t in enumerate(raw):
        where = f"[traffic][{i}]"
        if not isinstance(t, dict):
            raise InputError(f"{where} must be a table.")
        for key in ("entry_time", "speed"):
            if key not in t:
                raise InputError(f"{where} {key}: missing.")
        vehicle = vehicle_from_table(where, t, extra=("entry_time", "speed", "direction"))
        entry = typed(f"{where} entry_time", t["entry_time"], float)
        speed = typed(f"{where} speed", t["speed"], float)
        direction = t.get("direction", 1)
        if isinstance(direction, bool) or direction not in (1, -1):
            raise InputError(f"{where} direction must be 1 (the instrumented vehicles' way) "
                             f"or -1, got {direction!r}.")
        out.append(wrap(where, lambda v=vehicle, e=entry, s=speed, d=direction:
                        TrafficVehicle(v, e, s, d)))
    return tuple(out)


#: What a scenario's outputs add to its run, per byte of the run's histories: the NetCDF
#: dataset (every history, the bridge's reconstructed from its modes, and the midspan and
#: support histories derived from them) as the writer buffers it, then the summary's
#: derived histories. Measured (peak RSS above the same command on a 15 001-step run):
#: 300 001 steps, one car, 0.82 GB; two cars on class C with a sensor, 0.97 GB; 750 001
#: steps, 2.54 GB: 1.5-1.9 times the histories beyond them.
OUTPUTS_PER_HISTORY = 1.7


def memory_estimate(system) -> dict[str, float]:
    """Bytes `run_scenario` allocates for ``system`` (an assembled `VBISystem`), by part:
    the run's (`VBISystem.memory_estimate`) and its outputs' (`OUTPUTS_PER_HISTORY`)."""
    estimate = system.memory_estimate()
    estimate["outputs"] = OUTPUTS_PER_HISTORY * estimate["histories"]
    return estimate


def run_scenario(sc: Scenario, out_dir: Path, *, progress=None) -> dict:
    """Simulate a scenario and write its outputs into ``out_dir``; returns a summary.

    ``progress(fraction)`` is called as the integration proceeds."""

    from ..io import write_csv, write_json, write_text
    from ..solver import RunOptions, assemble, check_memory, run, single_threaded_blas

    with single_threaded_blas():
        system = assemble(sc.bridge, list(sc.vehicles), sc.speed, list(sc.offsets), [sc.road],
                          RunOptions(**sc.options), traffic=sc.traffic)
        check_memory(memory_estimate(system), system.options)
        res = run(system, sc.road, progress=progress)
    out_dir.mkdir(parents=True, exist_ok=True)
    if sc.output["netcdf"]:
        res.to_netcdf(out_dir / "result.nc")
    if sc.output["csv"]:
        # the declared quantities with CSV columns (the body acceleration and front-contact
        # x of every vehicle: what `identify` reads by default), then every DOF and every
        # wheel, for `identify --column`
        from ..io import VARIABLES

        cols, series = ["time"], [res.time]
        for var in VARIABLES:
            values = var.of(res) if var.csv else None
            if var.csv and values is not None:
                cols += [var.csv.format(i=i) for i in range(len(values))]
                series += list(values)
        for i, veh in enumerate(res.vehicles):
            for k, name in enumerate(veh.dof_names):
                cols.append(f"v{i}_{name.replace(' ', '_')}")
                series.append(res.vehicle(i).acceleration[k])
            for k, wheel in enumerate(res.wheel_acceleration(i)):
                cols.append(f"v{i}_wheel_{k}")
                series.append(wheel)
        write_csv(out_dir / "result.csv", cols, np.column_stack(series), "{:.10g}".format)
    if sc.instrument(res.dt) is not None:  # what the instrument logged, for `identify`
        for i in range(res.n_convoy):  # one file each: on the bridge at different times
            write_csv(out_dir / f"recorded_{i}.csv", ["time", "acceleration", "position"],
                      np.column_stack(sc.recorded(res, i)), "{:.10g}".format)
    if sc.output["plots"]:
        _plots(res, out_dir)
    modal = _modal_states(sc, res)
    if sc.output["plots"]:
        from .plotting import save, shapes_figure

        for i, m in enumerate(modal):
            if m.get("shapes") is not None:
                save(shapes_figure(m["shapes"], m["reference"]), out_dir / f"shapes_{i}.png")
    summary = {"n_steps": int(res.time.size), "dt_s": res.dt,
               "max_abs_vehicle_acceleration_m_per_s2":
                   np.max(np.abs(res.vehicle_acceleration), axis=1).tolist(),
               "bridge_frequencies_hz": sc.bridge.frequencies(3).tolist(),
               "lift_off": bool(res.lift_off.any()),
               "modal_state": [_modal_summary(m) for m in modal]}
    if not res.rigid_bridge:
        summary["min_midspan_displacement_m"] = res.midspan_displacement.min(axis=1).tolist()
        amp = res.dynamic_amplification()
        summary["dynamic_amplification"] = {
            "x_m": amp.x.tolist(), "deflection": amp.deflection.tolist(),
            "moment": amp.moment.tolist(), "max_abs_moment_N_m": amp.max_moment.tolist()}
        summary["max_abs_support_reaction_N"] = np.max(np.abs(res.support_reactions),
                                                       axis=1).tolist()
    write_json(out_dir / "summary.json", summary)
    write_text(out_dir / "report.html", _report(sc, res, out_dir, modal))
    return summary


#: Bridge modes whose shapes and damping a run's report identifies.
MODAL_MODES = 3


def _modal_states(sc: Scenario, res) -> list[dict]:
    """Per vehicle, the bridge's modal state from its record (the [sensor]'s where there is
    one), as ``identify --shapes --damping`` finds it: the contact-point response where
    the vehicle's model gives it (else the body's), the damping, then the shapes with the
    decay modelled; the FE shapes along the path for reference; or the reason there is
    none."""
    from ..analysis import contact_point_acceleration, damping_ratios, mode_shapes

    out: list[dict] = []
    if res.rigid_bridge:
        return [{"reason": "a rigid bridge has no modes"} for _ in sc.vehicles]
    fb = sc.bridge.frequencies(MODAL_MODES)
    modal = sc.bridge.modal_analysis(MODAL_MODES)
    v = float(res.speed.speed(0.0))
    for i, veh in enumerate(sc.vehicles):
        t, a, x = sc.recorded(res, i)
        record = "contact point"
        try:
            a = contact_point_acceleration(t, a, veh)
        except InputError:
            record = "body"
        try:
            d = damping_ratios(t, a, v, sc.bridge.length, fb, positions=x)
            ms = mode_shapes(t, a, v, sc.bridge.length, fb, positions=x, damping=d)
        except InputError as exc:
            out.append({"reason": str(exc)})
            continue
        fe = np.array([np.interp(ms.x, modal.node_positions, s) for s in modal.vertical_shapes])
        fe /= np.max(np.abs(fe), axis=1, keepdims=True)
        out.append({"record": record, "shapes": ms, "damping": d, "reference": fe})
    return out


def _modal_summary(m: dict) -> dict:
    """A vehicle's modal state for summary.json."""
    from ..analysis import mac

    if "reason" in m:
        return {"reason": m["reason"]}
    ms, d, fe = m["shapes"], m["damping"], m["reference"]
    return {"record": m["record"], "modes": [
        {"mode": k + 1, "carrier_hz": float(ms.frequencies[k]), "quality": float(ms.quality[k]),
         "mac_fe": mac(ms.shapes[k], fe[k]), "damping_ratio": float(d.ratio[k]),
         "damping_low": float(d.low[k]), "damping_high": float(d.high[k]),
         "damping_reason": d.reason[k]} for k in range(ms.shapes.shape[0])]}


def _report(sc: Scenario, res, out_dir: Path, modal: list[dict]) -> str:
    """report.html of one run: the model, each vehicle's figure, expected frequencies and
    identification (outcomes against the coupled band of the whole fleet), the bridge's
    modal state from its record (``modal``, `_modal_states`), the bridge."""
    import base64
    import html

    from ..analysis import (
        accepted,
        coupled_frequency_band,
        expected_frequencies,
        expected_identified_frequencies,
        identify,
        outcome,
    )
    from .html_page import figure_png, page, table
    from .words import interval, value

    n = 3
    fb = sc.bridge.frequencies(n)
    v = float(res.speed.speed(0.0))
    parts = ["<h1>driveby simulation</h1>",
             table(["bridge", "speed (m/s, at t = 0)", "road", "steps", "dt (s)"],
                   [[f"{sc.bridge.length:g} m, {sc.bridge.n_elements} elements, f_b = "
                     + ", ".join(f"{f:.3f}" for f in fb) + " Hz", f"{v:g}",
                     sc.road.description, res.time.size, f"{res.dt:.3g}"]])]
    vehicles, offsets = list(sc.vehicles), list(sc.offsets)
    sensor = sc.instrument(res.dt)
    mean = expected_identified_frequencies(sc.bridge, vehicles, offsets, n)
    low, high = coupled_frequency_band(sc.bridge, vehicles, offsets, n)
    parts.append("<p>Coupled bridge-like frequencies with every vehicle on its path: "
                 + ", ".join(f"{m:.3f} Hz (band {interval(lo, hi)})"
                             for m, lo, hi in zip(mean, low, high, strict=True))
                 + ". A mode is <b>identified</b> when a peak is detected above the threshold "
                 "inside its band widened by 1/T each side, <b>misidentified</b> when detected "
                 "outside it, <b>hidden</b> when nothing is detected.</p>")
    for i, veh in enumerate(vehicles):
        parts.append(f"<h2>vehicle {i}: {html.escape(type(veh).__name__)}, offset "
                     f"{offsets[i]:g} m</h2>")
        png = out_dir / f"vehicle_{i}.png"
        if png.is_file():
            parts.append(figure_png(base64.b64encode(png.read_bytes()).decode(), png.name))
        exp = expected_frequencies(sc.bridge, veh, v, sc.road)
        parts.append("<p>Expected: vehicle " + ", ".join(f"{f:.3f}" for f in exp.vehicle)
                     + " Hz; shifted bridge f_b,n -+ n v/(2L) "
                     + ", ".join(f"{a:.3f}/{b:.3f}" for a, b in
                                 zip(exp.shifted_lower, exp.shifted_upper, strict=True))
                     + " Hz; roughness band " + interval(*exp.roughness_band, fmt=".3g")
                     + " Hz.</p>")
        t, a, _ = sc.recorded(res, i)
        if sensor is not None:
            parts.append(f"<p>Identified from the [sensor] record: {sensor.sampling_rate:g} Hz, "
                         f"noise {sensor.noise_rms:g} m/s<sup>2</sup> rms.</p>")
        try:
            idn = identify(t, a, v, sc.bridge.length, fb, float(veh.frequencies()[0]))
        except InputError as exc:
            parts.append(f"<p>Identification unavailable: {html.escape(str(exc))}</p>")
            continue
        lo, hi = accepted(t[-1] - t[0], low, high)
        rows = [[r["mode"], f"{r['expected_hz']:.3f}", value(r["frequency_hz"]),
                 f"{r['visibility_db']:.1f}", f"{r['threshold_db']:.1f}",
                 outcome(True, r["identified"], r["frequency_hz"], lo[k], hi[k])]
                for k, r in enumerate(idn.mode_rows())]
        parts.append(table(["mode", "f_b (FE, Hz)", "found (Hz)", "visibility (dB)",
                            "threshold (dB)", "outcome"], rows))
        parts.append(_modal_html(modal[i], out_dir / f"shapes_{i}.png"))
    parts.append(_methods_html(sc, res, fb, v))
    from ..io import VARIABLES

    for var in VARIABLES:  # the declared quantities' figures (`_plots`)
        png = out_dir / f"{var.plot}.png"
        if var.plot and png.is_file():
            parts.append(f"<h2>{html.escape(var.meaning)}</h2>"
                         + figure_png(base64.b64encode(png.read_bytes()).decode(), png.name))
    return page("driveby simulation", parts)


def _same_model(a, b) -> bool:
    """Whether two vehicles are one model: the same type, matrices and contacts."""
    if type(a) is not type(b):
        return False
    pairs = [*zip(a.internal_matrices(), b.internal_matrices(), strict=True),
             (a.contact_offsets, b.contact_offsets), (a.contact_stiffness, b.contact_stiffness),
             (a.contact_damping, b.contact_damping)]
    return all(np.array_equal(x, y) for x, y in pairs)


def _methods_html(sc: Scenario, res, fb, v: float) -> str:
    """Every registered identification method (`driveby.analysis.methods`, plugins
    included) on the convoy's records: a method of k vehicles reads the first k (rear
    first, as the [sensor] records them) with vehicle 0's model, and is judged against its
    coupled prediction's band (vehicle 0 alone, or the first two at their offsets)."""
    from ..analysis import Measurement, accepted, identify, methods
    from ..analysis import outcome as outcome_of
    from .html_page import table
    from .words import value

    have = res.n_convoy
    tracks = tuple(sc.recorded(res, i) for i in range(have))
    vehicle, length = sc.vehicles[0], sc.bridge.length
    rows = []
    for m in methods():
        if m.vehicles > have:
            rows.append([m.title, "", "", "", "", f"unavailable: needs {m.vehicles} connected "
                         f"vehicles, the run has {have}"])
            continue
        if m.vehicle_model and not all(_same_model(w, vehicle)
                                       for w in sc.vehicles[1:m.vehicles]):
            rows.append([m.title, "", "", "", "", "unavailable: needs identical vehicles "
                         "(it reads vehicle 0's model for each)"])
            continue
        crossing = Measurement(tracks[0], tracks[:2] if have >= 2 else (), vehicle, length,
                               tracks[:m.vehicles])
        try:
            t, a = m.record(crossing)
            idn = identify(t, a, v, length, fb, float(vehicle.frequencies()[0]))
        except InputError as exc:
            rows.append([m.title, "", "", "", "", f"unavailable: {exc}"])
            continue
        try:
            _, low, high = m.prediction(sc.bridge, sc.vehicles, sc.offsets, fb.size)
        except InputError as exc:
            rows.append([m.title, "", "", "", "", f"unavailable: {exc}"])
            continue
        lo, hi = accepted(t[-1] - t[0], low, high)
        for j, r in enumerate(idn.mode_rows()):
            rows.append([m.title if j == 0 else "", r["mode"], f"{r['expected_hz']:.3f}",
                         value(r["frequency_hz"]), f"{r['visibility_db']:.1f}",
                         outcome_of(True, r["identified"], r["frequency_hz"], lo[j], hi[j])])
    return ("<h2>The identification methods</h2><p>Each registered method's record "
            "(its vehicles the convoy's first, rear first), identified and judged against "
            "the band of its coupled prediction.</p>"
            + table(["method", "mode", "f_b (FE, Hz)", "found (Hz)", "visibility (dB)",
                     "outcome"], rows))


def _modal_html(m: dict, png: Path) -> str:
    """A vehicle's modal-state part of the report."""
    import base64
    import html

    from .html_page import figure_png, table
    from .plotting import modal_state_table

    if "reason" in m:
        return f"<p>Mode shapes and damping unavailable: {html.escape(m['reason'])}</p>"
    head, rows = modal_state_table(m["shapes"], m["damping"], m["reference"])
    text = (f"<h3>The bridge's modes from this record</h3><p>From the {m['record']} "
            "response: the damping ratios (the coupled system's), then the shapes with the "
            "decay modelled (demodulation), against the FE modes along the path "
            "(docs/identification.md).</p>" + table(head, rows))
    if png.is_file():
        text += figure_png(base64.b64encode(png.read_bytes()).decode(), png.name)
    return text


def _plots(res, out_dir: Path) -> None:
    import matplotlib.pyplot as plt

    from ..analysis import expected_frequencies
    from .plotting import response_figure, save

    v = float(res.speed.speed(0.0))
    for i in range(res.n_convoy):  # the instrumented vehicles (not the traffic)
        exp = expected_frequencies(res.bridge, res.vehicles[i], v, res.road)
        fig = response_figure(res, res.spectrum(i, window="hann"), exp, vehicle=i,
                              title=f"vehicle {i}")
        save(fig, out_dir / f"vehicle_{i}.png")
    from ..io import VARIABLES

    for var in VARIABLES:  # each declared quantity with a figure: its rows against time
        values = var.of(res) if var.plot else None
        if values is None:
            continue
        fig, ax = plt.subplots(figsize=(8, 3.5), constrained_layout=True)
        for i, row in enumerate(np.atleast_2d(values)):
            ax.plot(res.time, row, lw=0.8, label=_row_label(res, var.dims[0], i))
        ax.set_xlabel("time t (s)")
        ax.set_ylabel(f"{var.meaning} ({var.unit})")
        ax.legend()
        ax.grid(alpha=0.3)
        save(fig, out_dir / f"{var.plot}.png")


def _row_label(res, dim: str, i: int) -> str:
    """A figure's legend for row ``i`` of a quantity of leading dimension ``dim``."""
    from ..io import COORDINATES

    if dim in COORDINATES:
        return f"x = {float(COORDINATES[dim][1](res)[i]):g} m"
    return f"{dim} {i}"
