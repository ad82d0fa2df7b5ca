"""Running a sweep: one grid point evaluated, the points run on Dask."""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...io import Record, Track
from ...validation import InputError
from .spec import GRID_KEYS, SweepSpec, base_bridge, point_sensor, point_vehicle
from .storage import mark_sweep, next_part_index, read_parts, set_aside, write_part

__all__ = ["SCHEDULER_TIMEOUT", "SEEDS_PER_TASK", "connect", "evaluate_point", "evaluate_points",
           "run_sweep", "tasks"]

#: Seconds to wait for an existing Dask scheduler to answer.
SCHEDULER_TIMEOUT = 10


def _road(point: dict, road_class: str, seed: int):
    from ...model import RoadProfile

    return RoadProfile.iso8608(road_class, seed=seed, convention=point["convention"],
                               reading=point["reading"])


def _speed(point: dict):
    """The point's speed (m/s), or a constant acceleration from it."""
    from ...model import ConstantAcceleration

    if point.get("acceleration", 0.0):
        return ConstantAcceleration(point["speed"], point["acceleration"])
    return point["speed"]


def _run_options(spec: SweepSpec, point: dict) -> dict:
    kw: dict = {}
    if point["approach_length"] > 0:
        kw |= {"start": "approach", "approach_length": point["approach_length"]}
    else:
        kw["start"] = spec.run.get("start", "on-bridge")
    if "dt" in spec.run:
        kw["dt"] = float(spec.run["dt"])
    return kw


def evaluate_point(spec: SweepSpec, point: dict) -> dict:
    """Simulate and identify one grid point on its own (two ``simulate`` calls); returns
    its row. [evaluate_points][driveby.app.sweep.run.evaluate_points] gives the same rows
    for many points at once."""
    from ...solver import simulate

    bridge = base_bridge(spec, point)
    car = point_vehicle(spec, point)
    kw = _run_options(spec, point) | {"road": _road(point, point["road_class"], point["seed"])}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        one = simulate(bridge, car, _speed(point), **kw)
        two = simulate(bridge, [car, car], _speed(point), offsets=[0.0, point["spacing"]],
                       **kw)
        trio = None
        if _connected(spec) >= 3:  # three connected vehicles (a sensor array asks for them)
            s = point["spacing"]
            run3 = simulate(bridge, [car] * 3, _speed(point), offsets=[0.0, s, 2 * s], **kw)
            trio = run3.record()
    pending = _measure(spec, point, bridge, car, one.record(), two.record(), one.dt,
                       trio=trio)
    return _identify_rows(spec, bridge, car, [pending])[0]


def _batch_key(point: dict) -> tuple:
    """Points with equal keys differ only in road class and seed: one batch."""
    return tuple(sorted((k, v) for k, v in point.items()
                        if k not in ("road_class", "seed", "point")))


def evaluate_points(spec: SweepSpec, points: list[dict], *, threads: int = 1) -> list[dict]:
    """Rows of many points, batched: points that differ only in road class and seed share
    one set-up and two ``simulate_batch`` calls (single vehicle, pair) over one smooth road
    and one reference-class road per seed. The model is linear in the road, and for one
    seed a class only scales the profile (amplitudes ~ sqrt(G_d(n0)), same phases), so

        response(class, seed) = response(smooth) + a_class (response(ref, seed) - response(smooth)),
        a_class = sqrt(G_d,class(n0) / G_d,ref(n0))

    exactly (docs/theory.md); the sensor (a linear filter, then noise) acts on the combined
    record. Rows equal ``evaluate_point``'s to round-off [`test_batched_rows_equal_point_rows`].
    ``threads``: for ``simulate_batch`` (1 in a sweep worker: the workers are the
    parallelism; numba's thread count is set per calling thread, so it is set here too).
    """
    import numba

    from ...model import ISO_GEOMETRIC_MEAN, PAPER_GD0, RoadProfile
    from ...solver import simulate_batch

    groups: dict[tuple, list[dict]] = {}
    for p in points:
        groups.setdefault(_batch_key(p), []).append(p)
    rows_by_point: dict[int, dict] = {}
    for group in groups.values():
        pending = []
        p0 = group[0]
        bridge = base_bridge(spec, p0)
        table = ISO_GEOMETRIC_MEAN if p0["convention"] == "iso" else PAPER_GD0
        # the roughest class of the group as the reference: a_class <= 1, so the smooth
        # part's round-off is never amplified
        ref_class = max({p["road_class"] for p in group}, key=lambda c: table[c])
        car = point_vehicle(spec, p0)
        seeds = sorted({p["seed"] for p in group})
        roads = [RoadProfile.smooth()] + [_road(p0, ref_class, s) for s in seeds]
        kw = _run_options(spec, p0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]
            one = simulate_batch(bridge, car, _speed(p0), roads=roads, threads=threads, **kw)
            two = simulate_batch(bridge, [car, car], _speed(p0), offsets=[0.0, p0["spacing"]],
                                 roads=roads, threads=threads, **kw)
            batches = [one, two]
            if _connected(spec) >= 3:  # three connected vehicles (a sensor array's)
                s = p0["spacing"]
                batches.append(simulate_batch(bridge, [car] * 3, _speed(p0),
                                              offsets=[0.0, s, 2 * s], roads=roads,
                                              threads=threads, **kw))
        # the sensor's filter and sampling are linear too: applied once per road (smooth
        # and one per seed), combined per class like the raw histories; noise per point
        sensor = point_sensor(spec, p0, one.dt)
        sampled = []
        for batch in batches:
            acc = batch.vehicle_acceleration
            if acc is None:  # kept by default
                raise RuntimeError("simulate_batch kept no accelerations")
            if sensor is None:
                sampled.append((batch.time, acc, batch.front_contact_x))
            else:
                t2, acc2 = sensor.sample(batch.time, acc)
                x2 = np.stack([np.interp(t2, batch.time, x) for x in batch.front_contact_x])
                sampled.append((t2, acc2, x2))
        for p in group:
            k = 1 + seeds.index(p["seed"])
            a = float(np.sqrt(table[p["road_class"]] / table[ref_class]))
            single, pair, *trio = (Record(t, acc[0] + a * (acc[k] - acc[0]), x)
                                   for t, acc, x in sampled)
            pending.append(_measure(spec, p, bridge, car, single, pair, one.dt,
                                    sampled=sensor is not None,
                                    trio=trio[0] if trio else None))
        for p, row in zip(group, _identify_rows(spec, bridge, car, pending), strict=True):
            rows_by_point[p["point"]] = row
    return [rows_by_point[p["point"]] for p in points]


@dataclass(frozen=True)
class _Measured:
    """A point's row before identification: its columns so far, the record of each method
    (time (s), acceleration (m/s^2)) or the reason there is none, and the coupled
    frequencies each method should find (Hz): (3, n_modes) per method, the average over the
    crossing and the lowest and highest during it."""

    point: dict
    row: dict
    records: dict
    coupled: dict


def _measure(spec: SweepSpec, point: dict, bridge, car, one: Record, two: Record, dt: float,
             sampled: bool = False, trio: Record | None = None) -> _Measured:
    """Measure (sensor) and subtract: the records of one point, ready to identify.

    ``one``, ``two``: the single vehicle's and the pair's body accelerations and front-contact
    x; ``dt`` the simulation's time step (s); ``sampled``: the records are through the
    point's sensor filter and sampling already (its noise not yet added); ``trio``: three
    connected vehicles' (for the ``"residuals"`` record; their noise drawn after the
    others')."""
    from ...analysis import Measurement, method_named, methods, sensor_arrays, spacing_factor

    n = spec.n_modes
    fb = bridge.frequencies(n)
    v, s = point["speed"], point["spacing"]
    sensor = point_sensor(spec, point, dt)
    rng = np.random.default_rng([point["seed"], point["point"]])

    def measured(res: Record, i):
        # a run's records always carry the front contact's x (Record.position)
        t, a, x = res.track(i)
        x = np.asarray(x)
        if sensor is None:
            return Track(t, a, x)
        if sampled:  # filtered and sampled already: the noise, from the point's seed
            return Track(t, a + sensor.noise(t.size, rng), x)
        t2, a = sensor.record(t, a, seed=rng)
        return Track(t2, a, np.interp(t2, t, x))

    row: dict = {k: point[k] for k in (*GRID_KEYS, *spec.grid, "point") if k in point}
    f_v = float(car.frequencies()[0])  # the lowest (body bounce) frequency of any vehicle
    row["vehicle_frequency"] = f_v
    row["frequency_ratio"] = f_v / fb[0]
    # the noise of each record drawn in this order: single, rear, front (then the three
    # connected vehicles' where a sensor array reads them)
    alone, pair = measured(one, 0), (measured(two, 0), measured(two, 1))
    tracks = tuple(measured(trio, i) for i in range(3)) if trio is not None else ()
    crossing = Measurement(alone, pair, car, bridge.length, tracks)
    # each method's record and each sensor array's the estimators read, or the reason
    # why there is none
    records: dict[str, tuple | str] = {}
    wanted = _estimator_records(spec)
    makers = [(m.name, m.record) for m in methods()]
    makers += [(a.name, a.make) for a in sensor_arrays() if a.name in wanted]
    for name, make in makers:
        try:
            records[name] = make(crossing)
        except InputError as exc:
            records[name] = str(exc)
    for k, f in enumerate(spacing_factor(fb, s, v)):
        row[f"spacing_factor_{k + 1}"] = float(f)
    # what the methods should find, each its own prediction for its vehicles of the
    # sweep's convoy (identical vehicles s apart; docs/identification.md); the rows keep the
    # vehicle's alone and the pair's coupled frequencies averaged over the crossing
    fleet, offsets = (car,) * 3, (0.0, s, 2.0 * s)
    coupled = {m.name: m.prediction(bridge, fleet, offsets, n) for m in methods()}
    alone_f = method_named("single").prediction(bridge, fleet, offsets, n)
    pair_f = method_named("pair").prediction(bridge, fleet, offsets, n)
    for k in range(n):
        row[f"coupled_frequency_{k + 1}"] = float(alone_f[0, k])
        row[f"pair_coupled_frequency_{k + 1}"] = float(pair_f[0, k])
    return _Measured(point, row, records, coupled)


def _identify_rows(spec: SweepSpec, bridge, car, measured: list[_Measured]) -> list[dict]:
    """Identify every record of ``measured`` (points of one vehicle and bridge) three ways,
    records on one time base at one speed stacked into one ``identify_batch`` call; returns
    the finished rows. A batch that cannot be identified (an ``InputError``) is identified
    record by record, so each row carries its own reason."""
    from ...analysis import accepted, identify, identify_batch, methods, outcome, records_per_stack

    n = spec.n_modes
    fb = bridge.frequencies(n)
    f_v = float(car.frequencies()[0])
    from ...analysis import FALSE_ALARM

    fp = float(spec.run.get("false_alarm", FALSE_ALARM))
    stacks: dict[tuple, list[tuple[int, str]]] = {}
    # per record its mode rows (Identification.mode_rows) or a status string; the
    # identifications themselves (each with its spectrum) are not kept
    found: dict[tuple[int, str], list | str] = {}
    names = [mt.name for mt in methods()]
    for i, m in enumerate(measured):
        for method in names:
            rec = m.records[method]
            if isinstance(rec, str):
                found[i, method] = rec
            else:
                key = (float(m.point["speed"]), rec[0].size, rec[0].tobytes())
                stacks.setdefault(key, []).append((i, method))
    for (v, _, _), members in stacks.items():
        t = measured[members[0][0]].records[members[0][1]][0]
        args = (v, bridge.length, fb, f_v)
        try:
            # a stack's worth at a time, its identifications (and spectra) dropped at once
            per = records_per_stack(t.size)
            for k in range(0, len(members), per):
                part = members[k:k + per]
                idns = identify_batch(t, [measured[i].records[mt][1] for i, mt in part],
                                      *args, false_alarm=fp)
                found.update((m, idn.mode_rows()) for m, idn in zip(part, idns, strict=True))
        except InputError:
            for i, mt in members:
                try:
                    found[i, mt] = identify(t, measured[i].records[mt][1], *args,
                                              false_alarm=fp).mode_rows()
                except InputError as exc:  # recorded with its reason, not as "not identified"
                    found[i, mt] = f"identification: {exc}"
    rows = []
    for i, m in enumerate(measured):
        row = dict(m.row)
        for decl in methods():
            got = found[i, decl.name]
            row[decl.column("status")] = got if isinstance(got, str) else "ok"
            modes = [None] * n if isinstance(got, str) else got
            rec = m.records[decl.name]
            duration = rec[0][-1] - rec[0][0] if not isinstance(rec, str) else math.nan
            mean, low, high = m.coupled[decl.name]
            low, high = accepted(duration, low, high)
            for k, md in enumerate(modes):
                detected = md is not None and md["identified"]
                f_k = md["frequency_hz"] if md is not None and detected else math.nan
                f_c = mean[k]
                result = outcome(md is not None, detected, f_k, low[k], high[k])
                col = functools.partial(decl.column, mode=k + 1)
                row[col("outcome")] = result
                row[col("identified")] = int(result == "identified")
                row[col("misidentified")] = int(result == "misidentified")
                row[col("detected")] = int(detected)
                row[col("frequency")] = f_k
                row[col("error")] = f_k - fb[k]
                row[col("coupled_error")] = f_k - f_c
                row[col("accepted_low")] = float(low[k])
                row[col("accepted_high")] = float(high[k])
                row[col("visibility")] = md["visibility_db"] if md is not None else math.nan
        _estimate(spec, bridge, car, m, row)
        rows.append(row)
    return rows


def _estimator_records(spec: SweepSpec) -> set[str]:
    """The records the sweep's estimators use."""
    from ...analysis import estimators

    wanted = spec.run.get("estimators", [])
    return {e.record for e in estimators() if e.name in wanted}


def _connected(spec: SweepSpec) -> int:
    """How many connected vehicles a point drives: the pair's two, or more where a sensor
    array the estimators read asks for them (`driveby.analysis.sensor_arrays`)."""
    from ...analysis import sensor_arrays

    wanted = _estimator_records(spec)
    return max([2, *(a.vehicles for a in sensor_arrays() if a.name in wanted)])


def _estimate(spec: SweepSpec, bridge, car, m: _Measured, row: dict) -> None:
    """The columns of the estimators the sweep runs (``[run] estimators``), each on its
    method's record; a record that is missing or an estimate that cannot be made leaves
    NaN and the reason in ``{name}_status``."""
    from ...analysis import EstimateInput, estimators

    wanted = spec.run.get("estimators", [])
    n = spec.n_modes
    for est in estimators():
        if est.name not in wanted:
            continue
        rec = m.records.get(est.record, f"no {est.record!r} record")
        values: dict = {}
        if isinstance(rec, str):
            status = rec
        else:
            try:
                values = est.estimate(EstimateInput(
                    rec[0], rec[1], float(m.point["speed"]), bridge, car, n,
                    rec[2] if len(rec) > 2 else None))
                status = "ok"
            except InputError as exc:
                status = f"{est.name}: {exc}"
        row[est.column("status")] = status
        for q, _, _ in est.quantities:
            got = np.asarray(values.get(q, np.full(n, np.nan)), dtype=float)
            for k in range(n):
                row[est.column(q, k + 1)] = float(got[k])


def _single_threaded_worker() -> None:
    """One BLAS and one numba thread in a sweep worker: the workers are the parallelism;
    OpenBLAS's spinning threads per worker process oversubscribe the cores (they showed as
    system time)."""
    import numba
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)
    numba.set_num_threads(1)
    _keep_freed_memory()


def _keep_freed_memory() -> None:
    """glibc only: fixed mmap and trim thresholds of 32 and 256 MiB, so that arrays of a few
    megabytes are reused from the heap instead of mapped and faulted in anew (a worker
    started with MALLOC_TRIM_THRESHOLD_ set has lost glibc's dynamic threshold; see
    ``run_sweep``). A no-op where glibc's mallopt is not available."""
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    if not name:
        return
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return
    m_trim_threshold, m_mmap_threshold = -1, -3  # glibc's malloc.h
    mallopt(m_mmap_threshold, 32 * 2**20)
    mallopt(m_trim_threshold, 256 * 2**20)


class _SingleThreadedPlugin:
    """A Dask worker plugin applying ``_single_threaded_worker`` to every worker, those
    joining later included."""

    name = "driveby-single-threaded"

    def setup(self, worker) -> None:
        _single_threaded_worker()


#: Most seeds in one task (with every road class of those seeds): bounds a task's memory
#: (a simulate_batch of 1 + SEEDS_PER_TASK roads) and the work lost to an interruption.
SEEDS_PER_TASK = 48


def tasks(points: list[dict], n_workers: int = 1) -> list[list[dict]]:
    """Split points into tasks of batchable points (same keys but road class and seed), at
    most ``SEEDS_PER_TASK`` seeds each, and into at least ``n_workers`` tasks where the
    seeds allow it."""
    groups: dict[tuple, list[dict]] = {}
    for p in points:
        groups.setdefault(_batch_key(p), []).append(p)
    per = SEEDS_PER_TASK
    while True:
        out = []
        for group in groups.values():
            seeds = sorted({p["seed"] for p in group})
            for i in range(0, len(seeds), per):
                chunk = set(seeds[i:i + per])
                out.append([p for p in group if p["seed"] in chunk])
        if len(out) >= n_workers or per == 1:
            return out
        per = max(1, per // 2)


@contextmanager
def connect(scheduler: str | None = None, n_workers: int = 2):
    """A Dask client for a sweep: a local cluster of ``n_workers`` single-threaded worker
    processes (their scratch space in the system's temporary directory, removed at the
    end), or the scheduler at ``scheduler`` (refused in one line if none answers within
    `SCHEDULER_TIMEOUT` seconds, whatever is listening there)."""
    import tempfile

    from distributed import Client, LocalCluster

    if scheduler is None:
        import dask

        # Dask's nannies start workers with MALLOC_TRIM_THRESHOLD_ set (64 KiB). Setting it
        # at all switches off glibc's dynamic mmap threshold, so every array above 128 KiB
        # is mmapped and unmapped again and its pages faulted in anew: a sweep task's
        # arrays of megabytes made most of a worker's time system time (1.6 million page
        # faults for 48 points, against 10 000 in one process). Without it, glibc's
        # defaults keep the memory in the process.
        environ = {k: v for k, v in
                   dask.config.get("distributed.nanny.pre-spawn-environ", {}).items()
                   if k != "MALLOC_TRIM_THRESHOLD_"}
        # the scheduler's HTTP server on a free local port: with dashboard_address=None it
        # still binds 8787, and a second sweep on the machine warns that the port is taken
        with tempfile.TemporaryDirectory(prefix="driveby-dask-") as scratch, \
                dask.config.set({"distributed.nanny.pre-spawn-environ": environ}), \
                LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                             dashboard_address="127.0.0.1:0", local_directory=scratch,
                             silence_logs=logging.CRITICAL) as cluster, \
                Client(cluster) as client:
            _register_plugin(client)
            yield client
        return
    client = _remote_client(scheduler)
    try:
        _register_plugin(client)
        yield client
    finally:
        client.close()


def _remote_client(scheduler: str):
    import asyncio

    from distributed import Client
    from distributed.comm import connect

    def failed(why: str) -> InputError:
        return InputError(f"--scheduler {scheduler!r}: no Dask scheduler answered within "
                          f"{SCHEDULER_TIMEOUT} s ({why}); start one with `dask scheduler` or "
                          "leave --scheduler out for a local cluster.")

    async def identity():
        # Client(timeout=...) bounds the connection, not the handshake with something that
        # is not a scheduler (an HTTP server keeps the socket open and never answers): ask
        # for its identity first, every step under one deadline
        comm = await connect(scheduler, timeout=SCHEDULER_TIMEOUT)
        try:
            await comm.write({"op": "identity"})
            return await comm.read()
        finally:
            await comm.close()

    try:
        who = asyncio.run(asyncio.wait_for(identity(), SCHEDULER_TIMEOUT))
    except TimeoutError:
        raise failed("no answer") from None
    except (OSError, ValueError, TypeError) as exc:
        raise failed(type(exc).__name__) from None
    except Exception as exc:  # whatever the other end sent, it is not a scheduler's answer
        raise failed(type(exc).__name__) from None
    if not isinstance(who, dict) or who.get("type") != "Scheduler":
        raise failed("the other end is not a Dask scheduler")
    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise failed(type(exc).__name__) from None


def _register_plugin(client) -> None:
    from distributed.diagnostics.plugin import WorkerPlugin

    class _Plugin(_SingleThreadedPlugin, WorkerPlugin):
        pass

    client.register_plugin(_Plugin())


def run_sweep(spec: SweepSpec, out_dir, *, scheduler: str | None = None, n_workers: int = 2,
              progress=None, limit: int | None = None, notice=None, client=None) -> int:
    """Run the points not yet recorded in ``out_dir``; returns how many were run.

    The points run as [tasks][driveby.app.sweep.run.tasks] of batched points
    ([evaluate_points][driveby.app.sweep.run.evaluate_points]); each finished task is
    one part on disk, so an interrupted sweep resumes per task. The directory is locked
    for the run: another run into it is refused. ``progress(done, total)`` is called as
    tasks finish. ``limit`` stops after that many points (for tests and trial runs).
    ``notice(message)`` is told of parts that are not used (unreadable, damaged, of another
    sweep, duplicates: see [driveby.app.sweep.storage][]), which are set aside and whose
    points are run again. ``client``: a Dask client to use (from
    [connect][driveby.app.sweep.run.connect]); without one, ``scheduler`` and
    ``n_workers`` make one.
    """
    from distributed import as_completed

    from ..manifest import locked

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with locked(out, "--out"):
        sid = mark_sweep(out, spec)
        points = spec.points()
        done_rows, bad = read_parts(out, expected_id=sid, n_points=len(points))
        for part in bad:
            dest = set_aside(part)
            if notice is not None:
                notice(f"sweep part {part.path.name} {part.reason}; set aside as {dest.name}, "
                       "its points run again.")
        done = set(done_rows["point"].astype(int)) if len(done_rows) else set()
        if progress:  # a resumed sweep starts from what it holds
            progress(len(done), len(points))
        todo = [p for p in points if p["point"] not in done]
        if limit is not None:
            todo = todo[:limit]
        if not todo:
            return 0
        index = next_part_index(out)
        finished = len(done)
        with contextlib.ExitStack() as stack:
            if client is None:
                client = stack.enter_context(connect(scheduler, n_workers))
            futures = [client.submit(evaluate_points, spec, chunk, pure=False)
                       for chunk in tasks(todo, n_workers)]
            for fut in as_completed(futures):
                rows = fut.result()
                write_part(out, rows, index, sweep=sid)
                index += 1
                finished += len(rows)
                if progress:
                    progress(finished, len(points))
    return len(todo)
