"""Road surface profiles r(x): ISO 8608 random roughness, measured samples, smooth road.

Elevation r is in metres, positive upward, as a function of the position x (m) along the
road (x = 0 at the bridge's left support). Every profile gives r(x), r'(x) and r''(x),
vectorised.

ISO 8608 (paper Eqs. 1-3)
-------------------------
The displacement PSD is G_d(n) = G_d(n0) (n / n0)^-w with n0 = 0.1 cycle/m and w = 2.
The profile is a sum of harmonics

    r(x) = sum_i d_i cos(k_i x + theta_i),   d_i = sqrt(2 G_d(n_i) dn),

with n_i at the *centre* of the i-th frequency bin of width dn and theta_i uniform on
[0, 2 pi). Two readings of the phase are offered (``reading``):

- ``"standard"`` (default): k_i = 2 pi n_i, n in cycle/m, the ISO/textbook form;
- ``"literal"``: k_i = n_i, Eq. (3) of the paper as printed (cos(n_s,i x + theta_i) with
  n in cycle/m), i.e. the standard profile stretched by 2 pi along x.

The harmonics are synthesised on a grid with one inverse FFT and evaluated between grid
points by cubic Hermite interpolation (`driveby.model._harmonic_grid`): the cost of evaluating
a profile at 15 000 points is a few milliseconds, and the values agree with the direct sum
of cosines to about 1e-5 of the profile's amplitude.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..validation import InputError, as_generator, choice, finite_array, non_negative, positive
from ._harmonic_grid import HarmonicGrid, Harmonics, local_grids

__all__ = [
    "ISO_CLASSES", "ISO_DEFAULT_BAND", "ISO_DEFAULT_DN", "ISO_GEOMETRIC_MEAN",
    "ISO_REFERENCE_FREQUENCY", "PAPER_BAND", "PAPER_DN", "PAPER_GD0", "SLOPE_VARIANCE_FRACTION",
    "Harmonics", "Reading", "RoadProfile", "derivatives_of_many", "estimate_max_frequency",
]

ISO_CLASSES = "ABCDEFGH"
#: n0 of ISO 8608 (cycle/m).
ISO_REFERENCE_FREQUENCY = 0.1
#: Geometric-mean G_d(n0) of each ISO 8608 class (m^3).
ISO_GEOMETRIC_MEAN = {c: 16e-6 * 4.0**i for i, c in enumerate(ISO_CLASSES)}
#: The paper's modified values G_d*(n0) (m^3): class A 0.001e-6; for B and C the square
#: root of the ISO geometric mean taken in units of 1e-6 m^3 (sqrt(64)e-6, sqrt(256)e-6).
#: driveby extends the square-root rule to D-H (sqrt(1024)e-6 = 32e-6, ...).
PAPER_GD0 = {"A": 0.001e-6} | {
    c: math.sqrt(ISO_GEOMETRIC_MEAN[c] / 1e-6) * 1e-6 for c in ISO_CLASSES[1:]
}
#: Default spatial-frequency band (cycle/m) of the ISO preset: 0.01-4 cycle/m (wavelengths
#: 0.25-100 m), VBI-2D's default and the range that excites road vehicles.
ISO_DEFAULT_BAND = (0.01, 4.0)
#: Default bin width (cycle/m) of the ISO preset: the profile does not repeat within 1 km.
ISO_DEFAULT_DN = 0.001
#: The paper's band (cycle/m) and bin width (Section 2).
PAPER_BAND = (1.0, 100.0)
PAPER_DN = 0.04

Reading = Literal["standard", "literal"]


def derivatives_of_many(roads, x, orders) -> list[list[np.ndarray]]:
    """What ``road.derivatives(x, orders, release=True)`` gives for each road, at the same
    positions ``x`` (m): harmonic roads on one wavenumber grid (ISO 8608 roads of one
    convention) have their local grids computed in one chirp-z call.

    Parameters
    ----------
    roads : sequence of RoadProfile
    x : array_like
        Positions (m), the same for every road.
    orders : sequence of int
        Derivative orders, each 0, 1 or 2.

    Returns
    -------
    list
        Per road, the list of r^(p)(x) for p in ``orders`` (m / m^p).

    Raises
    ------
    InputError
        An order other than 0, 1, 2; positions outside a sampled profile's extent.

    Examples
    --------
    >>> import numpy as np, driveby as db
    >>> from driveby.model._road import derivatives_of_many
    >>> roads = [db.RoadProfile.iso8608("B", seed=s) for s in (1, 2)]
    >>> x = np.linspace(0.0, 30.0, 301)
    >>> many = derivatives_of_many(roads, x, (0, 1))
    >>> bool(np.allclose(many[1][0], roads[1].elevation(x), rtol=0, atol=1e-12))
    True
    """
    orders = _orders(orders)
    xa = np.ascontiguousarray(finite_array("x", x), dtype=float)
    out: list = [None] * len(roads)
    groups: dict[tuple, list[int]] = {}
    for k, road in enumerate(roads):
        surf = road._surface
        if isinstance(surf, HarmonicGrid) and surf.local_window(xa) is not None:
            groups.setdefault((surf.k0, surf.dk, surf.m, surf.n), []).append(k)
        else:
            out[k] = road.derivatives(xa, orders, release=True)
    top = max(orders)
    for members in groups.values():
        surfaces = [roads[k]._surface for k in members]
        origin, points = surfaces[0].local_window(xa)
        grids = local_grids(surfaces, origin, points, top + 2)
        for k, surf, g in zip(members, surfaces, grids, strict=True):
            out[k] = surf.on_local_grids(g, origin, xa, orders)
    return out


#: Fraction of a sampled profile's slope variance below its estimated band edge.
SLOPE_VARIANCE_FRACTION = 0.999


def estimate_max_frequency(x, r) -> float:
    """The spatial frequency (cycle/m) below which ``SLOPE_VARIANCE_FRACTION`` of the
    slope variance of samples (x, r) lies (periodogram of the profile resampled uniformly
    at the finest spacing, detrended), at least one frequency bin. The slope, not the
    elevation, because the tyre damper and the time-step rule care about r' v."""
    xs, rs = np.asarray(x, float), np.asarray(r, float)
    dx = float(np.min(np.diff(xs)))
    grid = np.arange(xs[0], xs[-1] + 0.5 * dx, dx)
    ru = np.interp(grid, xs, rs)
    ru = ru - np.polyval(np.polyfit(grid, ru, 1), grid)
    n = np.fft.rfftfreq(grid.size, dx)
    # a Hann window: the rectangular window's leakage (sidelobes ~ 1/n^2) times the slope
    # weighting n^2 would spread a flat floor up to the Nyquist frequency
    slope_power = np.abs(np.fft.rfft(ru * np.hanning(ru.size))) ** 2 * n**2
    total = slope_power.sum()
    if not total > 0:
        return float(n[1]) if n.size > 1 else 1.0 / dx
    k = int(np.searchsorted(np.cumsum(slope_power) / total, SLOPE_VARIANCE_FRACTION))
    return float(n[min(max(k, 1), n.size - 1)])


@dataclass(frozen=True, eq=False)
class _Samples:
    """A sampled surface: positions (m), elevations (m), interpolation."""

    x: np.ndarray
    r: np.ndarray
    interpolation: str

    def derivatives(self, x: np.ndarray, orders, release: bool = False) -> list[np.ndarray]:
        """r^(p)(x) of the interpolant for p in ``orders`` (``release``: nothing to free)."""
        return [_sampled((self.x, self.r, self.interpolation), x, p) for p in orders]


#: Most harmonics of a synthesised profile (the default ISO profile has 3990): each costs
#: memory in every evaluation, and a finer dn changes no statistic a crossing can see.
MAX_HARMONICS = 1_000_000
#: Largest |elevation| (m) of a sampled profile: unevenness is centimetres; beyond this a
#: file holds something else (wrong units, a grade in absolute heights).
MAX_ELEVATION = 100.0


@dataclass(frozen=True, eq=False)
class RoadProfile:
    """A road surface profile r(x) (m, positive upward) along x (m).

    Build one with [iso8608][driveby.RoadProfile.iso8608],
    [from_samples][driveby.RoadProfile.from_samples], [smooth][driveby.RoadProfile.smooth] or
    [from_harmonics][driveby.RoadProfile.from_harmonics]; refine with
    [with_tyre_envelope][driveby.RoadProfile.with_tyre_envelope].

    Attributes
    ----------
    description : str
        What the profile is, for reports.
    extent : tuple of float
        Interval of x (m) where the profile is defined (infinite for harmonic profiles).
    max_spatial_frequency : float
        Highest angular spatial frequency present (rad/m), used by the time-step rule;
        0 for a smooth road.
    """

    description: str
    extent: tuple[float, float]
    max_spatial_frequency: float = 0.0
    #: What r(x) is: harmonics on their fast grid, samples, or None (smooth).
    _surface: HarmonicGrid | _Samples | None = field(default=None, repr=False)

    @property
    def harmonics(self) -> Harmonics | None:
        """The harmonic content (random profiles), else None."""
        return self._surface.harmonics if isinstance(self._surface, HarmonicGrid) else None

    # ----------------------------------------------------------------- constructors
    @classmethod
    def smooth(cls) -> RoadProfile:
        """A perfectly smooth road, r(x) = 0 everywhere."""
        return cls(description="smooth road", extent=(-np.inf, np.inf))

    @classmethod
    def iso8608(
        cls,
        road_class: str,
        seed: int | np.random.Generator | None = None,
        *,
        convention: Literal["iso", "paper"] = "iso",
        reading: Reading = "standard",
        band: tuple[float, float] | None = None,
        dn: float | None = None,
        gd0: float | None = None,
        waviness: float = 2.0,
    ) -> RoadProfile:
        """Random ISO 8608 profile by harmonic superposition (paper Eqs. 1-3).

        Parameters
        ----------
        road_class : {"A", ..., "H"}
            ISO 8608 roughness class.
        seed : int or numpy.random.Generator, optional
            Source of the random phases. The same seed gives the same profile. ``None``
            draws fresh entropy (not reproducible).
        convention : {"iso", "paper"}
            ``"iso"``: G_d(n0) is the class's geometric mean, band 0.01-4 cycle/m,
            dn = 0.001 cycle/m. ``"paper"``: the paper's G_d*(n0) (`PAPER_GD0`),
            band 1-100 cycle/m, dn = 0.04 cycle/m.
        reading : {"standard", "literal"}
            Phase of Eq. (3): ``"standard"`` cos(2 pi n x + theta) (default),
            ``"literal"`` cos(n x + theta) as printed in the paper.
        band : (float, float), optional
            Spatial-frequency band [n1, n2] (cycle/m), overriding the convention's.
        dn : float, optional
            Bin width (cycle/m), overriding the convention's. Harmonics sit at the bin
            centres n1 + (i + 1/2) dn; the number of bins is round((n2 - n1) / dn).
        gd0 : float, optional
            G_d(n0) (m^3), overriding the class value.
        waviness : float
            Exponent w of Eq. (1) (default 2).
        """
        road_class = choice("road_class", road_class, ISO_CLASSES)
        convention = choice("convention", convention, ("iso", "paper"))
        reading = choice("reading", reading, ("standard", "literal"))
        table = ISO_GEOMETRIC_MEAN if convention == "iso" else PAPER_GD0
        default_band = ISO_DEFAULT_BAND if convention == "iso" else PAPER_BAND
        g0 = table[road_class] if gd0 is None else positive("gd0", gd0)
        n1, n2 = default_band if band is None else band
        n1, n2 = positive("band[0]", n1), positive("band[1]", n2)
        if n2 <= n1:
            raise InputError(f"`band` must be (n1, n2) with n2 > n1 > 0, got ({n1}, {n2}).")
        dn = (ISO_DEFAULT_DN if convention == "iso" else PAPER_DN) if dn is None else dn
        dn = positive("dn", dn)
        n_bins = round((n2 - n1) / dn)
        if n_bins > MAX_HARMONICS:
            raise InputError(f"`dn` = {dn:g} cycle/m makes {n_bins} harmonics over the band "
                             f"{n1:g}-{n2:g} cycle/m; at most {MAX_HARMONICS} are accepted "
                             f"(dn >= {(n2 - n1) / MAX_HARMONICS:.2g}; the default is "
                             f"{ISO_DEFAULT_DN if convention == 'iso' else PAPER_DN:g}).")
        if n_bins < 1:
            raise InputError(f"`dn` must be smaller than the band width {n2 - n1}, got {dn}.")
        w = positive("waviness", waviness)
        rng = as_generator(seed)
        n, d, k = _iso_spectrum(g0, n1, dn, n_bins, w, reading)
        theta = rng.uniform(0.0, 2.0 * np.pi, n_bins)
        harmonics = Harmonics(wavenumber=k, amplitude=d, phase=theta, spatial_frequency=n)
        desc = (
            f"ISO 8608 class {road_class} ({convention} convention, G_d(n0)={g0:.4g} m^3, "
            f"band {n1:g}-{n2:g} cycle/m, dn={dn:g}, {reading} reading)"
        )
        return cls._from_harmonics(harmonics, desc)

    @classmethod
    def from_harmonics(
        cls, wavenumber, amplitude, phase, *, description: str = "harmonic profile"
    ) -> RoadProfile:
        """Profile r(x) = sum_i amplitude_i cos(wavenumber_i x + phase_i).

        ``wavenumber`` (rad/m) must be equally spaced and increasing (for the fast grid).
        """
        k = finite_array("wavenumber", wavenumber, ndim=1)
        d = finite_array("amplitude", amplitude, ndim=1)
        th = finite_array("phase", phase, ndim=1)
        if not (k.size == d.size == th.size) or k.size == 0:
            raise InputError(
                "`wavenumber`, `amplitude` and `phase` must be non-empty and of one length, "
                f"got {k.size}, {d.size}, {th.size}."
            )
        if np.any(d < 0):
            raise InputError("`amplitude` must be >= 0.")
        if k.size > 1:
            dk = np.diff(k)
            if np.any(dk <= 0) or np.ptp(dk) > 1e-9 * abs(dk[0]):
                raise InputError("`wavenumber` must be increasing and equally spaced.")
        h = Harmonics(k, d, th, k / (2 * np.pi))
        return cls._from_harmonics(h, description)

    @classmethod
    def _from_harmonics(cls, harmonics: Harmonics, description: str) -> RoadProfile:
        return cls(
            description=description,
            extent=(-np.inf, np.inf),
            max_spatial_frequency=float(np.max(harmonics.wavenumber)),
            _surface=HarmonicGrid(harmonics),
        )

    @classmethod
    def from_samples(
        cls, x, r, *, interpolation: Literal["linear", "cubic"] = "linear",
        description: str = "sampled profile", max_frequency: float | None = None,
    ) -> RoadProfile:
        """Profile from samples (x_i, r_i), e.g. a measured profile, defined on
        [x[0], x[-1]] only.

        Parameters
        ----------
        x : array_like
            Strictly increasing positions (m).
        r : array_like
            Elevations (m), positive upward.
        interpolation : {"linear", "cubic"}
            ``"linear"``: piecewise linear, slope piecewise constant (right-hand slope at a
            sample point), exact for ramps. ``"cubic"``: a not-a-knot cubic spline.
        description : str
            Text for reports.
        max_frequency : float, optional
            Highest spatial frequency the profile carries (cycle/m), for the time-step
            rule. Default: estimated from the samples' spectrum as the frequency below
            which 99.9 % of the slope variance lies (see ``estimate_max_frequency``); a
            profile band-limited to 4 cycle/m sampled every 1 cm then asks for a step set
            by 4 cycle/m, not by its 50 cycle/m Nyquist frequency.
        """
        xs = finite_array("x", x, ndim=1)
        rs = finite_array("r", r, ndim=1)
        if xs.size != rs.size or xs.size < 2:
            raise InputError(
                f"`x` and `r` must have one length >= 2, got {xs.size} and {rs.size}."
            )
        if np.any(np.diff(xs) <= 0):
            raise InputError("`x` must be strictly increasing.")
        if np.max(np.abs(rs)) > MAX_ELEVATION:
            raise InputError(f"`r` must lie within -+{MAX_ELEVATION:g} m (a profile's "
                             f"unevenness), got |r| up to {np.max(np.abs(rs)):.3g} m.")
        interpolation = choice("interpolation", interpolation, ("linear", "cubic"))
        if interpolation == "cubic" and xs.size < 4:
            raise InputError("`interpolation='cubic'` needs at least 4 samples.")
        smooth = bool(np.all(rs == 0.0))
        if max_frequency is None:
            n_max = 0.0 if smooth else estimate_max_frequency(xs, rs)
        else:
            n_max = positive("max_frequency", max_frequency)
        return cls(
            description=description,
            extent=(float(xs[0]), float(xs[-1])),
            max_spatial_frequency=2 * np.pi * n_max,
            _surface=_Samples(xs.copy(), rs.copy(), interpolation),
        )

    # ------------------------------------------------------------------ evaluation
    @property
    def is_smooth(self) -> bool:
        """True for the smooth road (r = 0 everywhere)."""
        return self._surface is None

    def covers(self, xmin: float, xmax: float) -> bool:
        """Whether the profile is defined on [xmin, xmax]."""
        return self.extent[0] <= xmin and xmax <= self.extent[1]

    def _check_extent(self, x: np.ndarray) -> None:
        if x.size and (np.min(x) < self.extent[0] or np.max(x) > self.extent[1]):
            raise InputError(
                f"`x` must lie within the profile's extent [{self.extent[0]}, {self.extent[1]}] m; "
                f"got values in [{np.min(x)}, {np.max(x)}]."
            )

    def derivative(self, x, order: int) -> np.ndarray:
        """d^order r / dx^order at x (order 0, 1 or 2), in m / m^order."""
        return self.derivatives(x, (order,))[0]

    def derivatives(self, x, orders=(0, 1, 2), *, release: bool = False) -> list[np.ndarray]:
        """[d^p r / dx^p at x for p in orders] (each 0, 1 or 2), sharing the work.

        ``release=True`` frees the evaluation grids this call had to build (memory stays
        bounded when many profiles are evaluated once each, as in a Monte Carlo batch).
        """
        orders = _orders(orders)
        xa = finite_array("x", x)
        self._check_extent(xa)
        if self._surface is None:
            return [np.zeros_like(xa) for _ in orders]
        return self._surface.derivatives(xa, orders, release)

    def elevation(self, x) -> np.ndarray:
        """r(x) (m)."""
        return self.derivative(x, 0)

    def slope(self, x) -> np.ndarray:
        """r'(x) (m/m)."""
        return self.derivative(x, 1)

    def curvature(self, x) -> np.ndarray:
        """r''(x) (1/m)."""
        return self.derivative(x, 2)

    def variance(self) -> float:
        """Theoretical variance of r (m^2): sum of d_i^2 / 2 (harmonic profiles only)."""
        if self.harmonics is None:
            raise InputError("`variance` is defined for harmonic (random) profiles only.")
        return float(np.sum(self.harmonics.amplitude**2) / 2.0)

    # ------------------------------------------------------------------ refinement
    def with_tyre_envelope(self, length: float) -> RoadProfile:
        """Moving average of r over a tyre contact of ``length`` (m), centred on x.

        For harmonic profiles the average is exact: each harmonic is scaled by
        sinc(k a / 2) = sin(k a / 2) / (k a / 2). For sampled profiles the piecewise
        linear profile is integrated exactly; the extent shrinks by a / 2 at each end.
        """
        a = non_negative("length", length)
        if a == 0.0 or self.is_smooth:
            return self
        desc = f"{self.description}, tyre envelope {a:g} m"
        if isinstance(self._surface, HarmonicGrid):
            h = self._surface.harmonics
            factor = np.sinc(h.wavenumber * a / (2 * np.pi))  # numpy sinc is sin(pi u)/(pi u)
            phase = np.where(factor < 0, h.phase + np.pi, h.phase)
            new = Harmonics(h.wavenumber, h.amplitude * np.abs(factor), phase, h.spatial_frequency)
            return self._from_harmonics(new, desc)
        surface = self._surface
        if not isinstance(surface, _Samples):  # the only kind left
            raise TypeError(f"unknown road surface {surface!r}")
        xs, rs = surface.x, surface.r
        lo, hi = xs[0] + a / 2, xs[-1] - a / 2
        if hi <= lo:
            raise InputError(f"`length` {a} m is longer than the sampled profile.")
        # integral of the linear interpolant, then the centred difference
        cum = np.concatenate([[0.0], np.cumsum(np.diff(xs) * (rs[1:] + rs[:-1]) / 2)])
        xn = xs[(xs >= lo) & (xs <= hi)]
        xn = np.unique(np.concatenate([[lo], xn, [hi]]))

        def integral(z: np.ndarray) -> np.ndarray:
            i = np.clip(np.searchsorted(xs, z, side="right") - 1, 0, xs.size - 2)
            t = z - xs[i]
            slope = (rs[i + 1] - rs[i]) / (xs[i + 1] - xs[i])
            return cum[i] + rs[i] * t + 0.5 * slope * t**2

        rn = (integral(xn + a / 2) - integral(xn - a / 2)) / a
        return RoadProfile.from_samples(xn, rn, interpolation="linear", description=desc)


def _orders(orders) -> tuple[int, ...]:
    """The derivative orders asked for, each 0, 1 or 2 (InputError otherwise)."""
    orders = tuple(orders)
    if not orders or any(p not in (0, 1, 2) for p in orders):
        raise InputError(f"`order` must be 0, 1 or 2, got {orders!r}.")
    return orders


@functools.lru_cache(maxsize=64)
def _iso_spectrum(g0: float, n1: float, dn: float, n_bins: int, w: float,
                  reading: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bin centres n_i (cycle/m), amplitudes d_i (m) and wavenumbers k_i (rad/m) of an ISO
    8608 profile: the same for every seed, so computed once (read-only arrays, shared)."""
    n = n1 + (np.arange(n_bins) + 0.5) * dn  # bin centres
    gd = g0 * (n / ISO_REFERENCE_FREQUENCY) ** (-w)  # Eq. (1)
    d = np.sqrt(2.0 * gd * dn)  # Eq. (2)
    k = 2.0 * np.pi * n if reading == "standard" else n.copy()
    for a in (n, d, k):
        a.flags.writeable = False
    return n, d, k


def _sampled(samples: tuple[np.ndarray, np.ndarray, str], x: np.ndarray, order: int) -> np.ndarray:
    xs, rs, kind = samples
    if kind == "cubic":
        from scipy.interpolate import CubicSpline

        return CubicSpline(xs, rs)(x, order)
    i = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, xs.size - 2)
    slope = (rs[i + 1] - rs[i]) / (xs[i + 1] - xs[i])
    if order == 0:
        return rs[i] + slope * (x - xs[i])
    if order == 1:
        return slope
    return np.zeros_like(x)
