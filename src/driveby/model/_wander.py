"""Wheel paths across a lane: the road beside a profile, correlated with it.

A vehicle never drives the same line twice: from pass to pass its wheels wander across
the lane by some decimetres, and the profile under them is a different one, correlated
with the first. driveby models the road surface as a homogeneous, isotropic Gaussian
field (C. J. Dodds and J. D. Robson, "The description of road surface roughness", Journal
of Sound and Vibration 31(2), 1973, 175-183): the longitudinal spectrum G_d(n) =
G_d(n0) (n / n0)^-w of every line then fixes the surface's two-dimensional spectrum
(S_2(kappa) proportional to kappa^-(w+1), kappa the wavenumber's magnitude), and with it
the coherence of two parallel lines a distance b apart, at wavenumber k (rad/m):

    gamma(k, b) = 2^(1 - nu) / Gamma(nu) z^nu K_nu(z),    z = k b,  nu = w / 2

(K_nu the modified Bessel function of the second kind; for w = 2, gamma = z K_1(z)).
It is 1 at b = 0 and falls with k b: long waves are shared across the lane, short ones are
not. Fits to measured parallel-track records ("Model of coherence function of road
unevenness in parallel tracks for vehicle simulation", 3492 records) find other models
closer; the isotropic one is the one the longitudinal spectrum alone decides.

`wheel_paths` gives the lines at stated lateral offsets from a harmonic profile (the
reference line, offset 0), drawn jointly and conditioned on it: per harmonic, the complex
amplitudes c_j = d_j exp(i theta_j) of the lines are Gaussian with correlation
gamma(k, |y_j - y_l|); given the reference's, the others are its gamma times it plus an
independent part (the conditional covariance's square root). Each line has the reference's
spectrum in expectation, and any two the coherence of their distance.
"""

from __future__ import annotations

import numpy as np

from ..validation import InputError, as_generator, finite_array, positive
from ._road import RoadProfile

__all__ = ["isotropic_coherence", "wheel_paths"]


def isotropic_coherence(wavenumber, distance, waviness: float = 2.0) -> np.ndarray:
    """gamma(k, b) of two parallel lines ``distance`` (m) apart at ``wavenumber`` (rad/m)
    on an isotropic surface whose lines have the spectrum exponent ``waviness`` (module
    docstring); broadcasts its arguments."""
    from scipy.special import gamma as gamma_fn
    from scipy.special import kv

    nu = positive("waviness", waviness) / 2.0
    z = np.abs(np.asarray(wavenumber, dtype=float) * np.asarray(distance, dtype=float))
    out = np.ones(z.shape)
    big = z > 1e-12
    zb = z[big]
    with np.errstate(over="ignore", under="ignore"):
        out[big] = 2.0 ** (1.0 - nu) / gamma_fn(nu) * zb**nu * kv(nu, zb)
    return np.where(np.isfinite(out), out, 0.0)


def wheel_paths(road: RoadProfile, offsets, seed=None, *, waviness: float = 2.0
                ) -> list[RoadProfile]:
    """The profiles at lateral ``offsets`` (m) from ``road`` (the reference line, offset 0)
    on one isotropic surface (module docstring).

    Parameters
    ----------
    road : RoadProfile
        A harmonic profile (`RoadProfile.iso8608`, `from_harmonics`), or smooth (then
        every line is smooth).
    offsets : sequence of float
        Lateral positions (m); 0 gives ``road`` itself. The lines are drawn together: ask
        for every offset a study needs in one call (a line's numbers depend on the set).
    seed : int or numpy.random.Generator, optional
        The surface beside the reference line.
    waviness : float
        The spectrum's exponent w (2 for ISO 8608's default).

    Returns
    -------
    list of RoadProfile
        One per offset, in their order.
    """
    y = finite_array("offsets", offsets, ndim=1)
    if road.is_smooth:
        return [road for _ in y]
    h = road.harmonics
    if h is None:
        raise InputError("`road` must be a harmonic profile (iso8608, from_harmonics) or "
                         "smooth to have wheel paths beside it; a sampled profile has no "
                         "surface model.")
    rng = as_generator(seed)
    others = np.unique(y[y != 0.0])
    out_of = {0.0: road}
    if others.size:
        k, d = h.wavenumber, h.amplitude
        c0 = d * np.exp(1j * h.phase)
        # per harmonic (rows), correlations with the reference and among the others
        r0 = isotropic_coherence(k[:, None], others[None, :], waviness)      # (nk, p)
        rr = isotropic_coherence(k[:, None, None], others[None, :, None] - others[None, None, :],
                                 waviness)                                   # (nk, p, p)
        cond = rr - r0[:, :, None] * r0[:, None, :]
        lam, vec = np.linalg.eigh(cond)
        root = vec * np.sqrt(np.clip(lam, 0.0, None))[:, None, :]
        xi = (rng.standard_normal((k.size, others.size))
              + 1j * rng.standard_normal((k.size, others.size))) / np.sqrt(2.0)
        lines = r0 * c0[:, None] + d[:, None] * np.einsum("kij,kj->ki", root, xi)
        for j, yj in enumerate(others):
            out_of[float(yj)] = RoadProfile.from_harmonics(
                k, np.abs(lines[:, j]), np.angle(lines[:, j]),
                description=f"{road.description}, wheel path {yj:+.3g} m")
    return [out_of[float(v)] for v in y]
