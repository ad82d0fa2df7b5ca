"""Many passes over one bridge at once: each its own speed, stiffness factor and road.

[simulate_passes][driveby.solver.simulate_passes] steps every pass over one spatial
grid (`driveby.solver._passes_kernel`): the contacts of all passes advance dx per step,
pass c at dt_c = dx / v_c, so the shape functions and the bridge's modal rows are shared
and only small per-pass constants differ. It is what a campaign's passes are made of
(`driveby.campaign`): one call instead of one run per distinct speed and temperature.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..model import (
    AVERAGE_ACCELERATION,
    GRAVITY,
    Bridge,
    Newmark,
    RoadProfile,
    RunOptions,
    Start,
    Vehicle,
    as_traffic,
    convoy,
)
from ..validation import InputError, positive, positive_int
from ._modes import modal_basis
from ._system import (
    DEFAULT_MEMORY_LIMIT,
    DEFAULT_TIME_LIMIT,
    TimeStepWarning,
    assemble,
    run_geometry,
    vehicle_step,
)
from ._threads import single_threaded_blas
from ._time_step import TimeStepRule, time_step_rule

__all__ = ["PassesResult", "pass_step", "simulate_passes"]


@dataclass(frozen=True, eq=False)
class PassesResult:
    """The passes of [simulate_passes][driveby.solver.simulate_passes]: one spatial grid,
    each pass its own time step.

    Attributes
    ----------
    speed : ndarray
        (n_passes,) each pass's speed (m/s).
    dt : ndarray
        (n_passes,) each pass's time step dx / v (s).
    dx : float
        The distance the contacts advance per step (m).
    time_step_rule : TimeStepRule
        The accuracy rule's limits (s) for the stiffest bridge and the fastest pass (the
        road's limit is the fastest pass's); ``dx`` meets it at every pass's speed.
    bridge_length : float
        m.
    contact_vehicle : ndarray
        (n_contacts,) vehicle index of every contact.
    contact_x : ndarray
        (n_contacts, n_steps) x of every contact at each step (m), every pass's.
    vehicle_acceleration : ndarray or None
        (n_passes, n_vehicles, n_steps) body accelerations (m/s^2), if kept.
    vehicle_displacement : ndarray or None
        (n_passes, n_vehicles, n_steps) body displacements (m), if kept.
    """

    speed: np.ndarray
    dt: np.ndarray
    dx: float
    time_step_rule: TimeStepRule
    bridge_length: float
    contact_vehicle: np.ndarray
    contact_x: np.ndarray
    vehicle_acceleration: np.ndarray | None
    vehicle_displacement: np.ndarray | None

    @property
    def n_passes(self) -> int:
        return int(self.speed.size)

    @property
    def n_steps(self) -> int:
        return int(self.contact_x.shape[1])

    def time(self, k: int) -> np.ndarray:
        """(n_steps,) pass ``k``'s sample times (s)."""
        return np.arange(self.n_steps) * float(self.dt[k])

    def record(self, k: int):
        """Pass ``k``'s records (`driveby.io.Record`: its times, each vehicle's body
        acceleration, the front contacts' x)."""
        from ..io import Record

        if self.vehicle_acceleration is None:
            raise InputError("these passes kept no vehicle_acceleration (keep=...).")
        if not (isinstance(k, (int, np.integer)) and 0 <= k < self.n_passes):
            raise InputError(f"pass index must be in 0..{self.n_passes - 1}, got {k!r}.")
        return Record(self.time(k), self.vehicle_acceleration[k], self.front_contact_x)

    def track(self, i: int = 0, k: int = 0):
        """Vehicle ``i``'s `driveby.io.Track` in pass ``k``."""
        return self.record(k).track(i)

    @property
    def front_contact_x(self) -> np.ndarray:
        """(n_vehicles, n_steps) x of each vehicle's front contact (m)."""
        first = [int(np.flatnonzero(self.contact_vehicle == i)[0])
                 for i in range(int(self.contact_vehicle.max()) + 1)]
        return self.contact_x[first]


def pass_step(bridge: Bridge, vehicles, speed: float, road: RoadProfile | None = None, *,
              n_modes: int = 3, traffic=()) -> float:
    """The spatial step (m) of the accuracy rule for passes as slow as ``speed`` (m/s):
    the bridge's and the vehicles' limits times the speed (they are limits on time), the
    road's as it is (a limit on distance: 20 steps per shortest wavelength). With
    ``traffic`` (a pass's `TrafficVehicle`s): their vehicles' limits too, and the road's
    under the fastest of them (it covers more road per step than the convoy: the step
    shrinks by speed / its speed), on its lane's road where it has one."""
    road = RoadProfile.smooth() if road is None else road
    others = list(traffic or ())
    fleet = convoy(vehicles) + tuple(t.vehicle for t in others)
    roads = [road] + [t.road for t in others if t.road is not None]
    roughest = max(roads, key=lambda r: r.max_spatial_frequency)
    fastest = max([speed] + [t.speed for t in others])
    rule = time_step_rule(bridge, fleet, fastest, roughest, n_modes=n_modes)
    return float(min(rule.bridge, rule.vehicle, rule.road) * speed)


def simulate_passes(bridge: Bridge, vehicles: Vehicle | Sequence[Vehicle], speeds,
                    offsets: Sequence[float] | None = None,
                    roads: Sequence[RoadProfile] | None = None, *,
                    stiffness_factors=None, bridge_modes: int | None = None,
                    dx: float | None = None, start: Start = "on-bridge",
                    approach_length: float = 0.0, exit_length: float = 0.0,
                    gravity: float = GRAVITY, newmark: Newmark = AVERAGE_ACCELERATION,
                    n_modes: int = 3, keep: Sequence[str] = ("vehicle_acceleration",),
                    threads: int | None = None, memory_limit: float = DEFAULT_MEMORY_LIMIT,
                    time_limit: float = DEFAULT_TIME_LIMIT,
                    options: RunOptions | None = None, traffic=None) -> PassesResult:
    """Passes of one convoy over one bridge, each at its own constant speed, bridge
    stiffness and road, integrated together.

    Parameters
    ----------
    bridge, vehicles, offsets
        As for [simulate][driveby.simulate].
    speeds : array_like
        (n_passes,) each pass's constant speed (m/s, > 0).
    roads : sequence of RoadProfile, optional
        (n_passes,) each pass's road (default smooth; the same object may repeat: it is
        evaluated once).
    stiffness_factors : array_like, optional
        (n_passes,) each pass's bridge EI and EA times its factor (> 0; default 1), as
        `simulate_batch`'s. Needs a bridge without support springs where they differ from 1.
    bridge_modes : int, optional
        Keep the lowest modes only (a modal truncation; `simulate_batch`'s); default all.
    dx : float, optional
        The distance the contacts advance per step (m). Default `pass_step` at the slowest
        pass and the stiffest bridge (so every pass meets the accuracy rule; faster passes
        take finer time steps than their own rule's). It is shortened so that a whole
        number of steps spans the run. A coarser dx warns (`TimeStepWarning`).
    start, approach_length, exit_length, gravity, newmark, n_modes
        As for [simulate][driveby.simulate].
    keep : sequence of {"vehicle_acceleration", "vehicle_displacement"}
        What is kept (n_passes, n_vehicles, n_steps).
    threads : int, optional
        Threads of the integration (default all cores).
    memory_limit, time_limit
        As for [simulate][driveby.simulate].
    options : RunOptions, optional
        The run's options as one object, instead of the keywords ``start`` to
        ``time_limit`` (which must then be left at their defaults).
    traffic : sequence, optional
        (n_passes,) each pass's other vehicles (a sequence of
        [TrafficVehicle][driveby.model.TrafficVehicle], empty or None for none), at their
        own speeds: each pass then has contacts of its own (its tables stacked,
        `_passes_kernel.integrate_passes_own`), still one call over the shared modes.

    Returns
    -------
    PassesResult
        Pass k's histories at its times ``result.time(k)``: each equals
        [simulate][driveby.simulate] of that pass at ``dt = result.dt[k]`` to round-off.

    Raises
    ------
    InputError
        A bad input, named; a bridge the modal kernel does not take (more than 600 DOFs,
        rigid), support springs with stiffness factors other than 1.
    """
    from . import _passes_kernel
    from ._batch import KEEPABLE

    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v) & (v > 0)):
        raise InputError(f"`speeds` must be a non-empty list of speeds > 0 (m/s), got "
                         f"{speeds!r}.")
    n = v.size
    road_list = [RoadProfile.smooth()] * n if roads is None else list(roads)
    if len(road_list) != n:
        raise InputError(f"`roads` must hold one road per pass ({n}), got {len(road_list)}.")
    f = np.ones(n) if stiffness_factors is None else np.asarray(stiffness_factors, dtype=float)
    if f.shape != (n,) or not np.all(np.isfinite(f) & (f > 0)):
        raise InputError(f"`stiffness_factors` must hold one factor > 0 per pass ({n}), got "
                         f"{stiffness_factors!r}.")
    for name in keep:
        if name not in KEEPABLE:
            raise InputError(f"`keep` entries must be among {KEEPABLE}, got {name!r}.")
    if not isinstance(bridge, Bridge):
        raise InputError(f"`bridge` must be a driveby.Bridge, got {type(bridge).__name__}.")
    if bridge.support_springs and np.any(f != f[0]):
        raise InputError("`stiffness_factors` on a bridge with support springs: its modes "
                         "change with the factor (the springs do not scale); use "
                         "simulate_batch, which runs each factor apart.")
    n_threads = positive_int("threads", threads) if threads is not None else (os.cpu_count() or 1)
    options = RunOptions.of(options, start=start, approach_length=approach_length,
                            exit_length=exit_length, gravity=gravity, newmark=newmark,
                            n_modes=n_modes, memory_limit=memory_limit, time_limit=time_limit)
    if options.dt is not None or options.rigid_bridge:
        raise InputError("`options`: simulate_passes steps every pass by `dx` on a flexible "
                         "bridge; its dt and rigid_bridge have no effect (use simulate_batch).")
    n_modes, newmark = options.n_modes, options.newmark
    top = max(1.0, float(np.max(f)))
    stiffest = (bridge.with_rigidity(bridge.flexural_rigidity * top, bridge.axial_rigidity * top)
                if top != 1.0 else bridge)
    unique: dict[int, RoadProfile] = {}
    for r in road_list:
        if not isinstance(r, RoadProfile):
            raise InputError(f"`roads` must hold driveby.RoadProfile, got {type(r).__name__}.")
        unique.setdefault(id(r), r)
    fleet = convoy(vehicles)
    roughest = max(unique.values(), key=lambda r: r.max_spatial_frequency)
    v_ref = float(np.min(v))
    rule = time_step_rule(stiffest, fleet, float(np.max(v)), roughest, n_modes=n_modes)
    needed = pass_step(stiffest, fleet, v_ref, roughest, n_modes=n_modes)
    if traffic is not None:  # each pass with its traffic at its own speed (dt = dx / v)
        if isinstance(traffic, (str, bytes)) or not hasattr(traffic, "__len__") \
                or len(traffic) != n:
            raise InputError(f"`traffic` must hold one entry (a sequence of TrafficVehicle, "
                             f"or None) per pass ({n}), got {traffic!r:.80}.")
        traffic = [as_traffic(t) for t in traffic]
        needed = min([needed] + [pass_step(stiffest, fleet, float(v[c]), road_list[c],
                                           n_modes=n_modes, traffic=t)
                                 for c, t in enumerate(traffic) if t])
    step = needed if dx is None else positive("dx", dx)
    if step > needed * (1 + 1e-9):
        warnings.warn(f"dx={step:g} m is coarser than the accuracy rule's {needed:.3g} m at "
                      f"the slowest pass ({v_ref:g} m/s); running anyway.", TimeStepWarning,
                      stacklevel=2)
    off = np.zeros(1) if offsets is None else np.asarray(offsets, dtype=float)
    try:
        _, travel = run_geometry(stiffest.length, fleet, off, options)
    except (IndexError, TypeError, ValueError):
        travel = stiffest.length  # assemble names what is wrong with the offsets below
    n_steps = max(1, int(np.ceil(travel / step - 1e-9)))
    step = travel / n_steps
    with warnings.catch_warnings(), single_threaded_blas():
        warnings.simplefilter("ignore", TimeStepWarning)  # dx was checked above
        system = assemble(stiffest, fleet, v_ref, offsets, list(unique.values()),
                          replace(options, dt=step / v_ref), kept=len(keep) * len(fleet) * n)
        modes = modal_basis(system)
    if modes is None:
        raise InputError("simulate_passes needs the modal kernel (a flexible, classically "
                         "damped bridge of at most 600 flexural DOFs); use simulate_batch.")
    phi, lam, cdiag, to_modal = modes
    nb_full = phi.shape[1]
    k = nb_full if bridge_modes is None else min(positive_int("bridge_modes", bridge_modes),
                                                  nb_full)
    s = system.matrices
    nt = system.time.size
    # per pass: Newmark's constants at dt = dx / v, the vehicles' step matrices, the modes'
    # stiffness and damping at its factor (K(f) = f / f_top K: `simulate_batch`'s)
    dts = step / v
    coefs = np.stack([newmark.constants(float(dt)) for dt in dts])
    kappas = s.kc[None, :] + coefs[:, 1:2] * s.cc[None, :]
    avvs, zs, dmats = vehicle_step(coefs, s.mv, s.cv, system.vehicle_stiffness, s.att, s.kc,
                                   s.cc)
    a0, a1 = s.coef[0], s.coef[1]
    omega2 = (lam - a0 - a1 * cdiag)[:k, None]
    ratio = (f / top)[None, :]
    cmod = np.ascontiguousarray(cdiag[:k, None] * np.sqrt(ratio))
    dvec = np.ascontiguousarray(omega2 * ratio + coefs[:, 0][None, :] + coefs[:, 1][None, :] * cmod)
    n_veh = len(fleet)
    if traffic is not None and any(traffic):
        acc, disp, last = _own_passes(
            stiffest, fleet, v, offsets, road_list, options, step, dts, list(traffic),
            np.ascontiguousarray(phi[:, :k]), to_modal[:k], dvec, cmod, system, keep,
            min(n_threads, n))
        return _finished(v, dts, step, rule, system, acc, disp, last)
    orders = (0, 1) if np.any(s.cc != 0.0) else (0,)
    evaluated = system.roads_under(list(unique.values()), orders)
    # step-major (a step's values of every road together), each pass an index into them
    rr = np.ascontiguousarray(np.stack([e[0] for e in evaluated], axis=-1).transpose(1, 0, 2))
    rp = (np.ascontiguousarray(np.stack([e[1] for e in evaluated], axis=-1).transpose(1, 0, 2))
          if len(orders) == 2 else np.zeros(rr.shape))
    place = {key: i for i, key in enumerate(unique)}
    which = np.array([place[id(r)] for r in road_list], dtype=np.int64)
    with single_threaded_blas():
        # the initial state at each pass's speed: the road's slope enters it only as v r'
        u0, ud0, udd0 = system.initial_state(rr[0].T[which], rp[0].T[which] * (v / v_ref)[:, None])
    nbp = system.n_bridge_dof
    states = []
    for x in (u0, ud0, udd0):
        out = np.empty((n, k + x.shape[1] - nbp))
        out[:, :k] = x[:, :nbp] @ to_modal[:k].T
        out[:, k:] = x[:, nbp:]
        states.append(out)
    acc = np.empty((n, n_veh, nt if "vehicle_acceleration" in keep else 0))
    disp = np.empty((n, n_veh, nt if "vehicle_displacement" in keep else 0))
    kernel: Any = _passes_kernel.integrate_passes  # a numba dispatcher
    kernel(
        s, np.ascontiguousarray(phi[:, :k]), dvec, cmod, coefs, v.copy(), kappas, avvs, zs,
        dmats, rr, rp, which, *states, system.body_dofs, acc, disp, min(n_threads, n))
    return _finished(v, dts, step, rule, system, acc, disp, states[0])


def _finished(v, dts, step, rule, system, acc, disp, last) -> PassesResult:
    """The result of the passes, refused if the run overflowed."""
    if not np.isfinite(last).all() or (acc.size and not np.isfinite(acc).all()):
        bad = int(np.argmin(np.isfinite(last).all(axis=1)))
        raise InputError(f"the run overflowed: pass {bad} is not finite; check the vehicles' "
                         "and roads' parameters (a stiffness or damping far beyond a "
                         "vehicle's, an elevation far beyond a road's).")
    return PassesResult(
        speed=v.copy(), dt=dts, dx=float(step), time_step_rule=rule,
        bridge_length=system.bridge.length, contact_vehicle=system.contact_vehicle,
        contact_x=system.contact_x, vehicle_acceleration=acc if acc.shape[2] else None,
        vehicle_displacement=disp if disp.shape[2] else None)


def _own_passes(stiffest, fleet, v, offsets, road_list, options, step, dts, traffic, phi,
                to_modal, dvec, cmod, system, keep, n_split):
    """`simulate_passes` with traffic: each pass assembled with its own traffic at its own
    dt (its contacts' elements, shape functions and speeds, its vehicles' matrices), the
    tables stacked with padding (contacts off the bridge with no stiffness, DOFs with no
    mass: they stay at rest and add exact zeros) and integrated in one call. Returns the
    kept histories and each pass's last state."""
    from ._passes_kernel import integrate_passes_own
    from ._system import check_memory

    n = v.size
    nt = system.time.size
    # the most contacts and vehicle DOFs of a pass (the convoy's and its traffic's)
    nc = max(sum(x.n_contacts for x in (*fleet, *(t.vehicle for t in traffic[c] or ())))
             for c in range(n))
    nv = max(sum(x.n_dof for x in (*fleet, *(t.vehicle for t in traffic[c] or ())))
             for c in range(n))
    # the stacked tables: shape functions and slopes (4 each), speeds and roads under the
    # contacts, elements (int64), and the kept histories; a pass's own are made one at a time
    check_memory({"the passes' contact tables": 8.0 * n * nc * nt * 12,
                  "the kept histories": 8.0 * n * len(fleet) * nt * len(keep)}, options)
    k = phi.shape[1]
    nbp = system.n_bridge_dof
    # the curvatures and the contacts' accelerations are not read by the step (only by a
    # single run's recorded contacts): no time axis
    tables = {name: np.zeros((n, *shape)) for name, shape in (
        ("nw", (nc, nt, 4)), ("ns", (nc, nt, 4)), ("nss", (nc, 0, 4)), ("mv", (nv, nv)),
        ("cv", (nv, nv)), ("avv", (nv, nv)), ("att", (nc, nv)), ("z", (nv, nc)),
        ("dmat", (nc, nc)), ("kc", (nc,)), ("cc", (nc,)), ("wc", (nc,)), ("vel", (nc, nt)),
        ("acc", (nc, 0)), ("rr", (nc, nt)), ("rp", (nc, nt)), ("coefs", (8,)))}
    elem = -np.ones((n, nc, nt), dtype=np.int64)
    states = [np.zeros((n, k + nv)) for _ in range(3)]
    with single_threaded_blas():
        for c in range(n):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TimeStepWarning)  # dx was checked with the traffic
                sc = assemble(stiffest, fleet, float(v[c]), offsets, [road_list[c]],
                              replace(options, dt=float(dts[c])), traffic=list(traffic[c] or ()))
            if sc.time.size != nt:  # an invariant of the spatial grid
                raise RuntimeError("a pass's time grid differs from the spatial grid's")
            m = sc.matrices
            j, q = m.kc.size, sc.n_vehicle_dof
            elem[c, :j] = m.elem
            for name, value in (("nw", m.nw), ("ns", m.ns), ("vel", m.vel)):
                tables[name][c, :j] = value
            for name, value in (("mv", m.mv), ("cv", m.cv), ("avv", m.avv_inv)):
                tables[name][c, :q, :q] = value
            tables["att"][c, :j, :q] = m.att
            tables["z"][c, :q, :j] = m.z
            tables["dmat"][c, :j, :j] = m.dmat
            for name in ("kc", "cc", "wc"):
                tables[name][c, :j] = getattr(m, name)
            tables["coefs"][c] = m.coef
            orders = (0, 1) if np.any(m.cc != 0.0) else (0,)
            values = sc.roads_under([road_list[c]], orders)[0]
            tables["rr"][c, :j] = values[0]
            if len(values) == 2:
                tables["rp"][c, :j] = values[1]
            start = sc.initial_state(tables["rr"][c, :j, 0], tables["rp"][c, :j, 0])
            for out, x in zip(states, start, strict=True):
                row = np.atleast_2d(x)[0]
                out[c, :k] = row[:nbp] @ to_modal.T
                out[c, k:k + q] = row[nbp:]
    n_veh = len(fleet)
    acc = np.empty((n, n_veh, nt if "vehicle_acceleration" in keep else 0))
    disp = np.empty((n, n_veh, nt if "vehicle_displacement" in keep else 0))
    s = system.matrices
    kernel: Any = integrate_passes_own  # a numba dispatcher
    kernel(tables["coefs"], s.chol, s.mband, s.cband, s.edofs, elem, tables["nw"],
           tables["ns"], tables["nss"], tables["mv"], tables["cv"], tables["avv"],
           tables["att"], tables["z"], tables["dmat"], tables["kc"], tables["cc"],
           tables["wc"], tables["vel"], tables["acc"], phi, dvec, cmod, tables["rr"],
           tables["rp"], *states, system.body_dofs, acc, disp, n_split)
    return acc, disp, states[0]
