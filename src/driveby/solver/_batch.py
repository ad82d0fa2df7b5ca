"""Monte Carlo over road profiles: many roads, one bridge, one convoy, one speed.

Every matrix, shape function and contact solve is shared; only the road under the
contacts differs, so the realizations are integrated together as multiple right-hand
sides (`driveby.solver._batch_kernel`), split across the machine's cores. Roads are
evaluated a chunk at a time (threads) and their evaluation grids freed again, so memory
stays bounded by what is kept.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from ..model._kinematics import SpeedProfile
from ..model._newmark import AVERAGE_ACCELERATION, Newmark
from ..model._road import RoadProfile
from ..model._traffic import TrafficVehicle
from ..model._vehicles import GRAVITY, Vehicle, convoy
from ..validation import InputError, positive_int
from ._response import BatchResult
from ._system import (
    DEFAULT_MEMORY_LIMIT,
    DEFAULT_TIME_LIMIT,
    RunOptions,
    Start,
    assemble,
    modal_basis,
)
from ._threads import single_threaded_blas

#: Use the modal batch kernel where it applies (`modal_basis`); a switch for tests.
MODAL = True

__all__ = ["KEEPABLE", "simulate_batch"]

KEEPABLE = ("vehicle_acceleration", "vehicle_displacement")


def simulate_batch(bridge, vehicles: Vehicle | Sequence[Vehicle],
                   speed: float | SpeedProfile, offsets: Sequence[float] | None = None,
                   roads: Sequence[RoadProfile] = (), *,
                   start: Start = "on-bridge", approach_length: float = 0.0,
                   exit_length: float = 0.0, dt: float | None = None,
                   rigid_bridge: bool = False, gravity: float = GRAVITY,
                   newmark: Newmark = AVERAGE_ACCELERATION, n_modes: int = 3,
                   keep: Sequence[str] = ("vehicle_acceleration",),
                   reduce: Callable[[BatchResult], Any] | None = None,
                   traffic: TrafficVehicle | Sequence[TrafficVehicle] | None = None,
                   chunk_size: int = 128, threads: int | None = None,
                   memory_limit: float = DEFAULT_MEMORY_LIMIT,
                   time_limit: float = DEFAULT_TIME_LIMIT) -> BatchResult:
    """[simulate][driveby.simulate] for a list of roads, integrated together.

    Parameters
    ----------
    bridge, vehicles, speed, offsets
        As for [simulate][driveby.simulate].
    roads : sequence of RoadProfile
        The realizations (at least one).
    start, approach_length, exit_length, dt, rigid_bridge, gravity, newmark, n_modes
        As for [simulate][driveby.simulate] (one [RunOptions][driveby.RunOptions]).
    traffic
        As for [simulate][driveby.simulate]: the same traffic on every road (its vehicles
        on their lane roads, or on each realization's road where they have none).
    keep : sequence of {"vehicle_acceleration", "vehicle_displacement"}
        Arrays kept for all realizations ((n_roads, n_vehicles, nt) each); keep nothing and
        pass ``reduce`` to stream.
    reduce : callable, optional
        Called with each chunk as it finishes, a [BatchResult][driveby.BatchResult] of
        its roads (``first_road`` the index of the first, ``n_roads`` how many, both
        body histories); its returns are collected in ``BatchResult.reduced``.
    chunk_size : int
        Realizations integrated (and roads evaluated) at a time.
    threads : int, optional
        Threads for the integration and road evaluation (default: all cores).
    memory_limit : float
        Bytes the batch may allocate (default 4 GB): checked before anything is allocated.
    time_limit : float
        Seconds the batch may be estimated to take (default 3600), checked before it starts.

    Returns
    -------
    BatchResult

    Raises
    ------
    InputError
        A bad input, named.

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 10)
    >>> roads = [db.RoadProfile.iso8608("A", seed=s) for s in range(3)]
    >>> batch = db.simulate_batch(bridge, db.SprungMass(1000.0, 170e3), 10.0, roads=roads)
    >>> batch.vehicle_acceleration.shape[:2]
    (3, 1)
    """
    from . import _batch_kernel, _modal_kernel

    try:
        roads = list(roads)
    except TypeError:
        raise InputError(f"`roads` must be a sequence of RoadProfile, got "
                         f"{type(roads).__name__}.") from None
    if not roads:
        raise InputError("`roads` must hold at least one RoadProfile.")
    for name in keep:
        if name not in KEEPABLE:
            raise InputError(f"`keep` entries must be among {KEEPABLE}, got {name!r}.")
    chunk = positive_int("chunk_size", chunk_size)
    n_threads = positive_int("threads", threads) if threads is not None else (os.cpu_count() or 1)
    options = RunOptions(start=start, approach_length=approach_length, exit_length=exit_length,
                         dt=dt, rigid_bridge=rigid_bridge, gravity=gravity, newmark=newmark,
                         n_modes=n_modes, memory_limit=memory_limit,
                         time_limit=time_limit)
    n_vehicles = len(convoy(vehicles))
    with single_threaded_blas():
        system = assemble(bridge, vehicles, speed, offsets, roads, options,
                          kept=len(keep) * n_vehicles, traffic=traffic)
    if len(roads) == 1:  # one road: the single-road kernel (faster than a column of one)
        return _one_road(system, roads[0], keep, reduce)
    nt, nc = system.time.size, system.contact_vehicle.size
    modes = modal_basis(system) if MODAL else None  # the modal kernel where it applies
    serial: Any
    parallel: Any
    if modes is None:
        bridge_args: tuple = ()
        serial, parallel = _batch_kernel.integrate_serial, _batch_kernel.integrate_batch
    else:
        bridge_args = modes[:3]  # Phi, diag(Phi^T A_b Phi), diag(Phi^T C_b Phi)
        serial, parallel = _modal_kernel.integrate_modal_serial, _modal_kernel.integrate_modal
    body = system.body_dofs
    n_veh = len(system.vehicles)
    kept = {name: np.empty((len(roads), n_veh, nt)) for name in keep}
    reduced: list = []
    pool = ThreadPoolExecutor(max_workers=n_threads)

    # the slope r' enters only through the tyre dashpots (c_j v r'): without any, it is
    # not evaluated (zeros give the same numbers: c_j r' = 0 either way)
    orders = (0, 1) if np.any(system.matrices.cc != 0.0) else (0,)

    def evaluate(part: list[RoadProfile]) -> list:
        # the roads' local grids stacked (one chirp-z call per wavenumber grid), freed again
        # with each call: memory stays bounded
        return system.roads_under(part, orders)

    try:
        for lo in range(0, len(roads), chunk):
            part = roads[lo:lo + chunk]
            n = len(part)
            rr = np.empty((n, nc, nt))
            rp = np.empty((n, nc, nt)) if len(orders) == 2 else np.zeros((n, nc, nt))
            pieces = [part[i::n_threads] for i in range(min(n_threads, n))]
            for i, values in enumerate(pool.map(evaluate, pieces)):
                for k, derivs in zip(range(i, n, n_threads), values, strict=True):
                    rr[k] = derivs[0]
                    if len(orders) == 2:
                        rp[k] = derivs[1]
            with single_threaded_blas():
                u0, ud0, udd0 = system.initial_state(rr[:, :, 0], rp[:, :, 0])
            # without ``reduce`` (which could alter what it is handed) the kernel writes
            # straight into the kept arrays (no copy), and records nothing else
            direct = reduce is None
            acc, disp = (
                kept[name][lo:lo + n] if direct and name in kept
                else np.empty((n, n_veh, 0 if direct else nt))
                for name in KEEPABLE)
            if modes is not None:
                nb = system.n_bridge_dof
                for state in (u0, ud0, udd0):  # bridge rows into modal coordinates
                    state[:, :nb] = state[:, :nb] @ modes[3].T
            args = (system.matrices, *bridge_args, rr, rp, u0, ud0, udd0, body, acc, disp)
            if min(n_threads, n) == 1:
                serial(*args, *(() if modes is None else (np.zeros((0, 0)), np.zeros((3, 0, 0)),
                                                           np.zeros((6, 0, 0)), 0, nt)))
            else:
                parallel(*args, min(n_threads, n))
            for name, hist in (("vehicle acceleration", acc), ("vehicle displacement", disp)):
                if hist.size and not np.isfinite(hist).all():
                    ok = np.isfinite(hist).reshape(n, -1).all(axis=1)
                    raise InputError(f"the run overflowed: the {name} of road "
                                     f"{lo + int(np.argmin(ok))} is not "
                                     "finite; check the vehicles' and roads' parameters (a "
                                     "stiffness or damping far beyond a vehicle's, an "
                                     "elevation far beyond a road's).")
            if not direct and "vehicle_acceleration" in kept:
                kept["vehicle_acceleration"][lo:lo + n] = acc
            if not direct and "vehicle_displacement" in kept:
                kept["vehicle_displacement"][lo:lo + n] = disp
            if reduce is not None:
                reduced.append(reduce(BatchResult(
                    time=system.time, dt=system.dt, time_step_rule=system.time_step_rule,
                    bridge_length=system.bridge.length, contact_vehicle=system.contact_vehicle,
                    contact_x=system.contact_x, vehicle_acceleration=acc,
                    vehicle_displacement=disp, reduced=[], n_roads=n, first_road=lo)))
    finally:
        pool.shutdown()
    return BatchResult(
        time=system.time, dt=system.dt, time_step_rule=system.time_step_rule,
        bridge_length=system.bridge.length, contact_vehicle=system.contact_vehicle,
        contact_x=system.contact_x,
        vehicle_acceleration=kept.get("vehicle_acceleration"),
        vehicle_displacement=kept.get("vehicle_displacement"), reduced=reduced,
        n_roads=len(roads),
    )


def _one_road(system, road: RoadProfile, keep: Sequence[str],
              reduce: Callable[[BatchResult], Any] | None) -> BatchResult:
    """A batch of one road, integrated by `run` (the single-road kernel: measured faster
    than the column kernels for one column, and the same numbers to round-off)."""
    from ._simulate import run

    try:
        res = run(system, road, store_bridge=False)
    except InputError as exc:  # name the road as a batch does ("the ... of road 0 is not finite")
        message = str(exc)
        if "overflowed" not in message:
            raise
        raise InputError(message.replace(" is not finite", " of road 0 is not finite", 1)) from None
    hist: dict[str, Any] = {"vehicle_acceleration": res.vehicle_acceleration[None],
                            "vehicle_displacement": res.vehicle_displacement[None]}
    common: dict[str, Any] = dict(time=system.time, dt=system.dt, time_step_rule=system.time_step_rule,
                  bridge_length=system.bridge.length, contact_vehicle=system.contact_vehicle,
                  contact_x=system.contact_x)
    reduced = [] if reduce is None else [reduce(BatchResult(**common, **hist, reduced=[],
                                                            n_roads=1))]
    return BatchResult(**common, vehicle_acceleration=hist["vehicle_acceleration"]
                       if "vehicle_acceleration" in keep else None,
                       vehicle_displacement=hist["vehicle_displacement"]
                       if "vehicle_displacement" in keep else None,
                       reduced=reduced, n_roads=1)
