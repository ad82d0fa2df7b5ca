"""Vehicle models: sprung mass, quarter car, half car.

Every vehicle is a linear system of DOFs q (vertical displacements in m, positive
upward, measured from static equilibrium on a flat road; pitch in rad, nose-up
positive) resting on the road through one or more *contact points*. Each contact is a
spring k_j and dashpot c_j between an *attachment* a_j^T q of the vehicle (the mass of a
sprung mass, the axle of a car) and the contact displacement u_c,j = w_bridge(x_j) + r(x_j).

    M q'' + C q' + K q = - sum_j a_j [k_j (a_j^T q - u_c,j) + c_j (a_j^T q' - u_c,j')]

The force that contact j exerts on what is beneath it is, positive upward,

    F_j = -W_j + k_j (a_j^T q - u_c,j) + c_j (a_j^T q' - u_c,j'),

with W_j the static load of the contact (N, positive downward). M, C, K are the vehicle's
*internal* matrices (suspension between body and axles); the contact springs and
dashpots are listed separately so that any number of contacts fits one interface.
Contact offsets are distances behind the vehicle's front contact (m, >= 0): a
multi-axle truck or a trailer is one more class implementing [Vehicle][driveby.Vehicle].
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..validation import InputError, non_negative, positive
from ._quantity import check_fields, quantity

__all__ = ["GRAVITY", "Contacts", "HalfCar", "QuarterCar", "SprungMass", "Vehicle", "convoy"]

#: Standard gravity (m/s^2).
GRAVITY = 9.81


@dataclass(frozen=True, eq=False)
class Contacts:
    """A vehicle's contact points, front first.

    Attributes
    ----------
    offsets : ndarray
        (n_contacts,) distance of each contact behind the front contact (m, >= 0).
    stiffness : ndarray
        (n_contacts,) contact spring k_j (N/m).
    damping : ndarray
        (n_contacts,) contact dashpot c_j (N s/m).
    attachment : ndarray
        (n_contacts, n_dof) attachment vector a_j of each contact.
    """

    offsets: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    attachment: np.ndarray

    def __post_init__(self) -> None:
        arrays = {k: np.atleast_1d(np.asarray(getattr(self, k), dtype=float))
                  for k in ("offsets", "stiffness", "damping")}
        n = arrays["offsets"].size
        for k, a in arrays.items():
            if a.shape != (n,):
                raise InputError(f"`{k}` must hold one value per contact ({n}), got shape {a.shape}.")
            object.__setattr__(self, k, a)
        att = np.atleast_2d(np.asarray(self.attachment, dtype=float))
        if att.shape[0] != n:
            raise InputError(f"`attachment` must have one row per contact ({n}), got {att.shape}.")
        object.__setattr__(self, "attachment", att)


class Vehicle(ABC):
    """Interface of a vehicle model (see the module docstring for the equations)."""

    #: Names of the DOFs, in order.
    dof_names: tuple[str, ...]
    #: Index of the DOF whose acceleration is "the vehicle's" (the body, sprung mass).
    body_dof: int = 0

    @property
    def n_dof(self) -> int:
        return len(self.dof_names)

    @abstractmethod
    def internal_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) of the vehicle without its contact springs."""

    @abstractmethod
    def gravity_force(self, g: float = GRAVITY) -> np.ndarray:
        """Generalised weight of each DOF (N or N m), negative for downward weight."""

    @abstractmethod
    def contacts(self) -> Contacts:
        """The vehicle's contacts, front first (see [Contacts][driveby.model.Contacts])."""

    @cached_property
    def _contacts(self) -> Contacts:
        return self.contacts()

    @property
    def contact_offsets(self) -> np.ndarray:
        """(n_contacts,) distance of each contact behind the front contact (m)."""
        return self._contacts.offsets

    @property
    def contact_stiffness(self) -> np.ndarray:
        """(n_contacts,) contact spring stiffness (N/m)."""
        return self._contacts.stiffness

    @property
    def contact_damping(self) -> np.ndarray:
        """(n_contacts,) contact dashpot (N s/m)."""
        return self._contacts.damping

    @property
    def contact_attachment(self) -> np.ndarray:
        """(n_contacts, n_dof) attachment vectors a_j."""
        return self._contacts.attachment

    @property
    def n_contacts(self) -> int:
        return int(np.size(self.contact_offsets))

    @property
    def length(self) -> float:
        """Distance from the front to the rear contact (m)."""
        return float(np.max(self.contact_offsets))

    def static_contact_loads(self, g: float = GRAVITY) -> np.ndarray:
        """Static load W_j carried by each contact on a flat rigid road (N, downward > 0)."""
        _, _, k = self.internal_matrices()
        a = self.contact_attachment
        k_tot = k + (a.T * self.contact_stiffness) @ a
        q_static = np.linalg.solve(k_tot, self.gravity_force(g))
        return -self.contact_stiffness * (a @ q_static)

    def frequencies(self) -> np.ndarray:
        """Undamped natural frequencies (Hz) on a rigid road, ascending."""
        return self._frequencies.copy()

    @cached_property
    def _frequencies(self) -> np.ndarray:
        """`frequencies`, computed once (a vehicle is immutable)."""
        from scipy.linalg import eigh

        m, _, k = self.internal_matrices()
        a = self.contact_attachment
        k_tot = k + (a.T * self.contact_stiffness) @ a
        lam = eigh(k_tot, m, eigvals_only=True)
        return np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)


@dataclass(frozen=True, eq=False)
class SprungMass(Vehicle):
    """A lumped mass on a suspension spring and dashpot (paper Fig. 1).

    Parameters
    ----------
    mass : float
        m_v (kg).
    stiffness : float
        k_v, suspension stiffness (N/m).
    damping : float
        c_v, suspension damping (N s/m), default 0.
    """

    mass: float = quantity("kg", "sprung mass", positive)
    stiffness: float = quantity("N/m", "sprung mass's spring (or frequency)", positive)
    damping: float = quantity("N s/m", "sprung mass's dashpot", non_negative, 0.0)

    dof_names = ("body",)

    def __post_init__(self) -> None:
        check_fields(self)

    def internal_matrices(self):
        return np.array([[self.mass]]), np.zeros((1, 1)), np.zeros((1, 1))

    def gravity_force(self, g: float = GRAVITY):
        return np.array([-self.mass * g])

    def contacts(self) -> Contacts:
        return Contacts(offsets=np.zeros(1), stiffness=np.array([self.stiffness]),
                        damping=np.array([self.damping]), attachment=np.ones((1, 1)))

    @property
    def frequency(self) -> float:
        """f_v = sqrt(k_v / m_v) / (2 pi) (Hz), Eq. (14)."""
        return float(np.sqrt(self.stiffness / self.mass) / (2 * np.pi))


@dataclass(frozen=True, eq=False)
class QuarterCar(Vehicle):
    """Two-DOF quarter car: body on a suspension, axle on a tyre.

    Parameters
    ----------
    body_mass, axle_mass : float
        Sprung and unsprung mass (kg).
    suspension_stiffness, suspension_damping : float
        Between body and axle (N/m, N s/m).
    tyre_stiffness, tyre_damping : float
        Between axle and road (N/m, N s/m).
    """

    body_mass: float = quantity("kg", "quarter/half car body", positive)
    axle_mass: float = quantity("kg", "unsprung mass (a half car: per axle, or a pair)",
                                positive)
    suspension_stiffness: float = quantity("N/m", "suspension spring", positive)
    suspension_damping: float = quantity("N s/m", "suspension dashpot", non_negative)
    tyre_stiffness: float = quantity("N/m", "tyre spring", positive)
    tyre_damping: float = quantity("N s/m", "tyre dashpot", non_negative, 0.0)

    dof_names = ("body", "axle")

    def __post_init__(self) -> None:
        check_fields(self)

    def internal_matrices(self):
        s = np.array([[1.0, -1.0], [-1.0, 1.0]])
        m = np.diag([self.body_mass, self.axle_mass])
        return m, self.suspension_damping * s, self.suspension_stiffness * s

    def gravity_force(self, g: float = GRAVITY):
        return -g * np.array([self.body_mass, self.axle_mass])

    def contacts(self) -> Contacts:
        return Contacts(offsets=np.zeros(1), stiffness=np.array([self.tyre_stiffness]),
                        damping=np.array([self.tyre_damping]), attachment=np.array([[0.0, 1.0]]))


def convoy(vehicles, kind: type = Vehicle) -> tuple:
    """One vehicle or a sequence of them (rear first) as a tuple: the one reading of "a
    vehicle or a convoy" for every function that takes either. ``kind``: the class every
    vehicle must be (a closed form needs SprungMass)."""
    fleet: tuple = ()
    if isinstance(vehicles, Vehicle):
        fleet = (vehicles,)
    else:
        try:
            fleet = tuple(vehicles)
        except TypeError:  # not a sequence: refused below
            pass
    if not fleet or not all(isinstance(v, kind) for v in fleet):
        raise InputError(f"`vehicles` must be a {kind.__name__} or a non-empty sequence of "
                         f"{kind.__name__}s, got {type(vehicles).__name__}.")
    return fleet


@dataclass(frozen=True, eq=False)
class HalfCar(Vehicle):
    """Two-axle half car: body bounce and pitch, front and rear axles (4 DOF).

    DOFs: body bounce z at the centre of mass (m, up), pitch phi (rad, nose-up positive:
    the body point a distance d ahead of the centre of mass moves z + d phi), front axle,
    rear axle (m, up). Pairs are (front, rear); a single number applies to both.

    Parameters
    ----------
    body_mass : float
        Sprung mass (kg).
    pitch_inertia : float
        Body moment of inertia about the centre of mass (kg m^2).
    axle_mass : float or (float, float)
        Unsprung masses (kg).
    front_distance, rear_distance : float
        Horizontal distance from the centre of mass to the front and rear axle (m).
    suspension_stiffness, suspension_damping : float or pair
        Body-axle springs (N/m) and dashpots (N s/m).
    tyre_stiffness, tyre_damping : float or pair
        Axle-road springs (N/m) and dashpots (N s/m).
    """

    body_mass: float = quantity("kg", "quarter/half car body", positive)
    pitch_inertia: float = quantity("kg m^2", "half car body's pitch inertia", positive)
    axle_mass: float | tuple[float, float] = quantity(
        "kg", "unsprung mass (a half car: per axle, or a pair)", positive)
    front_distance: float = quantity("m", "half car: body centre to front axle", positive)
    rear_distance: float = quantity("m", "half car: body centre to rear axle", positive)
    suspension_stiffness: float | tuple[float, float] = quantity(
        "N/m", "suspension spring", positive)
    suspension_damping: float | tuple[float, float] = quantity(
        "N s/m", "suspension dashpot", non_negative)
    tyre_stiffness: float | tuple[float, float] = quantity("N/m", "tyre spring", positive)
    tyre_damping: float | tuple[float, float] = quantity("N s/m", "tyre dashpot",
                                                         non_negative, 0.0)

    dof_names = ("body", "pitch", "front_axle", "rear_axle")

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def wheelbase(self) -> float:
        return self.front_distance + self.rear_distance

    def _suspension_map(self) -> np.ndarray:
        # suspension deflection j = body point above axle j minus axle j
        a, b = self.front_distance, self.rear_distance
        return np.array([[1.0, a, -1.0, 0.0], [1.0, -b, 0.0, -1.0]])

    def _pairs(self, name: str) -> tuple[float, float]:
        """A (front, rear) parameter; __post_init__ made every pair a tuple."""
        value = getattr(self, name)
        return (float(value[0]), float(value[1]))

    def internal_matrices(self):
        t = self._suspension_map()
        m = np.diag([self.body_mass, self.pitch_inertia, *self._pairs("axle_mass")])
        k = t.T @ np.diag(self.suspension_stiffness) @ t
        c = t.T @ np.diag(self.suspension_damping) @ t
        return m, c, k

    def gravity_force(self, g: float = GRAVITY):
        return -g * np.array([self.body_mass, 0.0, *self._pairs("axle_mass")])

    def contacts(self) -> Contacts:
        return Contacts(offsets=np.array([0.0, self.wheelbase]),
                        stiffness=np.array(self.tyre_stiffness),
                        damping=np.array(self.tyre_damping),
                        attachment=np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]))
