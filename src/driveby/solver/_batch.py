"""Monte Carlo over road profiles: many roads, one bridge, one convoy, one speed.

Every matrix, shape function and contact solve is shared; only the road under the
contacts differs, so the realizations are integrated together as multiple right-hand
sides (`driveby.solver._batch_kernel`), split across the machine's cores. Realizations
may also differ in the bridge's stiffness by a uniform factor (``stiffness_factors``: E
changed with temperature): such bridges share their modes, so in the bridge's modal
coordinates each realization has its own diagonal stiffness and damping and its own
small coupling matrix, and everything else stays shared (`driveby.solver._modal_kernel`).
A batch may integrate the bridge on its lowest modes only (``bridge_modes``: a modal
truncation, docs/verification.md "Modal truncation"). Roads are
evaluated a chunk at a time (threads) and their evaluation grids freed again, so memory
stays bounded by what is kept.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import fields
from typing import Any

import numpy as np

from ..io import KEEPABLE as io_keepable
from ..model import (
    AVERAGE_ACCELERATION,
    GRAVITY,
    Bridge,
    Newmark,
    RoadProfile,
    SpeedProfile,
    TrafficVehicle,
    Vehicle,
    convoy,
)
from ..validation import InputError, positive_int
from ._modes import modal_basis
from ._response import BatchResult
from ._system import (
    DEFAULT_MEMORY_LIMIT,
    DEFAULT_TIME_LIMIT,
    RunOptions,
    Start,
    assemble,
)
from ._threads import single_threaded_blas

#: Use the modal batch kernel where it applies (`modal_basis`); a switch for tests.
MODAL = True

__all__ = ["KEEPABLE", "simulate_batch"]

#: The histories a batch can keep: the declared ones (`driveby.io.VARIABLES`, ``batch``).
KEEPABLE = io_keepable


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
                   stiffness_factors: Sequence[float] | np.ndarray | None = None,
                   bridge_modes: int | None = None,
                   chunk_size: int = 128, threads: int | None = None,
                   memory_limit: float = DEFAULT_MEMORY_LIMIT,
                   time_limit: float = DEFAULT_TIME_LIMIT,
                   options: RunOptions | None = None) -> BatchResult:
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
    stiffness_factors : sequence of float, optional
        (n_roads,) each realization's bridge stiffness (EI and EA, every element) times its
        factor (> 0; `Bridge.with_rigidity`: the damping ratios kept), e.g. E at each pass's
        temperature. The time step is the rule's for ``bridge`` or for the stiffest
        realization, whichever is stiffer. Such bridges share their modes, so the realizations are still
        integrated together (the modal kernel, each column its own modal stiffness); where
        they do not (support springs, which do not scale; a bridge the modal kernel does not
        take) each factor's realizations are a batch of their own. Each realization equals
        [simulate][driveby.simulate] on its bridge to round-off.
    bridge_modes : int, optional
        Integrate the bridge on its lowest ``bridge_modes`` modes only (a modal truncation:
        the modes above are left out, their static part too); default all (exact). The
        modes of a Newmark step far above the band of interest cost as much as the rest and
        carry a static part that falls as the mode number to the fourth power
        (docs/verification.md "Modal truncation" measures it). Needs the modal kernel (a
        classically damped bridge of at most 600 DOFs).
    chunk_size : int
        Realizations integrated (and roads evaluated) at a time.
    threads : int, optional
        Threads for the integration and road evaluation (default: all cores).
    memory_limit : float
        Bytes the batch may allocate (default 4 GB): checked before anything is allocated.
    time_limit : float
        Seconds the batch may be estimated to take (default 3600), checked before it starts.
    options : RunOptions, optional
        The run's options as one object, instead of the keywords ``start`` to
        ``time_limit`` (which must then be left at their defaults).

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
    factors = _factors(stiffness_factors, len(roads))
    n_kept_modes = None if bridge_modes is None else positive_int("bridge_modes", bridge_modes)
    n_threads = positive_int("threads", threads) if threads is not None else (os.cpu_count() or 1)
    options = RunOptions.of(options, start=start, approach_length=approach_length,
                            exit_length=exit_length, dt=dt, rigid_bridge=rigid_bridge,
                            gravity=gravity, newmark=newmark, n_modes=n_modes,
                            memory_limit=memory_limit, time_limit=time_limit)
    n_vehicles = len(convoy(vehicles))
    with single_threaded_blas():
        # with stiffness factors above 1 the system is the stiffest bridge's: its time-step
        # rule holds for all (the modes are shared; each column's stiffness is its own)
        top = 1.0 if factors is None else max(1.0, float(np.max(factors)))
        stiffest = (bridge.with_rigidity(bridge.flexural_rigidity * top, bridge.axial_rigidity * top)
                    if top != 1.0 and isinstance(bridge, Bridge) else bridge)
        system = assemble(stiffest, vehicles, speed, offsets, roads, options,
                          kept=len(keep) * n_vehicles, traffic=traffic)
    plain = factors is None or bool(np.all(factors == 1.0)) or system.n_bridge_dof == 0
    if len(roads) == 1 and plain and n_kept_modes is None:
        # one road: the single-road kernel (faster than a column of one)
        return _one_road(system, roads[0], keep, reduce)
    nt, nc = system.time.size, system.contact_vehicle.size
    modes = modal_basis(system) if MODAL else None  # the modal kernel where it applies
    if modes is None and n_kept_modes is not None and system.n_bridge_dof:
        raise InputError(f"`bridge_modes` = {n_kept_modes} needs the modal kernel (a "
                         "classically damped bridge of at most 600 flexural DOFs); this "
                         f"bridge has {system.n_bridge_dof}: leave bridge_modes unset.")
    columns = None
    if not plain and factors is not None:
        columns = None if modes is None else _factor_columns(system, bridge, modes, factors)
        if columns is None:  # no shared modes: one batch per factor, at the stiffest's step
            return _by_factor(factors, roads, keep, reduce, chunk, lambda f, part, kept_: (
                simulate_batch(bridge.with_rigidity(bridge.flexural_rigidity * f,
                                                    bridge.axial_rigidity * f),
                               vehicles, speed, offsets, part, keep=kept_, traffic=traffic,
                               chunk_size=chunk, threads=n_threads,
                               **{f.name: getattr(options, f.name) for f in fields(options)
                                  if f.name != "dt"}, dt=system.dt)))
    if modes is not None and n_kept_modes is not None and n_kept_modes < modes[0].shape[1]:
        k = n_kept_modes
        modes = (np.ascontiguousarray(modes[0][:, :k]), modes[1][:k], modes[2][:k],
                 np.ascontiguousarray(modes[3][:k]))
        if columns is not None:
            columns = (columns[0][:k], columns[1][:k])
    serial: Any
    parallel: Any
    if modes is None:
        bridge_args: tuple = ()
        serial, parallel = _batch_kernel.integrate_serial, _batch_kernel.integrate_batch
    else:
        # Phi, diag(Phi^T A_b Phi), diag(Phi^T C_b Phi): shared (n_modes, 1) or per column
        bridge_args = (modes[0], modes[1].reshape(-1, 1), modes[2].reshape(-1, 1))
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
            if modes is not None:  # bridge rows into modal coordinates (the modes kept)
                u0, ud0, udd0 = (_to_modal(state, modes[3], system.n_bridge_dof)
                                 for state in (u0, ud0, udd0))
                if columns is not None:
                    bridge_args = (modes[0], *(np.ascontiguousarray(c[:, lo:lo + n])
                                               for c in columns))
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


def _factors(value, n_roads: int) -> np.ndarray | None:
    """``stiffness_factors`` checked: None, or (n_roads,) finite numbers > 0."""
    if value is None:
        return None
    try:
        out = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"`stiffness_factors` must be a sequence of numbers > 0, got "
                         f"{value!r}.") from None
    if out.shape != (n_roads,):
        raise InputError(f"`stiffness_factors` must hold one factor per road ({n_roads}), got "
                         f"shape {out.shape}.")
    bad = ~(np.isfinite(out) & (out > 0))
    if np.any(bad):
        k = int(np.argmax(bad))
        raise InputError(f"`stiffness_factors[{k}]` must be a finite number > 0, got "
                         f"{out[k]!r}.")
    return out


def _factor_columns(system, bridge, modes, factors: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray] | None:
    """diag(Phi^T A_b Phi) and diag(Phi^T C_b Phi) (n_modes, n_roads) of each realization's
    bridge (``bridge``'s EI and EA times its factor) in the modes Phi of ``modes`` (those of
    the system's bridge: ``bridge`` at f_top = max(1, the largest factor)); None where the
    bridges share no modes (support springs, which do not scale).

    Without springs K(f) = (f / f_top) K exactly, so Phi diagonalises every K(f) with
    omega_i^2 (f / f_top); the Rayleigh damping keeps its ratios (alpha scales with
    sqrt(f), beta with 1 / sqrt(f): `Bridge.rayleigh_coefficients` at the scaled
    frequencies), so each mode's c_i = 2 zeta_i omega_i scales with sqrt(f / f_top)."""
    if bridge.support_springs:
        return None
    _, lam, cdiag, _ = modes
    a0, a1 = system.matrices.coef[0], system.matrices.coef[1]
    f_top = max(1.0, float(np.max(factors)))
    ratio = (factors / f_top)[None, :]
    omega2 = lam - a0 - a1 * cdiag  # diag(Phi^T K Phi) of the system's bridge
    cmod = cdiag[:, None] * np.sqrt(ratio)
    dvec = omega2[:, None] * ratio + a0 + a1 * cmod
    top = factors == f_top  # the system's own bridge: its own numbers
    dvec[:, top], cmod[:, top] = lam[:, None], cdiag[:, None]
    return dvec, cmod


def _to_modal(state: np.ndarray, to_modal: np.ndarray, nb: int) -> np.ndarray:
    """A (n, nb + nv) physical state as (n, n_modes + nv): its bridge rows mapped to the
    modal coordinates of ``to_modal`` (n_modes, nb)."""
    out = np.empty((state.shape[0], to_modal.shape[0] + state.shape[1] - nb))
    out[:, :to_modal.shape[0]] = state[:, :nb] @ to_modal.T
    out[:, to_modal.shape[0]:] = state[:, nb:]
    return out


def _by_factor(factors: np.ndarray, roads: list, keep: Sequence[str],
               reduce: Callable[[BatchResult], Any] | None, chunk: int,
               batch: Callable[[float, list, tuple], BatchResult]) -> BatchResult:
    """A batch of bridges that share no modes, as one batch per stiffness factor
    (``batch(factor, roads, keep)``), put back in the roads' order; ``reduce`` is then
    called on consecutive chunks of the whole (both histories are kept for it)."""
    wanted = tuple(KEEPABLE) if reduce is not None else tuple(keep)
    parts = {}
    for f in np.unique(factors):
        idx = np.flatnonzero(factors == f)
        parts[float(f)] = (idx, batch(float(f), [roads[i] for i in idx], wanted))
    first = next(iter(parts.values()))[1]
    n_veh, nt = first.contact_vehicle.max() + 1, first.time.size
    for _, res in parts.values():
        if res.time.size != nt:  # an invariant: the time base does not depend on E
            raise RuntimeError("batches of one speed gave different time bases")
    hist = {name: np.empty((len(roads), int(n_veh), nt)) for name in wanted}
    for idx, res in parts.values():
        for name in wanted:
            hist[name][idx] = getattr(res, name)
    common: dict[str, Any] = dict(time=first.time, dt=first.dt,
                                  time_step_rule=first.time_step_rule,
                                  bridge_length=first.bridge_length,
                                  contact_vehicle=first.contact_vehicle,
                                  contact_x=first.contact_x)
    reduced = [] if reduce is None else [
        reduce(BatchResult(**common, vehicle_acceleration=hist["vehicle_acceleration"][lo:lo + chunk],
                           vehicle_displacement=hist["vehicle_displacement"][lo:lo + chunk],
                           reduced=[], n_roads=min(chunk, len(roads) - lo), first_road=lo))
        for lo in range(0, len(roads), chunk)]
    return BatchResult(**common, vehicle_acceleration=hist.get("vehicle_acceleration")
                       if "vehicle_acceleration" in keep else None,
                       vehicle_displacement=hist.get("vehicle_displacement")
                       if "vehicle_displacement" in keep else None,
                       reduced=reduced, n_roads=len(roads))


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
