"""Scenario files (TOML) for ``driveby simulate``: one run described without Python.

Errors name the key (``[vehicles][1] mass``) and say what is expected. The example printed
by ``driveby example-scenario`` is `EXAMPLE`.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..model._bridge import DEFAULT_ELEMENTS
from ..model.presets import CASE1_VEHICLE, PAPER_BRIDGE, PAPER_SPEED
from ..validation import InputError

__all__ = [
    "EXAMPLE", "SCHEMA", "TRUCK_PARTS", "VEHICLE_SCHEMA", "Scenario", "load_scenario", "parse_scenario",
    "read_csv_columns", "run_scenario", "vehicle_from_table",
]

EXAMPLE = f"""\
# driveby scenario: one simulation. SI units; see docs/conventions.md.
[bridge]
type = "simply_supported"   # or "continuous" (then give spans = [25.0, 25.0])
length = 30.0               # m
E = 27.5e9                  # Pa
I = 0.175                   # m^4
mass_per_length = 1000.0    # kg/m
area = 2.0                  # m^2
n_elements = {DEFAULT_ELEMENTS:<14d} # per span
damping_ratio = 0.0         # Rayleigh, modes 1 and 2

[[vehicles]]                # rear vehicle first
type = "sprung_mass"        # sprung_mass | quarter_car | half_car
mass = 1000.0               # kg
stiffness = 170e3           # N/m
damping = 0.0               # N s/m
offset = 0.0                # m ahead of the rear vehicle

[[vehicles]]
type = "sprung_mass"
mass = 1000.0
stiffness = 170e3
offset = 3.0

[road]
type = "iso8608"            # iso8608 | smooth | samples (file = "profile.csv", columns x,r)
class = "B"
seed = 1
convention = "iso"          # "iso" or "paper"
reading = "standard"        # "standard" (2 pi) or "literal" (Eq. 3 as printed)
tyre_envelope = 0.0         # m (moving average), 0 = none

[motion]
speed = {PAPER_SPEED:<19} # m/s at t = 0
acceleration = 0.0          # m/s^2 (constant)
start = "on-bridge"         # or "approach"
approach_length = 0.0       # m (approach only)
exit_length = 0.0           # m (approach only)

[solver]
dt = 0.0                    # s; 0 = driveby's accuracy rule
rigid_bridge = false

[output]
netcdf = true
csv = false
plots = true
"""

SCHEMA: dict[str, dict[str, type | tuple]] = {
    "bridge": {"type": str, "length": float, "spans": list, "E": float, "I": float,
               "mass_per_length": float, "area": float, "n_elements": int,
               "damping_ratio": float},
    "road": {"type": str, "class": str, "seed": int, "convention": str, "reading": str,
             "tyre_envelope": float, "file": str},
    "motion": {"speed": float, "acceleration": float, "start": str, "approach_length": float,
               "exit_length": float},
    "solver": {"dt": float, "rigid_bridge": bool},
    "output": {"netcdf": bool, "csv": bool, "plots": bool},
}
VEHICLE_SCHEMA: dict[str, dict[str, type | tuple]] = {
    "sprung_mass": {"mass": float, "stiffness": float, "damping": float},
    "quarter_car": {"body_mass": float, "axle_mass": float, "suspension_stiffness": float,
                    "suspension_damping": float, "tyre_stiffness": float, "tyre_damping": float},
    "half_car": {"body_mass": float, "pitch_inertia": float, "axle_mass": (float, list),
                 "front_distance": float, "rear_distance": float,
                 "suspension_stiffness": (float, list), "suspension_damping": (float, list),
                 "tyre_stiffness": (float, list), "tyre_damping": (float, list)},
}


def _typed(where: str, value: Any, kind) -> Any:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    for k in kinds:
        if k is float and isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
        if k is int and isinstance(value, int) and not isinstance(value, bool):
            return value
        if k in (str, bool, list) and isinstance(value, k):
            return value
    names = " or ".join({"float": "a number", "int": "an integer", "str": "a string",
                         "bool": "true or false", "list": "a list"}[k.__name__] for k in kinds)
    raise InputError(f"{where} must be {names}, got {value!r}.")


def _section(data: dict, name: str) -> dict:
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise InputError(f"[{name}] must be a table.")
    out = {}
    for key, value in table.items():
        if key not in SCHEMA[name]:
            raise InputError(f"[{name}] {key}: unknown key; accepted: {sorted(SCHEMA[name])}.")
        out[key] = _typed(f"[{name}] {key}", value, SCHEMA[name][key])
    return out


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


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file."""
    from ..io._files import read_toml

    p = Path(path)
    data = read_toml(p, "scenario file")
    sc = parse_scenario(data, base=p.parent)
    return replace(sc, inputs=(p, *sc.inputs))


def _construct(where: str, cls, args: dict, what: str = ""):
    """``cls(**args)``, naming the missing parameters first and ``where`` in any error."""
    required = [n for n, par in inspect.signature(cls).parameters.items()
                if par.default is inspect.Parameter.empty]
    missing = [n for n in required if n not in args]
    if missing:
        raise InputError(f"{where}: {what}needs {', '.join(missing)} (missing).")
    return _wrap(where, lambda: cls(**args))


def _wrap(where: str, make):
    try:
        return make()
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def parse_scenario(data: dict, base: Path = Path(".")) -> Scenario:
    """Build a Scenario from a parsed TOML dict (see `EXAMPLE`)."""
    from ..model._bridge import Bridge
    from ..model._kinematics import ConstantAcceleration, ConstantSpeed
    from ..model._road import RoadProfile

    for key in data:
        if key not in (*SCHEMA, "vehicles"):
            raise InputError(f"unknown section [{key}]; accepted: {sorted([*SCHEMA, 'vehicles'])}.")
    b = _section(data, "bridge")
    if "type" in b:
        kind = b.pop("type")
    elif "spans" in b and "length" in b:
        raise InputError("[bridge] has both length and spans: give type = \"simply_supported\" "
                         "(length) or \"continuous\" (spans).")
    else:  # unambiguous: spans mean a continuous bridge
        kind = "continuous" if "spans" in b else "simply_supported"
    if kind == "simply_supported" and "spans" in b:
        raise InputError("[bridge] spans: has no effect for type = \"simply_supported\" (give "
                         "length, or type = \"continuous\").")
    if kind == "continuous" and "length" in b:
        raise InputError("[bridge] length: has no effect for type = \"continuous\" (its length "
                         "is the sum of spans).")
    if "spans" in b:
        spans = b["spans"]
        if not spans or not all(isinstance(x, int | float) and not isinstance(x, bool)
                                for x in spans):
            raise InputError(f"[bridge] spans must be a non-empty list of numbers (m), got "
                             f"{spans!r}.")
    common = {k: b.get(k, PAPER_BRIDGE[k]) for k in ("E", "I", "mass_per_length", "area")}
    ne = b.get("n_elements", DEFAULT_ELEMENTS)
    damping = b.get("damping_ratio", 0.0)
    if kind == "simply_supported":
        bridge = _wrap("[bridge]", lambda: Bridge.simply_supported(
            b.get("length", PAPER_BRIDGE["length"]), n_elements=ne, damping_ratio=damping, **common))
    elif kind == "continuous":
        if "spans" not in b:
            raise InputError("[bridge] spans: required for type = \"continuous\".")
        bridge = _wrap("[bridge]", lambda: Bridge.continuous(
            b["spans"], elements_per_span=ne, damping_ratio=damping, **common))
    else:
        raise InputError(f"[bridge] type must be \"simply_supported\" or \"continuous\", got {kind!r}.")

    raw = data.get("vehicles", [{"type": "sprung_mass", **CASE1_VEHICLE}])
    if not isinstance(raw, list) or not raw:
        raise InputError("[[vehicles]] must be one or more tables.")
    vehicles, offsets = [], []
    for i, v in enumerate(raw):
        where = f"[vehicles][{i}]"
        vehicles.append(vehicle_from_table(where, v, extra=("offset",)))
        offsets.append(_typed(f"{where} offset", v.get("offset", 0.0), float))

    r = _section(data, "road")
    inputs: list[Path] = []
    iso_keys = {"class", "seed", "convention", "reading"} & set(r)
    if "type" in r:
        rtype = r["type"]
    elif iso_keys and "file" in r:
        raise InputError(f"[road] has file and {sorted(iso_keys)}: give type = \"iso8608\" or "
                         "\"samples\".")
    else:  # unambiguous: ISO keys mean an ISO profile, a file means samples
        rtype = "iso8608" if iso_keys else "samples" if "file" in r else "smooth"
    unused = {"smooth": iso_keys | ({"file"} & set(r)), "iso8608": {"file"} & set(r),
              "samples": iso_keys}.get(rtype, set())
    if rtype == "smooth" and r.get("tyre_envelope", 0.0):
        unused = unused | {"tyre_envelope"}
    if unused:
        raise InputError(f"[road] {', '.join(sorted(unused))}: has no effect for type = "
                         f"\"{rtype}\".")
    if rtype == "smooth":
        road = RoadProfile.smooth()
    elif rtype == "iso8608":
        road = _wrap("[road]", lambda: RoadProfile.iso8608(
            r.get("class", "A"), seed=r.get("seed", 1), convention=r.get("convention", "iso"),
            reading=r.get("reading", "standard")))
    elif rtype == "samples":
        if "file" not in r:
            raise InputError("[road] file: required for type = \"samples\" (CSV with x, r).")
        inputs.append(base / r["file"])
        x, z = read_csv_columns(base / r["file"], ("x", "r"))
        road = _wrap("[road]", lambda: RoadProfile.from_samples(x, z))
    else:
        raise InputError(f"[road] type must be \"iso8608\", \"smooth\" or \"samples\", got {rtype!r}.")
    if r.get("tyre_envelope", 0.0):
        road = _wrap("[road] tyre_envelope", lambda: road.with_tyre_envelope(r["tyre_envelope"]))

    m = _section(data, "motion")
    v0, acc = m.get("speed", PAPER_SPEED), m.get("acceleration", 0.0)
    speed = _wrap("[motion]", lambda: ConstantSpeed(v0) if acc == 0.0
                  else ConstantAcceleration(v0, acc))
    s = _section(data, "solver")
    options = {"start": m.get("start", "on-bridge"),
               "approach_length": m.get("approach_length", 0.0),
               "exit_length": m.get("exit_length", 0.0),
               "dt": s.get("dt") or None, "rigid_bridge": s.get("rigid_bridge", False)}
    from ..solver import RunOptions

    _wrap("[motion]/[solver]", lambda: RunOptions(**options))  # every option checked now
    output = {"netcdf": True, "csv": False, "plots": True} | _section(data, "output")
    return Scenario(bridge, tuple(vehicles), tuple(offsets), road, speed, options, output,
                    tuple(inputs))


#: Keys of a truck's part tables (driveby.model._trucks), each typed.
TRUCK_PARTS: dict[str, dict[str, type | tuple]] = {
    "bodies": {"name": str, "mass": float, "pitch_inertia": float, "cg": float},
    "hinges": {"x": float, "front": str, "rear": str},
    "axles": {"x": float, "body": str, "mass": float, "suspension_stiffness": float,
              "suspension_damping": float, "tyre_stiffness": float, "tyre_damping": float},
    "groups": {"x": float, "body": str, "mass": float, "pitch_inertia": float,
               "suspension_stiffness": float, "suspension_damping": float,
               "wheel_offsets": list, "tyre_stiffness": float, "tyre_damping": float},
}


def vehicle_from_table(where: str, v, extra: tuple[str, ...] = ()):
    """A vehicle from a TOML table: ``type`` = sprung_mass (default), quarter_car, half_car
    with their parameters (``VEHICLE_SCHEMA``), or truck (``preset`` or parts); keys in
    ``extra`` are left to the caller. Errors name ``where`` and the key."""
    from ..model._vehicles import HalfCar, QuarterCar, SprungMass

    if not isinstance(v, dict):
        raise InputError(f"{where} must be a table.")
    vtype = str(v.get("type", "sprung_mass"))
    if vtype == "truck":
        return _truck(where, {k: x for k, x in v.items() if k not in extra})
    if vtype not in VEHICLE_SCHEMA:
        raise InputError(f"{where} type must be one of {sorted([*VEHICLE_SCHEMA, 'truck'])}, "
                         f"got {vtype!r}.")
    makers = {"sprung_mass": SprungMass, "quarter_car": QuarterCar, "half_car": HalfCar}
    schema = VEHICLE_SCHEMA[vtype]
    args: dict[str, Any] = {}
    for key, value in v.items():
        if key == "type" or key in extra:
            continue
        if key not in schema:
            raise InputError(f"{where} {key}: unknown key for {vtype}; accepted: "
                             f"{sorted(schema)}" + (f" and {', '.join(extra)}." if extra else "."))
        args[key] = _typed(f"{where} {key}", value, schema[key])
    return _construct(where, makers[vtype], args, f"{vtype} ")


def _truck(where: str, v: dict):
    """A truck from a [[vehicles]] table: ``preset = "name"``, or its parts as arrays of
    tables (``bodies``, ``axles``, ``groups``, ``hinges``)."""
    from ..model._trucks import Axle, AxleGroup, Body, Hinge, Truck

    allowed = {"type", "offset", "preset", "name", *TRUCK_PARTS}
    for key in v:
        if key not in allowed:
            raise InputError(f"{where} {key}: unknown key for truck; accepted: "
                             f"{sorted(allowed - {'type'})}.")
    if "preset" in v:
        extra = set(v) & (set(TRUCK_PARTS) | {"name"})
        if extra:
            raise InputError(f"{where} {', '.join(sorted(extra))}: has no effect with preset "
                             "(give a preset or the parts, not both).")
        return _wrap(where, lambda: Truck.preset(v["preset"]))
    kinds = {"bodies": Body, "hinges": Hinge, "axles": Axle, "groups": AxleGroup}
    parts: dict[str, list] = {}
    for section, schema in TRUCK_PARTS.items():
        tables = v.get(section, [])
        if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
            raise InputError(f"{where} {section} must be an array of tables.")
        parts[section] = []
        for i, table in enumerate(tables):
            at = f"{where} {section}[{i}]"
            args = {}
            for key, value in table.items():
                if key not in schema:
                    raise InputError(f"{at} {key}: unknown key; accepted: {sorted(schema)}.")
                args[key] = _typed(f"{at} {key}", value, schema[key])
            if "wheel_offsets" in args:
                args["wheel_offsets"] = tuple(args["wheel_offsets"])
            parts[section].append(_construct(at, kinds[section], args))
    return _wrap(where, lambda: Truck(tuple(parts["bodies"]), axles=tuple(parts["axles"]),
                                      groups=tuple(parts["groups"]),
                                      hinges=tuple(parts["hinges"]),
                                      name=str(v.get("name", "truck"))))


def read_csv_columns(path, names) -> tuple[np.ndarray, ...]:
    """Named columns of a CSV file with a header line, as float arrays (clear errors)."""
    from ..io._records import read_csv_table

    table = read_csv_table(path)
    missing = [n for n in names if n not in table]
    if missing:
        raise InputError(f"{str(path)!r} lacks the column(s) {missing}; it has {list(table)}.")
    return tuple(table[n] for n in names)


def run_scenario(sc: Scenario, out_dir: Path, *, progress=None) -> dict:
    """Simulate a scenario and write its outputs into ``out_dir``; returns a summary.

    ``progress(fraction)`` is called as the integration proceeds."""
    import json

    from ..io._files import write_csv, write_text
    from ..solver import RunOptions, assemble, run
    from ..solver._system import check_memory
    from ..solver._threads import single_threaded_blas

    with single_threaded_blas():
        system = assemble(sc.bridge, list(sc.vehicles), sc.speed, list(sc.offsets), [sc.road],
                          RunOptions(**sc.options))
        # what the outputs add: writing the histories (NetCDF, CSV) and the summary's derived
        # histories cost about as much again as the histories (measured: a run estimated at
        # 1.03 GB without them peaked 1.71 GB above the interpreter's own)
        estimate = system.memory_estimate()
        estimate["outputs"] = estimate["histories"]
        check_memory(estimate, system.options)
        res = run(system, sc.road, progress=progress)
    out_dir.mkdir(parents=True, exist_ok=True)
    if sc.output["netcdf"]:
        res.to_netcdf(out_dir / "result.nc")
    if sc.output["csv"]:
        # the body acceleration and front-contact x of every vehicle (what `identify` reads
        # by default), then every DOF and every wheel, for `identify --column`
        cols = ["time"] + [f"acceleration_{i}" for i in range(res.n_vehicles)] + [
            f"position_{i}" for i in range(res.n_vehicles)]
        series = [res.time, *res.vehicle_acceleration, *res.front_contact_x]
        for i, veh in enumerate(res.vehicles):
            for k, name in enumerate(veh.dof_names):
                cols.append(f"v{i}_{name.replace(' ', '_')}")
                series.append(res.vehicle(i).acceleration[k])
            for k, wheel in enumerate(res.wheel_acceleration(i)):
                cols.append(f"v{i}_wheel_{k}")
                series.append(wheel)
        write_csv(out_dir / "result.csv", cols, np.column_stack(series), "{:.10g}".format)
    if sc.output["plots"]:
        _plots(res, out_dir)
    summary = {"n_steps": int(res.time.size), "dt_s": res.dt,
               "max_abs_vehicle_acceleration_m_per_s2":
                   np.max(np.abs(res.vehicle_acceleration), axis=1).tolist(),
               "bridge_frequencies_hz": sc.bridge.frequencies(3).tolist(),
               "lift_off": bool(res.lift_off.any())}
    if not res.rigid_bridge:
        summary["min_midspan_displacement_m"] = res.midspan_displacement.min(axis=1).tolist()
        amp = res.dynamic_amplification()
        summary["dynamic_amplification"] = {
            "x_m": amp.x.tolist(), "deflection": amp.deflection.tolist(),
            "moment": amp.moment.tolist(), "max_abs_moment_N_m": amp.max_moment.tolist()}
        summary["max_abs_support_reaction_N"] = np.max(np.abs(res.support_reactions),
                                                       axis=1).tolist()
    write_text(out_dir / "summary.json", json.dumps(summary, indent=2))
    write_text(out_dir / "report.html", _report(sc, res, out_dir))
    return summary


def _report(sc: Scenario, res, out_dir: Path) -> str:
    """report.html of one run: the model, each vehicle's figure, expected frequencies and
    identification (outcomes against the coupled band of the whole fleet), the bridge."""
    import base64
    import html

    from ..analysis._coupled import coupled_frequency_band, expected_identified_frequencies
    from ..analysis._identification import identify
    from ..analysis._methods import accepted, outcome
    from ..analysis._spectra import expected_frequencies
    from .html_page import figure_png, page, table

    n = 3
    fb = sc.bridge.frequencies(n)
    v = float(res.speed.speed(0.0))
    parts = ["<h1>driveby simulation</h1>",
             table(["bridge", "speed (m/s, at t = 0)", "road", "steps", "dt (s)"],
                   [[f"{sc.bridge.length:g} m, {sc.bridge.n_elements} elements, f_b = "
                     + ", ".join(f"{f:.3f}" for f in fb) + " Hz", f"{v:g}",
                     sc.road.description, res.time.size, f"{res.dt:.3g}"]])]
    vehicles, offsets = list(sc.vehicles), list(sc.offsets)
    mean = expected_identified_frequencies(sc.bridge, vehicles, offsets, n)
    low, high = coupled_frequency_band(sc.bridge, vehicles, offsets, n)
    parts.append("<p>Coupled bridge-like frequencies with every vehicle on its path: "
                 + ", ".join(f"{m:.3f} Hz (band {lo:.3f}-{hi:.3f})"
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
                     + " Hz; roughness band " + "-".join(f"{f:.3g}" for f in exp.roughness_band)
                     + " Hz.</p>")
        on = res.on_bridge(i)
        t, a = res.time[on], res.vehicle_acceleration[i][on]
        try:
            idn = identify(t, a, v, sc.bridge.length, fb, float(veh.frequencies()[0]))
        except InputError as exc:
            parts.append(f"<p>Identification unavailable: {html.escape(str(exc))}</p>")
            continue
        lo, hi = accepted(t[-1] - t[0], low, high)
        rows = [[r["mode"], f"{r['expected_hz']:.3f}", f"{r['frequency_hz']:.3f}",
                 f"{r['visibility_db']:.1f}", f"{r['threshold_db']:.1f}",
                 outcome(True, r["identified"], r["frequency_hz"], lo[k], hi[k])]
                for k, r in enumerate(idn.mode_rows())]
        parts.append(table(["mode", "f_b (FE, Hz)", "found (Hz)", "visibility (dB)",
                            "threshold (dB)", "outcome"], rows))
    png = out_dir / "bridge_deflection.png"
    if png.is_file():
        parts.append("<h2>bridge</h2>" + figure_png(base64.b64encode(png.read_bytes()).decode(),
                                                      png.name))
    return page("driveby simulation", parts)


def _plots(res, out_dir: Path) -> None:
    import matplotlib.pyplot as plt

    from ..analysis._spectra import expected_frequencies
    from .plotting import response_figure, save

    v = float(res.speed.speed(0.0))
    for i in range(res.n_vehicles):
        exp = expected_frequencies(res.bridge, res.vehicles[i], v, res.road)
        fig = response_figure(res, res.spectrum(i, window="hann"), exp, vehicle=i,
                              title=f"vehicle {i}")
        save(fig, out_dir / f"vehicle_{i}.png")
    if not res.rigid_bridge:
        fig, ax = plt.subplots(figsize=(8, 3.5), constrained_layout=True)
        for x, w in zip(res.bridge.midspans, res.midspan_displacement, strict=True):
            ax.plot(res.time, w * 1e3, lw=0.8, label=f"x = {x:g} m")
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("bridge deflection (mm, up)")
        ax.legend()
        ax.grid(alpha=0.3)
        save(fig, out_dir / "bridge_deflection.png")
