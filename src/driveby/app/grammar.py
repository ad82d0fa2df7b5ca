"""One file grammar for ``driveby simulate``, ``sweep`` and ``campaign`` (docs/files.md).

A scenario file is the base: ``[bridge]``, ``[[vehicles]]``, ``[road]``, ``[motion]``,
``[solver]``, ``[sensor]``, ``[output]``, ``[[traffic]]`` (timed vehicles) and
``[identification]`` (how the bridge is read from the vehicles: the connected vehicles'
``spacing``, a campaign's ``method``, a sweep's ``false_alarm``, ``n_modes`` and
``estimators``). A ``[grid]`` makes it a sweep; a ``[campaign]`` (with ``[damage]``, and
optionally ``[temperature]``, ``[traffic_stream]``, ``[wander]`` and a ``[grid]``) makes it
a campaign. A grid key is always a path into those tables (``motion.speed``, ``road.class``,
``vehicles.0.stiffness``, ``sensor.noise_rms``, ``identification.spacing``,
``bridge.E``); ``vehicles`` = [tables] compares whole vehicles. The short names a sweep's
rows carry (``speed``, ``road_class``, ``seed``, ...) are the columns' labels, not keys.

`sweep_tables` turns a sweep file of this grammar into the tables the sweep engine checks
(`driveby.app.sweep.parse_spec`: its 0.1 tables, kept as the engine's own); the campaign
reader (`driveby.app.campaign`) reads this grammar itself; `old_spelling` finds a key of
the 0.1 sweep and campaign grammars and names its new spelling; `upgrade` rewrites such a
file (``driveby upgrade FILE``).
"""

from __future__ import annotations

import copy
import json
import math
from typing import Any

from ..validation import InputError

__all__ = [
    "GRID_PATHS",
    "RUN_HOME",
    "file_kind",
    "identification_table",
    "in_file_words",
    "key_reference",
    "old_spelling",
    "refuse_old",
    "refuse_vehicles_twice",
    "sweep_tables",
    "to_toml",
    "upgrade",
]

#: Which command reads each [identification] key (the others are refused there: no effect).
_IDENTIFICATION_USE = {"sweep": ("spacing", "false_alarm", "n_modes", "estimators"),
                       "campaign": ("spacing", "method")}
#: A sweep's grid paths that its rows carry under a label (the 0.1 grid key).
GRID_PATHS = {
    "motion.speed": "speed", "motion.acceleration": "acceleration",
    "motion.approach_length": "approach_length", "road.class": "road_class",
    "road.seed": "seed", "road.convention": "convention", "road.reading": "reading",
    "identification.spacing": "spacing", "bridge.length": "span_length",
    "bridge.damping_ratio": "bridge_damping", "sensor.noise_rms": "noise_rms",
    "sensor.sampling_rate": "sampling_rate", "vehicles.0.frequency": "vehicle_frequency",
    "vehicles.0.stiffness": "stiffness", "vehicles.0.damping": "vehicle_damping",
    "vehicles": "vehicle_model"}
_LABEL_PATH = {label: path for path, label in GRID_PATHS.items()}
#: 0.1 sweep [run] keys and their tables now.
RUN_HOME = {"convention": "road", "reading": "road", "start": "motion", "dt": "solver",
             "false_alarm": "identification", "n_modes": "identification",
             "estimators": "identification"}
#: The base values a sweep takes from its tables where the grid does not list them (the
#: sweep reads them as one-value grid entries).
_SWEEP_BASE = {("road", "class"): "road_class", ("road", "seed"): "seed",
               ("motion", "speed"): "speed", ("motion", "acceleration"): "acceleration",
               ("motion", "approach_length"): "approach_length",
               ("identification", "spacing"): "spacing"}
_SWEEP_TABLES = ("bridge", "vehicles", "road", "motion", "solver", "sensor", "identification",
                 "grid")
_CAMPAIGN_ONLY = ("campaign", "damage", "temperature", "traffic_stream", "wander")


def file_kind(data: dict) -> str:
    """"campaign" (a ``[campaign]``), "sweep" (a ``[grid]`` without it) or "scenario"."""
    if "campaign" in data:
        return "campaign"
    return "sweep" if "grid" in data else "scenario"


def old_spelling(data: dict, kind: str) -> str | None:
    """The first key of a 0.1 sweep or campaign file in ``data`` and its spelling in this
    grammar (a one-line error), or None when the file is of this grammar."""
    raw_grid = data.get("grid")
    grid: dict = raw_grid if isinstance(raw_grid, dict) else {}
    tip = " (driveby upgrade FILE prints the file in this grammar)"
    if kind == "sweep":
        if "vehicle" in data:
            return "[vehicle] is now [[vehicles]] (one table: the vehicle the methods drive)" + tip
        if "models" in data:
            return ("[models.NAME] tables are now [grid] vehicles = [{name = \"NAME\", ...}, "
                    "...] (whole vehicle tables)" + tip)
        run = data.get("run")
        if isinstance(run, dict):
            for key in run:
                if key in RUN_HOME:
                    return f"[run] {key} is now [{RUN_HOME[key]}] {key}" + tip
            return "[run] is gone: its keys are in [road], [motion], [solver], [identification]" + tip
        for key in grid:
            if key in _LABEL_PATH:
                return f"[grid] {key} is now \"{_LABEL_PATH[key]}\"" + tip
            if key.startswith("vehicle."):
                return f"[grid] {key} is now \"vehicles.0.{key[8:]}\"" + tip
            if key.startswith("models."):
                return (f"[grid] {key}: a field of one of several vehicles; give the value in "
                        "each table of [grid] vehicles instead")
    if kind == "campaign":
        raw = data.get("campaign")
        c: dict = raw if isinstance(raw, dict) else {}
        for key in ("method", "spacing"):
            if key in c:
                return f"[campaign] {key} is now [identification] {key}" + tip
        if isinstance(data.get("traffic"), dict):
            return "a campaign's [traffic] (drawn per pass) is now [traffic_stream]" + tip
        for key in grid:
            table, _, rest = key.partition(".")
            if table == "vehicles" and rest and not rest.split(".")[0].isdigit():
                return f"[grid] {key} is now \"vehicles.0.{rest}\"" + tip
            if key.startswith("traffic."):
                return f"[grid] {key} is now \"traffic_stream.{key[8:]}\"" + tip
            if key in ("campaign.method", "campaign.spacing"):
                return f"[grid] {key} is now \"identification.{key[9:]}\"" + tip
    return None


def refuse_old(data: dict, kind: str) -> None:
    """`old_spelling`'s words as an `InputError`, where the file is of the 0.1 grammar."""
    said = old_spelling(data, kind)
    if said is not None:
        raise InputError(said + ".")


def refuse_vehicles_twice(grid: dict) -> None:
    """A grid's ``vehicles`` (whole tables) and ``vehicles.0.KEY`` (a field of the one
    vehicle) set the same fields: refused, in a sweep and a campaign alike."""
    also = [k for k in grid if k.startswith("vehicles.")]
    if "vehicles" in grid and also:
        raise InputError(f"[grid] vehicles and {also[0]} both set the vehicle's fields (the "
                         f"whole tables would override {also[0]}): grid one or the other.")


def identification_table(data: dict, kind: str) -> dict:
    """The checked ``[identification]`` of a ``kind`` ("sweep", "campaign") file: a key
    another kind reads is refused as having no effect here."""
    from ..io import IDENTIFICATION_SCHEMA, check_table

    table = check_table("identification", data.get("identification", {}),
                        IDENTIFICATION_SCHEMA)
    for key in table:
        if key not in _IDENTIFICATION_USE[kind]:
            use = [k for k, v in _IDENTIFICATION_USE.items() if key in v]
            raise InputError(f"[identification] {key}: has no effect in a {kind} (it is a "
                             f"{use[0]}'s: "
                             + ("a sweep runs every registered method" if key == "method"
                                else "a campaign's detector has [campaign] false_alarm"
                                if key == "false_alarm" else "see docs/files.md") + ").")
    return table


def sweep_tables(data: dict) -> dict:
    """A sweep file of this grammar as the tables `driveby.app.sweep.parse_spec` checks
    (its engine's: ``vehicle``, ``run``, ``models`` and the grid's labels)."""
    if file_kind(data) == "campaign":
        raise InputError("this file has a [campaign]: it is a campaign file (driveby campaign "
                         "FILE --out DIR).")
    refuse_old(data, "sweep")
    for key in data:
        if key not in _SWEEP_TABLES:
            also = (" (a campaign's: add [campaign] to make the file a campaign)"
                    if key in _CAMPAIGN_ONLY else " (a scenario's: driveby simulate)"
                    if key in ("output", "traffic") else "")
            raise InputError(f"unknown section [{key}] for a sweep{also}; accepted: "
                             f"{', '.join(_SWEEP_TABLES)}.")
    out: dict[str, Any] = {}
    if "bridge" in data:
        out["bridge"] = data["bridge"]
    vehicles = data.get("vehicles", [{}])
    if not isinstance(vehicles, list) or len(vehicles) != 1 or not isinstance(vehicles[0], dict):
        raise InputError("[[vehicles]] of a sweep is one table: the vehicle its methods "
                         "drive (the connected ones are copies of it, [identification] "
                         "spacing apart).")
    vehicle = dict(vehicles[0])
    if "offset" in vehicle:
        raise InputError("[vehicles][0] offset: has no effect in a sweep (the connected "
                         "vehicles are [identification] spacing apart).")
    ident = identification_table(data, "sweep")
    # the engine's settings, in the order a 0.1 file's [run] gave them (the road's, the
    # identification's, the start, the step): an upgraded file is the same sweep to its id
    run: dict[str, Any] = {}
    base: dict[str, Any] = {}
    later: dict[str, Any] = {}
    for table in ("road", "motion", "solver"):
        section = data.get(table, {})
        if not isinstance(section, dict):
            raise InputError(f"[{table}] must be a table, got {type(section).__name__}.")
        for key, value in section.items():
            if (table, key) in _SWEEP_BASE:
                base[_SWEEP_BASE[table, key]] = value
            elif table == "road" and key == "type" and value == "iso8608":
                continue  # a sweep's roads are ISO 8608 profiles
            elif table == "road" and key in ("convention", "reading"):
                run[key] = value
            elif (table, key) in (("motion", "start"), ("solver", "dt")):
                later[key] = value
            elif table == "road":
                raise InputError(f"[road] {key}: has no effect in a sweep (its roads are ISO "
                                 "8608 profiles of road.class and road.seed).")
            else:
                takes = ("start, speed, acceleration and approach_length" if table == "motion"
                         else "dt")
                raise InputError(f"[{table}] {key}: has no effect in a sweep (it takes {takes} "
                                 "there).")
    run |= {k: v for k, v in ident.items() if k != "spacing"} | later
    if "spacing" in ident:
        base["spacing"] = ident["spacing"]
    if "sensor" in data:
        out["sensor"] = data["sensor"]
    grid_in = data.get("grid", {})
    if not isinstance(grid_in, dict):
        raise InputError(f"[grid] must be a table, got {type(grid_in).__name__}.")
    grid: dict[str, Any] = {}
    models: dict[str, dict] = {}
    for key, values in grid_in.items():
        if key == "vehicles":
            grid["vehicle_model"] = _models(values, models)
        elif key in GRID_PATHS:
            grid[GRID_PATHS[key]] = values
        elif key.startswith("vehicles.0."):
            grid["vehicle." + key[len("vehicles.0."):]] = values
        elif key.split(".", 1)[0] in ("bridge", "sensor") and "." in key:
            grid[key] = values
        else:
            raise InputError(f"[grid] {key!r}: not a path a sweep varies; accepted: "
                             f"{sorted(GRID_PATHS)}, or a field by its path (bridge.E, "
                             "vehicles.0.pitch_inertia, sensor.cutoff).")
    refuse_vehicles_twice(grid_in)
    for key in ("convention", "reading"):  # a road setting in its table and in the grid
        if key in run and key in grid:
            raise InputError(f"[road] {key} and [grid] \"road.{key}\" set the same value; give "
                             "one of them.")
    for label, value in base.items():
        if label in grid:
            path = _LABEL_PATH[label]
            raise InputError(f"[{path.split('.')[0]}] {path.split('.', 1)[1]} and [grid] "
                             f"\"{path}\" set the same value; give one of them.")
        grid[label] = [value]
    if models:
        if vehicle:
            raise InputError(f"[vehicles][0] {', '.join(sorted(vehicle))}: has no effect with "
                             "[grid] vehicles (each of its tables is a whole vehicle).")
        out["models"] = models
    elif vehicle:
        out["vehicle"] = vehicle
    if run:
        out["run"] = run
    out["grid"] = grid
    return out


def in_file_words(message: str) -> str:
    """A sweep engine's message in the words of the file it read: its labels as the
    grid's paths, its [vehicle] as [vehicles][0], its [run] keys in their tables."""
    import re

    def grid(m: re.Match) -> str:
        keys = [k.strip() for k in m.group(1).split(",")]
        return "[grid] " + ", ".join(
            (f"\"{_LABEL_PATH[k.split(' ')[0]]}\"" + k[len(k.split(' ')[0]):])
            if k.split(" ")[0] in _LABEL_PATH else k for k in keys)

    message = re.sub(r"\[grid\] ((?:\w+(?: = [^,:]+)?)(?:, \w+(?: = [^,:]+)?)*)", grid,
                     message)
    message = re.sub(r"\[grid\] vehicle\.", "[grid] vehicles.0.", message)
    message = message.replace("[vehicle]", "[vehicles][0]")
    for key, table in RUN_HOME.items():
        message = message.replace(f"[run] {key}", f"[{table}] {key}")
    return re.sub(r"\[models\.(\w+)\]", r"[grid] vehicles (the table named \1)", message)


def _models(values: Any, models: dict) -> list[str]:
    """[grid] vehicles = [tables] as the sweep engine's named models (``name`` or
    ``vehicle_i``)."""
    if not isinstance(values, list) or not values or not all(isinstance(v, dict)
                                                             for v in values):
        raise InputError("[grid] vehicles: must be a non-empty list of vehicle tables "
                         "({type = ..., ...}).")
    names = []
    for i, table in enumerate(values):
        t = dict(table)
        name = t.pop("name", f"vehicle_{i}")
        if not isinstance(name, str) or not name or name in models:
            raise InputError(f"[grid] vehicles[{i}] name {name!r}: each vehicle needs a name "
                             "of its own (a string).")
        models[name] = t
        names.append(name)
    return names


def upgrade(data: dict) -> dict:
    """A 0.1 sweep or campaign file's tables in this grammar (a scenario's are unchanged).
    Refuses what has no spelling here (a field of one of several vehicles)."""
    kind = file_kind(data)
    out = copy.deepcopy(data)
    if kind == "sweep":
        return _upgrade_sweep(out)
    if kind == "campaign":
        c = out.get("campaign", {})
        ident = {k: c.pop(k) for k in ("method", "spacing") if k in c}
        if ident:
            out["identification"] = ident
        if isinstance(out.get("traffic"), dict):
            out["traffic_stream"] = out.pop("traffic")
        if isinstance(out.get("grid"), dict):
            grid = {}
            for key, values in out["grid"].items():
                table, _, rest = key.partition(".")
                if table == "vehicles" and rest and not rest.split(".")[0].isdigit():
                    key = f"vehicles.0.{rest}"
                elif table == "traffic":
                    key = f"traffic_stream.{rest}"
                elif key in ("campaign.method", "campaign.spacing"):
                    key = f"identification.{rest}"
                grid[key] = values
            out["grid"] = grid
    return out


def _upgrade_sweep(out: dict) -> dict:
    run = out.pop("run", {})
    for key, value in run.items():
        if key not in RUN_HOME:
            raise InputError(f"[run] {key}: not a key of a 0.1 sweep file either.")
        out.setdefault(RUN_HOME[key], {})[key] = value
    models = out.pop("models", {})
    if "vehicle" in out:
        out["vehicles"] = [out.pop("vehicle")]
    grid = {}
    for key, values in out.get("grid", {}).items():
        if key == "vehicle_model":
            grid["vehicles"] = [{"name": n, **models.get(n, {})} for n in values]
        elif key in _LABEL_PATH:
            grid[_LABEL_PATH[key]] = values
        elif key.startswith("vehicle."):
            grid[f"vehicles.0.{key[8:]}"] = values
        elif key.startswith("models."):
            raise InputError(f"[grid] {key}: a field of one of several vehicles has no "
                             "spelling in this grammar; give its values as whole tables in "
                             "[grid] vehicles.")
        else:
            grid[key] = values
    out["grid"] = grid
    order = ("bridge", "vehicles", "road", "motion", "solver", "sensor", "identification",
             "grid")
    return {k: out[k] for k in order if k in out} | {k: v for k, v in out.items()
                                                     if k not in order}


#: Where a table's keys are read, and the keys a command leaves out (refused there).
_READ_BY = {"bridge": ("scenario", "sweep", "campaign"), "vehicles": ("scenario", "sweep",
                                                                        "campaign"),
            "road": ("scenario", "sweep", "campaign"), "motion": ("scenario", "sweep",
                                                                  "campaign"),
            "solver": ("scenario", "sweep", "campaign"), "sensor": ("scenario", "sweep",
                                                                    "campaign"),
            "output": ("scenario",), "identification": ("sweep", "campaign"),
            **{t: ("campaign",) for t in _CAMPAIGN_ONLY}}
_NOT_IN = {("road", "type"): (), ("road", "tyre_envelope"): ("sweep",),
           ("road", "file"): ("sweep",), ("motion", "exit_length"): ("sweep",),
           ("solver", "rigid_bridge"): ("sweep",), ("sensor", "seed"): ("sweep", "campaign"),
           ("motion", "speed"): ("campaign",), ("motion", "acceleration"): ("campaign",),
           ("vehicles", "offset"): ("sweep", "campaign")}


def key_reference() -> str:
    """The key reference of docs/files.md (Markdown), from the schema's types and each
    key's unit and meaning, written once: on the model's dataclass field
    (`driveby.model.quantity`: the vehicles') or in `driveby.io.KEY_DOCS`."""
    from ..io import (
        CAMPAIGN_SCHEMA,
        IDENTIFICATION_SCHEMA,
        KEY_DOCS,
        SCHEMA,
        VEHICLE_SCHEMA,
        field_docs,
    )

    docs = KEY_DOCS | field_docs()

    def kind(t: Any) -> str:
        return " or ".join(x.__name__ for x in t) if isinstance(t, tuple) else t.__name__

    vehicle_keys: dict[str, Any] = {"type": str, "offset": float}
    for keys in VEHICLE_SCHEMA.values():
        vehicle_keys |= keys
    vehicle_keys["preset"] = str
    tables = {"bridge": SCHEMA["bridge"], "vehicles": vehicle_keys,
              **{t: SCHEMA[t] for t in ("road", "motion", "solver", "sensor", "output")},
              "identification": IDENTIFICATION_SCHEMA, **CAMPAIGN_SCHEMA}
    out = ["| table | key | type | unit | meaning | read by |", "|---|---|---|---|---|---|"]
    for table, keys in tables.items():
        if table == "identification":
            keys = IDENTIFICATION_SCHEMA
        for key, t in keys.items():
            unit, meaning = docs[table, key]
            if table == "identification":
                by = [k for k, v in _IDENTIFICATION_USE.items() if key in v]
            else:
                by = [c for c in _READ_BY[table] if c not in _NOT_IN.get((table, key), ())]
            name = f"[[{table}]]" if table == "vehicles" else f"[{table}]"
            out.append(f"| `{name}` | `{key}` | {kind(t)} | {unit} | {meaning} | "
                       f"{', '.join(by)} |")
    out += ["", "A sweep's grid paths that its rows carry under a short label (the column "
            "`driveby report --x` names):", "", "| grid path | row label |", "|---|---|"]
    out += [f"| `{path}` | `{label}` |" for path, label in GRID_PATHS.items()]
    return "\n".join(out) + "\n"


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise InputError(f"cannot write {v!r} ({type(v).__name__}) in a driveby file.")


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def to_toml(data: dict) -> str:
    """Tables of a driveby file as TOML text (tables, arrays of tables, inline values)."""
    lines: list[str] = []

    def table(name: str, body: dict, header: str) -> None:
        plain = {k: v for k, v in body.items() if not isinstance(v, dict)}
        subs = {k: v for k, v in body.items() if isinstance(v, dict)}
        if lines:
            lines.append("")
        lines.append(header)
        lines.extend(f"{_key(k)} = {_value(v)}" for k, v in plain.items())
        for k, v in subs.items():
            table(f"{name}.{_key(k)}", v, f"[{name}.{_key(k)}]")

    for name, body in data.items():
        if isinstance(body, list) and body and all(isinstance(x, dict) for x in body):
            for item in body:
                table(name, item, f"[[{_key(name)}]]")
        elif isinstance(body, dict):
            table(_key(name), body, f"[{_key(name)}]")
        else:
            raise InputError(f"{name}: a driveby file holds tables, got {body!r}.")
    return "\n".join(lines) + "\n"
