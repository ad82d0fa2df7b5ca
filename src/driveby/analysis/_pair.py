"""Two connected vehicles: synchronise by position, subtract (paper Sections 7-8).

Two vehicles of equal frequency on one road feel the roughness as the same function of
*position* (Eqs. 42-47), so their records, aligned by contact position, cancel it when
subtracted. The rear vehicle's time base is kept: at each rear sample (time t, position
x_r(t)) the front vehicle's record is interpolated at the instant t' when the front
vehicle was at x_r(t), found from the recorded front positions (so a varying speed is
handled, not only a shift by s / v). The common window is where both records cover the
same positions.

A bridge component of frequency f reaches the two vehicles s / v apart, so the difference
keeps it scaled by the spacing factor 2 |sin(pi f s / v)| (derived in docs/identification.md); at its nulls
(f s / v an integer) subtraction removes the bridge too.

Three or more connected vehicles, equally spaced (He, Yang and Yan, 2023): the residual of
each consecutive pair, taken at one instant t, is phi(x_i(t)) [q(t) - q(t - s / v)] with
the same factor q(t) - q(t - s / v) for every pair (q the bridge mode's modal coordinate),
so the residuals are sensors at x_i(t) of one carrier, the roughness removed
(`connected_residuals`; their shapes by the short-time FDD of `mode_shapes`). A single
pair's residual is not: as a function of position its envelope is |phi(x)| times a factor
that changes where the second vehicle enters and the first leaves (docs/identification.md).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..validation import InputError, finite_array, positive

__all__ = [
    "FREQUENCY_TOLERANCE", "NULL_FACTOR", "ConnectedResiduals", "PairResponse", "PairWarning",
    "connected_residuals", "recommend_spacings", "residual_sensors", "spacing_factor",
    "subtract_axles", "subtract_pair", "subtract_records",
]


class PairWarning(UserWarning):
    """The two-vehicle method's premise or geometry is doubtful (frequencies, spacing)."""


#: Relative difference of the two vehicles' frequencies beyond which a warning is given.
FREQUENCY_TOLERANCE = 0.02
#: Spacing factor below which a mode is reported as near a null (-6 dB).
NULL_FACTOR = 0.5


@dataclass(frozen=True, eq=False)
class PairResponse:
    """Synchronised and subtracted records on the rear vehicle's time base.

    Attributes
    ----------
    time : ndarray
        Rear vehicle's sample times in the common window (s).
    position : ndarray
        Rear vehicle's contact position at those times (m).
    acceleration : ndarray
        rear - front, the front taken at the same positions (m/s^2).
    rear, front : ndarray
        The two synchronised records (m/s^2).
    front_time : ndarray
        The instants at which the front vehicle was at ``position`` (s).
    """

    time: np.ndarray
    position: np.ndarray
    acceleration: np.ndarray
    rear: np.ndarray
    front: np.ndarray
    front_time: np.ndarray

    def track(self):
        """The residual as a `driveby.io.Track` (time, rear - front, the rear's position):
        the record the "pair" method identifies."""
        from ..io import Track

        return Track(self.time, self.acceleration, self.position)

    def record(self):
        """The residual as a one-row `driveby.io.Record`, as measured data are held."""
        from ..io import Record

        return Record(self.time, self.acceleration[None, :], self.position[None, :])


def spacing_factor(frequency, spacing: float, speed: float) -> np.ndarray:
    """2 |sin(pi f s / v)|: what subtraction keeps of a bridge component at f (Hz).

    Parameters
    ----------
    frequency : float or array_like
        Bridge frequency f (Hz).
    spacing : float
        Vehicle spacing s (m), > 0.
    speed : float
        Vehicle speed v (m/s), > 0.

    Returns
    -------
    ndarray
        The factor (0 at the nulls f = k v / s, at most 2).

    Raises
    ------
    InputError
        A non-positive spacing or speed.

    Examples
    --------
    >>> import driveby as db
    >>> float(db.spacing_factor(1.0, 1.0, 2.0))
    2.0
    """
    f = finite_array("frequency", frequency)
    s = positive("spacing", spacing)
    v = positive("speed", speed)
    return 2.0 * np.abs(np.sin(np.pi * f * s / v))


def recommend_spacings(frequencies, speed: float, spacings=None, *, count: int = 5):
    """Spacings (m) that keep every mode best: the largest minimum spacing factor.

    Parameters
    ----------
    frequencies : array_like
        Bridge frequencies (Hz) to keep.
    speed : float
        Vehicle speed v (m/s).
    spacings : array_like, optional
        The spacings to choose from (m); default 1-20 m every 0.1 m.
    count : int
        How many to return.

    Returns
    -------
    (ndarray, ndarray)
        The spacings, best first, and their minimum spacing factor over the modes.

    Raises
    ------
    InputError
        Non-positive speed, frequencies or spacings.

    Examples
    --------
    >>> import driveby as db
    >>> s, worst = db.recommend_spacings([3.83, 15.3, 34.5], 2.0, count=1)
    >>> bool(worst[0] > 1.0)
    True
    """
    f = np.atleast_1d(finite_array("frequencies", frequencies))
    grid = np.arange(1.0, 20.0001, 0.1) if spacings is None else finite_array("spacings", spacings)
    worst = np.array([spacing_factor(f, s, speed).min() for s in grid])
    order = np.argsort(-worst, kind="stable")[:count]
    return grid[order], worst[order]


def subtract_records(rear_time, rear_position, rear_acceleration, front_time, front_position,
                     front_acceleration, *, window: tuple[float, float] | None = None
                     ) -> PairResponse:
    """Synchronise the front record onto the rear record by position and subtract.

    Parameters
    ----------
    rear_time, rear_position, rear_acceleration : array_like
        The rear vehicle's record: times (s), positions (m), acceleration (m/s^2).
    front_time, front_position, front_acceleration : array_like
        The front vehicle's. Positions must increase strictly with time (the vehicles
        move forward).
    window : (float, float), optional
        Positions kept (m), e.g. the bridge; intersected with the positions both records
        cover.

    Returns
    -------
    PairResponse
        Rear minus front at the rear's samples whose position the front also covers.

    Raises
    ------
    InputError
        Records of unequal lengths, non-increasing positions, no common positions.

    Examples
    --------
    >>> import numpy as np, driveby as db
    >>> t = np.arange(0, 10, 0.01)
    >>> pair = db.subtract_records(t, 2 * t, np.sin(t), t, 2 * t + 3, np.sin(t + 1.5))
    >>> float(np.max(np.abs(pair.acceleration))) < 1e-3
    True
    """
    tr, xr, ar = (finite_array(n, v, ndim=1) for n, v in
                  (("rear_time", rear_time), ("rear_position", rear_position),
                   ("rear_acceleration", rear_acceleration)))
    tf, xf, af = (finite_array(n, v, ndim=1) for n, v in
                  (("front_time", front_time), ("front_position", front_position),
                   ("front_acceleration", front_acceleration)))
    if not tr.size == xr.size == ar.size:
        raise InputError(f"rear records differ in length: {tr.size}, {xr.size}, {ar.size}.")
    if not tf.size == xf.size == af.size:
        raise InputError(f"front records differ in length: {tf.size}, {xf.size}, {af.size}.")
    for name, x in (("rear_position", xr), ("front_position", xf)):
        if np.any(np.diff(x) <= 0):
            raise InputError(f"`{name}` must increase strictly (a vehicle moving forward).")
    lo, hi = max(xr[0], xf[0]), min(xr[-1], xf[-1])
    if window is not None:
        lo, hi = max(lo, window[0]), min(hi, window[1])
    if hi <= lo:
        raise InputError(
            f"the records cover no common positions: rear [{xr[0]:.4g}, {xr[-1]:.4g}] m, "
            f"front [{xf[0]:.4g}, {xf[-1]:.4g}] m" + (f", window {window}" if window else "") + ".")
    keep = (xr >= lo) & (xr <= hi)
    from scipy.interpolate import CubicSpline

    # when was the front vehicle at the rear's positions; its record at those instants
    t_at = CubicSpline(xf, tf)(xr[keep])
    front = CubicSpline(tf, af)(t_at)
    return PairResponse(tr[keep], xr[keep], ar[keep] - front, ar[keep], front, t_at)


def subtract_pair(result, rear: int = 0, front: int = 1, *, response: str = "body",
                  on_bridge: bool = True, frequency_tolerance: float = FREQUENCY_TOLERANCE,
                  n_modes: int = 3) -> PairResponse:
    """Subtract two vehicles of a simulation (``result``), synchronised by position.

    Parameters
    ----------
    result : SimulationResult
    rear, front : int
        Vehicle indices.
    response : {"body", "contact"}
        Subtract the body accelerations, or the contact-point responses recovered from
        them with [contact_point_acceleration][driveby.contact_point_acceleration].
    on_bridge : bool
        Keep only rear positions on the bridge, [0, L].
    frequency_tolerance : float
        Warn ([PairWarning][driveby.PairWarning]) when the vehicles' lowest frequencies differ by more
        than this fraction: the method's premise.
    n_modes : int
        Bridge modes whose spacing factor is checked; a warning names those near a null.

    Returns
    -------
    PairResponse
        The difference (rear minus front, m/s^2) on the rear vehicle's time base.

    Raises
    ------
    InputError
        Bad vehicle indices, an unknown ``response``, records that do not overlap.

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 10)
    >>> car = db.SprungMass(1000.0, 170e3)
    >>> res = db.simulate(bridge, [car, car], 10.0, offsets=[0.0, 3.0])
    >>> pair = db.subtract_pair(res)
    >>> pair.acceleration.shape == pair.time.shape
    True
    """

    for i in (rear, front):
        result._check_vehicle(i)
    if rear == front:
        raise InputError("`rear` and `front` must be different vehicles.")
    f_r = float(result.vehicles[rear].frequencies()[0])
    f_f = float(result.vehicles[front].frequencies()[0])
    if abs(f_r - f_f) > frequency_tolerance * min(f_r, f_f):
        warnings.warn(f"the two vehicles' frequencies differ ({f_r:.4g} vs {f_f:.4g} Hz, more "
                      f"than {frequency_tolerance:.0%}): their roughness responses do not "
                      "cancel.", PairWarning, stacklevel=2)
    if response not in ("body", "contact"):
        raise InputError(f"`response` must be 'body' or 'contact', got {response!r}.")
    records = [(result.time, result.front_contact_x[i], _response(result, i, response))
               for i in (rear, front)]
    window = (0.0, result.bridge.length) if on_bridge else None
    pair = subtract_records(*records[0], *records[1], window=window)
    if not result.rigid_bridge:
        spacing = float(np.median(result.front_contact_x[front] - result.front_contact_x[rear]))
        _warn_near_nulls(result, spacing, n_modes, "spacing")
    return pair


@dataclass(frozen=True, eq=False)
class ConnectedResiduals:
    """The residuals of consecutive connected vehicles at common instants.

    Attributes
    ----------
    time : ndarray
        (nt,) the instants (s) at which every residual's rear vehicle is on the bridge.
    position : ndarray
        (n_vehicles - 1, nt) each residual's position (m): its rear vehicle's front contact.
    acceleration : ndarray
        (n_vehicles - 1, nt) rear minus front, synchronised by position (m/s^2).
    spacing : float
        The vehicles' common spacing (m).
    """

    time: np.ndarray
    position: np.ndarray
    acceleration: np.ndarray
    spacing: float


def connected_residuals(result, *, response: str = "contact", n_modes: int = 3,
                        spacing_tolerance: float = 1e-3) -> ConnectedResiduals:
    """The residuals of three or more equally spaced connected vehicles, as sensors.

    Vehicle i's residual is vehicle i minus vehicle i + 1 (the one ahead) at vehicle i's
    positions (`subtract_pair`), kept at the instants when every residual's rear vehicle
    is on the bridge. Each is phi(x_i(t)) times one common factor (module docstring): pass
    them to [mode_shapes][driveby.mode_shapes] with ``positions=position`` and
    ``method="stfdd"``.

    Parameters
    ----------
    result : SimulationResult
        A run of three or more vehicles of one model, equally spaced (``offsets``).
    response : {"contact", "body"}
        Subtract the contact-point responses (default: the vehicles' own frequencies
        removed) or the body accelerations.
    n_modes : int
        Bridge modes whose spacing factor is checked (a `PairWarning` near a null).
    spacing_tolerance : float
        Largest relative difference of the spacings (m) accepted as equal.

    Returns
    -------
    ConnectedResiduals

    Raises
    ------
    InputError
        Fewer than three vehicles, an unknown ``response``, unequal spacings, no instant
        with every residual on the bridge.
    """
    n = len(result.vehicles)
    if n < 3:
        raise InputError(f"connected residuals need three or more vehicles, got {n}.")

    if response not in ("body", "contact"):
        raise InputError(f"`response` must be 'body' or 'contact', got {response!r}.")
    records = [_response(result, i, response) for i in range(n)]
    out = residual_sensors(result.time, np.array(result.front_contact_x), np.array(records),
                           result.bridge.length, spacing_tolerance=spacing_tolerance)
    if not result.rigid_bridge:
        _warn_near_nulls(result, out.spacing, n_modes, "spacing")
    return out


def residual_sensors(time, positions, accelerations, bridge_length, *,
                     spacing_tolerance: float = 1e-3) -> ConnectedResiduals:
    """`connected_residuals` from records: three or more vehicles' records on one time base.

    Parameters
    ----------
    time : array_like
        (nt,) sample times (s), common to the vehicles (e.g. through one sensor model).
    positions : array_like
        (n_vehicles, nt) each vehicle's contact position (m), rear vehicle first.
    accelerations : array_like
        (n_vehicles, nt) their records (m/s^2; contact-point responses remove their own
        frequencies).
    bridge_length : float
        Length of the bridge (m).
    spacing_tolerance : float
        Largest relative difference of the spacings accepted as equal.

    Returns
    -------
    ConnectedResiduals

    Raises
    ------
    InputError
        Fewer than three vehicles, shapes that differ, unequal spacings, no instant with
        every residual on the bridge.
    """
    t = finite_array("time", time, ndim=1)
    x = finite_array("positions", positions, ndim=2)
    a = finite_array("accelerations", accelerations, ndim=2)
    if x.shape != a.shape or x.shape[1] != t.size:
        raise InputError(f"`positions` {x.shape} and `accelerations` {a.shape} must both be "
                         f"(n_vehicles, {t.size}).")
    n = x.shape[0]
    if n < 3:
        raise InputError(f"connected residuals need three or more vehicles, got {n}.")
    tol = positive("spacing_tolerance", spacing_tolerance)
    length = positive("bridge_length", bridge_length)
    gaps = [float(np.median(x[i + 1] - x[i])) for i in range(n - 1)]
    if min(gaps) <= 0 or max(gaps) - min(gaps) > tol * max(gaps):
        raise InputError(f"connected residuals need equal spacings, rear vehicle first (their "
                         f"common factor q(t) - q(t - s / v)), got "
                         f"{[round(g, 6) for g in gaps]} m.")
    keep = np.ones(t.size, dtype=bool)
    acc = np.zeros((n - 1, t.size))
    pos = np.zeros((n - 1, t.size))
    for i in range(n - 1):
        p = subtract_records(t, x[i], a[i], t, x[i + 1], a[i + 1])
        idx = np.searchsorted(t, p.time)  # p.time is a run of t
        mask = np.zeros(t.size, dtype=bool)
        mask[idx] = True
        keep &= mask
        acc[i, idx] = p.acceleration
        pos[i, idx] = p.position
    keep &= np.all((pos >= 0.0) & (pos <= length), axis=0)
    if keep.sum() < 16:
        raise InputError(f"the residuals of {n} vehicles {gaps[0]:.3g} m apart are on the "
                         f"bridge together at {int(keep.sum())} instants (at least 16).")
    return ConnectedResiduals(t[keep], pos[:, keep], acc[:, keep], float(np.mean(gaps)))


def _response(result, i: int, response: str) -> np.ndarray:
    """Vehicle i's body acceleration of a run, or its contact-point response recovered
    from it (``response`` "contact"; the axle's record where the vehicle has one)."""
    from ._contact_point import contact_point_acceleration

    acc = result.vehicle_acceleration[i]
    if response == "contact":
        veh = result.vehicles[i]
        axle = result.vehicle(i).acceleration[-1] if veh.n_dof > 1 else None
        acc = contact_point_acceleration(result.time, acc, veh, axle_acceleration=axle)
    return acc


def _warn_near_nulls(result, spacing: float, n_modes: int, what: str) -> None:
    """PairWarning naming the modes whose spacing factor is near a null."""
    v = float(np.mean(result.speed.speed(result.time)))
    fb = result.bridge.frequencies(n_modes)
    factor = spacing_factor(fb, spacing, v)
    weak = np.flatnonzero(factor < NULL_FACTOR)
    if weak.size:
        modes = ", ".join(f"mode {k + 1} ({fb[k]:.3g} Hz): {factor[k]:.2f}" for k in weak)
        warnings.warn(f"{what} {spacing:.3g} m at {v:.3g} m/s is near a null of the spacing "
                      f"factor 2|sin(pi f s/v)| for {modes}; subtraction suppresses these "
                      "bridge components too.", PairWarning, stacklevel=3)


def subtract_axles(result, vehicle: int = 0, rear: int = -1, front: int = 0, *,
                   on_bridge: bool = True, n_modes: int = 3) -> PairResponse:
    """The two-vehicle method within one vehicle: subtract two of its wheels' accelerations,
    synchronised by position (same wheel path, spacing = the axle spacing).

    Parameters
    ----------
    result : SimulationResult
    vehicle : int
        Which vehicle of the run.
    rear, front : int
        Its contacts (front to rear numbering; negative counts from the rear).
    on_bridge : bool
        Keep only rear-wheel positions on the bridge, [0, L].
    n_modes : int
        Bridge modes whose spacing factor is checked (a PairWarning names those near a null).

    Returns
    -------
    PairResponse
        Rear minus front wheel acceleration (m/s^2) on the rear wheel's time base.

    Raises
    ------
    InputError
        Bad indices or records that do not overlap.

    Examples
    --------
    >>> import driveby as db
    >>> bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 10)
    >>> truck = db.Truck.preset("vbi2d-2axle-E01")
    >>> res = db.simulate(bridge, truck, 10.0, start="approach", approach_length=1.0)
    >>> pair = db.subtract_axles(res)
    >>> pair.acceleration.shape == pair.time.shape
    True
    """
    result._check_vehicle(vehicle)
    rows = np.flatnonzero(result.contact_vehicle == vehicle)
    n = rows.size
    picks = []
    for name, k in (("rear", rear), ("front", front)):
        if not isinstance(k, int | np.integer) or not -n <= k < n:
            raise InputError(f"`{name}` must be a contact index of vehicle {vehicle} "
                             f"(-{n}..{n - 1}), got {k!r}.")
        picks.append(int(k) % n)
    if picks[0] <= picks[1]:
        raise InputError(f"`rear` (contact {picks[0]}) must be behind `front` (contact "
                         f"{picks[1]}).")
    acc = result.wheel_acceleration(vehicle)
    x = result.contact_x[rows]
    window = (0.0, result.bridge.length) if on_bridge else None
    pair = subtract_records(result.time, x[picks[0]], acc[picks[0]], result.time, x[picks[1]],
                            acc[picks[1]], window=window)
    if not result.rigid_bridge:
        _warn_near_nulls(result, float(np.median(x[picks[1]] - x[picks[0]])), n_modes,
                         "axle spacing")
    return pair
