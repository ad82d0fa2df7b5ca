"""The model vocabulary: TOML tables to model objects, one schema for every file.

Scenario files (``driveby simulate``), sweep files (``driveby sweep``) and the command
line's vehicle flags describe the same things with the same tables and keys:

- ``[bridge]``: ``type`` (simply_supported | continuous), ``length`` or ``spans``, ``E``,
  ``I``, ``mass_per_length``, ``area``, ``elements_per_span`` (or, for one span,
  ``n_elements``: the whole bridge's, as on `Bridge`), ``damping_ratio``;
- a vehicle table: ``type`` = sprung_mass (``mass``, ``stiffness`` or ``frequency``,
  ``damping``), quarter_car, half_car (``VEHICLE_SCHEMA``), truck (``preset``, or its parts
  as arrays of tables, ``TRUCK_PARTS``);
- ``[road]``: ``type`` (iso8608 | smooth | samples), ``class``, ``seed``, ``convention``,
  ``reading``, ``tyre_envelope``, ``file``;
- ``[motion]``: ``speed``, ``acceleration``, ``start``, ``approach_length``, ``exit_length``;
- ``[solver]``: ``dt``, ``rigid_bridge``.

Defaults are the model's own (the paper's bridge, `DEFAULT_ELEMENTS`, `PAPER_SPEED`).
A sweep's grid overrides fields of these tables by their path (``bridge.damping_ratio``,
``vehicle.pitch_inertia``, ``vehicle.axles.1.suspension_stiffness``,
``models.NAME.tyre_stiffness``): `set_field`. Every error is one line naming the table and
the key.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

from ..model import DEFAULT_ELEMENTS
from ..model.presets import PAPER_BRIDGE, PAPER_SPEED
from ..validation import InputError

__all__ = [
    "CAMPAIGN_SCHEMA",
    "IDENTIFICATION_SCHEMA",
    "KEY_DOCS",
    "SCHEMA",
    "TRUCK_PARTS",
    "VEHICLE_SCHEMA",
    "bridge_from_table",
    "check_table",
    "construct",
    "field_docs",
    "read_csv_columns",
    "road_from_table",
    "run_options_from_tables",
    "sensor_from_table",
    "set_field",
    "speed_from_table",
    "typed",
    "vehicle_from_table",
    "wrap",
]

def _file_keys(name: str, table: str | None = None) -> dict:
    from .. import model

    return model.file_keys(getattr(model, name), table)


#: The tables of a scenario and the type of each key.
SCHEMA: dict[str, dict[str, type | tuple]] = {
    "bridge": {"type": str, "length": float, "spans": list, "E": float, "I": float,
               "mass_per_length": float, "area": float, "n_elements": int,
               "elements_per_span": int, "damping_ratio": float},
    "road": {"type": str, "class": str, "seed": int, "convention": str, "reading": str,
             "tyre_envelope": float, "file": str},
    # the run's options (`driveby.model.RunOptions`' fields of each table, declared there)
    "motion": {"speed": float, "acceleration": float,
               **{k: t for k, (t, _, _) in _file_keys("RunOptions", "motion").items()}},
    "solver": {k: t for k, (t, _, _) in _file_keys("RunOptions", "solver").items()},
    # the instrument's fields (`driveby.model.Sensor`, declared there), and a scenario's
    # noise seed
    "sensor": {**{k: t for k, (t, _, _) in _file_keys("Sensor").items()}, "seed": int},
    "output": {"netcdf": bool, "csv": bool, "plots": bool},
}
#: The tables a campaign file adds to a scenario's (`driveby campaign`; docs/campaigns.md).
CAMPAIGN_SCHEMA: dict[str, dict[str, type | tuple]] = {
    "campaign": {"passes": list, "repeats": int, "speed_mean": float, "speed_sd": float,
                 "speed_step": float, "false_alarm": float, "target": float, "seed": int,
                 "baseline_passes": int, "shapes": bool, "shape_repeats": int,
                 "bridge_modes": (int, str)},
    # how the bridge is read from the vehicles: the same table in a sweep
    # (`IDENTIFICATION_SCHEMA`); a campaign takes its method and spacing
    "identification": {"method": str, "spacing": float},
    "temperature": {"coefficient": float, "mean": float, "sd": float, "reference": float,
                    "step": float},
    "damage": {"location": float, "length": float, "severities": list},
    "traffic_stream": {"flow": float, "mass_min": float, "mass_max": float,
                       "speed_mean": float, "speed_sd": float, "frequency": float,
                       "damping_ratio": float, "opposite": float, "spacing": float},
    "wander": {"sd": float, "step": float, "seed": int},
}
#: ``[identification]``, how the bridge is read from the vehicles (docs/files.md): the
#: connected vehicles' ``spacing`` (m), a campaign's ``method``, a sweep's per-mode
#: ``false_alarm``, ``n_modes`` and ``estimators``.
IDENTIFICATION_SCHEMA: dict[str, type | tuple] = {
    "spacing": float, "method": str, "false_alarm": float, "n_modes": int, "estimators": list}
#: Each key's unit and meaning, written once: the key reference of docs/files.md is made
#: from these and the types above (`driveby.app.grammar.key_reference`; a test keeps them
#: equal). (table, key) -> (unit, meaning); "" for no unit.
KEY_DOCS: dict[tuple[str, str], tuple[str, str]] = {
    ("bridge", "type"): ("", '"simply_supported" (length) or "continuous" (spans)'),
    ("bridge", "length"): ("m", "span of a simply supported bridge (default the paper's 30)"),
    ("bridge", "spans"): ("m", "span lengths of a continuous bridge"),
    ("bridge", "E"): ("Pa", "Young's modulus"),
    ("bridge", "I"): ("m^4", "second moment of area"),
    ("bridge", "mass_per_length"): ("kg/m", "mass per unit length"),
    ("bridge", "area"): ("m^2", "cross-section (axial stiffness EA)"),
    ("bridge", "elements_per_span"): ("", "equal beam elements in each span (default 20)"),
    ("bridge", "n_elements"): ("", "the whole bridge's elements; one span only"),
    ("bridge", "damping_ratio"): ("", "Rayleigh damping ratio of modes 1 and 2 (< 1)"),
    ("road", "type"): ("", '"iso8608", "smooth" or "samples" (file); a sweep: iso8608'),
    ("road", "class"): ("", "ISO 8608 class A-H"),
    ("road", "seed"): ("", "the profile's random phases (a sweep: the point's noise too)"),
    ("road", "convention"): ("", '"iso" or "paper" (the PSD band and reference)'),
    ("road", "reading"): ("", '"standard" (2 pi) or "literal" (the paper\'s Eq. 3 as printed)'),
    ("road", "tyre_envelope"): ("m", "moving-average length of the tyre's footprint; 0: none"),
    ("road", "file"): ("", "CSV of x, r (m) samples, for type = \"samples\""),
    ("motion", "speed"): ("m/s", "speed at t = 0"),
    ("motion", "acceleration"): ("m/s^2", "constant acceleration"),
    ("sensor", "seed"): ("", "the noise's seed (a scenario's; vehicle i draws from [seed, i])"),
    ("output", "netcdf"): ("", "write run.nc"),
    ("output", "csv"): ("", "write the histories as CSV"),
    ("output", "plots"): ("", "write the figures"),
    ("identification", "spacing"): ("m", "connected vehicles' spacing (the pair, three for "
                                         "residuals and shapes)"),
    ("identification", "method"): ("", "a campaign's method: a registered name or "
                                       '"package.module:NAME"'),
    ("identification", "false_alarm"): ("", "a sweep's false-alarm probability per mode"),
    ("identification", "n_modes"): ("", "a sweep's bridge modes identified"),
    ("identification", "estimators"): ("", "a sweep's modal-state estimators by name"),
    ("campaign", "passes"): ("", "passes per campaign (baseline and test alike)"),
    ("campaign", "repeats"): ("", "campaign pairs per cell"),
    ("campaign", "speed_mean"): ("m/s", "mean pass speed"),
    ("campaign", "speed_sd"): ("m/s", "its standard deviation"),
    ("campaign", "speed_step"): ("m/s", "resolution the speeds are logged at"),
    ("campaign", "false_alarm"): ("", "the damage detector's false-alarm rate"),
    ("campaign", "target"): ("", "P(detect) that defines the minimum detectable damage"),
    ("campaign", "seed"): ("", "the campaign's draws (speeds, noise, traffic, seasons)"),
    ("campaign", "baseline_passes"): ("", "passes of the healthy baseline (default passes)"),
    ("campaign", "shapes"): ("", "also the shape detector and the located zone"),
    ("campaign", "shape_repeats"): ("", "its campaign pairs"),
    ("campaign", "bridge_modes"): ("", '"sensor", "all" or a count of modes integrated'),
    ("temperature", "coefficient"): ("1/degC", "E(T) = E_ref (1 + coefficient (T - ref))"),
    ("temperature", "mean"): ("degC", "the season's mean"),
    ("temperature", "sd"): ("degC", "its standard deviation"),
    ("temperature", "reference"): ("degC", "the temperature of E_ref"),
    ("temperature", "step"): ("degC", "resolution the temperatures are logged at"),
    ("damage", "location"): ("m", "centre of the zone of lost stiffness"),
    ("damage", "length"): ("m", "its length"),
    ("damage", "severities"): ("", "fractions of EI lost, increasing"),
    ("traffic_stream", "flow"): ("1/h", "vehicles an hour, both directions"),
    ("traffic_stream", "mass_min"): ("kg", "each a sprung mass, mass uniform in [min, max]"),
    ("traffic_stream", "mass_max"): ("kg", "upper end"),
    ("traffic_stream", "speed_mean"): ("m/s", "their mean speed"),
    ("traffic_stream", "speed_sd"): ("m/s", "its standard deviation"),
    ("traffic_stream", "frequency"): ("Hz", "their body frequency"),
    ("traffic_stream", "damping_ratio"): ("", "their damping ratio"),
    ("traffic_stream", "opposite"): ("", "the share going the other way"),
    ("traffic_stream", "spacing"): ("m", "their least headway"),
    ("wander", "sd"): ("m", "each pass's lateral offset ~ N(0, sd)"),
    ("wander", "step"): ("m", "the lateral grid"),
    ("wander", "seed"): ("", "the surface beside the road's line"),
    # a [[vehicles]] (or [[traffic]]) table: where it stands and its type; its type's keys
    # are documented on the model's fields (`field_docs`)
    ("vehicles", "type"): ("", '"sprung_mass" (default), "quarter_car", "half_car", "truck"'),
    ("vehicles", "offset"): ("m", "a scenario's: ahead of the rear vehicle"),
    ("vehicles", "frequency"): ("Hz", "sprung mass's frequency (sets stiffness)"),
    ("vehicles", "preset"): ("", "a truck preset's name (driveby.Truck.presets())"),
}
def _vehicle_types() -> dict[str, Any]:
    from ..model import HalfCar, QuarterCar, SprungMass

    return {"sprung_mass": SprungMass, "quarter_car": QuarterCar, "half_car": HalfCar}


def _vehicle_schema() -> dict[str, dict[str, type | tuple]]:
    """The keys of each vehicle type: its dataclass's quantities (`driveby.model.file_keys`:
    type, unit and meaning declared on the field), and a sprung mass's ``frequency`` (Hz),
    which sets its stiffness."""
    from ..model import file_keys

    out = {name: {k: t for k, (t, _, _) in file_keys(cls).items()}
           for name, cls in _vehicle_types().items()}
    out["sprung_mass"]["frequency"] = float
    return out


def field_docs() -> dict[tuple[str, str], tuple[str, str]]:
    """KEY_DOCS's entries of the quantities declared on the model's dataclass fields: the
    vehicles' (the first type that declares a key documents it) and the sensor's."""
    from ..model import RunOptions, Sensor, file_keys

    out: dict[tuple[str, str], tuple[str, str]] = {}
    for cls in _vehicle_types().values():
        for key, (_, unit, meaning) in file_keys(cls).items():
            out.setdefault(("vehicles", key), (unit, meaning))
    for key, (_, unit, meaning) in file_keys(Sensor).items():
        out["sensor", key] = (unit, meaning)
    for table in ("motion", "solver"):
        for key, (_, unit, meaning) in file_keys(RunOptions, table).items():
            out[table, key] = (unit, meaning)
    return out


#: The keys of each vehicle type (a truck: ``preset`` or ``TRUCK_PARTS``), from the model's
#: dataclasses.
VEHICLE_SCHEMA: dict[str, dict[str, type | tuple]] = _vehicle_schema()
#: Keys of a truck's part tables (driveby.model's Body, Hinge, Axle, AxleGroup), each typed.
TRUCK_PARTS: dict[str, dict[str, type | tuple]] = {
    "bodies": {"name": str, "mass": float, "pitch_inertia": float, "cg": float},
    "hinges": {"x": float, "front": str, "rear": str},
    "axles": {"x": float, "body": str, "mass": float, "suspension_stiffness": float,
              "suspension_damping": float, "tyre_stiffness": float, "tyre_damping": float},
    "groups": {"x": float, "body": str, "mass": float, "pitch_inertia": float,
               "suspension_stiffness": float, "suspension_damping": float,
               "wheel_offsets": list, "tyre_stiffness": float, "tyre_damping": float},
}


def typed(where: str, value: Any, kind) -> Any:
    """``value`` as ``kind`` (float, int, str, bool, list, or a tuple of them), or a
    one-line error naming ``where``."""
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


def check_table(name: str, table: Any, schema: dict | None = None) -> dict:
    """A table's keys checked against its schema (``SCHEMA[name]`` by default) and typed."""
    schema = SCHEMA[name] if schema is None else schema
    if not isinstance(table, dict):
        raise InputError(f"[{name}] must be a table.")
    out = {}
    for key, value in table.items():
        if key not in schema:
            raise InputError(f"[{name}] {key}: unknown key; accepted: {sorted(schema)}.")
        out[key] = typed(f"[{name}] {key}", value, schema[key])
    return out


def construct(where: str, cls, args: dict, what: str = ""):
    """``cls(**args)``, naming the missing parameters first and ``where`` in any error."""
    required = [n for n, par in inspect.signature(cls).parameters.items()
                if par.default is inspect.Parameter.empty]
    missing = [n for n in required if n not in args]
    if missing:
        raise InputError(f"{where}: {what}needs {', '.join(missing)} (missing).")
    return wrap(where, lambda: cls(**args))


def wrap(where: str, make):
    """``make()``, its InputError prefixed with ``where``."""
    try:
        return make()
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def bridge_from_table(b: dict, where: str = "[bridge]"):
    """A Bridge from a checked ``[bridge]`` table (the paper's bridge where a key is left out)."""
    from ..model import Bridge

    b = dict(b)
    if "type" in b:
        kind = b.pop("type")
    elif "spans" in b and "length" in b:
        raise InputError(f"{where} has both length and spans: give type = \"simply_supported\" "
                         "(length) or \"continuous\" (spans).")
    else:  # unambiguous: spans mean a continuous bridge
        kind = "continuous" if "spans" in b else "simply_supported"
    if kind == "simply_supported" and "spans" in b:
        raise InputError(f"{where} spans: has no effect for type = \"simply_supported\" (give "
                         "length, or type = \"continuous\").")
    if kind == "continuous" and "length" in b:
        raise InputError(f"{where} length: has no effect for type = \"continuous\" (its length "
                         "is the sum of spans).")
    if "spans" in b:
        spans = b["spans"]
        if not spans or not all(isinstance(x, int | float) and not isinstance(x, bool)
                                for x in spans):
            raise InputError(f"{where} spans must be a non-empty list of numbers (m), got "
                             f"{spans!r}.")
    common = {k: b.get(k, PAPER_BRIDGE[k]) for k in ("E", "I", "mass_per_length", "area")}
    ne = _elements_per_span(where, b, kind)
    damping = b.get("damping_ratio", 0.0)
    if kind == "simply_supported":
        return wrap(where, lambda: Bridge.simply_supported(
            b.get("length", PAPER_BRIDGE["length"]), n_elements=ne, damping_ratio=damping,
            **common))
    if kind == "continuous":
        if "spans" not in b:
            raise InputError(f"{where} spans: required for type = \"continuous\".")
        return wrap(where, lambda: Bridge.continuous(
            b["spans"], elements_per_span=ne, damping_ratio=damping, **common))
    raise InputError(f"{where} type must be \"simply_supported\" or \"continuous\", got "
                     f"{kind!r}.")


def _elements_per_span(where: str, b: dict, kind: str) -> int:
    """A file's mesh: ``elements_per_span``, or ``n_elements`` counting the whole bridge's
    elements as `Bridge.n_elements` does (so for one span only: a continuous bridge's
    total is refused rather than divided, which a 0.1 file meant per span)."""
    if "n_elements" in b and "elements_per_span" in b:
        raise InputError(f"{where} has both n_elements and elements_per_span: give one "
                         "(elements_per_span for every bridge; n_elements, the whole "
                         "bridge's, for one span).")
    if "n_elements" in b and kind == "continuous":
        raise InputError(f"{where} n_elements: counts the whole bridge's elements, which a "
                         "continuous bridge gives per span: write elements_per_span = "
                         f"{b['n_elements']!r} (the meaning n_elements had in 0.1 files).")
    return b.get("elements_per_span", b.get("n_elements", DEFAULT_ELEMENTS))


def vehicle_from_table(where: str, v, extra: tuple[str, ...] = ()):
    """A vehicle from a table: ``type`` = sprung_mass (default), quarter_car, half_car with
    their parameters (``VEHICLE_SCHEMA``; a sprung mass takes ``stiffness`` or its
    ``frequency`` in Hz), or truck (``preset`` or parts); keys in ``extra`` are left to the
    caller. Errors name ``where`` and the key."""
    import math

    if not isinstance(v, dict):
        raise InputError(f"{where} must be a table.")
    vtype = str(v.get("type", "sprung_mass"))
    if vtype == "truck":
        return _truck(where, {k: x for k, x in v.items() if k not in extra})
    if vtype not in VEHICLE_SCHEMA:
        raise InputError(f"{where} type must be one of {sorted([*VEHICLE_SCHEMA, 'truck'])}, "
                         f"got {vtype!r}.")
    makers = _vehicle_types()
    schema = VEHICLE_SCHEMA[vtype]
    args: dict[str, Any] = {}
    for key, value in v.items():
        if key == "type" or key in extra:
            continue
        if key not in schema:
            raise InputError(f"{where} {key}: unknown key for {vtype}; accepted: "
                             f"{sorted(schema)}" + (f" and {', '.join(extra)}." if extra else "."))
        args[key] = typed(f"{where} {key}", value, schema[key])
    if "frequency" in args:
        if "stiffness" in args:
            raise InputError(f"{where} stiffness: has no effect with frequency (it sets the "
                             "stiffness); give one of them.")
        f = args.pop("frequency")
        if not f > 0:
            raise InputError(f"{where} frequency must be > 0 (Hz), got {f!r}.")
        if "mass" in args:
            args["stiffness"] = args["mass"] * (2 * math.pi * f) ** 2
    return construct(where, makers[vtype], args, f"{vtype} ")


def _truck(where: str, v: dict):
    """A truck from a vehicle table: ``preset = "name"``, or its parts as arrays of tables
    (``bodies``, ``axles``, ``groups``, ``hinges``)."""
    from ..model import Axle, AxleGroup, Body, Hinge, Truck

    allowed = {"type", "preset", "name", *TRUCK_PARTS}  # a convoy's offset is the caller's
    for key in v:
        if key not in allowed:
            raise InputError(f"{where} {key}: unknown key for truck; accepted: "
                             f"{sorted(allowed - {'type'})}.")
    if "preset" in v:
        extra = set(v) & (set(TRUCK_PARTS) | {"name"})
        if extra:
            raise InputError(f"{where} {', '.join(sorted(extra))}: has no effect with preset "
                             "(give a preset or the parts, not both).")
        return wrap(where, lambda: Truck.preset(v["preset"]))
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
                args[key] = typed(f"{at} {key}", value, schema[key])
            if "wheel_offsets" in args:
                args["wheel_offsets"] = tuple(args["wheel_offsets"])
            parts[section].append(construct(at, kinds[section], args))
    return wrap(where, lambda: Truck(tuple(parts["bodies"]), axles=tuple(parts["axles"]),
                                     groups=tuple(parts["groups"]),
                                     hinges=tuple(parts["hinges"]),
                                     name=str(v.get("name", "truck"))))


def read_csv_columns(path, names) -> tuple:
    """Named columns of a CSV file with a header line, as float arrays (clear errors)."""
    from ._records import read_csv_table

    table = read_csv_table(path)
    missing = [n for n in names if n not in table]
    if missing:
        raise InputError(f"{str(path)!r} lacks the column(s) {missing}; it has {list(table)}.")
    return tuple(table[n] for n in names)


def road_from_table(r: dict, base: Path = Path(".")) -> tuple[Any, list[Path]]:
    """A RoadProfile from a checked ``[road]`` table, and the files it read (a profile's
    samples, relative to ``base``)."""
    from ..model import RoadProfile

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
        road = wrap("[road]", lambda: RoadProfile.iso8608(
            r.get("class", "A"), seed=r.get("seed", 1), convention=r.get("convention", "iso"),
            reading=r.get("reading", "standard")))
    elif rtype == "samples":
        if "file" not in r:
            raise InputError("[road] file: required for type = \"samples\" (CSV with x, r).")
        inputs.append(base / r["file"])
        x, z = read_csv_columns(base / r["file"], ("x", "r"))
        road = wrap("[road]", lambda: RoadProfile.from_samples(x, z))
    else:
        raise InputError(f"[road] type must be \"iso8608\", \"smooth\" or \"samples\", got "
                         f"{rtype!r}.")
    if r.get("tyre_envelope", 0.0):
        road = wrap("[road] tyre_envelope", lambda: road.with_tyre_envelope(r["tyre_envelope"]))
    return road, inputs


def speed_from_table(m: dict):
    """The speed profile of a checked ``[motion]`` table: constant, or constant
    acceleration from ``speed`` at t = 0."""
    from ..model import ConstantAcceleration, ConstantSpeed

    v0, acc = m.get("speed", PAPER_SPEED), m.get("acceleration", 0.0)
    return wrap("[motion]", lambda: ConstantSpeed(v0) if acc == 0.0
                else ConstantAcceleration(v0, acc))


def run_options_from_tables(m: dict, s: dict) -> dict:
    """The run's keyword arguments from checked ``[motion]`` and ``[solver]`` tables,
    validated now (as a RunOptions) so that a bad one is refused before any work."""
    from ..model import RunOptions, file_keys

    options = {k: m[k] for k in file_keys(RunOptions, "motion") if k in m}
    options |= {k: s[k] for k in file_keys(RunOptions, "solver") if k in s}
    if options.get("dt") == 0:  # 0: the accuracy rule's step, as leaving it out
        options["dt"] = None
    wrap("[motion]/[solver]", lambda: RunOptions(**options))
    return options


def sensor_from_table(s: dict, dt: float, where: str = "[sensor]"):
    """The instrument of a checked ``[sensor]`` table for a run of time step ``dt`` (s), or
    None where it changes nothing (no noise, no resampling). ``sampling_rate`` 0 or left out
    is the run's own rate 1/dt (a rate above it is the run's: nothing to resample);
    ``cutoff`` and ``filter_order`` as [Sensor][driveby.Sensor] takes them."""
    from ..model import Sensor

    rate, noise = s.get("sampling_rate", 0.0), s.get("noise_rms", 0.0)
    if rate < 0:
        raise InputError(f"{where} sampling_rate must be >= 0 (0: the run's rate), got {rate}.")
    if rate == 0 and noise == 0:
        return None
    from ..model import file_keys

    kw = {k: s[k] for k in file_keys(Sensor) if k in s and k not in ("sampling_rate",
                                                                       "noise_rms")}
    return wrap(where, lambda: Sensor(sampling_rate=min(rate or 1.0 / dt, 1.0 / dt),
                                      noise_rms=noise, **kw))


def set_field(tables: dict, path: str, value: Any) -> dict:
    """A copy of ``tables`` with the field at ``path`` (dot-separated: table, then keys or
    list indices, e.g. ``vehicle.axles.1.suspension_stiffness``) set to ``value``; the
    tables above it are copied, the rest shared. Errors name the path."""
    import copy

    parts = path.split(".")
    out = dict(tables)
    if parts[0] not in out:
        raise InputError(f"{path}: no [{parts[0]}] table here; tables: {sorted(tables)}.")
    node: Any = out
    for i, key in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if not key.isdigit() or int(key) >= len(node):
                raise InputError(f"{path}: {key!r} is not an index of a list of {len(node)}.")
            k: Any = int(key)
        elif isinstance(node, dict):
            k = key
        else:
            raise InputError(f"{path}: {'.'.join(parts[:i])} is a value, not a table.")
        if last:
            node[k] = value
        else:
            if isinstance(node, dict) and k not in node:
                node[k] = {}
            node[k] = copy.copy(node[k])
            node = node[k]
    return out
