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

__all__ = ["DampingEstimate", "ModeShapes", "damping_ratios", "mac", "mode_shapes"]

#: Estimators of the mode shapes.
SHAPE_METHODS = ("demodulation", "hilbert")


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
    """

    x: np.ndarray
    shapes: np.ndarray
    envelope: np.ndarray
    phase: np.ndarray
    frequencies: np.ndarray
    quality: np.ndarray
    method: str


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
    idx = np.concatenate([np.flatnonzero(row) for row in on])
    return (np.concatenate([t[row] for row in on]), a2[on], x2[on], length, idx, a2.shape[0])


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
    return np.sin(np.outer(x, ks) * np.pi / length)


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


def _symmetric(k: int, iu, upper) -> np.ndarray:
    """The (k, k) symmetric matrix of the upper-triangle values ``upper`` (at ``iu``)."""
    out = np.empty((k, k))
    out[iu] = upper
    out[(iu[1], iu[0])] = upper
    return out


def _decay_profile(t, a, basis, f, sigmas, drift=None):
    """The residual sum of squares of `_fit` at every decay rate of ``sigmas`` (1/s), the
    same least squares for all of them at once: with D the undamped design and
    E = e^(-sigma (t - t0)), the normal equations are D^T E^2 D c = D^T E a, so the Gram
    matrices of every sigma are one product of the decay weights with the products of
    D's columns (a few of them), and the right-hand sides another."""
    phase = 2 * np.pi * f * t if drift is None else 2 * np.pi * f * t + drift
    design = np.hstack([basis * np.cos(phase)[:, None], basis * np.sin(phase)[:, None]])
    n = design.shape[1]
    iu = np.triu_indices(n)
    pairs = design[:, iu[0]] * design[:, iu[1]]  # (nt, n (n + 1) / 2)
    out = np.empty(sigmas.size)
    tau = t - t.min()
    aa = float(a @ a)
    for lo in range(0, sigmas.size, 64):  # 64 rates a block: bounded memory
        s = sigmas[lo:lo + 64]
        decay = np.exp(-np.outer(s, tau))  # (n_s, nt)
        grams_upper = (decay * decay) @ pairs  # (n_s, n (n + 1) / 2)
        rhs = (decay * a) @ design  # (n_s, n)
        for k in range(s.size):
            coef = np.linalg.solve(_symmetric(n, iu, grams_upper[k]), rhs[k])
            out[lo + k] = max(aa - float(rhs[k] @ coef), 0.0)
    return out


def _bandpass(t, a, f, half_width):
    from scipy.signal import butter, sosfiltfilt

    fs = 1.0 / (t[1] - t[0])
    lo, hi = max(f - half_width, 1e-3), min(f + half_width, 0.45 * fs)
    sos = butter(4, [lo, hi], btype="bandpass", fs=fs, output="sos")
    return sosfiltfilt(sos, a)


def _standing(z, length, ks) -> tuple[float, float]:
    """Singular values (s1, s2) of [Re A(x), Im A(x)] along the bridge: a standing mode
    has one phase (s2 = 0), a carrier at the wrong frequency drifts in phase."""
    amp = _basis(np.linspace(0.0, length, 65), length, ks) @ z
    s = np.linalg.svd(np.column_stack([amp.real, amp.imag]), compute_uv=False)
    return float(s[0]), float(s[1])


def _carrier(t, a, x, length, f0, ks, duration, drift=None):
    """The carrier frequency near f0 (Hz): on a grid of 0.1/T over +-max(5 %, 3/T), the
    one whose fitted amplitude is most a standing shape (the largest in-phase energy
    s1^2 - s2^2, `_standing`; the residual alone barely moves where other components
    dominate the record), then a parabola through the best three."""
    span = max(0.05 * f0, 3.0 / duration)
    step = 0.1 / duration
    grid = np.arange(f0 - span, f0 + span + 1e-12, step)
    score = []
    for z in _grid_fits(t, a, _basis(x, length, ks), grid, drift):
        s1, s2 = _standing(z, length, ks)
        score.append(s1 * s1 - s2 * s2)
    return _grid_minimum(grid, -np.array(score))[0]


def _grid_fits(t, a, basis, grid, drift=None):
    """`_fit`'s amplitudes z (n_f, K) at every frequency of a uniform ``grid`` (Hz), the
    same least squares at once: with cos^2 = (1 + cos 2 phi) / 2, sin^2 = (1 - cos 2 phi) / 2
    and sin cos = sin 2 phi / 2, each Gram matrix is the fixed sum of B_i B_j plus the sum
    of B_i B_j e^(2 i phi), and each right-hand side the sum of a B_k e^(i phi); the
    carriers e^(i phi) of consecutive frequencies differ by the factor e^(2 pi i df t)."""
    k = basis.shape[1]
    iu = np.triu_indices(k)
    pairs = basis[:, iu[0]] * basis[:, iu[1]]  # (nt, K (K + 1) / 2)
    fixed = pairs.sum(axis=0)
    ab = (basis * a[:, None]).astype(complex)
    pairs_c = pairs.astype(complex)
    phase0 = 2 * np.pi * grid[0] * t if drift is None else 2 * np.pi * grid[0] * t + drift
    row = np.exp(1j * phase0)
    factor = np.exp(2j * np.pi * (grid[1] - grid[0]) * t) if grid.size > 1 else 1.0
    out = np.empty((grid.size, k), dtype=complex)
    for lo in range(0, grid.size, 32):  # 32 frequencies a block: bounded memory
        rows = np.empty((min(32, grid.size - lo), t.size), dtype=complex)
        for j in range(rows.shape[0]):
            rows[j] = row
            row = row * factor
        double = (rows * rows) @ pairs_c  # sums of B_i B_j e^(2 i phi)
        rhs = rows @ ab  # sums of a B_k e^(i phi): cos part real, sin part imaginary
        for j in range(rows.shape[0]):
            cc, ss, cs = (_symmetric(k, iu, v) for v in ((fixed + double[j].real) / 2,
                                                         (fixed - double[j].real) / 2,
                                                         double[j].imag / 2))
            gram = np.block([[cc, cs], [cs, ss]])
            coef = np.linalg.solve(gram, np.concatenate([rhs[j].real, rhs[j].imag]))
            out[lo + j] = coef[:k] + 1j * coef[k:]
    return out


def _reduced(t, a, x, drift, f_top):
    """The record for the searches (carrier and decay rate): low-passed (8th-order
    Butterworth, forward and backward: no phase shift) and kept every q-th sample, q the
    largest with 8 samples a period of ``f_top`` (Hz; the carrier and its sidebands). The
    searches cost O(samples) per grid point; a 2 kHz record of a 4 Hz carrier needs no
    more than ~30 Hz. Unchanged (q = 1) where the samples are not one uniform series
    (several sensors concatenated)."""
    dt = t[1] - t[0]
    q = int(np.floor(1.0 / (8.0 * f_top * dt)))
    if q < 2 or t.size < 64 * q or not np.allclose(np.diff(t), dt, rtol=1e-6, atol=0.0):
        return t, a, x, drift
    from scipy.signal import butter, sosfiltfilt

    sos = butter(8, 0.8 / q, output="sos")  # 0.8 of the reduced Nyquist frequency
    keep = slice(0, None, q)
    return (t[keep], sosfiltfilt(sos, a)[keep], x[keep],
            None if drift is None else drift[keep])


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
                n_x: int = 101, carrier=None, damping=None) -> ModeShapes:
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
    method : {"demodulation", "hilbert"}
        The estimator (module docstring).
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
    damping : array_like, optional
        (n_modes,) damping ratios of the modes (fraction of critical; e.g. `damping_ratios`'
        ``ratio`` of the same record, NaN taken as 0, a noisy estimate may be slightly
        negative): the carrier is fitted as decaying by
        exp(-xi 2 pi f t) along the crossing, so that the envelope is the shape and not the
        shape times the decay (at 2 m/s over the paper's bridge a 1 % damping takes the
        free vibration to e^-3.6 of its entry value; without it mode 1's MAC is 0.70).
        Default: undamped.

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
    f_in = _frequencies(frequencies)
    drifts = _drifts(carrier, idx, t_all, f_in.size)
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
    duration = t.max() - t.min()
    grid = np.linspace(0.0, length, n_x)
    v_mean = length / duration if duration > 0 else 0.0  # the path's mean speed on the bridge
    shapes, envelopes, phases, found, quality = [], [], [], [], []
    for n, f0 in enumerate(f_in, start=1):
        k_max = positive_int("n_basis", n_basis) if n_basis is not None else n + 3
        ks = np.arange(1, k_max + 1, dtype=float)
        # the carrier's sidebands reach k_max * v / (2 L) Hz; the band keeps them and a
        # margin, and drops the vehicle's own frequency and the driving components
        half = max(1.5 * (k_max + 1) * v_mean / (2 * length), 2.0 / duration)
        drift, mean = drifts[n - 1]
        centre = f0 if mean is None else mean
        tr, ar, xr, dr = _reduced(t, a, x, drift, 1.1 * centre + half)  # reach + sidebands
        f_c = _carrier(tr, ar, xr, length, centre, ks, duration, dr)
        sigma = float(xi[n - 1]) * 2 * np.pi * f_c  # the free vibration's decay rate (1/s)
        if method == "demodulation":  # on the record itself: no filter transients
            z, _ = _fit(t, a, _basis(x, length, ks), f_c, sigma=sigma, drift=drift)
            amp = _basis(grid, length, ks) @ z
        else:
            from scipy.signal import hilbert

            band = _bandpass(t, a, f_c, half)
            phase = 2 * np.pi * f_c * t + (0.0 if drift is None else drift)
            zt = np.conj(hilbert(band) * np.exp(-1j * phase))  # the complex envelope
            zt = zt * np.exp(sigma * (t - t.min()))  # the decay undone
            amp = np.interp(grid, x, zt.real) + 1j * np.interp(grid, x, zt.imag)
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
                      np.array(found), np.array(quality), method)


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
    drifts = _drifts(carrier, idx, t_all, f_in.size)
    floor = positive("noise_floor", noise_floor)
    duration = t.max() - t.min()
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
        # the searches on the reduced record (`_reduced`): the carrier's reach, sidebands
        tr, ar, xr, dr = _reduced(t, a, x, drift, 1.1 * centre + (n + 5) / duration)
        f_c = _carrier(tr, ar, xr, length, centre, full, duration, dr)
        found[i] = f_c
        # the mode's parity about midspan, from its shape: symmetric (odd k) or not
        z, _ = _fit(t, a, _basis(x, length, full), f_c, drift=drift)
        odd = float(np.sum(np.abs(z[0::2]) ** 2)) >= float(np.sum(np.abs(z[1::2]) ** 2))
        ks = np.arange(1 if odd else 2, 4 * m + 1, 2, dtype=float)[:m]
        w = 2 * np.pi * f_c
        # sigma from slightly negative (growth: a wrong carrier) to the rate at which the
        # amplitude falls to 1e-6 over the record
        top = np.log(1e6) / duration
        sig = np.linspace(-0.1 * top, top, 331)
        rss = _decay_profile(tr, ar, _basis(xr, length, ks), f_c, sig, dr)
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
        dof = max(ar.size - 2 * ks.size - 1, 1)
        s2 = rss[j] / dof
        ok = sig[(rss - rss[j]) / s2 <= 3.84]
        step = sig[1] - sig[0]  # the profile's grid: the interval is no finer than it
        out[i] = best / w
        low[i], high[i] = min(ok.min() - step, best) / w, max(ok.max() + step, best) / w
        reasons.append("")
    return DampingEstimate(out, low, high, found, tuple(reasons))
