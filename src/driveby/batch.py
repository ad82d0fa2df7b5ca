"""Monte Carlo over road profiles: many roads, one bridge, one convoy, one speed.

Every matrix, shape function and contact solve is shared; only the road under the
contacts differs, so the realizations are integrated together as multiple right-hand
sides (:mod:`driveby._batch_kernel`), split across the machine's cores. Roads are
evaluated a chunk at a time (threads) and their evaluation grids freed again, so memory
stays bounded by what is kept.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._validation import InputError, positive_int
from .newmark import AVERAGE_ACCELERATION
from .road import RoadProfile
from .solver import TimeStepRule, _prepare
from .vehicles import GRAVITY

KEEPABLE = ("vehicle_acceleration", "vehicle_displacement")


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Histories of many realizations (leading axis: road).

    Attributes
    ----------
    time : ndarray
        (nt,) s.
    contact_position : ndarray
        (n_vehicles, nt) front-contact x of each vehicle (m), the same for every road.
    vehicle_acceleration : ndarray or None
        (n_roads, n_vehicles, nt) body acceleration (m/s^2), if kept.
    vehicle_displacement : ndarray or None
        (n_roads, n_vehicles, nt) body displacement (m), if kept.
    reduced : list
        What ``reduce`` returned for each chunk, in order (empty without ``reduce``).
    """

    time: np.ndarray
    contact_position: np.ndarray
    vehicle_acceleration: np.ndarray | None
    vehicle_displacement: np.ndarray | None
    reduced: list
    dt: float
    time_step_rule: TimeStepRule
    n_roads: int
    bridge_length: float

    def on_bridge(self, i: int = 0) -> np.ndarray:
        """(nt,) True while vehicle ``i``'s front contact is on the bridge."""
        x = self.contact_position[i]
        return (x >= 0.0) & (x <= self.bridge_length + 1e-12)


@dataclass(frozen=True, eq=False)
class BatchChunk:
    """One chunk of realizations, as handed to ``reduce``: roads ``start`` to
    ``start + n - 1`` and their (n, n_vehicles, nt) body accelerations and displacements."""

    start: int
    time: np.ndarray
    contact_position: np.ndarray
    vehicle_acceleration: np.ndarray
    vehicle_displacement: np.ndarray


def simulate_batch(bridge, vehicles, speed, offsets=None, roads: Sequence[RoadProfile] = (), *,
                   start: str = "on-bridge", approach_length: float = 0.0,
                   exit_length: float = 0.0, dt: float | None = None,
                   rigid_bridge: bool = False, gravity: float = GRAVITY,
                   newmark=AVERAGE_ACCELERATION, n_modes: int = 3,
                   keep: Sequence[str] = ("vehicle_acceleration",),
                   reduce: Callable[[BatchChunk], Any] | None = None,
                   chunk_size: int = 128, threads: int | None = None) -> BatchResult:
    """:func:`driveby.simulate` for a list of roads, integrated together.

    Parameters are those of :func:`driveby.simulate`, with ``roads`` (a sequence of
    RoadProfile) instead of ``road``, and:

    keep : sequence of {"vehicle_acceleration", "vehicle_displacement"}
        Arrays kept for all realizations ((n_roads, n_vehicles, nt) each); keep nothing and
        pass ``reduce`` to stream.
    reduce : callable, optional
        Called with each :class:`BatchChunk` as it finishes; its returns are collected in
        ``BatchResult.reduced``.
    chunk_size : int
        Realizations integrated (and roads evaluated) at a time.
    threads : int, optional
        Threads for the integration and road evaluation (default: all cores).
    """
    from . import _batch_kernel

    roads = list(roads)
    if not roads:
        raise InputError("`roads` must hold at least one RoadProfile.")
    for name in keep:
        if name not in KEEPABLE:
            raise InputError(f"`keep` entries must be among {KEEPABLE}, got {name!r}.")
    chunk = positive_int("chunk_size", chunk_size)
    n_threads = positive_int("threads", threads) if threads is not None else (os.cpu_count() or 1)
    md = _prepare(bridge, vehicles, speed, offsets, roads, start=start,
                  approach_length=approach_length, exit_length=exit_length, dt=dt,
                  rigid_bridge=rigid_bridge, gravity=gravity, newmark=newmark, n_modes=n_modes)
    nt, nc = md.time.size, md.owner.size
    ntot = md.nb + md.mv.shape[0]
    body = np.array([md.start_dof[i] + v.body_dof for i, v in enumerate(md.fleet)])
    n_veh = len(md.fleet)
    front = np.array([int(np.flatnonzero(md.owner == i)[0]) for i in range(n_veh)])
    kept = {name: np.zeros((len(roads), n_veh, nt)) for name in keep}
    reduced: list = []
    pool = ThreadPoolExecutor(max_workers=n_threads)

    def evaluate(road: RoadProfile):
        fresh = road._grid is not None and not road._grid.s
        r, rp = road.derivatives(md.xc, (0, 1))
        if fresh:
            road._grid.s.clear()  # free the grid: memory stays bounded
        return r, rp

    try:
        for lo in range(0, len(roads), chunk):
            part = roads[lo:lo + chunk]
            n = len(part)
            rr = np.empty((n, nc, nt))
            rp = np.empty((n, nc, nt))
            for k, (r, d) in enumerate(pool.map(evaluate, part)):
                rr[k], rp[k] = r, d
            u0, ud0, udd0 = (np.empty((n, ntot)) for _ in range(3))
            for k in range(n):
                u0[k], ud0[k], udd0[k] = md.initial_state(rr[k, :, 0], rp[k, :, 0])
            acc = np.empty((n, n_veh, nt))
            disp = np.empty((n, n_veh, nt))
            _batch_kernel.integrate_batch(
                md.coef, md.chol, md.mband, md.cband, md.edofs, md.elem, md.nw, md.ns, md.mv,
                md.cv, md.avv_inv, md.att, md.z, md.dmat, md.kc, md.cc, md.wc, md.vel, rr, rp,
                u0, ud0, udd0, body, acc, disp, min(n_threads, n))
            if "vehicle_acceleration" in kept:
                kept["vehicle_acceleration"][lo:lo + n] = acc
            if "vehicle_displacement" in kept:
                kept["vehicle_displacement"][lo:lo + n] = disp
            if reduce is not None:
                reduced.append(reduce(BatchChunk(lo, md.time, md.xc[front], acc, disp)))
    finally:
        pool.shutdown()
    return BatchResult(
        time=md.time, contact_position=md.xc[front],
        vehicle_acceleration=kept.get("vehicle_acceleration"),
        vehicle_displacement=kept.get("vehicle_displacement"), reduced=reduced, dt=md.dt,
        time_step_rule=md.rule, n_roads=len(roads), bridge_length=bridge.length,
    )
