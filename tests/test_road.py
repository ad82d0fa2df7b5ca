import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.signal import welch

import driveby as db
from driveby.model._road import ISO_GEOMETRIC_MEAN, PAPER_GD0


@pytest.mark.parametrize("convention, reading", [("iso", "standard"), ("paper", "literal"),
                                                 ("paper", "standard")])
def test_fast_grid_matches_direct_cosine_sum(convention, reading):
    road = db.RoadProfile.iso8608("B", seed=7, convention=convention, reading=reading)
    x = np.random.default_rng(1).uniform(-20.0, 80.0, 200)
    for order in (0, 1, 2):
        direct = road.harmonics.evaluate_direct(x, order)
        # Hermite interpolation on a grid 16x finer than the shortest wavelength:
        # error ~ (2 pi / 16)^4 / 384 = 6e-5 of the amplitude; 3e-4 of the rms is ample
        assert np.max(np.abs(road.derivative(x, order) - direct)) < 3e-4 * np.std(direct)


def test_same_seed_same_profile_and_generators_accepted():
    x = np.linspace(0, 50, 1001)
    a = db.RoadProfile.iso8608("C", seed=42).elevation(x)
    b = db.RoadProfile.iso8608("C", seed=42).elevation(x)
    c = db.RoadProfile.iso8608("C", seed=43).elevation(x)
    d = db.RoadProfile.iso8608("C", seed=np.random.default_rng(42)).elevation(x)
    assert np.array_equal(a, b) and np.array_equal(a, d)
    assert not np.allclose(a, c)


@pytest.mark.parametrize("road_class", ["A", "C", "E"])
def test_variance_matches_iso_integral(road_class):
    # sigma^2 = G_d(n0) n0^2 (1/n1 - 1/n2) for w = 2 (docs/verification.md). Bin centres make
    # sum 2 G(n_i) dn / 2 a midpoint rule: error ~ (dn/n1)^2 / 24 ~ 0.05 % in the first bin.
    road = db.RoadProfile.iso8608(road_class, seed=3)
    n1, n2 = 0.01, 4.0
    exact = ISO_GEOMETRIC_MEAN[road_class] * 0.1**2 * (1 / n1 - 1 / n2)
    assert road.variance() == pytest.approx(exact, rel=2e-3)
    # the evaluated profile over one full period (1 / dn = 1000 m) has exactly that
    # variance (orthogonality of the harmonics), up to the interpolation error
    x = np.arange(0.0, 1000.0, 0.05)
    assert np.var(road.elevation(x)) == pytest.approx(exact, rel=5e-3)
    # published (docs/verification.md): 3.99 / 15.98 mm for A / C over 0.01-4 cycle/m
    if road_class in "AC":
        assert np.sqrt(exact) * 1e3 == pytest.approx({"A": 3.99, "C": 15.98}[road_class], abs=0.01)


def test_left_bin_edges_would_inflate_the_variance():
    # why harmonics sit at bin centres: with left edges the steep first bins dominate
    road = db.RoadProfile.iso8608("B", seed=1, dn=0.004)
    n = road.harmonics.spatial_frequency
    assert n[0] == pytest.approx(0.01 + 0.002)
    g0, dn = ISO_GEOMETRIC_MEAN["B"], 0.004
    exact = g0 * 0.01 * (1 / 0.01 - 1 / 4.0)
    left = np.sum(g0 * ((n - dn / 2) / 0.1) ** -2 * dn)
    assert left / exact > 1.15  # tens of percent too much
    assert road.variance() / exact == pytest.approx(1.0, abs=0.05)


def test_psd_follows_the_minus_two_slope_and_level():
    road = db.RoadProfile.iso8608("C", seed=11)
    dx = 0.05
    x = np.arange(0.0, 4000.0, dx)
    f, p = welch(road.elevation(x), fs=1 / dx, nperseg=2**14)
    band = (f > 0.05) & (f < 2.0)
    slope = np.polyfit(np.log(f[band]), np.log(p[band]), 1)[0]
    # Welch with 24 segments: each PSD value has ~20 % scatter, the fitted slope ~0.02
    assert slope == pytest.approx(-2.0, abs=0.1)
    level = np.exp(np.mean(np.log(p[band] * (f[band] / 0.1) ** 2)))
    # log-average of chi^2 estimates is biased low by ~2 %; 15 % tolerance
    assert level == pytest.approx(ISO_GEOMETRIC_MEAN["C"], rel=0.15)


def test_literal_reading_is_the_standard_profile_stretched_by_two_pi():
    std = db.RoadProfile.iso8608("B", seed=5, convention="paper", reading="standard")
    lit = db.RoadProfile.iso8608("B", seed=5, convention="paper", reading="literal")
    x = np.linspace(0, 60, 301)
    assert_allclose(lit.elevation(x), std.elevation(x / (2 * np.pi)), atol=1e-4 * np.sqrt(
        std.variance()))
    assert lit.harmonics.wavenumber[0] == pytest.approx(1.02)  # n_1 + dn/2 (rad/m)


def test_paper_preset_values():
    assert PAPER_GD0["A"] == pytest.approx(0.001e-6)
    assert PAPER_GD0["B"] == pytest.approx(8e-6)
    assert PAPER_GD0["C"] == pytest.approx(16e-6)
    assert PAPER_GD0["D"] == pytest.approx(32e-6)  # square-root rule extended
    road = db.RoadProfile.iso8608("B", seed=1, convention="paper")
    assert road.harmonics.spatial_frequency.size == round(99 / 0.04)


def test_tyre_envelope_of_harmonic_profile_is_the_moving_average():
    road = db.RoadProfile.iso8608("C", seed=2)
    env = road.with_tyre_envelope(0.24)
    x = np.array([3.0, 11.7, 25.2])
    s = np.linspace(-0.12, 0.12, 2001)
    avg = np.trapezoid(road.harmonics.evaluate_direct(x[:, None] + s[None, :]), s, axis=1) / 0.24
    # trapezoid on 2001 points is exact to ~1e-8 for wavelengths >= 0.25 m
    assert_allclose(env.elevation(x), avg, atol=1e-4 * np.sqrt(road.variance()))


def test_sampled_ramp_and_its_envelope():
    ramp = db.RoadProfile.from_samples([0.0, 10.0, 15.0, 30.0], [0.0, 0.0, 0.01, 0.01])
    assert_allclose(ramp.elevation([5.0, 12.5, 20.0]), [0.0, 0.005, 0.01])
    assert_allclose(ramp.slope([5.0, 12.5, 20.0]), [0.0, 0.002, 0.0])
    env = ramp.with_tyre_envelope(1.0)
    assert env.extent == (0.5, 29.5)
    # moving average of a kink at x = 10: at x = 10, mean of 0 (left half) and the ramp's
    # first 0.5 m (right half: average 0.0005) = 0.00025
    assert env.elevation(10.0) == pytest.approx(0.00025, rel=1e-9)
    assert env.elevation(12.5) == pytest.approx(0.005, rel=1e-9)
    with pytest.raises(db.InputError, match="extent"):
        ramp.elevation(31.0)


def test_smooth_road_is_zero():
    road = db.RoadProfile.smooth()
    assert road.is_smooth and np.all(road.elevation(np.linspace(-5, 5, 3)) == 0)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: db.RoadProfile.iso8608("Z"), "road_class"),
        (lambda: db.RoadProfile.iso8608("A", dn=-0.1), "dn"),
        (lambda: db.RoadProfile.iso8608("A", band=(4.0, 1.0)), "band"),
        (lambda: db.RoadProfile.iso8608("A", seed=1.5), "seed"),
        (lambda: db.RoadProfile.iso8608("A", reading="other"), "reading"),
        (lambda: db.RoadProfile.from_samples([0, 1, 1], [0, 0, 0]), "increasing"),
        (lambda: db.RoadProfile.from_samples([0, 1], [0, np.nan]), "finite"),
        (lambda: db.RoadProfile.smooth().with_tyre_envelope(-1.0), "length"),
    ],
)
def test_bad_road_input(call, match):
    with pytest.raises(db.InputError, match=match):
        call()


def test_a_sampled_profile_carries_its_band():
    # an ISO class C profile (band 0.01-4 cycle/m) sampled every 1 cm: the time-step rule
    # follows its 4 cycle/m band (estimate within one frequency bin, 1/200 cycle/m), not
    # the samples' 50 cycle/m Nyquist frequency
    x = np.arange(0.0, 200.0, 0.01)
    iso = db.RoadProfile.iso8608("C", seed=1)
    sampled = db.RoadProfile.from_samples(x, iso.elevation(x))
    assert sampled.max_spatial_frequency / (2 * np.pi) == pytest.approx(4.0, abs=0.02)
    given = db.RoadProfile.from_samples(x, iso.elevation(x), max_frequency=2.5)
    assert given.max_spatial_frequency == pytest.approx(2 * np.pi * 2.5)
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    car = db.SprungMass(1000.0, 170e3)
    rule = db.time_step_rule(bridge, [car], 20.0, sampled)
    ref = db.time_step_rule(bridge, [car], 20.0, iso)
    assert rule.road == pytest.approx(ref.road, rel=0.01)
    with pytest.raises(db.InputError, match="max_frequency"):
        db.RoadProfile.from_samples(x, iso.elevation(x), max_frequency=-1.0)


def test_the_last_sample_is_on_the_bridge_within_one_tolerance():
    # round-off in a travelled distance (here 4e-15 m past L) must not take a contact off
    # the bridge for the solver while the results count it on (issue: a 1.7 N jump)
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    e, xi = bridge.locate(np.array([30.0 + 4e-15, 30.0 + 1e-6, -4e-15]))
    assert e.tolist() == [19, -1, 0] and xi[0] == 1.0 and xi[2] == 0.0
    on_bridge = db.model._bridge.on_bridge
    assert on_bridge(30.0 + 4e-15, 30.0) and not on_bridge(30.0 + 1e-6, 30.0)


def test_many_roads_evaluated_together_equal_one_at_a_time():
    # derivatives_of_many stacks the local grids of harmonic roads on one wavenumber grid
    # (chirp-z in pieces); every other road goes its own way. Each result must be exactly
    # what the road's own derivatives(..., release=True) gives.
    from driveby.model._road import derivatives_of_many

    x = np.linspace(-3.0, 33.0, 4001)[None, :] + np.array([[0.0], [4.0]])
    xs = np.linspace(-10.0, 50.0, 601)
    roads = [db.RoadProfile.iso8608("C", seed=s) for s in range(11)]
    roads += [db.RoadProfile.iso8608("A", seed=3, convention="paper", reading="literal"),
              db.RoadProfile.smooth(),
              db.RoadProfile.from_samples(xs, 1e-3 * np.sin(xs))]
    got = derivatives_of_many(roads, x, (0, 1))
    for road, values in zip(roads, got, strict=True):
        want = road.derivatives(x, (0, 1), release=True)
        for a, b in zip(values, want, strict=True):
            assert a.shape == x.shape and np.array_equal(a, b)


def test_the_carrier_table_of_a_local_grid_equals_the_exponential():
    # on a local grid the kernel takes exp(i k0 x) from its value at the cell's left grid
    # point times a Taylor series in the cell (|k0 dx| <= 0.01); the same Hermite
    # interpolation with numpy's exp must agree to round-off (1e-12 of the amplitude: the
    # series' truncation is < 2e-18, the rest is the order of operations)
    road = db.RoadProfile.iso8608("C", seed=4)
    surf = road._surface
    x = np.linspace(-1.0, 31.0, 3001)
    origin, points = surf.local_window(x)
    assert abs(surf.k0 * surf.dx) <= 0.01  # the table applies
    g = surf.local_grids(origin, points, 3)
    u = (x - origin) / surf.dx
    i0 = np.floor(u).astype(int)
    t = u - i0
    h = [(1 + 2 * t) * (1 - t) ** 2, surf.dx * t * (1 - t) ** 2, t * t * (3 - 2 * t),
         surf.dx * t * t * (t - 1)]

    def hermite(p):
        return h[0] * g[p][i0] + h[1] * g[p + 1][i0] + h[2] * g[p][i0 + 1] + h[3] * g[p + 1][i0 + 1]

    ph = np.exp(1j * surf.k0 * x)
    want = [(ph * hermite(0)).real, (ph * (1j * surf.k0 * hermite(0) + hermite(1))).real]
    got = road.derivatives(x, (0, 1))
    for a, b in zip(got, want, strict=True):
        assert np.max(np.abs(a - b)) < 1e-12 * np.max(np.abs(b))


def test_profiles_of_one_spectrum_share_read_only_amplitudes():
    # the bin centres and amplitudes depend on the class, band, dn and waviness only:
    # computed once and shared, read-only so that no profile can alter another
    a, b = (db.RoadProfile.iso8608("C", seed=s).harmonics for s in (1, 2))
    assert a.amplitude is b.amplitude and not np.array_equal(a.phase, b.phase)
    with pytest.raises(ValueError):
        a.amplitude[0] = 0.0
    other = db.RoadProfile.iso8608("B", seed=1).harmonics
    assert other.amplitude is not a.amplitude
    assert_allclose(other.amplitude, a.amplitude / 2.0, rtol=1e-12)  # G_d ratio 1/4
