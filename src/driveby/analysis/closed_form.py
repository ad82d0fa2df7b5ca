"""Closed-form theory of the paper (Sections 6-7), re-derived and corrected.

Model (Eqs. 7-15, 26-35): simple uniform beam of span L, the vehicles' weights as moving
forces (the dynamic part of the contact force is neglected, Eq. 15), undamped sprung
masses, start convention "on-bridge": at t = 0 the rear vehicle at x = 0, vehicle j at
x = s_j, everything at rest. While every vehicle is on the bridge, mode n of the beam
(Eq. 16, generalised as Eq. 36-38) responds to the force of vehicle k as

    q_n^k(t) = D_n^k / (1 - S_n^2) [sin(W_n t + p_k) - sin p_k cos w_n t - S_n cos p_k sin w_n t]

with D_n^k = -2 m_k g L^3 / (n^4 pi^4 EI) (Eqs. 17, 37), W_n = n pi v / L, S_n = W_n / w_n
(Eq. 18) and p_k = n pi s_k / L. Vehicle j feels u_c = u_b(v t + s_j, t) + r(v t + s_j)
(Eq. 20). u_b at the vehicle is a product of two sines; written as a sum of cosines
F cos(l t + psi), every term drives the vehicle, from rest, as

    q = w_v^2 F / (w_v^2 - l^2) [cos(l t + psi) - cos psi cos w_v t + (l / w_v) sin psi sin w_v t],

so the response is a list of components: driving (l = 0 and 2 W_n), shifted bridge
(w_n -+ W_n), roughness (k_i v) and the vehicle's own frequency w_v, which collects the
free-vibration parts of all the others.

Corrections to the printed equations (docs/conventions.md has the list):
the driving frequencies of mode n are 0 and 2 n pi v / L (not (n -+ 1) pi v / L, which holds
for n = 1 only); A_3,n = -(A_1,n + A_2,n + A_4,n + A_5,n) from the zero initial conditions
(Eq. 22c is inconsistent with them); the denominator of the roughness part of Eq. (21)
is w_v^2 - (k_i v)^2 (not w_i^2); Eqs. (35)-(38) hold only while the front vehicle is on
the bridge, t <= (L - s) / v.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..model import GRAVITY, Bridge, RoadProfile, SprungMass, convoy
from ..validation import InputError, finite_array, positive, positive_int

__all__ = [
    "Components", "bridge_displacement", "bridge_modal_response", "roughness_acceleration",
    "roughness_amplitudes", "validity_time", "vehicle_acceleration", "vehicle_components",
    "vehicle_displacement",
]


@dataclass(frozen=True)
class Components:
    """Cosine components of a vehicle's response, y(t) = sum_i a_i cos(w_i t + psi_i).

    Attributes
    ----------
    angular_frequency : ndarray
        w_i (rad/s), >= 0.
    amplitude : ndarray
        a_i, >= 0 (m for displacements, m/s^2 for accelerations).
    phase : ndarray
        psi_i (rad).
    family : ndarray of str
        "driving", "shifted bridge", "vehicle" or "roughness".
    mode : ndarray of int
        Bridge mode n of driving and shifted-bridge terms (0 otherwise).
    """

    angular_frequency: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    family: np.ndarray
    mode: np.ndarray

    @property
    def frequency(self) -> np.ndarray:
        """Frequencies (Hz)."""
        return self.angular_frequency / (2 * np.pi)

    def evaluate(self, time) -> np.ndarray:
        """sum_i a_i cos(w_i t + psi_i) at ``time`` (s)."""
        t = finite_array("time", time)
        out = np.zeros_like(t)
        for start in range(0, self.amplitude.size, 512):
            sl = slice(start, start + 512)
            arg = np.multiply.outer(t, self.angular_frequency[sl]) + self.phase[sl]
            out += np.cos(arg) @ self.amplitude[sl]
        return out

    def select(self, family: str) -> Components:
        """The components of one family."""
        keep = self.family == family
        return Components(self.angular_frequency[keep], self.amplitude[keep],
                          self.phase[keep], self.family[keep], self.mode[keep])

    def dominant(self, count: int = 10) -> list[tuple[float, float, str, int]]:
        """The ``count`` largest components as (frequency Hz, amplitude, family, mode)."""
        order = np.argsort(self.amplitude)[::-1][:count]
        return [(float(self.frequency[i]), float(self.amplitude[i]), str(self.family[i]),
                 int(self.mode[i])) for i in order]


def _beam(bridge: Bridge) -> tuple[float, float, float]:
    """(L, EI, mbar) of a uniform simple span."""
    if not isinstance(bridge, Bridge):
        raise InputError(f"`bridge` must be a driveby.Bridge, got {type(bridge).__name__}.")
    if len(bridge.support_positions) != 2:
        raise InputError("the closed form needs a single simply supported span; "
                         f"`bridge` has supports at {bridge.support_positions}.")
    ei, mb = bridge.flexural_rigidity, bridge.mass_per_length
    if np.ptp(ei) > 1e-12 * ei[0] or np.ptp(mb) > 1e-12 * mb[0]:
        raise InputError("the closed form needs a uniform beam; `bridge` has varying EI or mass.")
    return bridge.length, float(ei[0]), float(mb[0])


def _fleet(vehicles) -> tuple[SprungMass, ...]:
    try:
        return convoy(vehicles, SprungMass)
    except InputError:
        raise InputError("`vehicle` must be a SprungMass (or a sequence of them): the closed "
                         "form is derived for sprung masses.") from None


def bridge_modal_response(bridge: Bridge, vehicles, speed: float, time, *, offsets=None,
                          n_modes: int = 40, g: float = GRAVITY) -> np.ndarray:
    """Generalised coordinates q_b,n(t) (m), Eqs. (16) and (36), shape (n_modes, nt).

    Valid while every vehicle is on the bridge.
    """
    length, ei, mbar = _beam(bridge)
    fleet = _fleet(vehicles)
    v = positive("speed", speed)
    n = positive_int("n_modes", n_modes)
    t = finite_array("time", time, ndim=1)
    off = np.zeros(len(fleet)) if offsets is None else finite_array("offsets", offsets, ndim=1)
    modes = np.arange(1, n + 1)[:, None]
    w_n = (modes * np.pi / length) ** 2 * np.sqrt(ei / mbar)  # Eq. (13)
    big_w = modes * np.pi * v / length
    s_n = big_w / w_n  # Eq. (18)
    q = np.zeros((n, t.size))
    for veh, s in zip(fleet, off, strict=True):
        d = -2 * veh.mass * g * length**3 / (modes**4 * np.pi**4 * ei)  # Eqs. (17), (37)
        p = modes * np.pi * s / length
        q += d / (1 - s_n**2) * (np.sin(big_w * t + p) - np.sin(p) * np.cos(w_n * t)
                                 - s_n * np.cos(p) * np.sin(w_n * t))
    return q


def bridge_displacement(bridge: Bridge, vehicles, speed: float, time, x, *, offsets=None,
                        n_modes: int = 40, g: float = GRAVITY) -> np.ndarray:
    """Bridge deflection u_b(x, t) (m, up) of Eqs. (19) / (38) at position x (m)."""
    length, _, _ = _beam(bridge)
    q = bridge_modal_response(bridge, vehicles, speed, time, offsets=offsets,
                              n_modes=n_modes, g=g)
    shape = np.sin(np.arange(1, q.shape[0] + 1) * np.pi * float(x) / length)
    return shape @ q


def _sine_product(c, a, alpha, b, beta):
    """c sin(a t + alpha) sin(b t + beta) as two cosine terms (freq, amp, phase)."""
    return [(a - b, 0.5 * c, alpha - beta), (a + b, -0.5 * c, alpha + beta)]


def vehicle_components(bridge: Bridge, vehicle, speed: float, road: RoadProfile | None = None,
                       *, vehicles: Sequence[SprungMass] | None = None, offsets=None,
                       index: int = 0, n_modes: int = 40, g: float = GRAVITY,
                       quantity: str = "acceleration") -> Components:
    """The cosine components of a vehicle's displacement or acceleration (Eqs. 21-25, 40-44).

    Parameters
    ----------
    bridge : Bridge
        Uniform simple span.
    vehicle : SprungMass
        The vehicle whose response is wanted (undamped; its damping is ignored).
    speed : float
        v (m/s).
    road : RoadProfile, optional
        Harmonic (random) profile or smooth (None).
    vehicles, offsets : optional
        The whole convoy loading the bridge and each one's offset s_k (m) ahead of the rear
        vehicle; default: ``vehicle`` alone at 0. ``index`` picks ``vehicle`` in the convoy.
    quantity : {"acceleration", "displacement"}
    """
    length, ei, mbar = _beam(bridge)
    fleet = _fleet(vehicle if vehicles is None else vehicles)
    me = fleet[index] if vehicles is not None else fleet[0]
    v = positive("speed", speed)
    n = positive_int("n_modes", n_modes)
    off = np.zeros(len(fleet)) if offsets is None else finite_array("offsets", offsets, ndim=1)
    if off.size != len(fleet):
        raise InputError(f"`offsets` must hold one value per vehicle ({len(fleet)}).")
    if quantity not in ("acceleration", "displacement"):
        raise InputError(f"`quantity` must be 'acceleration' or 'displacement', got {quantity!r}.")
    s_me = off[index] if vehicles is not None else 0.0
    w_v = np.sqrt(me.stiffness / me.mass)  # Eq. (14)
    terms: list[tuple[float, float, float, str, int]] = []
    for m in range(1, n + 1):
        w_n = (m * np.pi / length) ** 2 * np.sqrt(ei / mbar)
        big_w = m * np.pi * v / length
        s_n = big_w / w_n
        phi_me = m * np.pi * s_me / length
        for veh, s in zip(fleet, off, strict=True):
            d = -2 * veh.mass * g * length**3 / (m**4 * np.pi**4 * ei) / (1 - s_n**2)
            p = m * np.pi * s / length
            # u_b at the vehicle: sin(W t + phi_me) * q_n^k(t)
            parts = (_sine_product(d, big_w, phi_me, big_w, p)
                     + _sine_product(-d * np.sin(p), big_w, phi_me, w_n, np.pi / 2)
                     + _sine_product(-d * s_n * np.cos(p), big_w, phi_me, w_n, 0.0))
            for lam, amp, psi in parts:
                fam = "shifted bridge" if abs(abs(lam) - w_n) < 2 * big_w else "driving"
                terms.append((lam, amp, psi, fam, m))
    if road is not None and road.harmonics is not None:
        h = road.harmonics
        for k, d, th in zip(h.wavenumber, h.amplitude, h.phase, strict=True):
            terms.append((k * v, d, th + k * s_me, "roughness", 0))  # r(v t + s_me)
    return _sdof_response(terms, w_v, quantity)


def _sdof_response(terms, w_v: float, quantity: str) -> Components:
    """Undamped SDOF q'' + w_v^2 q = w_v^2 sum F cos(l t + psi), from rest."""
    freq, amp, phase, fam, mode = [], [], [], [], []
    cos_free, sin_free = 0.0, 0.0
    for lam, f, psi, family, m in terms:
        if lam < 0:
            lam, psi = -lam, -psi
        den = w_v**2 - lam**2
        if abs(den) < 1e-9 * w_v**2:
            raise InputError(f"a forcing term at {lam / (2 * np.pi):.4g} Hz coincides with the "
                             "vehicle frequency: the undamped closed form is singular there.")
        a = w_v**2 * f / den
        freq.append(lam)
        amp.append(a)
        phase.append(psi)
        fam.append(family)
        mode.append(m)
        cos_free += -a * np.cos(psi)
        sin_free += a * lam / w_v * np.sin(psi)
    # free vibration: cos_free cos(w_v t) + sin_free sin(w_v t) = R cos(w_v t - atan2(s, c))
    freq.append(w_v)
    amp.append(np.hypot(cos_free, sin_free))
    phase.append(-np.arctan2(sin_free, cos_free))
    fam.append("vehicle")
    mode.append(0)
    w = np.array(freq)
    a = np.array(amp)
    ph = np.array(phase)
    if quantity == "acceleration":
        a = -(w**2) * a  # d2/dt2 cos = -w^2 cos
    neg = a < 0
    a = np.abs(a)
    ph = np.where(neg, ph + np.pi, ph)
    return Components(w, a, np.mod(ph, 2 * np.pi), np.array(fam), np.array(mode))


def vehicle_acceleration(bridge: Bridge, vehicle, speed: float, time, road=None, **kwargs):
    """Vehicle acceleration (m/s^2) of the closed form at ``time`` (s), Eq. (23) corrected."""
    return vehicle_components(bridge, vehicle, speed, road, **kwargs).evaluate(time)


def vehicle_displacement(bridge: Bridge, vehicle, speed: float, time, road=None, **kwargs):
    """Vehicle displacement (m) of the closed form, Eq. (21) corrected."""
    return vehicle_components(bridge, vehicle, speed, road, quantity="displacement",
                              **kwargs).evaluate(time)


def roughness_acceleration(vehicle: SprungMass, speed: float, road: RoadProfile, time,
                           *, offset: float = 0.0) -> np.ndarray:
    """Roughness part q''_v,r of Eq. (25) (m/s^2): the vehicle on a rigid rough road."""
    if road.harmonics is None:
        raise InputError("`road` must be a harmonic (random) profile.")
    v = positive("speed", speed)
    w_v = np.sqrt(vehicle.stiffness / vehicle.mass)
    h = road.harmonics
    terms = [(k * v, d, th + k * offset, "roughness", 0)
             for k, d, th in zip(h.wavenumber, h.amplitude, h.phase, strict=True)]
    return _sdof_response(terms, w_v, "acceleration").evaluate(time)


def roughness_amplitudes(vehicle: SprungMass, speed: float, road: RoadProfile) -> np.ndarray:
    """Eqs. (45)-(47): A_r,i = |d_i w_v^2 (k_i v)^2 / (w_v^2 - (k_i v)^2)| (m/s^2).

    Two vehicles of one frequency have equal amplitudes: the basis of the subtraction.
    """
    if road.harmonics is None:
        raise InputError("`road` must be a harmonic (random) profile.")
    v = positive("speed", speed)
    w_v2 = vehicle.stiffness / vehicle.mass
    lam2 = (road.harmonics.wavenumber * v) ** 2
    return np.abs(road.harmonics.amplitude * w_v2 * lam2 / (w_v2 - lam2))


def validity_time(bridge: Bridge, speed: float, offsets) -> float:
    """Last time (s) at which Eqs. (35)-(38) hold: the front vehicle still on the bridge."""
    length, _, _ = _beam(bridge)
    off = finite_array("offsets", offsets, ndim=1)
    return float((length - off.max()) / positive("speed", speed))
