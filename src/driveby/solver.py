"""Vehicle-bridge interaction by finite elements and Newmark-beta (paper Section 3).

:func:`simulate` sets the model up (bridge matrices factored once, shape functions and
road under every contact at every step, vectorised) and hands the step loop to the
compiled kernel in :mod:`driveby._kernel`.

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
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ._validation import InputError, TimeStepWarning, choice, finite_array, non_negative, positive
from .bridge import Bridge
from .kinematics import SpeedProfile, as_speed_profile
from .newmark import AVERAGE_ACCELERATION, Newmark, max_omega_dt
from .road import RoadProfile
from .vehicles import GRAVITY, Vehicle

Start = Literal["on-bridge", "approach"]

#: Accuracy rule: period error of the highest bridge mode of interest (relative).
PERIOD_ERROR_TOLERANCE = 1e-3
#: Accuracy rule: steps per period of vehicle modes and of the highest roughness frequency.
STEPS_PER_PERIOD = 20


@dataclass(frozen=True)
class TimeStepRule:
    """driveby's default time step and what sets it (all in s).

    ``dt = min(bridge, vehicle, road)`` where ``bridge`` keeps Newmark's period error below
    0.1 % for the highest bridge mode of interest and ``vehicle``, ``road`` give 20 steps
    per period of the fastest vehicle mode and of the highest roughness frequency (spatial
    band times the highest speed).
    """

    dt: float
    bridge: float
    vehicle: float
    road: float


def time_step_rule(bridge: Bridge, vehicles: Sequence[Vehicle], max_speed: float,
                   road: RoadProfile, *, n_modes: int = 3, rigid_bridge: bool = False,
                   ) -> TimeStepRule:
    """The accuracy rule for the time step (see :class:`TimeStepRule`)."""
    if rigid_bridge:
        dt_b = np.inf
    else:
        n = min(n_modes, bridge.flexural_dofs.size)
        omega = bridge.modal_analysis(n).angular_frequencies[-1]
        dt_b = max_omega_dt(PERIOD_ERROR_TOLERANCE) / omega
    f_v = max(float(np.max(v.frequencies())) for v in vehicles)
    dt_v = 1.0 / (STEPS_PER_PERIOD * f_v)
    f_r = road.max_spatial_frequency / (2 * np.pi) * max_speed
    dt_r = 1.0 / (STEPS_PER_PERIOD * f_r) if f_r > 0 else np.inf
    return TimeStepRule(float(min(dt_b, dt_v, dt_r)), float(dt_b), float(dt_v), float(dt_r))


def simulate(
    bridge: Bridge,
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
):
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
        Start convention (module docstring).
    approach_length, exit_length : float
        Rigid road (m) before the bridge for the front vehicle, and after the bridge for
        the rear vehicle (``"approach"`` only).
    dt : float, optional
        Time step (s). Default: :func:`time_step_rule`, shortened so that a whole number
        of steps spans the run. A coarser step warns (:class:`TimeStepWarning`) and runs;
        the last step may then end up to one step past the end of the run.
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
        :meth:`SimulationResult.bridge_displacement`).

    Returns
    -------
    SimulationResult
    """
    from . import _kernel
    from .results import SimulationResult

    road = RoadProfile.smooth() if road is None else road
    md = _prepare(bridge, vehicles, speed, offsets, [road], start=start,
                  approach_length=approach_length, exit_length=exit_length, dt=dt,
                  rigid_bridge=rigid_bridge, gravity=gravity, newmark=newmark, n_modes=n_modes)
    rr, rp, rpp = road.derivatives(md.xc, (0, 1, 2))
    u, ud, udd = md.initial_state(rr[:, 0], rp[:, 0])
    nt, nb, nv = md.time.size, md.nb, md.mv.shape[0]
    keep = store_bridge and nb > 0
    out_ub = np.zeros((nt if keep else 0, nb))
    out_ab = np.zeros((nt if keep else 0, nb))
    out_q, out_qd, out_qdd = (np.zeros((nt, nv)) for _ in range(3))
    out_uc, out_vc, out_ac, out_f = (np.zeros((md.owner.size, nt)) for _ in range(4))
    _kernel.integrate(md.coef, md.chol, md.mband, md.cband, md.edofs, md.elem, md.nw, md.ns,
                      md.nss, md.mv, md.cv, md.avv_inv, md.att, md.z, md.dmat, md.kc, md.cc,
                      md.wc, md.vel, md.acc, rr, rp, rpp, u, ud, udd, out_ub, out_ab, out_q,
                      out_qd, out_qdd, out_uc, out_vc, out_ac, out_f)
    per_vehicle = tuple(
        (out_q[:, a:b].T.copy(), out_qd[:, a:b].T.copy(), out_qdd[:, a:b].T.copy())
        for a, b in zip(md.start_dof[:-1], md.start_dof[1:], strict=True)
    )
    return SimulationResult(
        time=md.time, bridge=bridge, vehicles=md.fleet, offsets=md.offsets, road=road,
        speed=md.profile, start=md.start, dt=md.dt, rigid_bridge=rigid_bridge,
        time_step_rule=md.rule, contact_vehicle=md.owner, contact_positions=md.xc,
        contact_force=out_f, contact_displacement=out_uc, contact_velocity=out_vc,
        contact_acceleration=out_ac, road_elevation=rr, vehicle_states=per_vehicle,
        bridge_dof_displacement=out_ub if keep else None,
        bridge_dof_acceleration=out_ab if keep else None,
        gravity=md.gravity, approach_length=md.approach, exit_length=md.exit,
    )


class _Model:
    """Everything a run needs apart from the road: geometry, time grid, matrices."""

    def initial_state(self, r0: np.ndarray, rp0: np.ndarray):
        """(u, u', u'') at t = 0 for the road values r0, r'0 under the contacts."""
        nb, nv = self.nb, self.mv.shape[0]
        u = np.zeros(nb + nv)
        ud = np.zeros(nb + nv)
        if self.start == "approach":
            ktot = self.kv + (self.att.T * self.kc) @ self.att
            u[nb:] = np.linalg.solve(ktot, self.att.T @ (self.kc * r0))
        udd = _initial_acceleration(self.bridge, nb, self.rigid, u, ud, self.mv, self.cv,
                                    self.kv, self.att, self.kc, self.cc, self.wc,
                                    self.elem[:, 0], self.nw[:, 0], r0, rp0, self.vel[0])
        return u, ud, udd


def _prepare(bridge, vehicles, speed, offsets, roads, *, start, approach_length, exit_length,
             dt, rigid_bridge, gravity, newmark, n_modes) -> _Model:
    """Validate the inputs and build the model of a run (module docstring)."""
    from scipy.linalg import cholesky_banded

    if not isinstance(bridge, Bridge):
        raise InputError(f"`bridge` must be a driveby.Bridge, got {type(bridge).__name__}.")
    fleet = (vehicles,) if isinstance(vehicles, Vehicle) else tuple(vehicles)
    if not fleet or not all(isinstance(v, Vehicle) for v in fleet):
        raise InputError("`vehicles` must be a Vehicle or a non-empty sequence of Vehicles.")
    profile = as_speed_profile(speed)
    for road in roads:
        if not isinstance(road, RoadProfile):
            raise InputError(f"`road` must be a driveby.RoadProfile, got {type(road).__name__}.")
    start = choice("start", start, ("on-bridge", "approach"))
    g = positive("gravity", gravity)
    approach = non_negative("approach_length", approach_length)
    exit_ = non_negative("exit_length", exit_length)
    if start == "on-bridge" and (approach > 0 or exit_ > 0):
        raise InputError("`approach_length` and `exit_length` apply to start='approach' only.")
    off = _offsets(offsets, len(fleet))
    length = bridge.length
    if start == "on-bridge" and off[-1] >= length:
        raise InputError(
            f"`offsets` must all be < the bridge length {length} m with start='on-bridge', "
            f"got {off[-1]}."
        )
    md = _Model()
    md.bridge, md.fleet, md.profile, md.start, md.offsets = bridge, fleet, profile, start, off
    md.gravity, md.approach, md.exit, md.rigid = g, approach, exit_, rigid_bridge

    # ---- geometry of the run: front-contact start positions and travel distance
    if start == "on-bridge":
        x0 = off.copy()
        travel = length
    else:
        x0 = off - off[-1] - approach
        travel = length + exit_ + fleet[0].length - x0[0]
    t_end = profile.time_to_travel(travel)
    roughest = max(roads, key=lambda r: r.max_spatial_frequency)
    rule = time_step_rule(bridge, fleet, profile.max_speed(t_end), roughest,
                          n_modes=n_modes, rigid_bridge=rigid_bridge)
    if dt is None:
        # the rule's step, shortened so that a whole number of steps spans the run
        step = t_end / np.ceil(t_end / rule.dt - 1e-9)
    else:
        step = positive("dt", dt)
        if step > rule.dt * (1 + 1e-9):
            warnings.warn(
                f"dt={step:g} s is coarser than the accuracy rule's {rule.dt:.3g} s "
                f"(bridge modes {rule.bridge:.3g} s, vehicle {rule.vehicle:.3g} s, "
                f"roughness {rule.road:.3g} s); running anyway.",
                TimeStepWarning, stacklevel=3,
            )
    md.rule, md.dt = rule, step
    nt = int(np.ceil(t_end / step - 1e-9)) + 1
    md.time = np.arange(nt) * step
    travelled = profile.distance(md.time)
    md.vel = profile.speed(md.time)
    md.acc = profile.acceleration(md.time)

    # ---- contacts: every vehicle's contacts, concatenated
    md.owner = np.concatenate([np.full(v.n_contacts, i) for i, v in enumerate(fleet)])
    behind = np.concatenate([v.contact_offsets for v in fleet])
    md.xc = (x0[md.owner] - behind)[:, None] + travelled[None, :]
    lo, hi = float(md.xc.min()), float(md.xc.max())
    for road in roads:
        if not road.covers(lo, hi):
            raise InputError(
                f"`road` must cover the contacts' path [{lo:.4g}, {hi:.4g}] m; its extent is "
                f"[{road.extent[0]:.4g}, {road.extent[1]:.4g}] m."
            )

    # ---- bridge
    md.coef = coef = newmark.constants(step)
    if rigid_bridge:
        md.nb = 0
        md.elem = -np.ones(md.xc.shape, dtype=np.int64)
        md.nw = md.ns = md.nss = np.zeros((*md.xc.shape, 4))
        md.chol = md.mband = md.cband = np.zeros((1, 0))
        md.edofs = np.zeros((1, 4), dtype=np.int64)
    else:
        kb, mb, cb = bridge.matrices("flexural")
        md.nb = kb.shape[0]
        elem, md.nw, md.ns, md.nss = bridge.shape_functions(md.xc)
        md.elem = elem.astype(np.int64)
        md.edofs = bridge.element_dofs
        p = _half_bandwidth(kb)
        md.chol = cholesky_banded(_to_band(kb + coef[0] * mb + coef[1] * cb, p), lower=True)
        md.mband, md.cband = _to_band(mb, p), _to_band(cb, p)

    # ---- vehicles: block-diagonal internal matrices, contact arrays
    nv = sum(v.n_dof for v in fleet)
    mv, cv, kv = (np.zeros((nv, nv)) for _ in range(3))
    att = np.zeros((md.owner.size, nv))
    md.start_dof = np.cumsum([0] + [v.n_dof for v in fleet])
    row = 0
    for i, v in enumerate(fleet):
        sl = slice(md.start_dof[i], md.start_dof[i + 1])
        m_i, c_i, k_i = v.internal_matrices()
        mv[sl, sl], cv[sl, sl], kv[sl, sl] = m_i, c_i, k_i
        att[row:row + v.n_contacts, sl] = v.contact_attachment
        row += v.n_contacts
    md.mv, md.cv, md.kv, md.att = mv, cv, kv, att
    md.kc = np.concatenate([v.contact_stiffness for v in fleet])
    md.cc = np.concatenate([v.contact_damping for v in fleet])
    md.wc = np.concatenate([v.static_contact_loads(g) for v in fleet])
    kappa = md.kc + coef[1] * md.cc
    avv = kv + coef[0] * mv + coef[1] * cv + (att.T * kappa) @ att
    md.avv_inv = np.linalg.inv(avv)
    md.z = md.avv_inv @ att.T
    md.dmat = kappa[:, None] * (att @ md.z)
    return md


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


def _half_bandwidth(a: np.ndarray) -> int:
    i, j = np.nonzero(a)
    return int(np.max(np.abs(i - j))) if i.size else 0


def _to_band(a: np.ndarray, p: int) -> np.ndarray:
    """Lower band storage band[d, j] = a[j + d, j] of a symmetric matrix."""
    n = a.shape[0]
    band = np.zeros((p + 1, n))
    for d in range(p + 1):
        band[d, : n - d] = np.diagonal(a, -d)
    return band


def _initial_acceleration(bridge, nb, rigid, u, ud, mv, cv, kv, att, kc, cc, wc,
                          elem0, nw0, r0, rp0, v0) -> np.ndarray:
    """Accelerations that satisfy the equations of motion at t = 0 (bridge at rest)."""
    nv = mv.shape[0]
    q, qd = u[nb:], ud[nb:]
    # bridge at rest and undeformed: u_c = r, u_c' = v r'
    force = -wc + kc * (att @ q - r0) + cc * (att @ qd - v0 * rp0)
    out = np.zeros(nb + nv)
    out[nb:] = np.linalg.solve(mv, -cv @ qd - kv @ q - att.T @ (force + wc))
    if not rigid and nb:
        _, mb, _ = bridge.matrices("flexural")
        load = np.zeros(nb)
        edofs = bridge.element_dofs
        for j, e in enumerate(elem0):
            if e >= 0:
                d = edofs[e]
                ok = d >= 0
                load[d[ok]] += nw0[j][ok] * force[j]
        out[:nb] = np.linalg.solve(mb, load)
    return out
