"""Trucks as data: a planar multibody vehicle builder and named presets.

A [Truck][driveby.Truck] is built from parts, all positions x in metres **behind the
front axle** (horizontal):

- [Body][driveby.model._trucks.Body]: a rigid body (mass, pitch inertia about its centre of
  gravity at ``cg``) with bounce z (m, up) and pitch phi (rad, nose-up positive: a point
  a distance d ahead of the CG moves z + d phi);
- [Hinge][driveby.model._trucks.Hinge]: joins two bodies at a point (a fifth wheel): equal
  vertical displacement there, no moment; the rear body's bounce becomes dependent;
- [Axle][driveby.model._trucks.Axle]: an unsprung mass (hop DOF) on a suspension spring and
  dashpot below a body, on one tyre;
- [AxleGroup][driveby.model._trucks.AxleGroup]: a walking beam / bogie (bounce and rotation
  DOFs, mass, pitch inertia) hung from a body by one suspension at its centre, carrying
  two or more wheels, each on a tyre.

The builder derives M, C and K (suspensions only; the tyres are the contacts of the
[Vehicle][driveby.Vehicle] interface) by mapping the independent DOFs q to the
coordinates of every part, p = T q, and summing springs as k e e^T with e the extension
of each spring written in q. The static wheel loads follow from the same matrices
(``static_contact_loads``). Contacts are ordered front to rear.

Presets ([Truck.preset][driveby.Truck.preset], [Truck.presets][driveby.Truck.presets]) carry
their sources in ``PRESET_SOURCES``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..validation import InputError, non_negative, positive, real
from ._vehicles import GRAVITY, Contacts, Vehicle

__all__ = ["PRESET_SOURCES", "Axle", "AxleGroup", "Body", "Hinge", "Truck"]


def _name(value, what: str) -> str:
    if not isinstance(value, str) or not value:
        raise InputError(f"`{what}` must be a non-empty string, got {value!r}.")
    return value


@dataclass(frozen=True)
class Body:
    """A rigid body of a truck.

    Parameters
    ----------
    name : str
        Unique name, used by axles, groups and hinges to refer to it.
    mass : float
        kg.
    pitch_inertia : float
        Moment of inertia about the centre of gravity (kg m^2).
    cg : float
        Position of the centre of gravity (m behind the front axle).
    """

    name: str
    mass: float
    pitch_inertia: float
    cg: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", _name(self.name, "name"))
        object.__setattr__(self, "mass", positive("mass", self.mass))
        object.__setattr__(self, "pitch_inertia", positive("pitch_inertia", self.pitch_inertia))
        object.__setattr__(self, "cg", real("cg", self.cg))


@dataclass(frozen=True)
class Hinge:
    """A hinge (fifth wheel) at ``x`` (m behind the front axle) joining body ``front`` to
    body ``rear``: vertical force, no moment."""

    x: float
    front: str
    rear: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", real("x", self.x))
        object.__setattr__(self, "front", _name(self.front, "front"))
        object.__setattr__(self, "rear", _name(self.rear, "rear"))


@dataclass(frozen=True)
class Axle:
    """An independent axle at ``x`` (m behind the front axle) below ``body``.

    Parameters
    ----------
    x : float
    body : str
    mass : float
        Unsprung mass (kg).
    suspension_stiffness, suspension_damping : float
        Between the body and the axle (N/m, N s/m).
    tyre_stiffness, tyre_damping : float
        Between the axle and the road (N/m, N s/m).
    """

    x: float
    body: str
    mass: float
    suspension_stiffness: float
    suspension_damping: float
    tyre_stiffness: float
    tyre_damping: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", real("x", self.x))
        object.__setattr__(self, "body", _name(self.body, "body"))
        for n in ("mass", "suspension_stiffness", "tyre_stiffness"):
            object.__setattr__(self, n, positive(n, getattr(self, n)))
        for n in ("suspension_damping", "tyre_damping"):
            object.__setattr__(self, n, non_negative(n, getattr(self, n)))


@dataclass(frozen=True)
class AxleGroup:
    """A walking beam (bogie) centred at ``x`` (m behind the front axle) below ``body``.

    Parameters
    ----------
    x : float
    body : str
    mass, pitch_inertia : float
        Of the group (kg, kg m^2 about its centre).
    suspension_stiffness, suspension_damping : float
        One suspension between the body and the group's centre (N/m, N s/m).
    wheel_offsets : sequence of float
        Wheel positions relative to the group centre (m, positive behind), two or more.
    tyre_stiffness, tyre_damping : float
        Of every wheel's tyre (N/m, N s/m).
    """

    x: float
    body: str
    mass: float
    pitch_inertia: float
    suspension_stiffness: float
    suspension_damping: float
    wheel_offsets: tuple[float, ...]
    tyre_stiffness: float
    tyre_damping: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", real("x", self.x))
        object.__setattr__(self, "body", _name(self.body, "body"))
        for n in ("mass", "pitch_inertia", "suspension_stiffness", "tyre_stiffness"):
            object.__setattr__(self, n, positive(n, getattr(self, n)))
        for n in ("suspension_damping", "tyre_damping"):
            object.__setattr__(self, n, non_negative(n, getattr(self, n)))
        offsets = tuple(real(f"wheel_offsets[{i}]", e) for i, e in enumerate(self.wheel_offsets))
        if len(offsets) < 2 or len(set(offsets)) != len(offsets):
            raise InputError(f"`wheel_offsets` must hold two or more distinct positions, got "
                             f"{offsets}.")
        object.__setattr__(self, "wheel_offsets", tuple(sorted(offsets)))


@dataclass(frozen=True, eq=False)
class Truck(Vehicle):
    """A truck built from bodies, hinges, axles and axle groups (module docstring).

    Parameters
    ----------
    bodies : sequence of Body
        Front body first; a body that is the ``rear`` of a hinge must follow the hinge's
        ``front`` body.
    axles : sequence of Axle
    groups : sequence of AxleGroup
    hinges : sequence of Hinge
    name : str
        For reports.

    Examples
    --------
    >>> import driveby as db
    >>> truck = db.Truck.preset("vbi2d-2A3-A01")
    >>> truck.n_contacts, truck.n_dof
    (5, 8)
    """

    bodies: tuple[Body, ...]
    axles: tuple[Axle, ...] = ()
    groups: tuple[AxleGroup, ...] = ()
    hinges: tuple[Hinge, ...] = ()
    name: str = "truck"
    _layout: dict = field(default_factory=dict, init=False, repr=False)

    body_dof = 0

    def __post_init__(self) -> None:
        for attr, kind in (("bodies", Body), ("axles", Axle), ("groups", AxleGroup),
                           ("hinges", Hinge)):
            items = tuple(getattr(self, attr))
            if not all(isinstance(i, kind) for i in items):
                raise InputError(f"`{attr}` must hold driveby.model._trucks.{kind.__name__} objects.")
            object.__setattr__(self, attr, items)
        if not self.bodies:
            raise InputError("`bodies` must hold at least one Body.")
        names = [b.name for b in self.bodies]
        if len(set(names)) != len(names):
            raise InputError(f"body names must be distinct, got {names}.")
        if not self.axles and not self.groups:
            raise InputError("a truck needs at least one Axle or AxleGroup.")
        for body_name in [a.body for a in self.axles] + [g.body for g in self.groups]:
            if body_name not in names:
                raise InputError(f"an axle or group refers to body {body_name!r}; bodies are "
                                 f"{names}.")
        for h in self.hinges:
            for end in (h.front, h.rear):
                if end not in names:
                    raise InputError(f"a hinge refers to body {end!r}; bodies are {names}.")
            if names.index(h.rear) <= names.index(h.front):
                raise InputError(f"hinge at {h.x} m: body {h.rear!r} must follow {h.front!r} "
                                 "in `bodies` (front to rear).")
        rears = [h.rear for h in self.hinges]
        if len(set(rears)) != len(rears):
            raise InputError("a body can hang from one hinge only.")
        for b in self.bodies[1:]:
            if b.name not in rears:
                raise InputError(f"body {b.name!r} is not joined to the truck: every body after "
                                 "the first hangs from a Hinge (two vehicles are a convoy: "
                                 "give them to simulate with offsets).")
        places = ([("body", b.name, b.cg) for b in self.bodies]
                  + [("hinge", f"{h.front}-{h.rear}", h.x) for h in self.hinges]
                  + [("axle", f"{i + 1}", a.x) for i, a in enumerate(self.axles)]
                  + [("group", f"{i + 1}", g.x + e) for i, g in enumerate(self.groups)
                     for e in g.wheel_offsets])
        for what, name, x in places:
            if not -MAX_OVERHANG <= x <= MAX_LENGTH:
                raise InputError(f"{what} {name} at x = {x:g} m: parts of a truck lie within "
                                 f"[-{MAX_OVERHANG:g}, {MAX_LENGTH:g}] m of the front axle.")
        object.__setattr__(self, "_layout", self._build())
        self._check_support()

    def _check_support(self) -> None:
        """Refuse a truck that cannot stand: on a rigid road its stiffness (suspensions and
        tyres) must hold every DOF, i.e. be positive definite (a body on one axle pitches
        freely; a trailer on a hinge alone too)."""
        lay = self._layout
        k = lay["stiffness"] + (lay["attachment"].T * lay["tyre_k"]) @ lay["attachment"]
        lam, vec = np.linalg.eigh(k)
        if lam[0] <= 1e-9 * lam[-1]:
            free = lay["dofs"][int(np.argmax(np.abs(vec[:, 0])))]
            raise InputError(f"the truck cannot stand: {free!r} has no support (a body needs "
                             "two supports - axles, groups or a hinge and an axle - at "
                             "different places).")

    # ------------------------------------------------------------------ assembly
    def _build(self) -> dict:
        """Independent DOFs, the map T from them to every part's coordinates, the springs
        and the wheels."""
        hinge_of = {h.rear: h for h in self.hinges}
        dofs: list[str] = []
        for b in self.bodies:
            if b.name not in hinge_of:
                dofs.append(f"{b.name} bounce")
            dofs.append(f"{b.name} pitch")
        for i, _ in enumerate(self.axles):
            dofs.append(f"axle {i + 1} hop")
        for i, _ in enumerate(self.groups):
            dofs += [f"group {i + 1} bounce", f"group {i + 1} rotation"]
        n = len(dofs)
        unit = np.eye(n)
        rows: dict[str, np.ndarray] = {}  # coordinate name -> row of T
        for b in self.bodies:
            rows[f"{b.name} pitch"] = unit[dofs.index(f"{b.name} pitch")]
            if b.name in hinge_of:  # z_R = z_F + (cg_F - x_h) phi_F - (cg_R - x_h) phi_R
                h = hinge_of[b.name]
                front = next(f for f in self.bodies if f.name == h.front)
                rows[f"{b.name} bounce"] = (rows[f"{front.name} bounce"]
                                            + (front.cg - h.x) * rows[f"{front.name} pitch"]
                                            - (b.cg - h.x) * rows[f"{b.name} pitch"])
            else:
                rows[f"{b.name} bounce"] = unit[dofs.index(f"{b.name} bounce")]
        body = {b.name: b for b in self.bodies}

        def point(name: str, x: float) -> np.ndarray:
            """Vertical displacement of the point of body ``name`` at x, in q."""
            return rows[f"{name} bounce"] + (body[name].cg - x) * rows[f"{name} pitch"]

        mass = np.zeros((n, n))
        for b in self.bodies:
            z, p = rows[f"{b.name} bounce"], rows[f"{b.name} pitch"]
            mass += b.mass * np.outer(z, z) + b.pitch_inertia * np.outer(p, p)
        springs = []  # (extension row, stiffness, damping)
        wheels = []  # (x, attachment row, tyre stiffness, tyre damping)
        weight = np.zeros(n)  # generalised mass of the translations (for gravity)
        for b in self.bodies:
            weight += b.mass * rows[f"{b.name} bounce"]
        for i, a in enumerate(self.axles):
            hop = unit[dofs.index(f"axle {i + 1} hop")]
            mass += a.mass * np.outer(hop, hop)
            weight += a.mass * hop
            springs.append((point(a.body, a.x) - hop, a.suspension_stiffness,
                            a.suspension_damping))
            wheels.append((a.x, hop, a.tyre_stiffness, a.tyre_damping))
        for i, g in enumerate(self.groups):
            z = unit[dofs.index(f"group {i + 1} bounce")]
            r = unit[dofs.index(f"group {i + 1} rotation")]
            mass += g.mass * np.outer(z, z) + g.pitch_inertia * np.outer(r, r)
            weight += g.mass * z
            springs.append((point(g.body, g.x) - z, g.suspension_stiffness,
                            g.suspension_damping))
            for e in g.wheel_offsets:  # a wheel e behind the centre is d = -e ahead of it
                wheels.append((g.x + e, z - e * r, g.tyre_stiffness, g.tyre_damping))
        wheels.sort(key=lambda w: w[0])
        xs = np.array([w[0] for w in wheels])
        if np.any(np.diff(xs) <= 0):
            raise InputError(f"wheels must sit at distinct positions, got {xs.tolist()}.")
        k = sum(s * np.outer(e, e) for e, s, _ in springs)
        c = sum(d * np.outer(e, e) for e, _, d in springs)
        return {"dofs": tuple(dofs), "mass": mass, "stiffness": k, "damping": c,
                "weight": weight, "wheel_x": xs,
                "attachment": np.array([w[1] for w in wheels]),
                "tyre_k": np.array([w[2] for w in wheels]),
                "tyre_c": np.array([w[3] for w in wheels])}

    @cached_property
    def dof_names(self) -> tuple[str, ...]:  # type: ignore[override]
        """Names of the independent DOFs, in order."""
        return self._layout["dofs"]

    def internal_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) of the truck without its tyres (kg, N s/m, N/m; rotational DOFs in
        kg m^2, N m s, N m)."""
        lay = self._layout
        return lay["mass"].copy(), lay["damping"].copy(), lay["stiffness"].copy()

    def gravity_force(self, g: float = GRAVITY) -> np.ndarray:
        """Generalised weight (N, N m): -g times the translational masses, in q."""
        return -g * self._layout["weight"]

    def contacts(self) -> Contacts:
        """Every wheel's tyre, front to rear."""
        lay = self._layout
        return Contacts(offsets=lay["wheel_x"] - lay["wheel_x"][0], stiffness=lay["tyre_k"],
                        damping=lay["tyre_c"], attachment=lay["attachment"])

    @property
    def wheel_positions(self) -> np.ndarray:
        """(n_wheels,) x of each wheel (m behind the front axle), front to rear."""
        return self._layout["wheel_x"].copy()

    # ------------------------------------------------------------------ presets
    @classmethod
    def presets(cls) -> list[str]:
        """Every preset name (see ``PRESET_SOURCES`` for where each comes from)."""
        return sorted(_PRESETS)

    @classmethod
    def preset(cls, name: str) -> Truck:
        """A named truck from the literature (``Truck.presets()`` lists them)."""
        if name not in _PRESETS:
            raise InputError(f"`name` must be one of {', '.join(map(repr, cls.presets()))}; "
                             f"got {name!r}.")
        return _PRESETS[name]()


#: Longest truck accepted (m behind the front axle): road trains reach ~53 m.
MAX_LENGTH = 60.0
#: Farthest a part may sit ahead of the front axle (m): body overhangs.
MAX_OVERHANG = 5.0


# ---------------------------------------------------------------------- presets
def _tractor_semitrailer(tractor: Body, trailer: Body, hinge_x: float, axle_x: Sequence[float],
                         masses, ks, cs, kt, ct, name: str) -> Truck:
    axles = tuple(Axle(x, "tractor" if i < 2 else "trailer", m, k, c, t, d)
                  for i, (x, m, k, c, t, d) in enumerate(zip(axle_x, masses, ks, cs, kt, ct,
                                                             strict=True)))
    return Truck((tractor, trailer), axles=axles, hinges=(Hinge(hinge_x, "tractor", "trailer"),),
                 name=name)


def _vbi2d_2a3_a01() -> Truck:
    return _tractor_semitrailer(
        Body("tractor", 4500.0, 4604.0, 0.5), Body("trailer", 31450.0, 16302.0, 8.8), 2.65,
        (0.0, 3.0, 10.6, 11.7, 12.8), (700.0, 1100.0, 750.0, 750.0, 750.0),
        (400e3, 1e6, 750e3, 750e3, 750e3), (1e3,) * 5, (1.75e6, 3.5e6, 3.5e6, 3.5e6, 3.5e6),
        (10e3,) * 5, "VBI-2D 2A3 (A01 values)")


def _vbi2d_2a3_e01() -> Truck:
    return _tractor_semitrailer(
        Body("tractor", 3100.0, 5000.0, 1.0), Body("trailer", 20000.0, 120000.0, 9.0), 4.0,
        (0.0, 4.5, 11.0, 12.2, 13.4), (750.0, 750.0, 1100.0, 1100.0, 1100.0),
        (6e6, 6e6, 10e6, 10e6, 10e6), (10e3, 10e3, 20e3, 20e3, 20e3),
        (1.75e6, 1.75e6, 3.5e6, 3.5e6, 3.5e6), (0.0,) * 5, "VBI-2D 2A3 (E01 values)")


def _vbi2d_2a3_g113_a01() -> Truck:
    tractor, trailer = Body("tractor", 4500.0, 4604.0, 0.5), Body("trailer", 31450.0, 16302.0, 8.8)
    axles = (Axle(0.0, "tractor", 700.0, 400e3, 1e3, 1.75e6, 10e3),
             Axle(3.0, "tractor", 1100.0, 1e6, 1e3, 3.5e6, 10e3))
    group = AxleGroup(10.7, "trailer", 2250.0, 200.0, 2.25e6, 3e3, (-1.1, 0.0, 1.1), 3.5e6,
                      10e3)
    return Truck((tractor, trailer), axles=axles, groups=(group,),
                 hinges=(Hinge(2.65, "tractor", "trailer"),), name="VBI-2D 2A3 G113 (A01 values)")


def _vbi2d_2axle_e01() -> Truck:
    body = Body("body", 10500.0, 50000.0, 2.5)
    axles = tuple(Axle(x, "body", 900.0, 6e6, 1e4, 1.75e6, 0.0) for x in (0.0, 5.0))
    return Truck((body,), axles=axles, name="VBI-2D two-axle truck (E01 values)")


def _example_rigid_3axle_26t() -> Truck:
    """EXAMPLE, not a measured or published vehicle: a three-axle rigid truck (6x4, 26 t)
    with a steer axle and a walking-beam tandem; per-axle values of the VBI-2D examples,
    body mass for a common European gross weight, geometry for typical axle spacings."""
    body = Body("body", 23100.0, 122000.0, 3.7)
    steer = Axle(0.0, "body", 700.0, 400e3, 1e3, 1.75e6, 10e3)
    tandem = AxleGroup(5.175, "body", 2200.0, 200.0, 2.0e6, 2e3, (-0.675, 0.675), 3.5e6, 10e3)
    return Truck((body,), axles=(steer,), groups=(tandem,),
                 name="EXAMPLE three-axle rigid truck, 26 t (not a measured vehicle)")


def _example_tractor_2tandem_40t() -> Truck:
    """EXAMPLE, not a measured or published vehicle: a 5-axle tractor-semitrailer (40 t)
    with a steer axle, a tandem drive group and a tandem trailer group (the layout of
    VBI-2D's Vehicle_3A2_G_1_2_2, which ships no values)."""
    tractor, trailer = Body("tractor", 4500.0, 4604.0, 1.6), Body("trailer", 31450.0, 16302.0,
                                                                  7.3)
    steer = Axle(0.0, "tractor", 700.0, 400e3, 1e3, 1.75e6, 10e3)
    drive = AxleGroup(3.8, "tractor", 2200.0, 200.0, 2.0e6, 2e3, (-0.65, 0.65), 3.5e6, 10e3)
    rear = AxleGroup(11.1, "trailer", 1500.0, 200.0, 1.5e6, 2e3, (-0.65, 0.65), 3.5e6, 10e3)
    return Truck((tractor, trailer), axles=(steer,), groups=(drive, rear),
                 hinges=(Hinge(3.1, "tractor", "trailer"),),
                 name="EXAMPLE 5-axle tractor-semitrailer with two tandems, 40 t (not a "
                      "measured vehicle)")


_PRESETS = {
    "example-rigid-3axle-26t": _example_rigid_3axle_26t,
    "example-tractor-2tandem-40t": _example_tractor_2tandem_40t,
    "vbi2d-2A3-A01": _vbi2d_2a3_a01,
    "vbi2d-2A3-E01": _vbi2d_2a3_e01,
    "vbi2d-2A3-G113-A01": _vbi2d_2a3_g113_a01,
    "vbi2d-2axle-E01": _vbi2d_2axle_e01,
}

#: Where every preset's parameters come from.
PRESET_SOURCES = {
    "example-rigid-3axle-26t": "EXAMPLE, not literature values: no published parameter set "
                               "for this layout could be read; per-axle values of the VBI-2D "
                               "examples, body mass for a 26 t gross weight, typical geometry. "
                               "Frequencies and loads checked against an independent planar "
                               "model of the same inputs",
    "example-tractor-2tandem-40t": "EXAMPLE, not literature values: the layout of VBI-2D's "
                                   "Vehicle_3A2_G_1_2_2 (no values shipped) with example values "
                                   "for a 40 t gross weight; frequencies and loads checked "
                                   "against VBI-2D's matrices for these inputs",
    "vbi2d-2A3-A01": "VBI-2D (D. Cantero, NTNU), model Vehicle_2A3 with the values of its input "
                     "script A01_VBI_input_and_run.m: 5-axle tractor-semitrailer, independent axles",
    "vbi2d-2A3-E01": "VBI-2D, model Vehicle_2A3 with the values of its example E01_Example.m",
    "vbi2d-2A3-G113-A01": "VBI-2D, model Vehicle_2A3_G_1_1_3 (trailer axles as one tridem "
                          "group) with the A01 values",
    "vbi2d-2axle-E01": "VBI-2D, model Vehicle_2 (rigid two-axle truck) with the values of its "
                       "example E01_Example.m: body 10.5 t, 50 t m^2, axles 2.5 m either side "
                       "of the centre of gravity",
}
