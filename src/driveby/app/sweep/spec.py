"""Sweep files: the base case, the grid, and their validation (see [driveby.app.sweep][])."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...analysis import FALSE_ALARM
from ...io import (
    SCHEMA,
    TRUCK_PARTS,
    VEHICLE_SCHEMA,
    bridge_from_table,
    check_table,
    sensor_from_table,
    set_field,
    vehicle_from_table,
)
from ...model.presets import CASE1_VEHICLE, PAPER_BRIDGE, PAPER_SPEED
from ...validation import InputError
from ..examples import SWEEP as EXAMPLE

__all__ = [
    "BRIDGE_KEYS", "DEFAULTS", "EXAMPLE", "GRID_KEYS", "RUN_KEYS", "VEHICLE_KEYS",
    "SweepSpec", "base_bridge", "check_values", "load_spec", "parse_spec", "point_vehicle",
    "read_spec",
    "spec_json",
]


GRID_KEYS = {
    "speed": float, "vehicle_frequency": float, "stiffness": float, "road_class": str,
    "spacing": float, "approach_length": float, "vehicle_damping": float, "seed": int,
    "noise_rms": float, "sampling_rate": float,
    "span_length": float, "bridge_damping": float, "acceleration": float,
    "convention": str, "reading": str, "vehicle_model": str,
}
DEFAULTS = {"speed": PAPER_SPEED, "spacing": 3.0, "approach_length": 0.0, "vehicle_damping": 0.0,
            "seed": 1, "noise_rms": 0.0, "sampling_rate": 0.0, "road_class": "A"}
#: The [bridge] keys: the model vocabulary's (driveby.io's schema), the same as a scenario's.
BRIDGE_KEYS = set(SCHEMA["bridge"])
#: The [vehicle] keys of a sweep's vehicle: any vehicle table of the schema.
VEHICLE_KEYS = {"type", "preset", "name", *TRUCK_PARTS,
                *(k for keys in VEHICLE_SCHEMA.values() for k in keys)}
#: The grid keys that name a model field (a dotted path into the same tables can be swept
#: too: ``bridge.E``, ``vehicle.pitch_inertia``, ``models.NAME.axles.0.tyre_stiffness``).
FIELD_OF = {"span_length": "bridge.length", "bridge_damping": "bridge.damping_ratio",
            "vehicle_frequency": "vehicle.frequency", "stiffness": "vehicle.stiffness",
            "vehicle_damping": "vehicle.damping", "noise_rms": "sensor.noise_rms",
            "sampling_rate": "sensor.sampling_rate"}
#: The settings of a sweep's [run] that the scenario's tables also name, by table: a sweep
#: takes them in either place (one of them).
SCHEMA_RUN_KEYS = {"road": ("convention", "reading"), "motion": ("start",), "solver": ("dt",)}
#: The tables a dotted grid key may reach.
FIELD_TABLES = ("bridge", "vehicle", "models", "sensor")
RUN_KEYS = {"convention", "reading", "false_alarm", "n_modes", "dt", "start", "estimators"}


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: base sections and the grid (lists per key)."""

    bridge: dict
    vehicle: dict
    run: dict
    grid: dict = field(default_factory=dict)
    models: dict = field(default_factory=dict)
    #: The instrument on the vehicles: a checked [sensor] table (the scenario's, without
    #: ``seed``: a point's noise is drawn from the point's seed).
    sensor: dict = field(default_factory=dict)

    @property
    def n_modes(self) -> int:
        return int(self.run.get("n_modes", 3))

    @property
    def defaults(self) -> dict:
        """The value of every grid key a point takes when the grid does not list it (the
        vehicle's damping is the [vehicle] section's)."""
        b = self.bridge
        return dict(DEFAULTS) | {
            "vehicle_damping": float(self.vehicle.get("damping", 0.0)),
            "span_length": float(b.get("length", PAPER_BRIDGE["length"])),
            "bridge_damping": float(b.get("damping_ratio", 0.0)),
            "acceleration": 0.0,
            "noise_rms": float(self.sensor.get("noise_rms", 0.0)),
            "sampling_rate": float(self.sensor.get("sampling_rate", 0.0)),
            "convention": str(self.run.get("convention", "iso")),
            "reading": str(self.run.get("reading", "standard"))}

    def points(self) -> list[dict]:
        """Every grid point (dicts with every GRID_KEYS entry that applies), with an id.

        A grid value is always the point's value, zero included; keys not in the grid
        take [defaults][driveby.app.sweep.spec.SweepSpec.defaults].
        """
        keys = sorted(self.grid)
        out = []
        base = self.defaults
        for i, combo in enumerate(itertools.product(*(self.grid[k] for k in keys))):
            p = base | dict(zip(keys, combo, strict=True))
            for name, path in FIELD_OF.items():  # a named field swept by its path: both
                if path in p:                    # columns hold the point's value
                    p[name] = p[path]
            p["point"] = i
            out.append(p)
        return out


def is_field(key: str) -> bool:
    """A grid key that names a model field by its path (``bridge.E``)."""
    return "." in key and key.split(".", 1)[0] in FIELD_TABLES


def _check_section(name: str, table: Any, allowed: set[str]) -> dict:
    if not isinstance(table, dict):
        raise InputError(f"[{name}] must be a table, got {type(table).__name__}.")
    for key in table:
        if key not in allowed:
            raise InputError(f"[{name}] has an unknown key {key!r}; accepted: {sorted(allowed)}.")
    return dict(table)


def load_spec(path) -> SweepSpec:
    """Read and validate a sweep file of the one grammar (`driveby.app.grammar`: a
    scenario's tables and a ``[grid]`` of paths); errors name the key and what is expected,
    a 0.1 sweep file's key its new spelling."""
    from ...io import read_toml

    return read_spec(read_toml(Path(path), "sweep file"))


def read_spec(data: dict) -> SweepSpec:
    """A sweep of the one grammar given as tables (a parsed sweep file: a scenario's tables
    and a ``[grid]`` of paths), checked; errors in the file's words. `parse_spec` takes
    the engine's own tables (0.1's spelling)."""
    from ..grammar import in_file_words, sweep_tables

    tables = sweep_tables(data)
    try:
        return parse_spec(tables)
    except InputError as exc:
        raise InputError(in_file_words(str(exc))) from None


def parse_spec(data: dict) -> SweepSpec:
    """Validate the sections of a sweep given as a dict (see the module docstring)."""
    sections = ("bridge", "vehicle", "road", "motion", "solver", "sensor", "run", "grid",
                "models", "methods")  # methods: a sweep.json's record of them (`spec_json`)
    for key in data:
        if key not in sections:
            raise InputError(f"unknown section [{key}]; accepted: {', '.join(sections)}.")
    models = data.get("models", {})
    if not isinstance(models, dict) or not all(isinstance(m, dict) for m in models.values()):
        raise InputError("[models] must hold named vehicle tables ([models.NAME] with type = "
                         "... and its parameters).")
    bridge = check_table("bridge", data.get("bridge", {}))
    sensor = check_table("sensor", data.get("sensor", {}))
    if "seed" in sensor:
        raise InputError("[sensor] seed: a sweep draws each point's noise from the point's "
                         "seed (grid key seed); leave it out.")
    vehicle = _check_section("vehicle", data.get("vehicle", {}), VEHICLE_KEYS)
    run = _check_section("run", data.get("run", {}), RUN_KEYS)
    for table, keys in SCHEMA_RUN_KEYS.items():  # the scenario's tables, the keys sweeps take
        section = check_table(table, data.get(table, {}), {k: SCHEMA[table][k] for k in keys})
        for key, value in section.items():
            if key in run:
                raise InputError(f"[{table}] {key} and [run] {key} name the same setting; give "
                                 "one of them.")
            run[key] = value
    grid_in = data.get("grid", {})
    if not isinstance(grid_in, dict):
        raise InputError(f"[grid] must be a table, got {type(grid_in).__name__}.")
    grid = {}
    for key, values in grid_in.items():
        if key not in GRID_KEYS and not is_field(key):
            raise InputError(f"[grid] has an unknown key {key!r}; accepted: {sorted(GRID_KEYS)}, "
                             "or a model field by its path (bridge.E, vehicle.pitch_inertia, "
                             "models.NAME.axles.0.tyre_stiffness).")
        if not isinstance(values, list) or not values:
            raise InputError(f"[grid] {key} must be a non-empty list, got {values!r}.")
        if is_field(key):  # a model field: its values as written (the schema types them)
            for v in values:
                if not isinstance(v, int | float | str | bool):
                    raise InputError(f"[grid] {key} entries must be numbers or strings, got "
                                     f"{v!r}.")
            grid[key] = list(values)
            continue
        kind = GRID_KEYS[key]
        for v in values:
            ok = isinstance(v, str) if kind is str else (
                isinstance(v, int | float) and not isinstance(v, bool))
            if not ok or (kind is int and not isinstance(v, int)):
                raise InputError(f"[grid] {key} entries must be {kind.__name__}, got {v!r}.")
        grid[key] = [kind(v) for v in values]
    if "vehicle_frequency" in grid and "stiffness" in grid:
        raise InputError("[grid] give vehicle_frequency or stiffness, not both.")
    for name, path in FIELD_OF.items():
        if name in grid and path in grid:
            raise InputError(f"[grid] {name} and {path} name the same field; give one of them.")
    _refuse_ignored(vehicle, grid, models, grid_in)
    n_points = int(np.prod([len(v) for v in grid.values()], dtype=float))
    if n_points > MAX_POINTS:
        raise InputError(f"[grid] makes {n_points:.3g} points; at most {MAX_POINTS} are accepted "
                         "(10 000 take ~30 s on 2 cores): split the sweep.")
    spec = SweepSpec(bridge, vehicle, run, grid, dict(models), sensor)
    check_values(spec)
    return spec


#: Most points of one sweep (about a day on 2 cores at the measured ~3 ms a point).
MAX_POINTS = 10_000_000
#: Largest seed a sweep takes: rows are stored in NetCDF3, whose integers are 32-bit.
MAX_SEED = 2**31 - 1


def _refuse_ignored(vehicle: dict, grid: dict, models: dict, raw: dict) -> None:
    """Keys that would be accepted and then dropped, and grid values listed twice (``raw``:
    the grid as written): one-line errors naming them."""
    for key, values in grid.items():
        seen: dict = {}
        for i, v in enumerate(values):
            if v in seen:  # 5 and 5.0 alike: one point counted twice
                raise InputError(f"[grid] {key}: {raw[key][seen[v]]!r} and {raw[key][i]!r} (entries "
                                 f"{seen[v]} and {i}) are the same value; each point must be "
                                 "listed once.")
            seen[v] = i
    if "stiffness" in vehicle and "frequency" in vehicle:
        raise InputError("[vehicle] stiffness: has no effect with frequency (it sets the "
                         "stiffness); give one of them.")
    if "vehicle_model" in grid:
        extra = sorted(vehicle)
        if extra:
            raise InputError(f"[vehicle] {', '.join(extra)}: has no effect with [grid] "
                             "vehicle_model (give the parameters in the [models] tables).")
    elif models:
        raise InputError("[models]: has no effect without [grid] vehicle_model = [...] naming "
                         f"them ({sorted(models)}).")


def _check_sensors(spec: SweepSpec) -> None:
    """Every combination of the sensor's swept fields built (a cut-off is checked against
    its sampling rate); ``cutoff`` only with a stated ``sampling_rate`` (the run's own rate
    is known only when it runs)."""
    keys = [k for k in sorted(spec.grid) if k in ("noise_rms", "sampling_rate")
            or k.startswith("sensor.")]
    for combo in itertools.product(*(spec.grid[k] for k in keys)):
        point = spec.defaults | dict(zip(keys, combo, strict=True))
        table = _tables(spec, point)["sensor"]
        where = "[sensor]" if not keys else "[grid] " + ", ".join(
            f"{k} = {v!r}" for k, v in zip(keys, combo, strict=True))
        if "cutoff" in table and not table.get("sampling_rate", 0.0) > 0:
            raise InputError(f"{where}: a cutoff needs a sampling_rate > 0 (the run's own "
                             "rate is known only when it runs).")
        try:  # built for the finest step a run could take (1 MHz: a rate is capped at 1/dt)
            point_sensor(spec, point, 1e-6)
        except InputError as exc:
            raise InputError(f"{where}: {exc}" if keys else str(exc)) from None


def check_values(spec: SweepSpec) -> None:
    """Every value of every point, checked before any work starts (errors name the key)."""
    from ...analysis import estimators
    from ...model import ISO_CLASSES
    from ...validation import choice, non_negative, positive, positive_int, real

    def at(where: str, check) -> Any:
        try:
            return check()
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None

    run = spec.run
    at("[run] convention", lambda: choice("convention", run.get("convention", "iso"),
                                          ("iso", "paper")))
    at("[run] reading", lambda: choice("reading", run.get("reading", "standard"),
                                       ("standard", "literal")))
    at("[run] start", lambda: choice("start", run.get("start", "on-bridge"),
                                     ("on-bridge", "approach")))
    fa = at("[run] false_alarm", lambda: real("false_alarm", run.get("false_alarm", FALSE_ALARM)))
    if not 0.0 < fa < 1.0:
        raise InputError(f"[run] false_alarm must lie in (0, 1), got {fa}.")
    at("[run] n_modes", lambda: positive_int("n_modes", run.get("n_modes", 3)))
    names = run.get("estimators", [])
    known = [e.name for e in estimators()]
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise InputError(f"[run] estimators must be a list of names (of {known}), got {names!r}.")
    for name in names:
        if name not in known:
            raise InputError(f"[run] estimators: {name!r} is not an estimator; accepted: "
                             f"{known}.")
    if len(set(names)) != len(names):
        raise InputError(f"[run] estimators: {names} names one twice.")
    if "dt" in run:
        at("[run] dt", lambda: positive("dt", run["dt"]))
    bridge = at("[bridge]", lambda: base_bridge(spec))
    if "dt" in run:
        _check_dt(spec, bridge, float(run["dt"]))
    if spec.n_modes > bridge.flexural_dofs.size:
        raise InputError(f"[run] n_modes = {spec.n_modes}: this mesh has "
                         f"{bridge.flexural_dofs.size} flexural modes; give n_modes <= "
                         f"{bridge.flexural_dofs.size} or more elements.")
    z0 = float(spec.bridge.get("damping_ratio", 0.0))
    if not z0 < 1.0:
        raise InputError(f"[bridge] damping_ratio {z0}: a damping ratio must be < 1.")
    checks = {"speed": positive, "vehicle_frequency": positive, "stiffness": positive,
              "spacing": positive, "approach_length": non_negative,
              "vehicle_damping": non_negative, "noise_rms": non_negative,
              "sampling_rate": non_negative, "span_length": positive,
              "bridge_damping": non_negative, "acceleration": real}
    choices = {"road_class": ISO_CLASSES, "convention": ("iso", "paper"),
               "reading": ("standard", "literal")}
    for key, values in spec.grid.items():
        for i, value in enumerate(values):
            where = f"[grid] {key}[{i}]"
            if key in checks:
                at(where, lambda k=key, v=value: checks[k](k, v))
            elif key in choices:
                at(where, lambda k=key, v=value: choice(k, v, choices[k]))
            elif key == "seed" and value < 0:
                raise InputError(f"{where}: `seed` must be >= 0, got {value}.")
            elif key == "seed" and value > MAX_SEED:
                raise InputError(f"{where}: `seed` must be <= {MAX_SEED} (2**31 - 1: rows are "
                                 f"stored as 32-bit integers), got {value}.")
    for key, values in spec.grid.items():  # model fields by their path: built to be checked
        if not is_field(key):
            continue
        table = key.split(".", 1)[0]
        for i, value in enumerate(values):
            point = spec.defaults | {key: value}
            if table == "models":
                point["vehicle_model"] = key.split(".")[1]
            where = f"[grid] {key}[{i}] = {value!r}"
            if table == "bridge":
                b = at(where, lambda p=point: base_bridge(spec, p))
                if spec.n_modes > b.flexural_dofs.size:
                    raise InputError(f"{where}: this mesh has {b.flexural_dofs.size} flexural "
                                     f"modes, fewer than [run] n_modes = {spec.n_modes}.")
            elif table != "sensor":  # the sensor's fields: checked together, below
                at(where, lambda p=point: point_vehicle(spec, p))
    _check_sensors(spec)
    for name in spec.grid.get("vehicle_model", []):
        at(f"[grid] vehicle_model {name!r}",
           lambda n=name: point_vehicle(spec, spec.defaults | {"vehicle_model": n}))
    for key in ("vehicle_frequency", "stiffness", "vehicle_damping"):
        for value in spec.grid.get(key, [None]):
            point = spec.defaults | ({key: value} if value is not None else {})
            at(f"[vehicle] with {key} = {value}" if value is not None else "[vehicle]",
               lambda p=point: point_vehicle(spec, p))
    for z in spec.grid.get("bridge_damping", []):
        if z >= 1.0:
            raise InputError(f"[grid] bridge_damping {z}: a damping ratio must be < 1.")
    lengths = spec.grid.get("span_length", [bridge.length])
    for a in spec.grid.get("acceleration", []):
        for v0 in spec.grid.get("speed", [spec.defaults["speed"]]):
            if v0 * v0 + 2 * a * (max(lengths) + 50.0) <= 0:
                raise InputError(f"[grid] acceleration {a} m/s^2 stops a vehicle starting at "
                                 f"{v0} m/s before it has crossed.")
    on_bridge = run.get("start", "on-bridge") == "on-bridge" and 0.0 in spec.grid.get(
        "approach_length", [0.0])
    for s in spec.grid.get("spacing", [spec.defaults["spacing"]]):
        if on_bridge and s >= min(lengths):
            raise InputError(f"[grid] spacing {s} m: with the on-bridge start both vehicles "
                             f"start on the {min(lengths)} m bridge, so spacing < length.")


def _check_dt(spec: SweepSpec, bridge, dt: float) -> None:
    """A sweep's fixed ``dt`` may not be coarser than the accuracy rule's step for any of
    its vehicles at its highest speed on its roughest road (a single run warns; a sweep,
    whose runs are not watched, refuses)."""
    from ...model import RoadProfile
    from ...solver import time_step_rule

    v_max = max(spec.grid.get("speed", [spec.defaults["speed"]]))
    v_max += max(0.0, *spec.grid.get("acceleration", [0.0])) * 10.0  # a few s of speeding up
    point = spec.defaults
    names = spec.grid.get("vehicle_model", [None])
    conv = spec.grid.get("convention", [point["convention"]])
    reading = spec.grid.get("reading", [point["reading"]])
    worst = min(
        time_step_rule(bridge, [point_vehicle(spec, point | ({"vehicle_model": m} if m else {})
                                              | _stiffest(spec))],
                       v_max, RoadProfile.iso8608("A", seed=1, convention=c, reading=r),
                       n_modes=spec.n_modes).dt
        for m in names for c in conv for r in reading)
    if dt > worst * (1 + 1e-9):
        raise InputError(f"[run] dt = {dt:g} s is coarser than the accuracy rule's {worst:.3g} s "
                         "for this sweep's stiffest vehicle at its highest speed; leave dt out "
                         f"(the rule's step) or give dt <= {worst:.3g}.")


def _stiffest(spec: SweepSpec) -> dict:
    """The grid values that make the sprung mass stiffest (its shortest period)."""
    for key in ("vehicle_frequency", "stiffness"):
        if key in spec.grid:
            return {key: max(spec.grid[key])}
    return {}


def _tables(spec: SweepSpec, point: dict | None) -> dict:
    """The model tables of a point: the sweep's [bridge], [vehicle] and [models] with the
    point's fields set: first its named keys (``span_length`` and ``bridge_damping``, which
    every point holds, the section's value by default; ``vehicle_frequency`` and
    ``stiffness`` where swept), then its fields by path (``bridge.E``)."""
    tables: dict = {"bridge": dict(spec.bridge), "vehicle": dict(spec.vehicle),
                    "models": {k: dict(v) for k, v in spec.models.items()},
                    "sensor": dict(spec.sensor)}
    if point is None:
        return tables
    for key in ("noise_rms", "sampling_rate"):  # every point holds them ([sensor]'s default)
        if key in point:
            tables["sensor"][key] = point[key]
    if "span_length" in point and "spans" not in spec.bridge:
        tables["bridge"]["length"] = point["span_length"]
    if "bridge_damping" in point:
        tables["bridge"]["damping_ratio"] = point["bridge_damping"]
    fields = [(FIELD_OF[k], point[k]) for k in ("vehicle_frequency", "stiffness") if k in point]
    fields += [(k, v) for k, v in point.items() if is_field(k)]
    for path, value in fields:
        if path == "vehicle.frequency":
            tables["vehicle"].pop("stiffness", None)
        elif path == "vehicle.stiffness":
            tables["vehicle"].pop("frequency", None)
        try:
            tables = set_field(tables, path, value)
        except InputError as exc:
            raise InputError(f"[grid] {exc}") from None
    return tables


def point_sensor(spec: SweepSpec, point: dict, dt: float):
    """The instrument of a point ([sensor] with the point's ``noise_rms``,
    ``sampling_rate`` and ``sensor.KEY`` fields) for a run of time step ``dt`` (s), or None
    where it changes nothing."""
    return sensor_from_table(check_table("sensor", _tables(spec, point)["sensor"]), dt)


def base_bridge(spec: SweepSpec, point: dict | None = None):
    """The [bridge] table's bridge (the schema's: simply supported or continuous), with a
    point's fields set where the grid sets them (``span_length``, ``bridge_damping``,
    ``bridge.KEY``)."""
    return bridge_from_table(check_table("bridge", _tables(spec, point)["bridge"]))


def point_vehicle(spec: SweepSpec, point: dict):
    """The vehicle of a point: the [vehicle] table (any vehicle of the schema: a sprung mass
    by default, the paper's Case 1 where a key is left out) or its [models.NAME] table
    with ``vehicle_model``, with the point's fields set."""
    tables = _tables(spec, point)
    named = ("vehicle_frequency", "stiffness", "vehicle_damping")
    if point.get("vehicle_model") is not None:
        name = point["vehicle_model"]
        if name not in spec.models:
            raise InputError(f"[grid] vehicle_model {name!r}: no [models.{name}] table; "
                             f"models: {sorted(spec.models)}.")
        for key in named:
            if key in spec.grid:
                raise InputError(f"[grid] {key}: has no effect with vehicle_model (give the "
                                 "parameters in the [models] tables).")
        return vehicle_from_table(f"[models.{name}]", tables["models"][name])
    v = tables["vehicle"]
    vtype = v.get("type", "sprung_mass")
    if vtype != "sprung_mass":
        for key in named:
            if key in spec.grid:
                what = "a truck preset" if "preset" in v else f"a {vtype}"
                raise InputError(f"[grid] {key}: has no effect for {what} (sweep its field by "
                                 "its path, e.g. vehicle.suspension_stiffness).")
        return vehicle_from_table("[vehicle]", v)
    base = dict(CASE1_VEHICLE) | {"damping": 0.0}
    if "frequency" in v:
        base.pop("stiffness")
    v = base | v
    if "vehicle_damping" in point:  # the point's value always (0.0 included)
        v["damping"] = point["vehicle_damping"]
    return vehicle_from_table("[vehicle]", v)


#: The identification methods driveby registers itself: a sweep run with only these has
#: no "methods" entry in its identity (the sweeps of earlier versions keep their ids).
BUILT_IN_METHODS = ("single", "pair", "contact")


def spec_json(spec: SweepSpec) -> str:
    """The sweep's identity (``sweep.json``, hashed into its id): everything that sets its
    rows. Its instrument (``[sensor]``) where there is one, and the registered methods
    (whose columns the rows carry) where plugins add to the built-in ones: a resume with
    another instrument or other methods is another sweep."""
    import json

    from ...analysis import methods

    names = [m.name for m in methods()]
    return json.dumps({"bridge": spec.bridge, "vehicle": spec.vehicle, "run": spec.run,
                       "grid": spec.grid} | ({"models": spec.models} if spec.models else {})
                      | ({"sensor": spec.sensor} if spec.sensor else {})
                      | ({"methods": names} if tuple(names) != BUILT_IN_METHODS else {}),
                      indent=2)


