"""The assembled VBI system of a run: everything the step loop needs except the road.

[assemble][driveby.solver.assemble] validates a run's inputs once and returns a
[VBISystem][driveby.solver.VBISystem], an immutable object shared by
[simulate][driveby.simulate] and [simulate_batch][driveby.simulate_batch].

Equations (paper Eq. 4, generalised to any vehicle with contacts j): with
u_c,j = N_j^T q_b + r(x_j) and u_c,j' = N_j^T q_b' + v N_j'^T q_b + v r'(x_j),

    vehicle: M_v q'' + C_v q' + K_v q + sum_j a_j [k_j (a_j^T q - u_c,j) + c_j (a_j^T q' - u_c,j')] = 0
    bridge:  M_b q_b'' + C_b q_b' + K_b q_b = sum_j N_j F_j,
             F_j = -W_j + k_j (a_j^T q - u_c,j) + c_j (a_j^T q' - u_c,j')

The bridge row of the right-hand side therefore carries -c_j v r'(x_j) N_j: the printed
Eq. (4) drops this v (a typo; the vehicle row has it).

Start conventions
-----------------
``"on-bridge"`` (the paper's, assumed by the closed forms): at t = 0 the rear vehicle's
front contact is at x = 0 and the others are ahead at their offsets; the bridge is at
rest and undeformed, every vehicle DOF is zero (static equilibrium on a flat road), so
the weights act from t = 0 and the road elevation at t = 0 is not compensated. The run
ends when the rear vehicle's front contact reaches x = L.

``"approach"``: the front vehicle's front contact starts ``approach_length`` before the
left support, the others behind it; each vehicle is at rest in static equilibrium on the
road beneath it. The run ends when the rear vehicle's rear contact has left the bridge,
plus ``exit_length``. Off the bridge a contact rides the rigid road.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..model import (
    DEFAULT_MEMORY_LIMIT,
    DEFAULT_TIME_LIMIT,
    Bridge,
    RoadProfile,
    RunOptions,
    SpeedProfile,
    Start,
    TrafficVehicle,
    Vehicle,
    as_speed_profile,
    as_traffic,
    convoy,
    derivatives_of_many,
)
from ..validation import (
    InputError,
    TimeStepWarning,
    finite_array,
)
from ._time_step import TimeStepRule, time_step_rule

__all__ = ["DEFAULT_MEMORY_LIMIT", "DEFAULT_TIME_LIMIT", "SECONDS_PER_DOF_STEP", "RunOptions",
           "Start", "StepMatrices", "VBISystem", "assemble", "check_memory", "check_time",
           "memory_estimate", "time_estimate"]

def memory_estimate(nt: int, n_contacts: int, n_vehicle_dof: int, n_bridge_dof: int, *,
                    store_bridge: bool, n_roads: int = 1, kept: int = 0) -> dict[str, float]:
    """Bytes a run allocates, by part: the system (contact positions, velocities and
    accelerations, elements and the Hermite shape functions, value, slope and curvature,
    under every contact at every step), the road under the contacts, the histories kept
    (contacts, vehicle DOFs, the bridge's DOFs if ``store_bridge``), and ``kept``
    (n_roads, n_vehicles, nt) arrays of a batch."""
    f = 8.0 * nt
    return {
        "system": f * (n_contacts * 16 + 2),
        "road": f * n_contacts * 3 * min(n_roads, 128),
        "histories": f * (n_contacts * 4 + n_vehicle_dof * 3
                          + (3 * n_bridge_dof if store_bridge else 0)),  # u, u'' (u' if damped)
        "batch results": f * kept * n_roads,
    }


#: Seconds per step and per unit of work (bridge DOF; a vehicle DOF or contact counts as 10)
#: of the compiled step loop on one core, measured by bench/bench_case1.py (Case 1, 40 DOFs:
#: 2.3 us a step; 400 elements, 800 DOFs: 43 us a step); a batch realization costs ~0.1 of
#: a single run.
SECONDS_PER_DOF_STEP = 6e-8
#: Seconds per step and per cubed contact: the contacts' coupled system S (n_contacts
#: square, dense) is factorised every step, which dominates a run with traffic: measured
#: on the paper's bridge with n sprung masses of traffic at 10 m/s (11856 steps; 2 cores,
#: the test suite beside it): 40 vehicles 1.0 s, 80 vehicles 5.6 s (4.8e-4 s a step, of
#: which 3.8e-4 s beyond the linear part: 7e-10 per cubed contact).
SECONDS_PER_CONTACT3_STEP = 7e-10


def time_estimate(nt: int, n_contacts: int, n_vehicle_dof: int, n_bridge_dof: int,
                  n_roads: int = 1) -> float:
    """Seconds a run of ``nt`` steps is expected to take (the step loop; set-up is small):
    linear in the bridge's and vehicles' DOFs, cubic in the contacts (their dense system)."""
    work = n_bridge_dof + 10 * (n_vehicle_dof + n_contacts)
    per_run = nt * (SECONDS_PER_DOF_STEP * work + SECONDS_PER_CONTACT3_STEP * n_contacts**3)
    return per_run if n_roads == 1 else per_run * (1.0 + 0.1 * (n_roads - 1))


def check_time(seconds: float, options: RunOptions) -> None:
    """Refuse (InputError) a run estimated to take longer than ``options.time_limit``."""
    if seconds > options.time_limit:
        raise InputError(
            f"this run is estimated to take about {seconds / 60:.3g} min, more than "
            f"time_limit = {options.time_limit:g} s: use a coarser dt, a shorter run or fewer "
            "elements, or raise time_limit.")


def check_memory(estimate: dict[str, float], options: RunOptions) -> None:
    """Refuse (InputError) a run whose estimate exceeds ``options.memory_limit``."""
    total = sum(estimate.values())
    if total <= options.memory_limit:
        return
    worst = max(estimate, key=lambda k: estimate[k])
    raise InputError(
        f"this run needs about {total / 1e9:.3g} GB ({worst} {estimate[worst] / 1e9:.3g} GB), "
        f"more than memory_limit = {options.memory_limit / 1e9:.3g} GB: use a coarser dt, a "
        "shorter run or fewer elements, store_bridge=False, or raise memory_limit.")


class StepMatrices(NamedTuple):
    """The arrays of the compiled step loop (see `driveby.solver._steps`).

    Bridge: Newmark constants ``coef`` (8,), banded Cholesky factor of
    A_b = K_b + a0 M_b + a1 C_b, M_b and C_b in lower band storage, element DOF table
    (n_elements, 4; -1 for a removed DOF), element under each contact (n_contacts, nt;
    -1 off the bridge) and the Hermite shape functions' values, slopes and curvatures
    there (n_contacts, nt, 4). Vehicles (all of the convoy, block-diagonal): M, C, A_vv^-1,
    the attachment matrix (n_contacts, n_vehicle_dof), Z = A_vv^-1 a^T, D = kappa a Z,
    contact stiffness, damping and static loads (n_contacts,). Each contact's velocity
    dx/dt and acceleration at every step (n_contacts, nt): the convoy's shared speed
    history, a traffic vehicle's own constant velocity (negative going -x).
    """

    coef: np.ndarray
    chol: np.ndarray
    mband: np.ndarray
    cband: np.ndarray
    edofs: np.ndarray
    elem: np.ndarray
    nw: np.ndarray
    ns: np.ndarray
    nss: np.ndarray
    mv: np.ndarray
    cv: np.ndarray
    avv_inv: np.ndarray
    att: np.ndarray
    z: np.ndarray
    dmat: np.ndarray
    kc: np.ndarray
    cc: np.ndarray
    wc: np.ndarray
    vel: np.ndarray
    acc: np.ndarray


@dataclass(frozen=True, eq=False)
class VBISystem:
    """The assembled model of one run, without the road (build it with [assemble][driveby.solver.assemble]).

    Attributes
    ----------
    bridge : Bridge
    vehicles : tuple of Vehicle
        The convoy, rear first, then the traffic's vehicles in the order of ``traffic``.
    speed : SpeedProfile
    offsets : ndarray
        (n_vehicles,) front-contact offset of each vehicle ahead of the rear one (m).
    options : RunOptions
    time_step_rule : TimeStepRule
    dt : float
        The time step used (s).
    time : ndarray
        (nt,) s.
    contact_vehicle : ndarray
        (n_contacts,) vehicle index of every contact (each vehicle's contacts front first).
    contact_x : ndarray
        (n_contacts, nt) x of every contact (m).
    vehicle_dof_start : ndarray
        (n_vehicles + 1,) first vehicle DOF of each vehicle in the convoy's DOF vector.
    n_bridge_dof : int
        Bridge DOFs integrated (flexural; 0 for a rigid bridge).
    vehicle_stiffness : ndarray
        Convoy's internal stiffness matrix K_v (for the approach start's equilibrium).
    matrices : StepMatrices
        The arrays of the compiled step loop.
    traffic : tuple of TrafficVehicle
        The vehicles crossing with the convoy, not recorded (`driveby.model.TrafficVehicle`).
    """

    bridge: Bridge
    vehicles: tuple[Vehicle, ...]
    speed: SpeedProfile
    offsets: np.ndarray
    options: RunOptions
    time_step_rule: TimeStepRule
    dt: float
    time: np.ndarray
    contact_vehicle: np.ndarray
    contact_x: np.ndarray
    vehicle_dof_start: np.ndarray
    n_bridge_dof: int
    vehicle_stiffness: np.ndarray = field(repr=False)
    matrices: StepMatrices = field(repr=False)
    traffic: tuple[TrafficVehicle, ...] = field(default=(), repr=False)

    @property
    def n_convoy(self) -> int:
        """Vehicles of the convoy (the rest of ``vehicles`` are the traffic's)."""
        return len(self.vehicles) - len(self.traffic)

    def road_under(self, road: RoadProfile, orders) -> list[np.ndarray]:
        """The road's derivatives of ``orders`` under every contact at every step (each
        (n_contacts, nt)): ``road`` under the convoy and the traffic without a lane road of
        its own, each other traffic vehicle's lane road under its contacts."""
        if all(t.road is None for t in self.traffic):
            return road.derivatives(self.contact_x, orders)
        return self.roads_under([road], orders)[0]

    def roads_under(self, roads: Sequence[RoadProfile], orders) -> list[list[np.ndarray]]:
        """`road_under` for several roads of the convoy's lane (one chirp-z evaluation per
        wavenumber grid: `driveby.model._road.derivatives_of_many`); the traffic's lane
        roads are evaluated once and shared."""
        lanes = [(k, t.road) for k, t in enumerate(self.traffic) if t.road is not None]
        if not lanes:
            return derivatives_of_many(roads, self.contact_x, orders)
        own = np.ones(self.contact_vehicle.size, dtype=bool)
        fill = []
        for k, lane in lanes:
            rows = self.contact_vehicle == self.n_convoy + k
            own &= ~rows
            fill.append((rows, lane.derivatives(self.contact_x[rows], orders)))
        out = []
        for values in derivatives_of_many(roads, self.contact_x[own], orders):
            full = [np.empty(self.contact_x.shape) for _ in values]
            for d, v in zip(full, values, strict=True):
                d[own] = v
            for rows, lane_values in fill:
                for d, v in zip(full, lane_values, strict=True):
                    d[rows] = v
            out.append(full)
        return out

    @property
    def n_vehicle_dof(self) -> int:
        """DOFs of the whole convoy."""
        return int(self.vehicle_dof_start[-1])

    @property
    def front_contacts(self) -> np.ndarray:
        """(n_vehicles,) index of each vehicle's front contact."""
        return np.array([int(np.flatnonzero(self.contact_vehicle == i)[0])
                         for i in range(len(self.vehicles))])

    @property
    def body_dofs(self) -> np.ndarray:
        """(n_vehicles,) index of each vehicle's body DOF in the convoy's DOF vector."""
        return np.array([self.vehicle_dof_start[i] + v.body_dof
                         for i, v in enumerate(self.vehicles)])

    def memory_estimate(self, *, store_bridge: bool = True, n_roads: int = 1,
                        kept: int = 0) -> dict[str, float]:
        """Bytes a run of this system allocates, by part: the system's arrays, the road
        under the contacts, the histories kept, a batch's kept results."""
        return memory_estimate(self.time.size, self.contact_vehicle.size, self.n_vehicle_dof,
                               self.n_bridge_dof, store_bridge=store_bridge, n_roads=n_roads,
                               kept=kept)

    def initial_state(self, r0: np.ndarray, rp0: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u, u', u'') at t = 0 for the road values r0 (m) and slopes r'0 under the contacts.

        The bridge is at rest and undeformed; the vehicles are at rest, at zero
        ("on-bridge") or in static equilibrium on the road beneath them ("approach"); the
        accelerations satisfy the equations of motion at t = 0. ``r0`` and ``rp0`` are
        (n_contacts,) for one road or (n_roads, n_contacts) for many (then each state is
        (n_roads, n_dof): the equations are linear in the road, one solve serves all).
        """
        s = self.matrices
        nb, nv = self.n_bridge_dof, self.n_vehicle_dof
        r = np.atleast_2d(np.asarray(r0, dtype=float))
        rp = np.atleast_2d(np.asarray(rp0, dtype=float))
        n = r.shape[0]
        u = np.zeros((n, nb + nv))
        ud = np.zeros((n, nb + nv))
        if self.options.start == "approach":
            ktot = self.vehicle_stiffness + (s.att.T * s.kc) @ s.att
            u[:, nb:] = np.linalg.solve(ktot, s.att.T @ (s.kc * r).T).T
        q, qd = u[:, nb:], ud[:, nb:]
        # bridge at rest and undeformed: u_c = r, u_c' = v r'
        from ._steps import tyre_force

        # the kernels' contact law, evaluated by NumPy (its Python function: no compilation)
        force = tyre_force.py_func(s.wc, s.kc, s.cc, q @ s.att.T - r,
                                   qd @ s.att.T - s.vel[:, 0] * rp)
        udd = np.zeros((n, nb + nv))
        rhs = -qd @ s.cv.T - q @ self.vehicle_stiffness.T - (force + s.wc) @ s.att
        udd[:, nb:] = np.linalg.solve(s.mv, rhs.T).T
        if nb:
            from scipy.linalg import solveh_banded

            load = np.zeros((n, nb))
            for j, e in enumerate(s.elem[:, 0]):
                if e >= 0:
                    d = s.edofs[e]
                    ok = d >= 0
                    load[:, d[ok]] += s.nw[j, 0][ok] * force[:, j, None]
            udd[:, :nb] = solveh_banded(s.mband, load.T, lower=True).T  # M_b in band storage
        if np.ndim(r0) == 1:
            return u[0], ud[0], udd[0]
        return u, ud, udd


def _offsets(offsets, n: int) -> np.ndarray:
    if offsets is None:
        if n > 1:
            raise InputError(f"`offsets` is required for {n} vehicles (one per vehicle).")
        return np.zeros(1)
    off = finite_array("offsets", offsets, ndim=1)
    if off.size != n:
        raise InputError(f"`offsets` must hold one value per vehicle ({n}), got {off.size}.")
    if off[0] != 0.0:
        raise InputError(f"`offsets[0]` must be 0 (the rear vehicle), got {off[0]}.")
    if np.any(np.diff(off) <= 0):
        raise InputError(f"`offsets` must be strictly increasing, got {off.tolist()}.")
    return off


def half_bandwidth(a) -> int:
    """Largest |i - j| of a non-zero a[i, j] (dense or scipy.sparse)."""
    i, j = a.nonzero()
    return int(np.max(np.abs(i - j))) if i.size else 0


def to_band(a, p: int) -> np.ndarray:
    """Lower band storage band[d, j] = a[j + d, j] of a symmetric matrix (dense or sparse)."""
    n = a.shape[0]
    band = np.zeros((p + 1, n))
    for d in range(p + 1):
        band[d, : n - d] = a.diagonal(-d)
    return band


def run_geometry(length: float, fleet, off: np.ndarray, opts: RunOptions
                 ) -> tuple[np.ndarray, float]:
    """(front-contact start positions (n_vehicles,), travel distance) of a run (m): from
    the offsets on the bridge ("on-bridge", travel L), or behind the approach ("approach",
    travel L + exit + the rear vehicle's length from its start)."""
    if opts.start == "on-bridge":
        return off.copy(), float(length)
    x0 = off - off[-1] - opts.approach_length
    return x0, float(length + opts.exit_length + fleet[0].length - x0[0])


def vehicle_step(coef: np.ndarray, mv, cv, kv, att, kc, cc) -> tuple[np.ndarray, ...]:
    """The vehicles' step matrices for Newmark's ``coef``: A_vv^-1 (A_vv = K_v + a0 M_v +
    a1 C_v + a^T diag(kappa) a, kappa = k + a1 c), Z = A_vv^-1 a^T and D = kappa a Z;
    ``coef`` (n, 8) gives them for n steps at once (stacked along a first axis)."""
    c = np.asarray(coef)[..., None, None]
    a0, a1 = c[..., 0, :, :], c[..., 1, :, :]
    kappa = kc + a1[..., 0] * cc  # (.., n_contacts)
    avv_inv = np.linalg.inv(kv + a0 * mv + a1 * cv + np.einsum("jk,...j,jl->...kl", att, kappa,
                                                                  att))
    z = avv_inv @ att.T
    return avv_inv, z, kappa[..., :, None] * (att @ z)


def assemble(bridge: Bridge, vehicles: Vehicle | Sequence[Vehicle],
             speed: float | SpeedProfile, offsets: Sequence[float] | None = None,
             roads: Sequence[RoadProfile] = (), options: RunOptions | None = None,
             *, store_bridge: bool = False, kept: int = 0,
             traffic: TrafficVehicle | Sequence[TrafficVehicle] | None = None) -> VBISystem:
    """Validate a run's inputs and assemble its [VBISystem][driveby.solver.VBISystem].

    Parameters
    ----------
    bridge : Bridge
        The finite-element bridge.
    vehicles : Vehicle or sequence of Vehicle
        One vehicle or a convoy, rear first.
    speed : float or SpeedProfile
        Convoy speed (m/s) or speed history shared by all vehicles.
    offsets : sequence of float, optional
        Front-contact offset (m) of each vehicle ahead of the rear one's (``offsets[0] ==
        0``, strictly increasing). Default 0 for a single vehicle.
    roads : sequence of RoadProfile
        The roads the system will run on: each must cover the contacts' path, and the
        roughest sets the time-step rule's road limit. Empty: a smooth road.
    options : RunOptions, optional
        Start convention, time step, integration, memory limit (defaults of
        [RunOptions][driveby.RunOptions]).
    store_bridge, kept
        What the run will keep (bridge histories; (n_roads, n_vehicles, nt) arrays of a
        batch), for the memory check made before anything is allocated.
    traffic : TrafficVehicle or sequence of TrafficVehicle, optional
        Other vehicles crossing during the run, each at its own speed and direction
        (`driveby.model.TrafficVehicle`): integrated with the convoy, not recorded.

    Returns
    -------
    VBISystem

    Raises
    ------
    InputError
        A bad input, named.

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 10)
    >>> system = db.solver.assemble(bridge, db.SprungMass(1000.0, 170e3), 10.0)
    >>> system.n_bridge_dof, system.n_vehicle_dof
    (20, 1)
    """
    from scipy.linalg import cholesky_banded

    opts = RunOptions() if options is None else options
    if not isinstance(opts, RunOptions):
        raise InputError(f"`options` must be a driveby RunOptions, got {type(opts).__name__}.")
    if not isinstance(bridge, Bridge):
        raise InputError(f"`bridge` must be a driveby.Bridge, got {type(bridge).__name__}.")
    fleet = convoy(vehicles)
    others = as_traffic(traffic)
    everyone = fleet + tuple(t.vehicle for t in others)
    profile = as_speed_profile(speed)
    roads = list(roads) or [RoadProfile.smooth()]
    for road in roads:
        if not isinstance(road, RoadProfile):
            raise InputError(f"`road` must be a driveby.RoadProfile, got {type(road).__name__}.")
    off = _offsets(offsets, len(fleet))
    if not opts.rigid_bridge and opts.n_modes > bridge.flexural_dofs.size:
        raise InputError(f"`n_modes` must be <= {bridge.flexural_dofs.size} (the mesh's flexural "
                         f"modes), got {opts.n_modes}.")
    for i in range(1, len(fleet)):  # vehicle i's rear contact ahead of vehicle i-1's front
        gap = off[i] - fleet[i].length - off[i - 1]
        if gap <= 0:
            raise InputError(f"`offsets`: vehicle {i} (front at {off[i]:g} m, "
                             f"{fleet[i].length:g} m long) overlaps vehicle {i - 1} (front at "
                             f"{off[i - 1]:g} m); give offsets[{i}] > "
                             f"{off[i - 1] + fleet[i].length:g}.")
    length = bridge.length
    if opts.start == "on-bridge" and off[-1] >= length:
        raise InputError(
            f"`offsets` must all be < the bridge length {length} m with start='on-bridge', "
            f"got {off[-1]}."
        )

    # ---- geometry of the run: front-contact start positions and travel distance
    x0, travel = run_geometry(length, fleet, off, opts)
    t_end = profile.time_to_travel(travel)
    roughest = max(roads + [t.road for t in others if t.road is not None],
                   key=lambda r: r.max_spatial_frequency)
    fastest = max([profile.max_speed(t_end)] + [t.speed for t in others])
    rule = time_step_rule(bridge, everyone, fastest, roughest,
                          n_modes=opts.n_modes, rigid_bridge=opts.rigid_bridge)
    if opts.dt is None:
        # the rule's step, shortened so that a whole number of steps spans the run
        step = t_end / np.ceil(t_end / rule.dt - 1e-9)
    else:
        step = opts.dt
        if step > rule.dt * (1 + 1e-9):
            warnings.warn(
                f"dt={step:g} s is coarser than the accuracy rule's {rule.dt:.3g} s "
                f"(bridge modes {rule.bridge:.3g} s, vehicle {rule.vehicle:.3g} s, "
                f"roughness {rule.road:.3g} s); running anyway.",
                TimeStepWarning, stacklevel=3,
            )
    nt = int(np.ceil(t_end / step - 1e-9)) + 1
    n_contacts = sum(v.n_contacts for v in everyone)
    n_bridge = 0 if opts.rigid_bridge else int(bridge.flexural_dofs.size)
    n_vdof = sum(v.n_dof for v in everyone)
    try:
        check_memory(memory_estimate(nt, n_contacts, n_vdof, n_bridge,
                                     store_bridge=store_bridge, n_roads=len(roads), kept=kept),
                     opts)
        check_time(time_estimate(nt, n_contacts, n_vdof, n_bridge, n_roads=len(roads)), opts)
    except InputError as exc:
        if opts.dt is not None:
            raise
        # the rule's step made the run this large: say which part of the model sets it
        limits = {"the bridge's modes": rule.bridge, "the vehicles' fastest mode": rule.vehicle,
                  "the road's roughness at this speed": rule.road}
        what = min(limits, key=lambda k: limits[k])
        raise InputError(f"{exc} (The time-step rule's dt = {rule.dt:.3g} s, {float(nt):.3g} "
                         f"steps, is set by {what}: check its parameters.)") from None
    time = np.arange(nt) * step
    travelled = profile.distance(time)

    # ---- contacts: every vehicle's contacts, concatenated
    owner = np.concatenate([np.full(v.n_contacts, i) for i, v in enumerate(everyone)])
    n_convoy_contacts = sum(v.n_contacts for v in fleet)
    behind = np.concatenate([v.contact_offsets for v in fleet])
    xc = np.concatenate([(x0[owner[:n_convoy_contacts]] - behind)[:, None] + travelled[None, :]]
                        + [t.contact_x(time, length) for t in others])
    same_lane = np.concatenate([np.ones(n_convoy_contacts, dtype=bool)]
                               + [np.full(t.vehicle.n_contacts, t.road is None) for t in others])
    paths = [(roads, xc[same_lane], "`road`")] + [
        ([t.road], t.contact_x(time, length), f"`traffic[{k}].road`")
        for k, t in enumerate(others) if t.road is not None]
    for lane_roads, x_lane, name in paths:
        lo, hi = float(x_lane.min()), float(x_lane.max())
        for road in lane_roads:
            if not road.covers(lo, hi):
                raise InputError(
                    f"{name} must cover the contacts' path [{lo:.4g}, {hi:.4g}] m; its extent "
                    f"is [{road.extent[0]:.4g}, {road.extent[1]:.4g}] m."
                )

    # ---- bridge
    coef = opts.newmark.constants(step)
    if opts.rigid_bridge:
        nb = 0
        elem = -np.ones(xc.shape, dtype=np.int64)
        nw = ns = nss = np.zeros((*xc.shape, 4))
        chol = mband = cband = np.zeros((1, 0))
        edofs = np.zeros((1, 4), dtype=np.int64)
    else:
        kb, mb, cb = bridge.matrices("flexural", sparse=True)
        nb = kb.shape[0]
        elem_f, nw, ns, nss = bridge.shape_functions(xc)
        elem = elem_f.astype(np.int64)
        edofs = bridge.element_dofs
        p = half_bandwidth(kb)
        chol = cholesky_banded(to_band(kb + coef[0] * mb + coef[1] * cb, p), lower=True)
        mband, cband = to_band(mb, p), to_band(cb, p)

    # ---- vehicles: block-diagonal internal matrices, contact arrays
    start_dof = np.cumsum([0] + [v.n_dof for v in everyone])
    nv = int(start_dof[-1])
    mv, cv, kv = (np.zeros((nv, nv)) for _ in range(3))
    att = np.zeros((owner.size, nv))
    row = 0
    for i, v in enumerate(everyone):
        sl = slice(start_dof[i], start_dof[i + 1])
        mv[sl, sl], cv[sl, sl], kv[sl, sl] = v.internal_matrices()
        att[row:row + v.n_contacts, sl] = v.contact_attachment
        row += v.n_contacts
    kc = np.concatenate([v.contact_stiffness for v in everyone])
    cc = np.concatenate([v.contact_damping for v in everyone])
    wc = np.concatenate([v.static_contact_loads(opts.gravity) for v in everyone])
    # each contact's dx/dt and d2x/dt2: the convoy's history, a traffic vehicle's constant
    vel = np.empty(xc.shape)
    acc = np.zeros(xc.shape)
    vel[:n_convoy_contacts] = profile.speed(time)
    acc[:n_convoy_contacts] = profile.acceleration(time)
    for k, t in enumerate(others):
        vel[owner == len(fleet) + k] = t.velocity
    avv_inv, z, dmat = vehicle_step(coef, mv, cv, kv, att, kc, cc)
    matrices = StepMatrices(
        coef=coef, chol=chol, mband=mband, cband=cband, edofs=edofs, elem=elem, nw=nw, ns=ns,
        nss=nss, mv=mv, cv=cv, avv_inv=avv_inv, att=att, z=z, dmat=dmat,
        kc=kc, cc=cc, wc=wc, vel=vel, acc=acc)
    return VBISystem(
        bridge=bridge, vehicles=everyone, speed=profile, offsets=off, options=opts,
        time_step_rule=rule, dt=float(step), time=time, contact_vehicle=owner,
        contact_x=xc, vehicle_dof_start=start_dof, n_bridge_dof=nb,
        vehicle_stiffness=kv, matrices=matrices, traffic=others)
