"""The bridge's mode shapes and damping from a record made on a passing vehicle.

Physics (the paper's Eqs. 16-20, with damping; Yang, Li and Chang, Smart Structures and
Systems 13(5), 2014): under a moving load, mode n of the bridge carries a free vibration at
its frequency omega_n, excited at entry and decaying as exp(-xi_n omega_n t); the vehicle
at x(t) feels it through the mode shape, so the component of its record around omega_n is

    a_n(t) = phi_n(x(t)) exp(-xi_n omega_n t) (C cos omega_n t + D sin omega_n t):

a carrier whose envelope is |phi_n| along the path, whose phase flips by pi at every node
of phi_n and whose decay is the damping. The carrier's frequency is the coupled one (the
bridge with the vehicle on it), which the estimators find near the frequency they are
given.

Two estimators of the shape:

- ``"hilbert"`` (the 2014 paper's): a zero-phase band-pass around the carrier, the
  analytic signal's envelope, the sign from the carrier's phase (a jump of pi at a node);
- ``"demodulation"``: least squares of the record on the carrier times a smooth basis of
  x (the sines sin(k pi x / L), k = 1..K, which vanish at the bridge's ends): a complex
  amplitude A(x) = sum_k z_k sin(k pi x / L), whose principal real direction is the signed
  shape. Its band is set by K (the carrier's sidebands up to K pi v / L), not by a filter's
  transients, which is what keeps it accurate at speed.

- ``"stfdd"`` (several sensors: a truck's axles, connected vehicles; Malekjafarian and
  OBrien, Engineering Structures 81, 2014): short-time frequency-domain decomposition.
  The record is cut into short segments (a few carrier periods, a quarter of one apart);
  in each, the Hann-windowed spectrum of every sensor on the bridge at the carrier gives
  the cross-spectral matrix c c^H, whose first singular vector is the shape's values at
  the sensors' positions then, to one factor; the shape (in the sines of the
  demodulation) is the least-squares solution of phi(x_j) u_i - phi(x_i) u_j = 0 over
  every segment and pair of sensors (the right singular vector of the smallest singular
  value). Only ratios of sensors at one instant enter: the free vibration's amplitude and
  decay cancel, no damping is modelled.

Damping (`damping_ratios`): the same least squares with the decay exp(-sigma t) in the
model and the shape restricted to the mode's parity about midspan (symmetric for odd n,
antisymmetric for even n, as on a simple or symmetric continuous bridge), so that the
decay is what breaks the symmetry; xi = sigma / omega_c. The vehicle adds its own damping
to the coupled system: what is estimated is the coupled system's (`coupled_damping`
predicts it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import InputError, finite_array, positive, positive_int, uniform_step
from ._carrier import (
    band_fits,
    band_profile,
    bandpass,
    carrier_frequency,
    fit,
    for_modes,
    grid_minimum,
    search_band,
    sines,
)

__all__ = ["DampingEstimate", "ModeShapes", "damping_ratios", "mac", "mode_shapes"]

#: Estimators of the mode shapes.
SHAPE_METHODS = ("demodulation", "hilbert", "stfdd")


@dataclass(frozen=True, eq=False)
class ModeShapes:
    """Mode shapes identified from a record.

    Attributes
    ----------
    x : ndarray
        (n_x,) positions along the bridge (m).
    shapes : ndarray
        (n_modes, n_x) signed shapes, normalised to max |phi| = 1 (the sign convention: the
        first extremum from x = 0 with |phi| > 0.5 is positive).
    envelope : ndarray
        (n_modes, n_x) the carrier's amplitude along the bridge (m/s^2, as the record).
    phase : ndarray
        (n_modes, n_x) the carrier's phase relative to its mean (rad; a jump of pi at a node).
    frequencies : ndarray
        (n_modes,) the carrier frequencies found (Hz): the coupled ones.
    quality : ndarray
        (n_modes,) how much the carrier's amplitude along the bridge is one standing shape:
        (s1^2 - s2^2) / (s1^2 + s2^2) of its in-phase and quadrature parts (1: a single
        phase with pi jumps at the nodes, as a mode; low where noise, another component or
        a wrong carrier make it drift).
    method : str
        The estimator.
    observed : (float, float)
        The positions the record covers (m): outside them the shapes are the basis'
        extrapolation, not an estimate (a pair residual under the on-bridge start covers
        only [s, L]: the front vehicle starts at x = s).
    """

    x: np.ndarray
    shapes: np.ndarray
    envelope: np.ndarray
    phase: np.ndarray
    frequencies: np.ndarray
    quality: np.ndarray
    method: str
    observed: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True, eq=False)
class DampingEstimate:
    """Damping ratios identified from a record.

    Attributes
    ----------
    ratio : ndarray
        (n_modes,) damping ratio (fraction of critical) of the coupled system's mode; NaN
        where it could not be estimated.
    low, high : ndarray
        (n_modes,) a 95 % interval (from the least-squares profile of the decay rate; it
        assumes the residual uncorrelated, so it is a lower bound of the uncertainty).
    frequencies : ndarray
        (n_modes,) the carrier frequencies (Hz).
    reason : tuple of str
        Per mode, "" or why there is no estimate.
    """

    ratio: np.ndarray
    low: np.ndarray
    high: np.ndarray
    frequencies: np.ndarray
    reason: tuple[str, ...]


def mac(a, b) -> float:
    """Modal assurance criterion |a . b|^2 / ((a . a)(b . b)) of two shapes sampled at the
    same points (1 for shapes equal up to a factor, 0 for orthogonal ones)."""
    a = np.asarray(a, dtype=float).ravel()
    b = np.asarray(b, dtype=float).ravel()
    if a.shape != b.shape:
        raise InputError(f"mac: shapes of {a.size} and {b.size} points.")
    den = float(a @ a) * float(b @ b)
    return float((a @ b) ** 2 / den) if den > 0 else 0.0


def _record(time, acceleration, speed, bridge_length, positions):
    """The samples on the bridge: times, values, positions (stacked over sensors for a
    (n_sensors, nt) record), the length, the index of each sample in ``time`` and the
    number of sensors."""
    t = finite_array("time", time, ndim=1)
    a = finite_array("acceleration", acceleration)
    if a.ndim not in (1, 2) or a.shape[-1] != t.size:
        raise InputError(f"`acceleration` must be (nt,) or (n_sensors, nt) with nt = {t.size}, "
                         f"got shape {a.shape}.")
    if t.size < 16:
        raise InputError(f"a record of {t.size} samples is too short (at least 16).")
    uniform_step(t)
    length = positive("bridge_length", bridge_length)
    a2 = np.atleast_2d(a)
    if positions is None:
        if a.ndim == 2:
            raise InputError("several sensors need their `positions` ((n_sensors, nt), m).")
        v = positive("speed", speed)
        x2 = (v * (t - t[0]))[None, :]
    else:
        x2 = np.atleast_2d(finite_array("positions", positions))
        if x2.shape != a2.shape:
            raise InputError(f"`positions` must have the shape of `acceleration` {a.shape}, "
                             f"got {np.shape(positions)}.")
    on = (x2 >= 0.0) & (x2 <= length)
    if on.sum() < 16:
        raise InputError("fewer than 16 samples lie on the bridge (0 <= x <= bridge_length).")
    for k, (row, keep) in enumerate(zip(x2, on, strict=True)):
        step = np.diff(row[keep])
        if step.size and np.any(step <= 0):
            where = float(row[keep][1:][step <= 0][0])
            raise InputError(f"`positions` of sensor {k} must increase on the bridge (the "
                             f"vehicle moving forward); they stop or go back at x = "
                             f"{where:.4g} m (a speed history that stops is not a crossing).")
    lo, hi = float(x2[on].min()), float(x2[on].max())
    if hi - lo < 0.5 * length:
        raise InputError(f"the record covers x = {lo:.4g} to {hi:.4g} m of the {length:g} m "
                         "bridge: shorter than half a crossing (the shapes need the bridge "
                         "travelled; `time` from the entry, or `positions`).")
    idx = np.concatenate([np.flatnonzero(row) for row in on])
    return (np.concatenate([t[row] for row in on]), a2[on], x2[on], length, idx, a2.shape[0])


def _in_band(f, t) -> None:
    """The expected frequencies (Hz) must lie where the record can show a carrier: above
    2/T (two periods over the time on the bridge) and below 0.45 of the sampling rate."""
    duration = float(t.max() - t.min())
    fs = 1.0 / float(t[1] - t[0])
    bad = [float(x) for x in f if not 2.0 / duration < x < 0.45 * fs]
    if bad:
        raise InputError(f"`frequencies` {bad} Hz lie outside the record's band ({2 / duration:.3g}"
                         f" to {0.45 * fs:.4g} Hz: two periods over its {duration:.3g} s on the "
                         f"bridge, 0.45 of its {fs:.4g} Hz sampling rate).")


def _drifts(carrier, idx, t, n_modes):
    """Per mode, the carrier's phase drift 2 pi int (f(t) - mean f) dt (rad) at the used
    samples and its mean (Hz), from the expected frequency at each time (``carrier``
    (n_modes, nt), Hz); or (None, None)."""
    if carrier is None:
        return [(None, None)] * n_modes
    c = finite_array("carrier", carrier, ndim=2)
    if c.shape != (n_modes, t.size):
        raise InputError(f"`carrier` must be (n_modes, nt) = ({n_modes}, {t.size}) Hz, got "
                         f"{c.shape}.")
    dt = t[1] - t[0]
    out = []
    for row in c:
        mean = float(row[idx].mean())
        phase = 2 * np.pi * dt * np.cumsum(row - mean)
        out.append((phase[idx], mean))
    return out


def _frequencies(frequencies) -> np.ndarray:
    f = finite_array("frequencies", frequencies, ndim=1)
    if f.size == 0 or np.any(f <= 0):
        raise InputError(f"`frequencies` must be positive (Hz), got {f.tolist()}.")
    return f


def _stfdd(t, a, x, length, f_c, carrier_row, ks, grid, cycles):
    """The `"stfdd"` shape at ``grid`` (module docstring) from (n_sensors, nt) records ``a``
    at positions ``x`` (m), the carrier f_c (Hz; ``carrier_row``, (nt,) Hz or None, its
    local value in each segment), segments of ``cycles`` carrier periods. Returns the shape
    and the quality 1 - s_min / s_next of the homogeneous system (1: one shape fits every
    ratio; 0: two fit equally)."""
    dt = t[1] - t[0]
    width = max(round(cycles / (f_c * dt)), 8)
    hop = max(width // 4, 1)
    window = np.hanning(width)
    rows = []
    for lo in range(0, t.size - width + 1, hop):
        seg = slice(lo, lo + width)
        xs = x[:, seg]
        on = np.all((xs >= 0.0) & (xs <= length), axis=1)
        if on.sum() < 2:
            continue
        f_s = f_c if carrier_row is None else f_c + float(carrier_row[seg].mean()
                                                          - carrier_row.mean())
        probe = window * np.exp(2j * np.pi * f_s * t[seg])
        c = a[on][:, seg] @ probe  # each sensor's spectrum at the carrier
        energy = float(np.vdot(c, c).real)
        if energy == 0.0:
            continue
        u = c / np.sqrt(energy)  # the first singular vector of c c^H
        u = (u * np.exp(-1j * np.angle(u[np.argmax(np.abs(u))]))).real
        b = sines(xs[on].mean(axis=1), length, ks)  # (n_on, K): at the segment's centre
        w = np.sqrt(energy)
        for i in range(u.size):
            for j in range(i + 1, u.size):
                rows.append(w * (b[j] * u[i] - b[i] * u[j]))
    if len(rows) < ks.size:
        raise InputError("stfdd: fewer segments with two sensors on the bridge than unknowns "
                         f"({len(rows)} < {ks.size}); a longer record or more sensors.")
    m = np.array(rows)
    _, s, vt = np.linalg.svd(m / np.max(np.abs(m)), full_matrices=False)
    quality = 1.0 - s[-1] / s[-2] if s.size > 1 and s[-2] > 0 else 0.0
    return sines(grid, length, ks) @ vt[-1], float(quality)


def _signed(shape):
    """Normalised to max |phi| = 1, signed so that the first lobe reaching |phi| > 0.5
    from x = 0 is positive."""
    peak = np.max(np.abs(shape))
    if peak == 0:
        return shape
    out = shape / peak
    first = int(np.argmax(np.abs(out) > 0.5))
    return out if out[first] > 0 else -out


def mode_shapes(time, acceleration, speed, bridge_length, frequencies, *, positions=None,
                method: str = "demodulation", n_basis: int | None = None,
                n_x: int = 101, carrier=None, damping=None,
                segment_cycles: float | None = None) -> ModeShapes:
    """The bridge's mode shapes from a record made on a passing vehicle.

    Parameters
    ----------
    time : array_like
        (nt,) uniform sample times (s).
    acceleration : array_like
        (nt,) the record (m/s^2): a body response, the contact-point response (better: the
        vehicle's own frequency removed) or a pair residual (better still: the roughness
        removed), synchronised by position. Or (n_sensors, nt): several sensors at once
        (a truck's axles, connected vehicles), each at its own ``positions`` row; they
        see one free vibration, so the demodulation fits them together with one shape
        and one carrier (sensors at different x at the same time separate the shape
        from the carrier's slow changes).
    speed : float
        Speed (m/s): positions are speed * (time - time[0]) (the first sample at entry)
        unless ``positions`` is given.
    bridge_length : float
        Length of the bridge (m); samples off it are not used.
    frequencies : array_like
        (n_modes,) expected bridge frequencies (Hz), e.g. the FE model's; the carrier is
        searched within +-5 % (at least 3/T) of each.
    positions : array_like, optional
        (nt,) or (n_sensors, nt) x of each sensor at each sample (m): a speed history, a
        truck's wheels. Required for several sensors.
    method : {"demodulation", "hilbert", "stfdd"}
        The estimator (module docstring); "stfdd" needs several sensors, and its
        ``envelope`` is |shape| (only the sensors' ratios enter it).
    n_basis : int, optional
        Sines in the shape's basis (demodulation); default n + 3 for mode n.
    n_x : int
        Points of the returned shapes along the bridge.
    carrier : array_like, optional
        (n_modes, nt) the expected carrier frequency at each sample (Hz): the coupled
        frequency along the crossing, which a heavy vehicle moves by several percent
        (`coupled_frequencies` at the vehicle's positions). Its variation about its mean
        is followed, and the carrier is searched near its mean (+-5 %, at least 3/T)
        instead of near ``frequencies``. Default: constant, near ``frequencies``.
    damping : array_like or DampingEstimate, optional
        (n_modes,) damping ratios of the modes (fraction of critical, NaN taken as 0, a
        noisy estimate may be slightly negative), or the `damping_ratios` estimate of the
        same record, whose carrier frequencies are then used (no second search; with the
        same ``carrier``, ``positions`` and the default basis, they are the ones this
        function would find): the carrier is fitted as decaying by
        exp(-xi 2 pi f t) along the crossing, so that the envelope is the shape and not the
        shape times the decay (at 2 m/s over the paper's bridge a 1 % damping takes the
        free vibration to e^-3.6 of its entry value; without it mode 1's MAC is 0.70).
        Default: undamped. Not used by "stfdd".
    segment_cycles : float, optional
        "stfdd": the segments' length in carrier periods. The shape is blurred over the
        distance the sensors travel in one, fewer cycles resolve neighbouring frequencies
        less well; default: the time to travel L / (4 (n + 1)) for mode n (an eighth of
        mode 1's half-wave), between 2 and 6 cycles.

    Returns
    -------
    ModeShapes

    Raises
    ------
    InputError
        A bad input, named.

    Examples
    --------
    >>> import numpy as np, driveby as db
    >>> t = np.arange(0.0, 15.0, 1e-3)
    >>> a = np.sin(np.pi * 2.0 * t / 30.0) * np.cos(2 * np.pi * 3.9 * t)
    >>> ms = db.mode_shapes(t, a, 2.0, 30.0, [3.8])
    >>> round(db.analysis.mac(ms.shapes[0], np.sin(np.pi * ms.x / 30.0)), 6)
    1.0
    """
    if method not in SHAPE_METHODS:
        raise InputError(f"`method` must be one of {SHAPE_METHODS}, got {method!r}.")
    t_all = finite_array("time", time, ndim=1)
    t, a, x, length, idx, n_sensors = _record(time, acceleration, speed, bridge_length,
                                              positions)
    if n_sensors > 1 and method == "hilbert":
        raise InputError("the hilbert estimator takes one record; several sensors are fitted "
                         "together by the demodulation.")
    if n_sensors < 2 and method == "stfdd":
        raise InputError("the stfdd estimator needs several sensors ((n_sensors, nt) "
                         "`acceleration` and `positions`).")
    f_in = _frequencies(frequencies)
    _in_band(f_in, t)
    drifts = _drifts(carrier, idx, t_all, f_in.size)
    known = None  # carriers already found (a DampingEstimate's)
    if isinstance(damping, DampingEstimate):
        known = np.asarray(damping.frequencies, dtype=float)
        if known.shape != f_in.shape:
            raise InputError(f"`damping` estimates {known.size} modes, `frequencies` has "
                             f"{f_in.size}.")
        damping = damping.ratio
    if damping is None:
        xi = np.zeros(f_in.size)
    else:
        xi = np.asarray(damping, dtype=float).ravel()
        if xi.shape != f_in.shape:
            raise InputError(f"`damping` must hold one ratio per frequency ({f_in.size}), got "
                             f"{np.shape(damping)}.")
        xi = np.where(np.isnan(xi), 0.0, xi)
        if np.any(~np.isfinite(xi)) or np.any(np.abs(xi) >= 1):  # an estimate may be < 0
            raise InputError(f"`damping` ratios must lie in (-1, 1) (NaN: none), got "
                             f"{np.asarray(damping).tolist()}.")
    n_x = positive_int("n_x", n_x)
    observed = (float(x.min()), float(x.max()))
    if segment_cycles is not None:
        segment_cycles = positive("segment_cycles", segment_cycles)
    duration = t.max() - t.min()
    grid = np.linspace(0.0, length, n_x)
    v_mean = length / duration if duration > 0 else 0.0  # the path's mean speed on the bridge
    k_top = positive_int("n_basis", n_basis) if n_basis is not None else f_in.size + 3
    # the 2014 method's band-pass on the record as given: its transients are its own, and
    # on the low-passed, decimated record they differ (at 20 m/s mode 1's MAC is 0.16
    # there, 0.96 on the record as given)
    full = (t, a, x, drifts)
    # the rest on the record low-passed above the highest carrier and its sidebands
    t, a, x, drifts = for_modes(t, a, x, drifts, f_in, k_top, duration)
    shapes, envelopes, phases, found, quality = [], [], [], [], []
    for n, f0 in enumerate(f_in, start=1):
        k_max = positive_int("n_basis", n_basis) if n_basis is not None else n + 3
        ks = np.arange(1, k_max + 1, dtype=float)
        # the carrier's sidebands reach k_max * v / (2 L) Hz; the band keeps them and a
        # margin, and drops the vehicle's own frequency and the driving components
        half = max(1.5 * (k_max + 1) * v_mean / (2 * length), 2.0 / duration)
        drift, mean = drifts[n - 1]
        centre = f0 if mean is None else mean
        if known is not None:
            f_c = float(known[n - 1])
        else:
            band = search_band(t, a, x, drift, centre, k_max, duration)
            f_c = carrier_frequency(band, length, ks, duration)
        sigma = float(xi[n - 1]) * 2 * np.pi * f_c  # the free vibration's decay rate (1/s)
        if method == "stfdd":  # ratios at one instant: no amplitude, no decay, no phase
            row = None if carrier is None else np.asarray(carrier, dtype=float)[n - 1]
            shape, q = _stfdd(t_all, np.atleast_2d(np.asarray(acceleration, dtype=float)),
                              np.atleast_2d(np.asarray(positions, dtype=float)), length, f_c,
                              row, ks, grid, segment_cycles if segment_cycles is not None
                              else min(max(f_c * length / (4 * (n + 1) * v_mean), 2.0), 6.0))
            shape = _signed(shape)
            shapes.append(shape)
            envelopes.append(np.abs(shape))
            phases.append(np.where(shape < 0, np.pi, 0.0))
            found.append(f_c)
            quality.append(max(0.0, min(1.0, q)))
            continue
        if method == "demodulation":  # the least squares itself: no band-pass transients
            z, _ = fit(t, a, sines(x, length, ks), f_c, sigma=sigma, drift=drift)
            amp = sines(grid, length, ks) @ z
        else:
            from scipy.signal import hilbert

            tf, af, xf, df = full
            drift_f = df[n - 1][0]
            passed = bandpass(tf, af, f_c, half)
            phase = 2 * np.pi * f_c * tf + (0.0 if drift_f is None else drift_f)
            zt = np.conj(hilbert(passed) * np.exp(-1j * phase))  # the complex envelope
            zt = zt * np.exp(sigma * (tf - tf.min()))  # the decay undone
            amp = np.interp(grid, xf, zt.real) + 1j * np.interp(grid, xf, zt.imag)
        _, s, vt = np.linalg.svd(np.column_stack([amp.real, amp.imag]), full_matrices=False)
        axis = np.arctan2(vt[0, 1], vt[0, 0])
        shape = amp.real * vt[0, 0] + amp.imag * vt[0, 1]  # the in-phase (standing) part
        env = np.abs(amp)
        ph = np.angle(amp * np.exp(-1j * axis))
        q = (s[0] ** 2 - s[1] ** 2) / (s[0] ** 2 + s[1] ** 2) if s[0] > 0 else 0.0
        shapes.append(_signed(shape))
        envelopes.append(env)
        phases.append(ph)
        found.append(f_c)
        quality.append(max(0.0, min(1.0, q)))
    return ModeShapes(grid, np.array(shapes), np.array(envelopes), np.array(phases),
                      np.array(found), np.array(quality), method, observed)


def damping_ratios(time, acceleration, speed, bridge_length, frequencies, *, positions=None,
                   n_basis: int | None = None, noise_floor: float = 0.01,
                   carrier=None) -> DampingEstimate:
    """The damping ratios of the bridge's modes (as coupled with the vehicle) from a record.

    The carrier of mode n is fitted as phi(x) e^(-sigma t) with phi in the sines of the
    mode's parity about midspan (module docstring); sigma is found by a one-dimensional
    search of the least-squares residual, xi = sigma / (2 pi f_c).

    Parameters
    ----------
    time, acceleration, speed, bridge_length, frequencies, positions, carrier
        As for [mode_shapes][driveby.mode_shapes].
    n_basis : int, optional
        Sines of the mode's parity in the basis (default 3).
    noise_floor : float
        No estimate where the fitted free vibration has decayed, by the time the vehicle
        leaves, below this fraction of its initial amplitude (the decay is then not seen
        across the crossing but only at its start).

    Returns
    -------
    DampingEstimate

    Raises
    ------
    InputError
        A bad input, named.

    Examples
    --------
    >>> import numpy as np, driveby as db
    >>> t = np.arange(0.0, 15.0, 1e-3)
    >>> f, xi = 3.9, 0.005
    >>> a = (np.sin(np.pi * 2.0 * t / 30.0) * np.exp(-xi * 2 * np.pi * f * t)
    ...      * np.cos(2 * np.pi * f * t))
    >>> round(float(db.damping_ratios(t, a, 2.0, 30.0, [3.8]).ratio[0]), 4)
    0.005
    """
    t_all = finite_array("time", time, ndim=1)
    t, a, x, length, idx, _ = _record(time, acceleration, speed, bridge_length, positions)
    f_in = _frequencies(frequencies)
    _in_band(f_in, t)
    drifts = _drifts(carrier, idx, t_all, f_in.size)
    floor = positive("noise_floor", noise_floor)
    duration = t.max() - t.min()
    # the searches on the record low-passed above the highest carrier and its sidebands
    t, a, x, drifts = for_modes(t, a, x, drifts, f_in, f_in.size + 3, duration)
    out = np.full(f_in.size, np.nan)
    low, high = out.copy(), out.copy()
    found = np.zeros(f_in.size)
    reasons = []
    for i, f0 in enumerate(f_in):
        n = i + 1
        m = positive_int("n_basis", n_basis) if n_basis is not None else 3
        full = np.arange(1, n + 4, dtype=float)
        drift, mean = drifts[i]
        centre = f0 if mean is None else mean
        # the searches on the baseband record (`baseband`)
        band = search_band(t, a, x, drift, centre, full.size, duration)
        f_c = carrier_frequency(band, length, full, duration)
        found[i] = f_c
        # the mode's parity about midspan, from its shape: symmetric (odd k) or not
        z = band_fits(band, sines(band.x, length, full), [f_c])[0][0]
        odd = float(np.sum(np.abs(z[0::2]) ** 2)) >= float(np.sum(np.abs(z[1::2]) ** 2))
        ks = np.arange(1 if odd else 2, 4 * m + 1, 2, dtype=float)[:m]
        w = 2 * np.pi * f_c
        # sigma from slightly negative (growth: a wrong carrier) to the rate at which the
        # amplitude falls to 1e-6 over the record
        top = np.log(1e6) / duration
        sig = np.linspace(-0.1 * top, top, 331)
        rss = band_profile(band, sines(band.x, length, ks), f_c, sig)
        best, j = grid_minimum(sig, rss)
        if j in (0, sig.size - 1):  # an edge of the grid is a bound, not an estimate
            edge = ("at or above its top, a decay to 1e-6 over the record" if j
                    else "at or below its bottom, a growing carrier")
            reasons.append(f"mode {n}: the decay rate lies outside the searched range "
                           f"[{sig[0]:.3g}, {sig[-1]:.3g}] 1/s ({edge})")
            continue
        if np.exp(-best * duration) < floor:
            reasons.append(f"mode {n}: the free vibration decays below {floor:g} of its "
                           f"initial amplitude before the vehicle leaves (sigma = {best:.3g} "
                           "1/s): too much damping for this speed")
            continue
        # a 95 % interval from the profile: (RSS - RSS_min) / s^2 <= 3.84
        # (real degrees of freedom: two a complex sample, those the filter leaves)
        dof = max(2.0 * band.independent * band.t.size - 2 * ks.size - 1, 1.0)
        s2 = rss[j] / dof
        ok = sig[(rss - rss[j]) / s2 <= 3.84]
        step = sig[1] - sig[0]  # the profile's grid: the interval is no finer than it
        out[i] = best / w
        low[i], high[i] = min(ok.min() - step, best) / w, max(ok.max() + step, best) / w
        reasons.append("")
    return DampingEstimate(out, low, high, found, tuple(reasons))
