"""One VBI run: [simulate][driveby.simulate] (paper Section 3).

The model is assembled by [assemble][driveby.solver.assemble] (bridge matrices
factored once, shape functions and road under every contact at every step, vectorised).
The steps are those of the modal kernel (`driveby.solver._modal_kernel`, one realization)
where the bridge's damping is classical and it has at most MODAL_LIMIT DOFs, and of the
banded single-road kernel (`driveby.solver._kernel`) otherwise; both record the same
histories, the contact kinematics and forces by the one contact law (`_steps`).
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from ..model import AVERAGE_ACCELERATION, GRAVITY, Newmark, RoadProfile, SpeedProfile, TrafficVehicle, Vehicle
from ..validation import InputError
from ._modes import modal_basis
from ._response import BridgeDofs, SimulationResult, VehicleResponse
from ._system import (
    DEFAULT_MEMORY_LIMIT,
    DEFAULT_TIME_LIMIT,
    RunOptions,
    Start,
    TimeStepWarning,
    VBISystem,
    assemble,
    check_memory,
)
from ._threads import single_threaded_blas

__all__ = ["MODAL", "check_finite", "run", "simulate"]

#: Integrate a single road in the bridge's modal coordinates where that is exact (a
#: classically damped bridge of at most MODAL_LIMIT DOFs: `modal_basis`); the banded
#: single-road kernel otherwise. A switch for tests.
MODAL = True


def simulate(
    bridge,
    vehicles: Vehicle | Sequence[Vehicle],
    speed: float | SpeedProfile,
    offsets: Sequence[float] | None = None,
    road: RoadProfile | None = None,
    *,
    start: Start = "on-bridge",
    approach_length: float = 0.0,
    exit_length: float = 0.0,
    dt: float | None = None,
    rigid_bridge: bool = False,
    gravity: float = GRAVITY,
    newmark: Newmark = AVERAGE_ACCELERATION,
    n_modes: int = 3,
    store_bridge: bool = True,
    traffic: TrafficVehicle | Sequence[TrafficVehicle] | None = None,
    memory_limit: float = DEFAULT_MEMORY_LIMIT,
    time_limit: float = DEFAULT_TIME_LIMIT,
    progress: Callable[[float], None] | None = None,
    options: RunOptions | None = None,
) -> SimulationResult:
    """Simulate vehicles crossing a bridge over a road profile.

    Parameters
    ----------
    bridge : Bridge
        The finite-element bridge.
    vehicles : Vehicle or sequence of Vehicle
        One vehicle or a convoy, rear first.
    speed : float or SpeedProfile
        Convoy speed (m/s) or speed history shared by all vehicles.
    offsets : sequence of float, optional
        Distance (m) of each vehicle's front contact ahead of the rear vehicle's:
        ``offsets[0] == 0``, strictly increasing. Default 0 for a single vehicle.
    road : RoadProfile, optional
        Road surface (default smooth). Must cover every contact's path.
    start : {"on-bridge", "approach"}
        Start convention ([RunOptions][driveby.RunOptions]; docs/conventions.md).
    approach_length, exit_length : float
        Rigid road (m) before the bridge for the front vehicle, and after the bridge for
        the rear vehicle (``"approach"`` only).
    dt : float, optional
        Time step (s). Default: [time_step_rule][driveby.time_step_rule], shortened so
        that a whole number of steps spans the run. A coarser step warns
        ([TimeStepWarning][driveby.TimeStepWarning]) and runs; the last step may then end
        up to one step past the end of the run.
    rigid_bridge : bool
        Infinitely stiff bridge: the vehicle is excited by the road alone (Section 5).
    gravity : float
        g (m/s^2).
    newmark : Newmark
        Integration parameters (default constant average acceleration).
    n_modes : int
        Bridge modes of interest for the time-step rule.
    store_bridge : bool
        Keep the bridge's nodal displacement and acceleration histories (needed by
        [SimulationResult.bridge_displacement][driveby.SimulationResult.bridge_displacement]).
    traffic : TrafficVehicle or sequence of TrafficVehicle, optional
        Other vehicles crossing during the run, each at its own constant speed, in either
        direction, on its lane's road (`driveby.model.TrafficVehicle`; drawn at random by
        `driveby.campaign.Traffic`). They are integrated with the convoy (they load the
        bridge and ride it) and follow it in ``SimulationResult.vehicles``.
    memory_limit : float
        Bytes the run may allocate (default 4 GB). A run estimated to need more is refused
        before anything is allocated, with what to change.
    time_limit : float
        Seconds the run may be estimated to take (default 3600; steps x DOFs at the
        measured cost of the step loop). A longer one is refused before it starts.
    progress : callable, optional
        Called with the fraction done (0 to 1) as the integration proceeds (about 100
        times).
    options : RunOptions, optional
        The run's options as one object, instead of the keywords ``start`` to
        ``time_limit`` (which must then be left at their defaults).

    Returns
    -------
    SimulationResult

    Raises
    ------
    InputError
        A bad input, named with its value and what is accepted.

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 10)
    >>> res = db.simulate(bridge, db.SprungMass(1000.0, 170e3), speed=10.0)
    >>> res.vehicle_acceleration.shape[0]
    1
    """
    road = RoadProfile.smooth() if road is None else road
    if not isinstance(store_bridge, bool | np.bool_):
        raise InputError(f"`store_bridge` must be True or False, got {store_bridge!r}.")
    options = RunOptions.of(options, start=start, approach_length=approach_length,
                            exit_length=exit_length, dt=dt, rigid_bridge=rigid_bridge,
                            gravity=gravity, newmark=newmark, n_modes=n_modes,
                            memory_limit=memory_limit, time_limit=time_limit)
    with single_threaded_blas():
        system = assemble(bridge, vehicles, speed, offsets, [road], options,
                          store_bridge=store_bridge, traffic=traffic)
        return run(system, road, store_bridge=store_bridge, progress=progress)


def check_finite(system: VBISystem, vehicle_acceleration, contact_force,
                 bridge_last) -> None:
    """Refuse a run whose histories are not finite (an overflow: a damping of 1e30 N s/m, a
    road of 1e300 m), naming the first quantity and time at which it happened.
    ``bridge_last`` is the bridge's state at the last step (physical or modal; empty for a
    rigid bridge): a value that is not finite stays so in Newmark's recursion (every new
    state depends on the last), so the last step tells whether any step overflowed."""
    hint = ("check the vehicles' and road's parameters (a stiffness or damping far beyond a "
            "vehicle's, an elevation far beyond a road's).")
    for name, hist, time_axis in (("vehicle acceleration", vehicle_acceleration, -2),
                                  ("contact force", contact_force, -1)):
        if hist.size and not np.isfinite(hist).all():
            bad = ~np.isfinite(hist)
            step = int(np.min(np.nonzero(bad.any(axis=tuple(
                a for a in range(hist.ndim) if a != hist.ndim + time_axis)))[0]))
            raise InputError(f"the run overflowed: the {name} is not finite from t = "
                             f"{system.time[step]:.4g} s on; {hint}")
    if not np.isfinite(bridge_last).all():
        raise InputError(f"the run overflowed: the bridge displacement is not finite at the "
                         f"end of the run (t = {system.time[-1]:.4g} s); {hint}")


def run(system: VBISystem, road: RoadProfile, *, store_bridge: bool = True,
        progress: Callable[[float], None] | None = None) -> SimulationResult:
    """Integrate an assembled system over one road (the second half of
    [simulate][driveby.simulate]); ``progress`` as there."""
    from . import _kernel

    modes = modal_basis(system) if MODAL else None
    # the modal path holds the bridge's modal states over the run (then its DOFs if kept)
    check_memory(system.memory_estimate(store_bridge=store_bridge or modes is not None),
                 system.options)
    s = system.matrices
    rr, rp, rpp = system.road_under(road, (0, 1, 2))
    u, ud, udd = system.initial_state(rr[:, 0], rp[:, 0])
    if modes is not None:
        return _run_modal(system, road, modes, (rr, rp, rpp), (u, ud, udd), store_bridge,
                          progress)
    nt, nb, nv = system.time.size, system.n_bridge_dof, system.n_vehicle_dof
    keep = store_bridge and nb > 0
    out_ub = np.zeros((nt if keep else 0, nb))
    damped = any(c != 0.0 for c in system.bridge.rayleigh_coefficients)
    out_vb = np.zeros((nt if keep and damped else 0, nb))  # undamped: velocity not needed
    out_ab = np.zeros((nt if keep else 0, nb))
    out_q, out_qd, out_qdd = (np.zeros((nt, nv)) for _ in range(3))
    out_uc, out_vc, out_ac, out_f = (np.zeros((system.contact_vehicle.size, nt))
                                     for _ in range(4))
    outs = (out_ub, out_vb, out_ab, out_q, out_qd, out_qdd, out_uc, out_vc, out_ac, out_f)
    _integrate(lambda first, last: _kernel.integrate(s, rr, rp, rpp, u, ud, udd, *outs,
                                                     first, last), nt, progress)
    check_finite(system, out_qdd, out_f, u[:nb])  # u: the state the kernel reached
    bridge = BridgeDofs((out_ub, out_vb if damped else None, out_ab)) if keep else None
    return _result(system, road, (out_q, out_qd, out_qdd), (out_uc, out_vc, out_ac, out_f), rr,
                   bridge)


def _integrate(steps: Callable[[int, int], None], nt: int,
               progress: Callable[[float], None] | None) -> None:
    """``steps(first, last)`` over the whole run: at once, or with ``progress`` in about
    100 consecutive pieces, each starting where the last one ended (first = previous
    last - 1), the fraction done reported after each."""
    if progress is None:
        steps(0, nt)
        return
    edges = np.unique(np.linspace(0, nt, min(nt, 101)).astype(int))
    for first, last in zip(edges[:-1], edges[1:], strict=True):
        steps(max(first - 1, 0), last)
        progress(last / nt)


def _result(system: VBISystem, road: RoadProfile, vehicle, contact, rr,
            bridge: BridgeDofs | None) -> SimulationResult:
    """The SimulationResult of a run: vehicle (q, q', q'') (nt, n_vehicle_dof), contact
    (u_c, u_c', u_c'', F) (n_contacts, nt), the bridge's DOF histories or None."""
    out_q, out_qd, out_qdd = vehicle
    out_uc, out_vc, out_ac, out_f = contact
    starts = system.vehicle_dof_start
    per_vehicle = tuple(
        VehicleResponse(veh.dof_names, out_q[:, a:b].T.copy(), out_qd[:, a:b].T.copy(),
                        out_qdd[:, a:b].T.copy())
        for veh, a, b in zip(system.vehicles, starts[:-1], starts[1:], strict=True)
    )
    opts = system.options
    return SimulationResult(
        time=system.time, bridge=system.bridge, vehicles=system.vehicles,
        offsets=system.offsets, road=road, speed=system.speed, start=opts.start,
        dt=system.dt, rigid_bridge=opts.rigid_bridge, time_step_rule=system.time_step_rule,
        bridge_length=system.bridge.length,
        contact_vehicle=system.contact_vehicle, contact_x=system.contact_x,
        contact_force=out_f, contact_displacement=out_uc, contact_velocity=out_vc,
        contact_acceleration=out_ac, road_elevation=rr, vehicle_states=per_vehicle,
        bridge_dofs=bridge,
        gravity=opts.gravity, approach_length=opts.approach_length,
        exit_length=opts.exit_length, traffic=system.traffic,
    )


def _modal_pass(system: VBISystem, modes, road_under, state, outputs,
                progress) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step one road through the modal kernel from the physical initial ``state`` (u, u',
    u''), recording into ``outputs`` (modal displacements (nt, nb) or (0, nb), vehicle
    states (3, nt, nv), the bridge under the contacts (6, nc, nt)). Returns the modal
    velocities and accelerations at step 0 and the state reached at the last step."""
    from . import _modal_kernel

    phi, dvec, cmod, to_modal = modes
    rr, rp = road_under[:2]
    nb, n_veh = system.n_bridge_dof, len(system.vehicles)
    u0, ud0, udd0 = (x[None, :].copy() for x in state)
    for x in (u0, ud0, udd0):  # bridge rows into modal coordinates
        x[:, :nb] = x[:, :nb] @ to_modal.T
    start = (ud0[0, :nb].copy(), udd0[0, :nb].copy())
    empty = np.empty((1, n_veh, 0))
    out_modal, out_vehicle, out_contact = outputs
    args = (system.matrices, phi, dvec.reshape(-1, 1), cmod.reshape(-1, 1), rr[None], rp[None],
            u0, ud0, udd0,
            system.body_dofs, empty, empty, out_modal, out_vehicle, out_contact)
    _integrate(lambda first, last: _modal_kernel.integrate_modal_serial(*args, first, last),
               system.time.size, progress)
    return start[0], start[1], u0[0]


def _replay_modal(inputs: tuple, road: RoadProfile, nt: int) -> np.ndarray:
    """The modal displacements (nt, n_bridge_dof) of a modal run, by running it again
    from its inputs (bridge, convoy, speed, offsets, options with the run's dt, traffic):
    the same assembly, modes and kernel on the same numbers, so the same histories."""
    bridge, vehicles, speed, offsets, options, traffic = inputs
    with warnings.catch_warnings(), single_threaded_blas():
        warnings.simplefilter("ignore", TimeStepWarning)  # warned once, at the run
        system = assemble(bridge, vehicles, speed, offsets, [road], options, traffic=traffic)
        modes = modal_basis(system)
        if modes is None or system.time.size != nt:  # an invariant, not an input
            raise RuntimeError("the replayed run does not match the original run")
        road_under = system.road_under(road, (0, 1, 2))
        state = system.initial_state(road_under[0][:, 0], road_under[1][:, 0])
        nb, nc = system.n_bridge_dof, system.contact_vehicle.size
        out = np.empty((nt, nb))
        _modal_pass(system, modes, road_under, state, (out, np.empty((3, 0, 0)),
                                                       np.empty((6, nc, 0))), None)
    return out


def _run_modal(system: VBISystem, road: RoadProfile, modes, road_under, state,
               store_bridge: bool, progress) -> SimulationResult:
    """One road through the modal kernel (a classically damped bridge: `modal_basis`), one
    realization: the same step as the batch's, its vehicles' states and the bridge under
    every contact recorded, then the contact kinematics and forces by the contact law
    (`_steps.contact_kinematics`, `_steps.tyre_force`). The bridge's DOF histories are
    computed when first asked for, by a second pass that records the modal displacements
    (`_replay_modal`): a run read for its vehicles does not hold (nt, n_bridge_dof) arrays
    it does not need (their first-touch cost is a quarter of a Case 1 run)."""
    from ._steps import contact_kinematics, tyre_force

    s = system.matrices
    rr, rp, rpp = road_under
    nt, nb, nv = system.time.size, system.n_bridge_dof, system.n_vehicle_dof
    nc = system.contact_vehicle.size
    out_vehicle = np.empty((3, nt, nv))
    out_contact = np.empty((6, nc, nt))
    ud_start, udd_start, last = _modal_pass(
        system, modes, road_under, state, (np.empty((0, nb)), out_vehicle, out_contact),
        progress)
    q, qd, qdd = out_vehicle
    w, wd, wdd, sl, sld, cu = out_contact
    uc, vc, ac = contact_kinematics.py_func(w, wd, wdd, sl, sld, cu, rr, rp, rpp, s.vel, s.acc)
    force = tyre_force.py_func(s.wc[:, None], s.kc[:, None], s.cc[:, None],
                               s.att @ q.T - uc, s.att @ qd.T - vc)
    check_finite(system, qdd, force, last[:nb])
    bridge = None
    if store_bridge and nb > 0:
        damped = any(c != 0.0 for c in system.bridge.rayleigh_coefficients)
        inputs = (system.bridge, system.vehicles[:system.n_convoy], system.speed,
                  system.offsets, replace(system.options, dt=system.dt), system.traffic)
        bridge = BridgeDofs(modes=modes[0], modal=functools.partial(_replay_modal, inputs,
                                                                     road, nt),
                            start=(ud_start, udd_start), coef=s.coef, damped=damped)
    return _result(system, road, (q, qd, qdd), (uc, vc, ac, force), rr, bridge)
