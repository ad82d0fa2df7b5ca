"""Fast evaluation of a harmonic sum r(x) = sum_i d_i cos(k_i x + theta_i), vectorised.

The random road profiles of `driveby.model._road` are such sums (paper Eqs. 1-3) with equally
spaced wavenumbers k_i = k_0 + i dk. `HarmonicGrid` writes r(x) = Re[exp(i k_0 x) S(x)]
with a slowly varying complex envelope S, computes S and its derivatives on a grid (one
inverse FFT over the period 2 pi / dk, or a chirp-z transform onto a local window) and
interpolates between grid points by cubic Hermite: ~6e-5 of the amplitude, a few
milliseconds for 15 000 points. `local_grids` does the chirp-z step for many profiles on
one wavenumber grid at once. Positions x in m, wavenumbers in rad/m.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

__all__ = ["HarmonicGrid", "Harmonics", "local_grids"]


@dataclass(frozen=True)
class Harmonics:
    """The harmonic content of a profile: r(x) = sum_i amplitude_i cos(wavenumber_i x + phase_i).

    Attributes
    ----------
    wavenumber : ndarray
        Angular spatial frequency k_i (rad/m). A vehicle at speed v sees k_i v (rad/s).
    amplitude : ndarray
        d_i (m), >= 0.
    phase : ndarray
        theta_i (rad).
    spatial_frequency : ndarray
        n_i as specified (cycle/m): k_i = 2 pi n_i in the standard reading, k_i = n_i in the
        paper's literal reading.

    Notes
    -----
    A profile is immutable: for ISO 8608 profiles ``wavenumber``, ``amplitude`` and
    ``spatial_frequency`` are read-only arrays shared by every profile of the same
    spectrum (only the phases differ between seeds).
    """

    wavenumber: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    spatial_frequency: np.ndarray

    def evaluate_direct(self, x: np.ndarray, derivative: int = 0) -> np.ndarray:
        """Direct sum of cosines (slow; a reference for tests)."""
        x = np.asarray(x, dtype=float)
        out = np.zeros_like(x)
        for start in range(0, self.wavenumber.size, 256):
            k = self.wavenumber[start : start + 256, None]
            arg = k * x.ravel()[None, :] + self.phase[start : start + 256, None]
            d = self.amplitude[start : start + 256, None] * k**derivative
            # d^p/dx^p cos(a) = cos(a + p pi/2)
            out += np.sum(d * np.cos(arg + derivative * np.pi / 2), axis=0).reshape(x.shape)
        return out


class HarmonicGrid:
    """Fast evaluation of a harmonic sum whose wavenumbers are equally spaced.

    With k_i = k_0 + i dk, r(x) = Re[exp(i k_0 x) S(x)] where S(x) = sum_i c_i exp(i i dk x)
    and c_i = d_i exp(i theta_i). S is periodic with period 2 pi / dk and band-limited to
    M dk, so one inverse FFT gives S (or a derivative) on a grid 16 times finer than its
    shortest wavelength; cubic Hermite interpolation (value and slope at both ends of a grid
    cell) is accurate to ~(2 pi / 16)^4 / 384 = 6e-5 of the amplitude. The grids of S^(p)
    are computed lazily, only for the orders that are evaluated (r needs p = 0, 1; r' also
    p = 2; r'' also p = 3).
    """

    OVERSAMPLING = 16

    def __init__(self, harmonics: Harmonics):
        self.harmonics = harmonics
        k = harmonics.wavenumber
        self.k0 = float(k[0])
        self.dk = float(k[1] - k[0]) if k.size > 1 else 1.0
        self.m = k.size
        self.n = _fast_len(self.OVERSAMPLING * self.m)
        self.period = 2.0 * np.pi / self.dk
        self.dx = self.period / self.n
        self.s: dict[int, np.ndarray] = {}

    @functools.cached_property
    def coef(self) -> np.ndarray:
        """c_i = d_i exp(i theta_i), computed when first evaluated (in a batch, by the
        thread that evaluates the road)."""
        return self.harmonics.amplitude * np.exp(1j * self.harmonics.phase)

    def spectrum(self, p: int) -> np.ndarray:
        """Zero-padded coefficients of S^(p) (length n)."""
        c = np.zeros(self.n, dtype=complex)
        c[: self.m] = self.coef * (1j * self.dk * np.arange(self.m)) ** p
        return c

    def ensure(self, orders) -> None:
        """Compute the grids of S^(p) for the given p (one inverse FFT each)."""
        import scipy.fft

        need = [p for p in orders if p not in self.s]
        if need:
            batch = np.stack([self.spectrum(p) for p in need])
            grids = scipy.fft.ifft(batch, axis=1) * self.n
            self.s.update(zip(need, grids, strict=True))

    def derivatives(self, x: np.ndarray, orders, release: bool = False) -> list[np.ndarray]:
        """r^(p)(x) for p in ``orders``; ``release`` frees the grids this call built."""
        had = set(self.s)
        out = self.evaluate(x, orders)
        if release:
            for p in set(self.s) - had:
                del self.s[p]
        return out

    def evaluate(self, x: np.ndarray, derivatives) -> list[np.ndarray]:
        """r^(d)(x) for each d in ``derivatives``."""
        from ._road_kernel import evaluate

        derivatives = tuple(derivatives)
        top = max(derivatives)
        xa = np.ascontiguousarray(x, dtype=float)
        local = self.local_window(xa)
        if local is not None:
            # a local grid over [lo, hi] only: a chirp-z transform of length ~M + points
            # instead of an FFT over the whole period
            origin, points = local
            return self.on_local_grids(self.local_grids(origin, points, top + 2), origin,
                                       xa, derivatives)
        self.ensure(range(top + 2))
        grids = np.stack([self.s[p] for p in range(top + 2)])
        out = np.empty((top + 1, *xa.shape))
        evaluate(grids, xa, 0.0, self.period, self.dx, self.k0, top, out)
        return [out[d] for d in derivatives]

    def on_local_grids(self, grids: np.ndarray, origin: float, xa: np.ndarray,
                       derivatives) -> list[np.ndarray]:
        """r^(d)(xa) for each d in ``derivatives`` from local grids (``local_grids``, at
        least max(derivatives) + 2 orders) starting at ``origin`` (m)."""
        from ._road_kernel import evaluate

        top = max(derivatives)
        out = np.empty((top + 1, *xa.shape))
        evaluate(np.ascontiguousarray(grids), xa, origin, np.inf, self.dx, self.k0, top, out)
        return [out[d] for d in derivatives]

    def local_window(self, xa: np.ndarray) -> tuple[float, int] | None:
        """(origin (m), points) of the local grid for positions ``xa``, or None where the
        whole period's grid is the cheaper one."""
        if xa.size <= 64:
            return None
        lo, hi = float(xa.min()), float(xa.max())
        if not hi - lo < 0.25 * self.period:
            return None
        return lo - self.dx, int(np.ceil((hi - lo) / self.dx)) + 3

    def local_grids(self, origin: float, points: int, orders: int) -> np.ndarray:
        """S^(p)(origin + j dx), j < points, p < orders, by chirp-z transforms."""
        return local_grids([self], origin, points, orders)[0]


def local_grids(surfaces: list[HarmonicGrid], origin: float, points: int,
                 orders: int) -> np.ndarray:
    """``HarmonicGrid.local_grids`` of surfaces on one wavenumber grid (same k0, dk, m,
    n), (n_surfaces, orders, points): one chirp-z call for all of them."""
    first = surfaces[0]
    i = np.arange(first.m)
    carrier = np.exp(1j * first.dk * origin * i)
    weights = [(1j * first.dk * i) ** p for p in range(orders)]
    transform = _czt(first.m, points, first.dk * first.dx)
    out = np.empty((len(surfaces), orders, points), dtype=complex)
    per = 8  # surfaces a call: the transform's work arrays stay in the cache
    for lo in range(0, len(surfaces), per):
        part = surfaces[lo:lo + per]
        stack = np.stack([surf.coef * carrier * w for surf in part for w in weights])
        out[lo:lo + len(part)] = transform(stack, axis=-1).reshape(len(part), orders, points)
    return out


@functools.lru_cache(maxsize=32)
def _czt(n: int, m: int, step: float):
    """A reusable chirp-z transform X_j = sum_k x_k exp(i step k j), j < m (scipy's CZT
    with w = exp(i step), a = 1); its set-up costs more than applying it."""
    from scipy.signal import CZT

    return CZT(n, m, np.exp(1j * step), 1.0)


def _fast_len(n: int) -> int:
    import scipy.fft

    return int(scipy.fft.next_fast_len(int(n)))
