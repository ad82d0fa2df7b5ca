"""Contact-point response from a vehicle's own records (Yang et al. 2018).

Sprung mass (m, k, c): m q'' = -k (q - u_c) - c (q' - u_c'), so in the frequency domain

    U_c'' = [1 - m w^2 / (k + i c w)] Q''                  (Yang et al. 2018)

(undamped: u_c = q + q'' / w_v^2). Quarter car (body b, axle a, tyre k_t, c_t): adding the
two equations of motion, m_b q_b'' + m_a q_a'' = -k_t (q_a - u_c) - c_t (q_a' - u_c'), so

    U_c'' = Q_a'' - w^2 (m_b Q_b'' + m_a Q_a'') / (k_t + i c_t w),

which needs both the body and the axle records. The vehicle's own frequency disappears;
the contact point is bridge plus road (u_c = u_b + r), so roughness stays in it.

The filter is applied by FFT on the record with its mean removed, zero-padded to twice its
length to limit wrap-around. It grows as w^2 at high frequency and would amplify noise
(and, in simulated records, the unresolved high modes of the FE model) without bound, so
it is tapered to zero between 0.8 and 1 x ``cutoff`` (default: 100 Hz or 0.4 x the
sampling rate if lower; drive-by frequencies of interest lie well below).
"""

from __future__ import annotations

import numpy as np

from ..model import QuarterCar, SprungMass, Vehicle
from ..validation import InputError, finite_array, positive, uniform_step

__all__ = ["DEFAULT_CUTOFF", "contact_point_acceleration", "lowpass_taper"]

#: Default upper frequency (Hz) of the contact-point filter.
DEFAULT_CUTOFF = 100.0


def contact_point_acceleration(time, acceleration, vehicle: Vehicle, *, axle_acceleration=None,
                               cutoff: float | None = None) -> np.ndarray:
    """Contact-point acceleration (m/s^2) from the body (and axle) acceleration record.

    Parameters
    ----------
    time : array_like
        Uniform sample times (s).
    acceleration : array_like
        Body (sprung-mass) acceleration (m/s^2).
    vehicle : SprungMass or QuarterCar
        Its properties (damping included).
    axle_acceleration : array_like, optional
        Axle acceleration (m/s^2): required for a QuarterCar.
    cutoff : float, optional
        Low-pass cut-off (Hz) of the result.

    Returns
    -------
    ndarray
        The contact-point acceleration (m/s^2) at the record's times.

    Raises
    ------
    InputError
        A record that is not uniform or finite, a vehicle other than a sprung mass or
        quarter car, a quarter car without its axle record.

    Examples
    --------
    >>> import numpy as np, driveby as db
    >>> car = db.SprungMass(1000.0, 170e3)
    >>> t = np.arange(0, 20, 0.005)
    >>> a = np.sin(2 * np.pi * 1.0 * t)
    >>> db.contact_point_acceleration(t, a, car).shape == t.shape
    True
    """
    t = finite_array("time", time, ndim=1)
    a = finite_array("acceleration", acceleration, ndim=1)
    if t.size != a.size or t.size < 8:
        raise InputError(f"`time` and `acceleration` must have one length >= 8, got {t.size}, "
                         f"{a.size}.")
    fs = 1.0 / uniform_step(t)
    fc = min(0.4 * fs, DEFAULT_CUTOFF) if cutoff is None else positive("cutoff", cutoff)
    n = t.size
    nfft = 2 * n
    w = 2 * np.pi * np.fft.rfftfreq(nfft, 1.0 / fs)
    mean = a.mean()
    spec = np.fft.rfft(a - mean, nfft)
    if isinstance(vehicle, SprungMass):
        h = 1.0 - vehicle.mass * w**2 / (vehicle.stiffness + 1j * vehicle.damping * w)
        out = spec * h
    elif isinstance(vehicle, QuarterCar):
        if axle_acceleration is None:
            raise InputError("`axle_acceleration` is required for a QuarterCar (body and axle "
                             "records).")
        b = finite_array("axle_acceleration", axle_acceleration, ndim=1)
        if b.size != n:
            raise InputError(f"`axle_acceleration` must have {n} samples, got {b.size}.")
        spec_a = np.fft.rfft(b - b.mean(), nfft)
        kt = vehicle.tyre_stiffness + 1j * vehicle.tyre_damping * w
        out = spec_a - w**2 * (vehicle.body_mass * spec + vehicle.axle_mass * spec_a) / kt
        mean = b.mean()
    else:
        raise InputError("`vehicle` must be a SprungMass or a QuarterCar, got "
                         f"{type(vehicle).__name__}.")
    return np.fft.irfft(out * lowpass_taper(w / (2 * np.pi), fc), nfft)[:n] + mean


def lowpass_taper(f, cutoff: float) -> np.ndarray:
    """1 below 0.8 cutoff, a raised cosine to 0 at cutoff, 0 above."""
    x = np.clip((np.asarray(f) / cutoff - 0.8) / 0.2, 0.0, 1.0)
    return 0.5 * (1 + np.cos(np.pi * x))
