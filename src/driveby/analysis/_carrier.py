"""The carrier searches and fits behind `mode_shapes` and `damping_ratios`.

A mode's component of a record is a carrier A(x) e^(-sigma t) e^(-i w t) / 2 + conj., A in
the sines sin(k pi x / L) (`sines`). The final fits are least squares on the record
low-passed above the highest carrier (`lowpassed`, `fit`); the searches (the carrier's
frequency, the decay rate) run on the record brought to baseband about the expected
frequency (`baseband`: heterodyned, low-passed, decimated), where every trial frequency
shares one real Gram matrix (`band_fits`, `band_profile`, `carrier_frequency`). The
zero-phase filters are padded by the record's mirror image (`padding`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Band", "band_fits", "band_profile", "bandpass", "baseband", "carrier_frequency",
           "fit", "for_modes", "grid_minimum", "lowpass_sos", "lowpassed", "padding",
           "search_band", "search_span", "segments", "sines", "standing", "unpack"]


def sines(x, length, ks):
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


def fit(t, a, basis, f, sigma=0.0, drift=None):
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


def unpack(k: int) -> np.ndarray:
    """The (k, k) index of each entry of a symmetric matrix in its upper triangle's values
    (``np.triu_indices(k)`` order): ``upper[..., unpack(k)]`` is the full matrix."""
    iu = np.triu_indices(k)
    out = np.empty((k, k), dtype=int)
    out[iu] = np.arange(iu[0].size)
    out[(iu[1], iu[0])] = out[iu]
    return out


def bandpass(t, a, f, half_width):
    from scipy.signal import butter, sosfiltfilt

    fs = 1.0 / (t[1] - t[0])
    lo, hi = max(f - half_width, 1e-3), min(f + half_width, 0.45 * fs)
    sos = butter(4, [lo, hi], btype="bandpass", fs=fs, output="sos")
    return sosfiltfilt(sos, a)


def standing(z, length, ks) -> np.ndarray:
    """s1^2 - s2^2 of [Re A(x), Im A(x)] along the bridge (s1, s2 its singular values), for
    each row of amplitudes ``z`` (n, K): the in-phase energy of a standing shape (s2 = 0 for
    one phase; a carrier at the wrong frequency drifts in phase). With P = sum Re^2,
    Q = sum Im^2 and R = sum Re Im, s1^2 - s2^2 = sqrt((P - Q)^2 + 4 R^2)."""
    amp = np.atleast_2d(z) @ sines(np.linspace(0.0, length, 65), length, ks).T
    p = np.sum(amp.real ** 2, axis=1)
    q = np.sum(amp.imag ** 2, axis=1)
    r = np.sum(amp.real * amp.imag, axis=1)
    return np.sqrt((p - q) ** 2 + 4 * r * r)


def lowpass_sos(order: int, wn: float) -> np.ndarray:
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


def padding(wn: float) -> int:
    """Samples of padding each side for a zero-phase Butterworth low-pass of cutoff ``wn``
    (cycles a sample): four periods of the cutoff, by which its transient has died out;
    scipy's default (27 samples for 8th order) is a fraction of one period at a low cutoff.
    The padding is the record's mirror image ("even"): scipy's default odd extension
    2 x[0] - x(-t) carries the constant 2 x[0] into the pad, which a low-pass keeps; on a
    heterodyned noisy record that one sample's broadband noise makes an edge transient of
    ~40 times the in-band noise power (measured) and widens the damping intervals ~3.6
    times."""
    return int(np.ceil(4.0 / wn))


def segments(t) -> list[np.ndarray]:
    """The indices of each uniform run of samples in ``t`` (one per sensor of a stacked
    record)."""
    dt = t[1] - t[0]
    breaks = np.flatnonzero(~np.isclose(np.diff(t), dt, rtol=1e-6, atol=0.0)) + 1
    return np.split(np.arange(t.size), breaks)


def lowpassed(t, a, x, drifts, f_top):
    """The record low-passed (8th-order Butterworth, forward and backward: no phase shift)
    and kept every q-th sample, q the largest with 8 samples a period of ``f_top`` (Hz: the
    highest carrier and its sidebands), each sensor's run on its own: what the fits use
    (they cost O(samples); a 2 kHz record of modes below 40 Hz needs ~320 Hz). Unchanged
    where q < 2. ``drifts`` as `_drifts` gives them, kept at the same samples."""
    dt = t[1] - t[0]
    q = int(np.floor(1.0 / (8.0 * f_top * dt)))
    runs = segments(t)
    if q < 2 or min(r.size for r in runs) < 64 * q:
        return t, a, x, drifts
    from scipy.signal import sosfiltfilt

    sos = lowpass_sos(8, 0.8 / q)  # 0.8 of the reduced Nyquist frequency
    keep = [r[::q] for r in runs]
    pad = padding(0.4 / (q * dt))
    a_low = np.concatenate([sosfiltfilt(sos, a[r], padtype="even",
                                        padlen=min(pad, r.size - 1))[::q] for r in runs])
    k = np.concatenate(keep)
    return t[k], a_low, x[k], [(None if d is None else d[k], m) for d, m in drifts]


def for_modes(t, a, x, drifts, f_in, k_top, duration):
    """`lowpassed` for the modes of ``f_in`` (Hz; or the carriers' means of ``drifts``):
    above the highest carrier's search span and its sidebands (k_top sines), 10 % more."""
    top = max(f if m is None else m for f, (_, m) in zip(f_in, drifts, strict=True))
    return lowpassed(t, a, x, drifts,
                      1.1 * top + search_span(top, duration) + 2.0 * (k_top + 1) / duration)


class Band(NamedTuple):
    """A record brought to baseband about f0 for the searches (`baseband`)."""

    t: np.ndarray  # (nb,) sample times (s)
    y: np.ndarray  # (nb,) complex baseband record (m/s^2)
    x: np.ndarray  # (nb,) positions (m)
    f0: float  # the heterodyne's frequency (Hz)
    independent: float  # the fraction of the samples that are independent (the filter)


def baseband(t, a, x, drift, f0, half) -> Band:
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
    sos = lowpass_sos(8, wn)
    phase = 2 * np.pi * f0 * t + (0.0 if drift is None else drift)
    y = a * np.exp(1j * phase)
    ts, ys, xs = [], [], []
    for seg in segments(t):
        ys_seg = y[seg]
        if seg.size > 3 * (2 * sos.shape[0] + 1):
            ys_seg = sosfiltfilt(sos, ys_seg, padtype="even",
                                 padlen=min(padding(cut * dt), seg.size - 1))
        keep = slice(0, None, q)
        ts.append(t[seg][keep])
        ys.append(ys_seg[keep])
        xs.append(x[seg][keep])
    return Band(np.concatenate(ts), np.concatenate(ys), np.concatenate(xs), float(f0),
                 min(1.0, 2.0 * cut * dt * q))


def band_fits(band: Band, basis, grid, sigma=0.0):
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


def band_profile(band: Band, basis, f, sigmas):
    """The residual sums of squares of `band_fits` at one frequency f (Hz) and every decay
    rate of ``sigmas`` (1/s), all at once: the Gram matrices are one product of the squared
    decays with the products of the basis' columns, the right-hand sides another."""
    k = basis.shape[1]
    iu = np.triu_indices(k)
    pairs = basis[:, iu[0]] * basis[:, iu[1]]  # (nb, K (K + 1) / 2)
    yb = (band.y * np.exp(2j * np.pi * (f - band.f0) * band.t))[:, None] * basis  # (nb, K)
    decay = np.exp(-np.outer(sigmas, band.t - band.t.min()))  # (n_s, nb)
    grams = 0.25 * ((decay * decay) @ pairs)[:, unpack(k)]  # (n_s, K, K)
    rhs = 0.5 * (decay @ yb)  # (n_s, K)
    z = np.linalg.solve(grams, rhs[..., None])[..., 0]
    rss = float(np.vdot(band.y, band.y).real) - np.einsum("ij,ij->i", rhs.conj(), z).real
    return np.maximum(rss, 0.0)


def carrier_frequency(band: Band, length, ks, duration) -> float:
    """The carrier frequency near the band's f0 (Hz): the one whose fitted amplitude is most
    a standing shape (the largest in-phase energy s1^2 - s2^2, `standing`; the residual
    alone barely moves where other components dominate the record), searched over
    +-max(5 %, 3/T) on a grid of 0.5/T (the score's main lobe is ~2/T wide: four points in
    it), then on a grid of 0.1/T over +-1/T about the best point (within the span), then a
    parabola through the best three."""
    f0 = band.f0
    span = search_span(f0, duration)
    basis = sines(band.x, length, ks)
    coarse = np.arange(f0 - span, f0 + span + 1e-12, 0.5 / duration)
    best = coarse[int(np.argmax(standing(band_fits(band, basis, coarse)[0], length, ks)))]
    lo, hi = max(best - 1.0 / duration, f0 - span), min(best + 1.0 / duration, f0 + span)
    fine = np.arange(lo, hi + 1e-12, 0.1 / duration)
    score = standing(band_fits(band, basis, fine)[0], length, ks)
    return grid_minimum(fine, -score)[0]


def search_span(f0, duration) -> float:
    """The carrier's search span about f0 (Hz): +-5 %, at least 3/T."""
    return max(0.05 * f0, 3.0 / duration)


def search_band(t, a, x, drift, f0, k_max, duration) -> Band:
    """The baseband record for the searches about f0 (Hz): its band holds the searched
    span, the refinement's 1/T and the carrier's sidebands up to the basis' k_max / (2 T)
    (sin(k pi x / L) along a crossing of T seconds), with half as much again."""
    return baseband(t, a, x, drift, f0,
                     search_span(f0, duration) + (1.0 + 0.75 * (k_max + 1)) / duration)


def grid_minimum(grid, y) -> tuple[float, int]:
    """The minimum of y on a uniform grid, refined by a parabola through the best three
    points (the grid point at an end or where y is not convex there), and its index."""
    i = int(np.argmin(y))
    if 0 < i < grid.size - 1:
        y0, y1, y2 = y[i - 1], y[i], y[i + 1]
        den = y0 - 2 * y1 + y2
        if den > 0:
            return float(grid[i] + 0.5 * (y0 - y2) / den * (grid[1] - grid[0])), i
    return float(grid[i]), i
