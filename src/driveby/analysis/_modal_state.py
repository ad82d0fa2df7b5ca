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
from typing import NamedTuple

import numpy as np

from ..validation import InputError, finite_array, positive, positive_int, uniform_step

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


def _basis(x, length, ks):
    """The (n, K) sines sin(k pi x / L) at the positions x for the integers k of ``ks``,
    by the recurrence sin((k + 1) u) = 2 cos u sin(k u) - sin((k - 1) u) (stable: |2 cos u|
    <= 2; a multiply-add a value, where np.sin costs ~20 times as much)."""
    ks = np.asarray(ks, dtype=int)
    u = np.pi * np.asarray(x, dtype=float) / length
    top = int(ks.max())
    out = np.empty((u.size, top + 1))
    out[:, 0] = 0.0
    out[:, 1] = np.sin(u)
    two_c = 2.0 * np.cos(u)
    for k in range(1, top):
        np.subtract(two_c * out[:, k], out[:, k - 1], out=out[:, k + 1])
    return out[:, ks]


def _fit(t, a, basis, f, sigma=0.0, drift=None):
    """Least squares of a on B_k(x(t)) e^(-sigma t) (cos, sin)(2 pi f t), ``basis`` the
    (nt, K) B_k along the record: the complex coefficients z_k (A(x) = sum z_k B_k(x):
    a ~ Re(A e^(-sigma t) e^(-i w t))) and the residual sum of squares (normal equations:
    2K unknowns, K a handful)."""
    phase = 2 * np.pi * f * t if drift is None else 2 * np.pi * f * t + drift
    b = basis * np.exp(-sigma * (t - t.min()))[:, None] if sigma else basis
    design = np.hstack([b * np.cos(phase)[:, None], b * np.sin(phase)[:, None]])
    gram = design.T @ design
    rhs = design.T @ a
    coef = np.linalg.solve(gram, rhs)
    rss = float(a @ a - rhs @ coef)
    n = basis.shape[1]
    return coef[:n] + 1j * coef[n:], max(rss, 0.0)


def _unpack(k: int) -> np.ndarray:
    """The (k, k) index of each entry of a symmetric matrix in its upper triangle's values
    (``np.triu_indices(k)`` order): ``upper[..., _unpack(k)]`` is the full matrix."""
    iu = np.triu_indices(k)
    out = np.empty((k, k), dtype=int)
    out[iu] = np.arange(iu[0].size)
    out[(iu[1], iu[0])] = out[iu]
    return out


def _bandpass(t, a, f, half_width):
    from scipy.signal import butter, sosfiltfilt

    fs = 1.0 / (t[1] - t[0])
    lo, hi = max(f - half_width, 1e-3), min(f + half_width, 0.45 * fs)
    sos = butter(4, [lo, hi], btype="bandpass", fs=fs, output="sos")
    return sosfiltfilt(sos, a)


def _standing(z, length, ks) -> np.ndarray:
    """s1^2 - s2^2 of [Re A(x), Im A(x)] along the bridge (s1, s2 its singular values), for
    each row of amplitudes ``z`` (n, K): the in-phase energy of a standing shape (s2 = 0 for
    one phase; a carrier at the wrong frequency drifts in phase). With P = sum Re^2,
    Q = sum Im^2 and R = sum Re Im, s1^2 - s2^2 = sqrt((P - Q)^2 + 4 R^2)."""
    amp = np.atleast_2d(z) @ _basis(np.linspace(0.0, length, 65), length, ks).T
    p = np.sum(amp.real ** 2, axis=1)
    q = np.sum(amp.imag ** 2, axis=1)
    r = np.sum(amp.real * amp.imag, axis=1)
    return np.sqrt((p - q) ** 2 + 4 * r * r)


def _lowpass_sos(order: int, wn: float) -> np.ndarray:
    """The digital Butterworth low-pass of even ``order`` and cutoff ``wn`` (a fraction of
    the Nyquist frequency) in second-order sections: scipy's poles and gain (``butter``'s
    "zpk", 0.1 ms), paired here by conjugates, every zero at z = -1 (``output="sos"`` spends
    ten times as long pairing general zeros and poles)."""
    from scipy.signal import butter

    _, poles, gain = butter(order, wn, output="zpk")
    upper = poles[poles.imag > 0]  # one of each conjugate pair
    sos = np.zeros((upper.size, 6))
    sos[:, :3] = (1.0, 2.0, 1.0)  # (1 + z^-1)^2
    sos[:, 3] = 1.0
    sos[:, 4] = -2.0 * upper.real
    sos[:, 5] = np.abs(upper) ** 2
    sos[0, :3] *= gain
    return sos


def _padding(wn: float) -> int:
    """Samples of padding each side for a zero-phase Butterworth low-pass of cutoff ``wn``
    (cycles a sample): four periods of the cutoff, by which its transient has died out;
    scipy's default (27 samples for 8th order) is a fraction of one period at a low cutoff.
    The padding is the record's mirror image ("even"): scipy's default odd extension
    2 x[0] - x(-t) carries the constant 2 x[0] into the pad, which a low-pass keeps; on a
    heterodyned noisy record that one sample's broadband noise makes an edge transient of
    ~40 times the in-band noise power (measured) and widens the damping intervals ~3.6
    times."""
    return int(np.ceil(4.0 / wn))


def _segments(t) -> list[np.ndarray]:
    """The indices of each uniform run of samples in ``t`` (one per sensor of a stacked
    record)."""
    dt = t[1] - t[0]
    breaks = np.flatnonzero(~np.isclose(np.diff(t), dt, rtol=1e-6, atol=0.0)) + 1
    return np.split(np.arange(t.size), breaks)


def _lowpassed(t, a, x, drifts, f_top):
    """The record low-passed (8th-order Butterworth, forward and backward: no phase shift)
    and kept every q-th sample, q the largest with 8 samples a period of ``f_top`` (Hz: the
    highest carrier and its sidebands), each sensor's run on its own: what the fits use
    (they cost O(samples); a 2 kHz record of modes below 40 Hz needs ~320 Hz). Unchanged
    where q < 2. ``drifts`` as `_drifts` gives them, kept at the same samples."""
    dt = t[1] - t[0]
    q = int(np.floor(1.0 / (8.0 * f_top * dt)))
    runs = _segments(t)
    if q < 2 or min(r.size for r in runs) < 64 * q:
        return t, a, x, drifts
    from scipy.signal import sosfiltfilt

    sos = _lowpass_sos(8, 0.8 / q)  # 0.8 of the reduced Nyquist frequency
    keep = [r[::q] for r in runs]
    pad = _padding(0.4 / (q * dt))
    a_low = np.concatenate([sosfiltfilt(sos, a[r], padtype="even",
                                        padlen=min(pad, r.size - 1))[::q] for r in runs])
    k = np.concatenate(keep)
    return t[k], a_low, x[k], [(None if d is None else d[k], m) for d, m in drifts]


def _for_modes(t, a, x, drifts, f_in, k_top, duration):
    """`_lowpassed` for the modes of ``f_in`` (Hz; or the carriers' means of ``drifts``):
    above the highest carrier's search span and its sidebands (k_top sines), 10 % more."""
    top = max(f if m is None else m for f, (_, m) in zip(f_in, drifts, strict=True))
    return _lowpassed(t, a, x, drifts,
                      1.1 * top + _span(top, duration) + 2.0 * (k_top + 1) / duration)


class _Band(NamedTuple):
    """A record brought to baseband about f0 for the searches (`_baseband`)."""

    t: np.ndarray  # (nb,) sample times (s)
    y: np.ndarray  # (nb,) complex baseband record (m/s^2)
    x: np.ndarray  # (nb,) positions (m)
    f0: float  # the heterodyne's frequency (Hz)
    independent: float  # the fraction of the samples that are independent (the filter)


def _baseband(t, a, x, drift, f0, half) -> _Band:
    """The record about f0 (Hz) for the searches: y = a e^(i phi0), phi0 = 2 pi f0 t + drift,
    low-passed (8th-order Butterworth, forward and backward: no phase shift) at 1.5 ``half``
    (Hz: the searched span and the carrier's sidebands) and kept every q-th sample, q the
    largest with the filter's cutoff below 0.8 of the reduced Nyquist frequency. The
    component A(x) e^(-i w t) / 2 + conj is then A(x) e^(-i (w - w0) t) / 2, the image at
    w + w0 filtered out: the searches' least squares on it cost O(samples) per trial, and
    a 2 kHz record of a 4 Hz mode keeps ~4 samples a second. Each uniform run of samples
    (one sensor's) is filtered on its own."""
    from scipy.signal import sosfiltfilt

    dt = t[1] - t[0]
    cut = 1.5 * half
    q = max(int(np.floor(1.0 / (8.0 * cut * dt))), 1)  # 8 cut a second: 4 times the band
    wn = min(2.0 * cut * dt, 0.9)  # the cutoff, as a fraction of the record's Nyquist
    sos = _lowpass_sos(8, wn)
    phase = 2 * np.pi * f0 * t + (0.0 if drift is None else drift)
    y = a * np.exp(1j * phase)
    ts, ys, xs = [], [], []
    for seg in _segments(t):
        ys_seg = y[seg]
        if seg.size > 3 * (2 * sos.shape[0] + 1):
            ys_seg = sosfiltfilt(sos, ys_seg, padtype="even",
                                 padlen=min(_padding(cut * dt), seg.size - 1))
        keep = slice(0, None, q)
        ts.append(t[seg][keep])
        ys.append(ys_seg[keep])
        xs.append(x[seg][keep])
    return _Band(np.concatenate(ts), np.concatenate(ys), np.concatenate(xs), float(f0),
                 min(1.0, 2.0 * cut * dt * q))


def _band_fits(band: _Band, basis, grid, sigma=0.0):
    """The amplitudes z (n_f, K) of A(x) = sum z_k B_k(x) at every frequency of ``grid``
    (Hz), on the baseband record: least squares of y on B_k e^(-sigma tau) e^(-i dw t) / 2
    (dw = 2 pi (f - f0), tau = t - t0), whose Gram matrix (1/4) sum B_i B_j e^(-2 sigma tau)
    is real and the same at every frequency; and the residual sums of squares (n_f,)."""
    w = np.exp(-sigma * (band.t - band.t.min())) if sigma else np.ones(band.t.size)
    b = basis * w[:, None]
    gram = 0.25 * (b.T @ b)
    carriers = np.exp(2j * np.pi * np.outer(np.asarray(grid) - band.f0, band.t))  # (n_f, nb)
    rhs = 0.5 * (carriers * band.y) @ b  # (n_f, K)
    z = np.linalg.solve(gram, rhs.T).T
    rss = float(np.vdot(band.y, band.y).real) - np.einsum("ij,ij->i", rhs.conj(), z).real
    return z, np.maximum(rss, 0.0)


def _band_profile(band: _Band, basis, f, sigmas):
    """The residual sums of squares of `_band_fits` at one frequency f (Hz) and every decay
    rate of ``sigmas`` (1/s), all at once: the Gram matrices are one product of the squared
    decays with the products of the basis' columns, the right-hand sides another."""
    k = basis.shape[1]
    iu = np.triu_indices(k)
    pairs = basis[:, iu[0]] * basis[:, iu[1]]  # (nb, K (K + 1) / 2)
    yb = (band.y * np.exp(2j * np.pi * (f - band.f0) * band.t))[:, None] * basis  # (nb, K)
    decay = np.exp(-np.outer(sigmas, band.t - band.t.min()))  # (n_s, nb)
    grams = 0.25 * ((decay * decay) @ pairs)[:, _unpack(k)]  # (n_s, K, K)
    rhs = 0.5 * (decay @ yb)  # (n_s, K)
    z = np.linalg.solve(grams, rhs[..., None])[..., 0]
    rss = float(np.vdot(band.y, band.y).real) - np.einsum("ij,ij->i", rhs.conj(), z).real
    return np.maximum(rss, 0.0)


def _carrier(band: _Band, length, ks, duration) -> float:
    """The carrier frequency near the band's f0 (Hz): the one whose fitted amplitude is most
    a standing shape (the largest in-phase energy s1^2 - s2^2, `_standing`; the residual
    alone barely moves where other components dominate the record), searched over
    +-max(5 %, 3/T) on a grid of 0.5/T (the score's main lobe is ~2/T wide: four points in
    it), then on a grid of 0.1/T over +-1/T about the best point (within the span), then a
    parabola through the best three."""
    f0 = band.f0
    span = _span(f0, duration)
    basis = _basis(band.x, length, ks)
    coarse = np.arange(f0 - span, f0 + span + 1e-12, 0.5 / duration)
    best = coarse[int(np.argmax(_standing(_band_fits(band, basis, coarse)[0], length, ks)))]
    lo, hi = max(best - 1.0 / duration, f0 - span), min(best + 1.0 / duration, f0 + span)
    fine = np.arange(lo, hi + 1e-12, 0.1 / duration)
    score = _standing(_band_fits(band, basis, fine)[0], length, ks)
    return _grid_minimum(fine, -score)[0]


def _span(f0, duration) -> float:
    """The carrier's search span about f0 (Hz): +-5 %, at least 3/T."""
    return max(0.05 * f0, 3.0 / duration)


def _search_band(t, a, x, drift, f0, k_max, duration) -> _Band:
    """The baseband record for the searches about f0 (Hz): its band holds the searched
    span, the refinement's 1/T and the carrier's sidebands up to the basis' k_max / (2 T)
    (sin(k pi x / L) along a crossing of T seconds), with half as much again."""
    return _baseband(t, a, x, drift, f0,
                     _span(f0, duration) + (1.0 + 0.75 * (k_max + 1)) / duration)


def _grid_minimum(grid, y) -> tuple[float, int]:
    """The minimum of y on a uniform grid, refined by a parabola through the best three
    points (the grid point at an end or where y is not convex there), and its index."""
    i = int(np.argmin(y))
    if 0 < i < grid.size - 1:
        y0, y1, y2 = y[i - 1], y[i], y[i + 1]
        den = y0 - 2 * y1 + y2
        if den > 0:
            return float(grid[i] + 0.5 * (y0 - y2) / den * (grid[1] - grid[0])), i
    return float(grid[i]), i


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
        b = _basis(xs[on].mean(axis=1), length, ks)  # (n_on, K): at the segment's centre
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
    return _basis(grid, length, ks) @ vt[-1], float(quality)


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
    t, a, x, drifts = _for_modes(t, a, x, drifts, f_in, k_top, duration)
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
            band = _search_band(t, a, x, drift, centre, k_max, duration)
            f_c = _carrier(band, length, ks, duration)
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
            z, _ = _fit(t, a, _basis(x, length, ks), f_c, sigma=sigma, drift=drift)
            amp = _basis(grid, length, ks) @ z
        else:
            from scipy.signal import hilbert

            tf, af, xf, df = full
            drift_f = df[n - 1][0]
            passed = _bandpass(tf, af, f_c, half)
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
    t, a, x, drifts = _for_modes(t, a, x, drifts, f_in, f_in.size + 3, duration)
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
        # the searches on the baseband record (`_baseband`)
        band = _search_band(t, a, x, drift, centre, full.size, duration)
        f_c = _carrier(band, length, full, duration)
        found[i] = f_c
        # the mode's parity about midspan, from its shape: symmetric (odd k) or not
        z = _band_fits(band, _basis(band.x, length, full), [f_c])[0][0]
        odd = float(np.sum(np.abs(z[0::2]) ** 2)) >= float(np.sum(np.abs(z[1::2]) ** 2))
        ks = np.arange(1 if odd else 2, 4 * m + 1, 2, dtype=float)[:m]
        w = 2 * np.pi * f_c
        # sigma from slightly negative (growth: a wrong carrier) to the rate at which the
        # amplitude falls to 1e-6 over the record
        top = np.log(1e6) / duration
        sig = np.linspace(-0.1 * top, top, 331)
        rss = _band_profile(band, _basis(band.x, length, ks), f_c, sig)
        best, j = _grid_minimum(sig, rss)
        if np.exp(-best * duration) < floor:
            reasons.append(f"mode {n}: the free vibration decays below {floor:g} of its "
                           f"initial amplitude before the vehicle leaves (sigma = {best:.3g} "
                           "1/s): too much damping for this speed")
            continue
        if j in (0, sig.size - 1):
            reasons.append(f"mode {n}: the decay rate lies outside the searched range")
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
