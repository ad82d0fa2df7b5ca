"""The results of a crossing: one response type per genuinely different thing.

- `Crossing`: what every result has (the time grid, where every contact is, "on the
  bridge");
- `SimulationResult`: one road, every history (vehicles' DOFs by name, contacts, the
  bridge's DOFs);
- `BatchResult`: many roads, the vehicles' body histories with a leading realization
  axis; what ``simulate_batch(reduce=...)`` hands over a chunk at a time is a
  `BatchResult` of that chunk (``first_road`` says which roads).

The results hold histories and thin methods: internal forces and dynamic amplification
are computed by `driveby.analysis` (``_internal_forces``), NetCDF is written by
`driveby.io` (``_netcdf``).

Units: s, m, m/s, m/s^2, N. Displacements and accelerations positive upward; vehicle
DOFs measured from static equilibrium on a flat road; contact forces are the force on
the surface beneath the contact, positive upward (a weight is negative).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..analysis import Spectrum, amplitude_spectrum
from ..model import (
    GRAVITY,
    ON_BRIDGE_TOLERANCE,
    Bridge,
    RoadProfile,
    SpeedProfile,
    Vehicle,
    vehicle_on_bridge,
)
from ..validation import InputError
from ._time_step import TimeStepRule

__all__ = ["ON_BRIDGE_TOLERANCE", "BatchResult", "BridgeDofs", "Crossing", "SimulationResult",
           "VehicleResponse"]


@dataclass(frozen=True, eq=False)
class VehicleResponse:
    """Every DOF of one vehicle: (n_dof, nt) displacement (m or rad), velocity (m/s or
    rad/s) and acceleration (m/s^2 or rad/s^2), DOFs named by ``dof_names``."""

    dof_names: tuple[str, ...]
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray




class BridgeDofs:
    """The bridge's DOF histories of a run, (nt, n_bridge_dof) each: given, or computed
    once on first use from the modal coordinates the run stepped in (u = q Phi^T).

    Parameters
    ----------
    histories : (displacement, velocity, acceleration), optional
        The physical histories (velocity may be None: an undamped bridge).
    modes : ndarray, optional
        (n_bridge_dof, n_modes) Phi, with ``modal`` the (nt, n_modes) modal displacements
        or a function that computes them (a second pass of the run), ``start`` the modal
        velocities and accelerations at step 0 and ``coef`` Newmark's constants: the modal
        rates are replayed from them by the run's Newmark update
        (`_modal_kernel.replay_rates`): its numbers to round-off.
    damped : bool
        Whether velocities are kept (they enter a force only through damping).
    """

    def __init__(self, histories=None, *, modes=None, modal=None, start=None, coef=None,
                 damped: bool = True):
        self._given = histories
        self._modes, self._source, self._damped = modes, modal, damped
        self._start, self._coef = start, coef

    @functools.cached_property
    def _modal(self) -> np.ndarray:
        return self._source() if callable(self._source) else self._source

    @functools.cached_property
    def _modal_rates(self) -> tuple[np.ndarray, np.ndarray]:
        from ._modal_kernel import replay_rates

        ud, udd = np.empty_like(self._modal), np.empty_like(self._modal)
        ud0, udd0 = self._start
        replay_rates(self._coef, self._modal, ud0, udd0, ud, udd)
        return ud, udd

    def _physical(self, k: int) -> np.ndarray:
        if self._given is not None:
            return self._given[k]
        modal = self._modal if k == 0 else self._modal_rates[k - 1]
        return modal @ self._modes.T

    @functools.cached_property
    def displacement(self) -> np.ndarray:
        """(nt, n_bridge_dof) m (rotations rad)."""
        return self._physical(0)

    @functools.cached_property
    def velocity(self) -> np.ndarray | None:
        """(nt, n_bridge_dof) m/s, or None for an undamped bridge."""
        if self._given is not None:
            return self._given[1]
        return self._physical(1) if self._damped else None

    @functools.cached_property
    def acceleration(self) -> np.ndarray:
        """(nt, n_bridge_dof) m/s^2."""
        return self._physical(2)


@dataclass(frozen=True, eq=False)
class Crossing:
    """What every result of a crossing has: the time grid and where the contacts are.

    "On the bridge" has one meaning for every result: vehicle i is on the bridge from its
    front contact reaching x = 0 to its rear contact reaching x = L (both included, with
    `ON_BRIDGE_TOLERANCE` for round-off).

    Attributes
    ----------
    time : ndarray
        (nt,) s.
    dt : float
        Time step (s).
    time_step_rule : TimeStepRule
        The accuracy rule's step and what set it.
    bridge_length : float
        Total length of the bridge (m).
    contact_vehicle : ndarray
        (n_contacts,) vehicle index of every contact (each vehicle's contacts front first).
    contact_x : ndarray
        (n_contacts, nt) x of every contact (m).
    """

    time: np.ndarray
    dt: float
    time_step_rule: TimeStepRule
    bridge_length: float
    contact_vehicle: np.ndarray
    contact_x: np.ndarray

    @property
    def n_vehicles(self) -> int:
        """Vehicles in the convoy."""
        return int(self.contact_vehicle.max()) + 1

    def _ends(self, last: bool) -> np.ndarray:
        idx = [np.flatnonzero(self.contact_vehicle == i) for i in range(self.n_vehicles)]
        return np.array([int(r[-1] if last else r[0]) for r in idx])

    @property
    def front_contact_x(self) -> np.ndarray:
        """(n_vehicles, nt) x of each vehicle's front contact (m)."""
        return self.contact_x[self._ends(last=False)]

    @property
    def rear_contact_x(self) -> np.ndarray:
        """(n_vehicles, nt) x of each vehicle's rear contact (m)."""
        return self.contact_x[self._ends(last=True)]

    def on_bridge(self, i: int = 0) -> np.ndarray:
        """(nt,) True while vehicle ``i`` is on the bridge: from its front contact reaching
        x = 0 to its rear contact reaching x = L."""
        self._check_vehicle(i)
        rows = self.contact_x[self.contact_vehicle == i]
        return vehicle_on_bridge(rows[0], rows[-1], self.bridge_length)

    def _check_vehicle(self, i: int) -> None:
        if not (isinstance(i, (int, np.integer)) and 0 <= i < self.n_vehicles):
            raise InputError(f"vehicle index must be in 0..{self.n_vehicles - 1}, got {i!r}.")

    def _body_acceleration(self, k: int | None) -> np.ndarray:
        """(n_vehicles, nt) body accelerations (of realization ``k`` for a batch): each
        result type's own."""
        raise NotImplementedError

    def record(self, k: int | None = None):
        """The crossing's records as measured data are held (`driveby.io.Record`: time,
        each vehicle's body acceleration, its front-contact x), of realization ``k`` for
        a batch: what `driveby identify` reads and the methods' tracks come from."""
        from ..io import Record

        return Record(self.time, self._body_acceleration(k), self.front_contact_x)

    def track(self, i: int = 0, k: int | None = None):
        """Vehicle ``i``'s `driveby.io.Track` (time, body acceleration, front-contact x), of
        realization ``k`` for a batch."""
        self._check_vehicle(i)
        return self.record(k).track(i)


@dataclass(frozen=True, eq=False)
class SimulationResult(Crossing):
    """Time histories of a VBI run (see the module docstring for units and signs).

    Besides the fields of [Crossing][driveby.solver.Crossing]:

    Attributes
    ----------
    contact_force : ndarray
        (n_contacts, nt) force on the surface beneath, positive upward (N).
    contact_displacement, contact_velocity, contact_acceleration : ndarray
        (n_contacts, nt) bridge plus road under each contact, and its time derivatives:
        the ground truth of the contact-point response.
    road_elevation : ndarray
        (n_contacts, nt) r(x) under each contact (m).
    bridge_dofs : BridgeDofs or None
        The bridge's DOF histories (``store_bridge=True``); also as
        ``bridge_dof_displacement``, ``bridge_dof_velocity``, ``bridge_dof_acceleration``.
    vehicles : tuple of Vehicle
        The convoy (rear first), then the traffic's vehicles: every per-vehicle array has
        one row per vehicle in this order, every contact array one per contact.
    traffic : tuple of TrafficVehicle
        The vehicles crossing with the convoy (``simulate(traffic=...)``); the convoy is
        ``vehicles[:n_convoy]``.
    """

    bridge: Bridge
    vehicles: tuple[Vehicle, ...]
    offsets: np.ndarray
    road: RoadProfile
    speed: SpeedProfile
    start: str
    rigid_bridge: bool
    contact_force: np.ndarray
    contact_displacement: np.ndarray
    contact_velocity: np.ndarray
    contact_acceleration: np.ndarray
    road_elevation: np.ndarray
    vehicle_states: tuple[VehicleResponse, ...] = field(repr=False)
    bridge_dofs: BridgeDofs | None = field(default=None, repr=False)
    gravity: float = GRAVITY
    approach_length: float = 0.0
    exit_length: float = 0.0
    traffic: tuple = field(default=(), repr=False)

    @property
    def n_convoy(self) -> int:
        """Vehicles of the convoy (the first rows; the rest are the traffic's)."""
        return len(self.vehicles) - len(self.traffic)

    # ------------------------------------------------------------------ vehicles
    def vehicle(self, i: int) -> VehicleResponse:
        """All DOFs of vehicle ``i`` (0 = rear)."""
        self._check_vehicle(i)
        return self.vehicle_states[i]

    def _body(self, name: str) -> np.ndarray:
        return np.stack([getattr(s, name)[veh.body_dof] for s, veh in
                         zip(self.vehicle_states, self.vehicles, strict=True)])

    @property
    def vehicle_displacement(self) -> np.ndarray:
        """(n_vehicles, nt) body (sprung mass) vertical displacement (m)."""
        return self._body("displacement")

    @property
    def vehicle_velocity(self) -> np.ndarray:
        """(n_vehicles, nt) body vertical velocity (m/s)."""
        return self._body("velocity")

    @property
    def vehicle_acceleration(self) -> np.ndarray:
        """(n_vehicles, nt) body (sprung mass) vertical acceleration (m/s^2)."""
        return self._body("acceleration")

    def _body_acceleration(self, k: int | None) -> np.ndarray:
        if k is not None:
            raise InputError(f"a single run has no realization index, got k={k!r}.")
        return self.vehicle_acceleration

    def wheel_acceleration(self, i: int = 0) -> np.ndarray:
        """(n_contacts of vehicle i, nt) vertical acceleration (m/s^2, up) of the points the
        contact springs hang from (each wheel's axle point; a group wheel moves with its
        group's bounce and rotation), front to rear."""
        self._check_vehicle(i)
        return self.vehicles[i].contact_attachment @ self.vehicle_states[i].acceleration

    def dof_acceleration(self, i: int, dof: str | int) -> np.ndarray:
        """(nt,) acceleration of vehicle i's DOF ``dof`` (a name from its ``dof_names`` or
        an index): m/s^2, or rad/s^2 for a pitch or rotation."""
        self._check_vehicle(i)
        names = self.vehicles[i].dof_names
        if isinstance(dof, str):
            if dof not in names:
                raise InputError(f"`dof` must be one of {list(names)}, got {dof!r}.")
            k = names.index(dof)
        elif isinstance(dof, int | np.integer) and 0 <= dof < len(names):
            k = int(dof)
        else:
            raise InputError(f"`dof` must be a name or an index in 0..{len(names) - 1}, got "
                             f"{dof!r}.")
        return self.vehicle_states[i].acceleration[k]

    @property
    def lift_off(self) -> np.ndarray:
        """(n_contacts, nt) True where the contact force is tensile (the tyre would lift)."""
        return self.contact_force > 0.0

    def spectrum(self, i: int = 0, *, window: str | None = None, zero_pad: int = 1,
                 on_bridge_only: bool = True) -> Spectrum:
        """Amplitude spectrum of vehicle ``i``'s body acceleration while on the bridge."""
        sel = self.on_bridge(i) if on_bridge_only else np.ones(self.time.size, bool)
        return amplitude_spectrum(self.time[sel], self.vehicle_acceleration[i][sel],
                                  window=window, zero_pad=zero_pad)

    # ------------------------------------------------------------------ bridge
    @property
    def bridge_dof_displacement(self) -> np.ndarray | None:
        """(nt, n_bridge_dof) displacements of the bridge's flexural DOFs (m, rad), or None."""
        return None if self.bridge_dofs is None else self.bridge_dofs.displacement

    @property
    def bridge_dof_velocity(self) -> np.ndarray | None:
        """(nt, n_bridge_dof) velocities (None for an undamped bridge: they enter no force)."""
        return None if self.bridge_dofs is None else self.bridge_dofs.velocity

    @property
    def bridge_dof_acceleration(self) -> np.ndarray | None:
        """(nt, n_bridge_dof) accelerations (m/s^2, rad/s^2), or None."""
        return None if self.bridge_dofs is None else self.bridge_dofs.acceleration

    def _bridge_at(self, x, history: np.ndarray | None, name: str) -> np.ndarray:
        if self.rigid_bridge:
            return np.zeros((np.size(x), self.time.size)).squeeze()
        if history is None:
            raise InputError(f"`{name}` needs the bridge history: simulate(..., store_bridge=True).")
        from ..analysis import deflection_at

        return deflection_at(self.bridge, x, history)

    def bridge_displacement(self, x) -> np.ndarray:
        """Vertical displacement history (m) at position(s) x (m): (nt,) or (len(x), nt)."""
        return self._bridge_at(x, self.bridge_dof_displacement, "bridge_displacement")

    def bridge_acceleration(self, x) -> np.ndarray:
        """Vertical acceleration history (m/s^2) at position(s) x (m)."""
        return self._bridge_at(x, self.bridge_dof_acceleration, "bridge_acceleration")

    def _histories(self, name: str):
        if self.rigid_bridge:
            raise InputError(f"`{name}` is not defined for a rigid bridge.")
        u, ud, udd = (self.bridge_dof_displacement, self.bridge_dof_velocity,
                      self.bridge_dof_acceleration)
        if u is None or udd is None:
            raise InputError(f"`{name}` needs the bridge history: simulate(..., store_bridge=True).")
        if ud is None:  # an undamped bridge: its velocities enter no force
            ud = np.zeros_like(u)
        return u, ud, udd

    def bending_moment(self, x: float) -> np.ndarray:
        """(nt,) bending moment (N m, sagging positive) at the section x (m), by equilibrium
        with the elements' consistent loads (see [driveby.analysis._internal_forces][])."""
        from ..analysis import section_forces

        u, ud, udd = self._histories("bending_moment")
        return section_forces(self.bridge, x, u, ud, udd, self.contact_x, self.contact_force)[0]

    def shear_force(self, x: float) -> np.ndarray:
        """(nt,) shear force V = dM/dx (N) at the section x (m)."""
        from ..analysis import section_forces

        u, ud, udd = self._histories("shear_force")
        return section_forces(self.bridge, x, u, ud, udd, self.contact_x, self.contact_force)[1]

    @property
    def support_reactions(self) -> np.ndarray:
        """(n_supports, nt) force of each support on the bridge (N, upward positive),
        supports in the order of ``bridge.support_positions``."""
        from ..analysis import support_reactions

        u, ud, udd = self._histories("support_reactions")
        return support_reactions(self.bridge, u, ud, udd, self.contact_x, self.contact_force)

    def static_loads(self) -> np.ndarray:
        """(n_contacts,) static load of each contact on the surface (N, up: -W_j)."""
        return -np.concatenate([v.static_contact_loads(self.gravity) for v in self.vehicles])

    def dynamic_amplification(self, x=None):
        """Dynamic amplification of deflection and bending moment at sections x (default:
        every midspan): max |dynamic| / max |static| over the run, the static response being
        that of the vehicles' static axle loads standing at each step's positions.

        Returns
        -------
        Amplification
            See [driveby.analysis.dynamic_amplification][].
        """
        from ..analysis import dynamic_amplification

        self._histories("dynamic_amplification")
        return dynamic_amplification(self, x)

    @property
    def midspan_displacement(self) -> np.ndarray:
        """(n_spans, nt) vertical displacement at the middle of every span (m)."""
        return np.atleast_2d(self.bridge_displacement(self.bridge.midspans))

    # ------------------------------------------------------------------ export
    def parameters(self) -> dict[str, Any]:
        """Plain description of the run (for file metadata and reports)."""
        return {
            "start": self.start, "dt": self.dt, "n_steps": int(self.time.size),
            "rigid_bridge": int(self.rigid_bridge), "gravity": self.gravity,
            "approach_length": self.approach_length, "exit_length": self.exit_length,
            "road": self.road.description, "bridge_length": self.bridge.length,
            "bridge_elements": self.bridge.n_elements,
            "vehicles": "; ".join(repr(v) for v in self.vehicles),
            "offsets": self.offsets.tolist(),
            "speed": repr(self.speed),
            "traffic": "; ".join(f"{t.vehicle!r} entering at {t.entry_time:g} s at "
                                 f"{t.speed:g} m/s, direction {t.direction:+d}"
                                 + ("" if t.road is None else f", road {t.road.description}")
                                 for t in self.traffic) or "none",
        }

    def to_dataset(self):
        """An `xarray.Dataset` with every history, units in the attributes
        (`driveby.io` writes it)."""
        from ..io import result_dataset

        return result_dataset(self)

    def to_netcdf(self, path) -> None:
        """Write [to_dataset][driveby.SimulationResult.to_dataset] to a NetCDF file
        (atomically: temporary file, rename)."""
        from ..io import write_dataset

        write_dataset(self.to_dataset(), path)


@dataclass(frozen=True, eq=False)
class BatchResult(Crossing):
    """Histories of many realizations (leading axis: road).

    The time grid and contact positions are those of every realization
    ([Crossing][driveby.solver.Crossing]). ``simulate_batch(reduce=...)`` hands each chunk
    over as a `BatchResult` of that chunk: ``first_road`` is then the index of its first
    road, ``n_roads`` its size.

    Attributes
    ----------
    vehicle_acceleration : ndarray or None
        (n_roads, n_vehicles, nt) body acceleration (m/s^2), if kept.
    vehicle_displacement : ndarray or None
        (n_roads, n_vehicles, nt) body displacement (m), if kept.
    reduced : list
        What ``reduce`` returned for each chunk, in order (empty without ``reduce``).
    n_roads : int
        Realizations integrated.
    first_road : int
        Index of the first realization held (0 but for a chunk).
    """

    vehicle_acceleration: np.ndarray | None
    vehicle_displacement: np.ndarray | None
    reduced: list
    n_roads: int
    first_road: int = 0

    def _body_acceleration(self, k: int | None) -> np.ndarray:
        if self.vehicle_acceleration is None:
            raise InputError("this batch kept no vehicle_acceleration (keep=...).")
        if k is None or not (isinstance(k, (int, np.integer)) and
                             0 <= k < self.vehicle_acceleration.shape[0]):
            raise InputError(f"a batch's record takes its realization k in 0.."
                             f"{self.vehicle_acceleration.shape[0] - 1}, got {k!r}.")
        return self.vehicle_acceleration[k]
