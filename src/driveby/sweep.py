"""Parameter sweeps: every point simulated and identified, rows written as they finish.

A sweep file (TOML) holds a base case and a grid; the sweep is the Cartesian product of
the grid's lists. Each point runs one vehicle alone and the two-vehicle pair (same
vehicle, rear at 0 and front at ``spacing``), optionally through a sensor, and identifies
the bridge frequencies three ways: the single vehicle's body acceleration ("single"), the
subtracted pair ("pair") and the single vehicle's contact-point response ("contact").
Each point reduces to one row. Points run on Dask (a local cluster by default, or an
existing scheduler); finished rows are written in parts (NetCDF, atomic), so a run that is
interrupted resumes where it stopped, and every point is recorded exactly once.

Example file (``driveby example-sweep`` prints it)::

    [bridge]
    length = 30.0
    E = 27.5e9
    I = 0.175
    mass_per_length = 1000.0
    area = 2.0
    n_elements = 20

    [vehicle]
    mass = 1000.0
    stiffness = 170e3

    [run]
    convention = "paper"
    reading = "literal"
    false_alarm = 0.01

    [grid]
    road_class = ["A", "B", "C"]
    speed = [1.0, 2.0, 4.0]
    seed = [1, 2, 3]
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import InputError

EXAMPLE = """\
# driveby sweep file: a base case and a grid (the sweep is the product of the lists).
[bridge]                 # simply supported span (SI units)
length = 30.0            # m
E = 27.5e9               # Pa
I = 0.175                # m^4
mass_per_length = 1000.0 # kg/m
area = 2.0               # m^2
n_elements = 20

[vehicle]                # sprung mass
mass = 1000.0            # kg
stiffness = 170e3        # N/m (or frequency = 2.07, Hz)
damping = 0.0            # N s/m

[run]
convention = "paper"     # road preset: "iso" or "paper"
reading = "literal"      # Eq. (3): "standard" (2 pi) or "literal"
false_alarm = 0.01       # per mode
start = "on-bridge"      # used where approach_length = 0

[grid]                   # any of: speed, vehicle_frequency, stiffness, road_class,
                         # spacing, approach_length, vehicle_damping, noise_rms,
                         # sampling_rate, seed
road_class = ["A", "B", "C"]
speed = [1.0, 2.0, 4.0]
seed = [1, 2, 3, 4, 5]
"""

GRID_KEYS = {
    "speed": float, "vehicle_frequency": float, "stiffness": float, "road_class": str,
    "spacing": float, "approach_length": float, "vehicle_damping": float, "seed": int,
    "noise_rms": float, "sampling_rate": float,
}
DEFAULTS = {"speed": 2.0, "spacing": 3.0, "approach_length": 0.0, "vehicle_damping": 0.0,
            "seed": 1, "noise_rms": 0.0, "sampling_rate": 0.0, "road_class": "A"}
BRIDGE_KEYS = {"length", "E", "I", "mass_per_length", "area", "n_elements", "damping_ratio"}
VEHICLE_KEYS = {"mass", "stiffness", "damping", "frequency"}
RUN_KEYS = {"convention", "reading", "false_alarm", "n_modes", "dt", "start"}
METHODS = ("single", "pair", "contact")


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: base sections and the grid (lists per key)."""

    bridge: dict
    vehicle: dict
    run: dict
    grid: dict = field(default_factory=dict)

    @property
    def n_modes(self) -> int:
        return int(self.run.get("n_modes", 3))

    def points(self) -> list[dict]:
        """Every grid point (dicts with every GRID_KEYS entry that applies), with an id."""
        keys = sorted(self.grid)
        out = []
        for i, combo in enumerate(itertools.product(*(self.grid[k] for k in keys))):
            p = dict(DEFAULTS) | dict(zip(keys, combo, strict=True))
            p["point"] = i
            out.append(p)
        return out


def _check_section(name: str, table: Any, allowed: set[str]) -> dict:
    if not isinstance(table, dict):
        raise InputError(f"[{name}] must be a table, got {type(table).__name__}.")
    for key in table:
        if key not in allowed:
            raise InputError(f"[{name}] has an unknown key {key!r}; accepted: {sorted(allowed)}.")
    return dict(table)


def load_spec(path) -> SweepSpec:
    """Read and validate a sweep file (errors name the key and what is expected)."""
    from ._io import read_toml

    p = Path(path)
    data = read_toml(p, "sweep file")
    return parse_spec(data)


def parse_spec(data: dict) -> SweepSpec:
    """Validate the sections of a sweep given as a dict (see the module docstring)."""
    for key in data:
        if key not in ("bridge", "vehicle", "run", "grid"):
            raise InputError(f"unknown section [{key}]; accepted: bridge, vehicle, run, grid.")
    bridge = _check_section("bridge", data.get("bridge", {}), BRIDGE_KEYS)
    vehicle = _check_section("vehicle", data.get("vehicle", {}), VEHICLE_KEYS)
    run = _check_section("run", data.get("run", {}), RUN_KEYS)
    grid_in = _check_section("grid", data.get("grid", {}), set(GRID_KEYS))
    grid = {}
    for key, values in grid_in.items():
        if not isinstance(values, list) or not values:
            raise InputError(f"[grid] {key} must be a non-empty list, got {values!r}.")
        kind = GRID_KEYS[key]
        for v in values:
            ok = isinstance(v, str) if kind is str else (
                isinstance(v, int | float) and not isinstance(v, bool))
            if not ok or (kind is int and not isinstance(v, int)):
                raise InputError(f"[grid] {key} entries must be {kind.__name__}, got {v!r}.")
        grid[key] = [kind(v) for v in values]
    if "vehicle_frequency" in grid and "stiffness" in grid:
        raise InputError("[grid] give vehicle_frequency or stiffness, not both.")
    spec = SweepSpec(bridge, vehicle, run, grid)
    # build the base objects once so that bad values fail before any point runs
    _bridge(spec)
    _vehicle(spec, dict(DEFAULTS))
    return spec


def _bridge(spec: SweepSpec):
    from .bridge import Bridge

    b = dict(length=30.0, E=27.5e9, I=0.175, mass_per_length=1000.0, area=2.0,
             n_elements=20, damping_ratio=0.0) | spec.bridge
    return Bridge.simply_supported(b["length"], b["E"], b["I"], b["mass_per_length"],
                                   b["area"], b["n_elements"], damping_ratio=b["damping_ratio"])


def _vehicle(spec: SweepSpec, point: dict):
    from .vehicles import SprungMass

    v = dict(mass=1000.0, stiffness=170e3, damping=0.0) | spec.vehicle
    mass = float(v["mass"])
    if "frequency" in v:
        v["stiffness"] = mass * (2 * np.pi * float(v["frequency"])) ** 2
    if "vehicle_frequency" in point:
        v["stiffness"] = mass * (2 * np.pi * point["vehicle_frequency"]) ** 2
    if "stiffness" in point:
        v["stiffness"] = point["stiffness"]
    damping = point.get("vehicle_damping", 0.0) or float(v.get("damping", 0.0))
    return SprungMass(mass, float(v["stiffness"]), damping)


def evaluate_point(spec: SweepSpec, point: dict) -> dict:
    """Simulate and identify one grid point; returns its row (plain values)."""
    from .contact import contact_point_acceleration
    from .identification import identify
    from .pair import PairWarning, spacing_factor, subtract_records
    from .road import RoadProfile
    from .sensor import Sensor
    from .solver import simulate

    bridge = _bridge(spec)
    car = _vehicle(spec, point)
    n = spec.n_modes
    fb = bridge.frequencies(n)
    v, s = point["speed"], point["spacing"]
    road = RoadProfile.iso8608(point["road_class"], seed=point["seed"],
                               convention=spec.run.get("convention", "iso"),
                               reading=spec.run.get("reading", "standard"))
    kw: dict = {"road": road}
    if point["approach_length"] > 0:
        kw |= {"start": "approach", "approach_length": point["approach_length"]}
    else:
        kw["start"] = spec.run.get("start", "on-bridge")
    if "dt" in spec.run:
        kw["dt"] = float(spec.run["dt"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        one = simulate(bridge, car, v, **kw)
        two = simulate(bridge, [car, car], v, offsets=[0.0, s], **kw)
    sensor = None
    if point["sampling_rate"] > 0 or point["noise_rms"] > 0:
        rate = point["sampling_rate"] or 1.0 / one.dt
        sensor = Sensor(sampling_rate=min(rate, 1.0 / one.dt), noise_rms=point["noise_rms"])
    rng = np.random.default_rng([point["seed"], point["point"]])

    def measured(res, i):
        t, a, x = res.time, res.vehicle_acceleration[i], res.contact_position[i]
        if sensor is not None:
            t2, a = sensor.record(t, a, seed=rng)
            x = np.interp(t2, t, x)
            t = t2
        return t, a, x

    row: dict = {k: point[k] for k in (*GRID_KEYS, "point") if k in point}
    row["vehicle_frequency"] = car.frequency
    row["frequency_ratio"] = car.frequency / fb[0]
    fp = float(spec.run.get("false_alarm", 0.01))
    t, a, x = measured(one, 0)
    on = (x >= 0) & (x <= bridge.length)
    records = {"single": (t[on], a[on])}
    try:
        ac = contact_point_acceleration(t, a, car)
        records["contact"] = (t[on], ac[on])
    except InputError:
        records["contact"] = None
    tr, ar, xr = measured(two, 0)
    tf, af, xf = measured(two, 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PairWarning)
        try:
            pair = subtract_records(tr, xr, ar, tf, xf, af, window=(0.0, bridge.length))
            records["pair"] = (pair.time, pair.acceleration)
        except InputError:
            records["pair"] = None
    for k, f in enumerate(spacing_factor(fb, s, v)):
        row[f"spacing_factor_{k + 1}"] = float(f)
    for method in METHODS:
        rec = records[method]
        idn = None
        if rec is not None:
            try:
                idn = identify(rec[0], rec[1], v, bridge.length, fb, car.frequency,
                               false_alarm=fp)
            except InputError:
                idn = None
        for k in range(n):
            ok = idn is not None and bool(idn.identified[k])
            row[f"{method}_identified_{k + 1}"] = int(ok)
            row[f"{method}_frequency_{k + 1}"] = float(idn.frequencies[k]) if ok else math.nan
            row[f"{method}_error_{k + 1}"] = float(idn.frequencies[k] - fb[k]) if ok else math.nan
            row[f"{method}_visibility_{k + 1}"] = (float(idn.visibility[k]) if idn is not None
                                                   else math.nan)
    return row


# ---------------------------------------------------------------------- storage
def read_rows(out_dir):
    """All rows written so far (a pandas DataFrame, one row per finished point)."""
    import pandas as pd
    import xarray as xr

    parts = sorted(Path(out_dir).glob("part-*.nc"))
    frames = []
    for part in parts:
        with xr.open_dataset(part, engine="scipy") as ds:
            frames.append(ds.to_dataframe().reset_index(drop=True))
    if not frames:
        return pd.DataFrame()
    return pd.concat(frames, ignore_index=True)


def _write_part(out_dir: Path, rows: list[dict], index: int) -> None:
    import pandas as pd
    import xarray as xr

    from ._io import atomic_path

    df = pd.DataFrame(rows)
    ds = xr.Dataset.from_dataframe(df.reset_index(drop=True))
    with atomic_path(out_dir / f"part-{index:06d}.nc") as tmp:
        ds.to_netcdf(tmp, engine="scipy")


def run_sweep(spec: SweepSpec, out_dir, *, scheduler: str | None = None, n_workers: int = 2,
              progress=None, flush_every: int = 2, limit: int | None = None) -> int:
    """Run the points not yet recorded in ``out_dir``; returns how many were run.

    ``progress(done, total)`` is called as points finish. ``limit`` stops after that many
    points (for tests and trial runs).
    """
    from distributed import Client, LocalCluster, as_completed

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep.json").write_text(_spec_json(spec))
    done_rows = read_rows(out)
    done = set(done_rows["point"].astype(int)) if len(done_rows) else set()
    todo = [p for p in spec.points() if p["point"] not in done]
    if limit is not None:
        todo = todo[:limit]
    total = len(spec.points())
    if not todo:
        return 0
    index = len(list(out.glob("part-*.nc")))
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, local_directory=str(out / ".dask"),
                               silence_logs=40)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    buffer: list[dict] = []
    finished = len(done)
    try:
        futures = [client.submit(evaluate_point, spec, p, pure=False) for p in todo]
        for fut in as_completed(futures):
            buffer.append(fut.result())
            finished += 1
            if len(buffer) >= flush_every:
                _write_part(out, buffer, index)
                index += 1
                buffer = []
            if progress:
                progress(finished, total)
        if buffer:
            _write_part(out, buffer, index)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return len(todo)


def _spec_json(spec: SweepSpec) -> str:
    import json

    return json.dumps({"bridge": spec.bridge, "vehicle": spec.vehicle, "run": spec.run,
                       "grid": spec.grid}, indent=2)


# ---------------------------------------------------------------------- statistics
def wilson_interval(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default)."""
    if trials <= 0:
        return (math.nan, math.nan)
    p = successes / trials
    den = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / den
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def identification_table(rows, by: tuple[str, str], method: str, mode: int):
    """Probability of identifying ``mode`` by ``method`` over the seeds, per cell of ``by``:
    a DataFrame with columns by + [n, k, p, low, high]."""
    import pandas as pd

    col = f"{method}_identified_{mode}"
    out = []
    for key, grp in rows.groupby(list(by)):
        k, n = int(grp[col].sum()), len(grp)
        lo, hi = wilson_interval(k, n)
        out.append(dict(zip(by, key if isinstance(key, tuple) else (key,), strict=True))
                   | {"n": n, "k": k, "p": k / n, "low": lo, "high": hi})
    return pd.DataFrame(out)
