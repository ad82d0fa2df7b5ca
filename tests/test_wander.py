"""Wheel paths across the lane (issue 18, item 1): the isotropic surface's coherence against
its defining integral, the lines drawn beside a profile against that coherence and the
profile's spectrum, and a campaign's passes on their own lines."""

import numpy as np
import pytest
from scipy.integrate import quad

import driveby as db
from driveby.campaign import Campaign, Distribution, Wander, run_campaign
from driveby.model import isotropic_coherence, wheel_paths
from driveby.validation import InputError


@pytest.mark.parametrize("w", [2.0, 2.5])
@pytest.mark.parametrize("n, b", [(0.05, 1.0), (0.2, 0.3), (1.0, 0.2), (3.0, 0.1)])
def test_the_coherence_is_the_isotropic_spectrums_cross_integral(w, n, b):
    # the second method: the isotropic two-dimensional spectrum kappa^-(w+1) integrated
    # across the lane, with and without the lateral cosine (quadrature to ~1e-10)
    def s2(m):
        return (n * n + m * m) ** (-(w + 1) / 2)

    cross = quad(s2, 0, np.inf, weight="cos", wvar=2 * np.pi * b)[0]
    auto = quad(s2, 0, np.inf)[0]
    assert isotropic_coherence(2 * np.pi * n, b, w) == pytest.approx(cross / auto, rel=1e-8)


def test_wheel_paths_have_the_roads_spectrum_and_the_coherence_of_their_distance():
    # 300 surfaces beside one reference line; for each harmonic the lines' complex
    # amplitudes c = d exp(i theta). Over the seeds E[c_a conj(c_b)] / d^2 is the coherence
    # of their distance and E|c|^2 / d^2 is 1. Averaged over groups of 20 harmonics, each
    # estimate's standard error is < 1 / sqrt(300 x 20) = 0.013: bound 0.05 (4 errors).
    road = db.RoadProfile.iso8608("B", seed=1, dn=0.01)
    k, d = road.harmonics.wavenumber, road.harmonics.amplitude
    y = [0.0, 0.2, 0.5]
    amp = []
    for s in range(300):
        lines = wheel_paths(road, y, seed=s)
        assert lines[0] is road
        amp.append([ln.harmonics.amplitude * np.exp(1j * ln.harmonics.phase) for ln in lines])
    c = np.array(amp)  # (seeds, lines, harmonics)
    groups = np.arange(k.size) // 20
    for a, b in ((0, 1), (0, 2), (1, 2)):
        est = np.mean(np.real(c[:, a] * np.conj(c[:, b])), axis=0) / d**2
        want = isotropic_coherence(k, abs(y[a] - y[b]))
        for g in np.unique(groups):
            sel = groups == g
            assert abs(np.mean(est[sel]) - np.mean(want[sel])) < 0.05
    power = np.mean(np.abs(c[:, 1:]) ** 2, axis=0) / d**2
    for g in np.unique(groups):
        assert np.all(np.abs(np.mean(power[:, groups == g], axis=1) - 1) < 0.1)  # chi^2: 2x
    # long waves are shared across the lane, short ones are not
    near = wheel_paths(road, [0.1], seed=0)[0]
    x = np.linspace(0, 30, 3001)
    assert np.corrcoef(near.elevation(x), road.elevation(x))[0, 1] > 0.9


def test_wheel_paths_refuse_what_has_no_surface_model_and_keep_the_smooth_road():
    smooth = db.RoadProfile.smooth()
    assert all(r is smooth for r in wheel_paths(smooth, [0.1, -0.2]))
    sampled = db.RoadProfile.from_samples([0.0, 10.0, 40.0], [0.0, 0.01, 0.0])
    with pytest.raises(InputError, match="harmonic profile"):
        wheel_paths(sampled, [0.1])
    with pytest.raises(InputError, match="wander `offset` must be a Distribution"):
        Wander(0.2)
    with pytest.raises(InputError, match="wander step"):
        Wander(Distribution.normal(0.0, 0.2, "offset"), step=0.0)


def test_a_campaigns_passes_drive_their_own_lines(paper_bridge, case1_vehicle):
    road = db.RoadProfile.iso8608("A", seed=1, dn=0.01)

    def campaign(wander):
        return Campaign(paper_bridge, case1_vehicle, road, 8, Distribution.fixed(10.0, "speed"),
                        sensor=db.Sensor(200.0, noise_rms=0.01), wander=wander)

    wander = Wander(Distribution.normal(0.0, 0.2, "offset"), step=0.1, seed=3)
    a, b = run_campaign(campaign(wander), seed=5), run_campaign(campaign(wander), seed=5)
    np.testing.assert_array_equal(a.frequencies, b.frequencies)
    assert np.all(np.isin(np.round(a.offset / 0.1), np.round(wander.grid / 0.1)))
    assert np.unique(a.offset).size > 1
    still = run_campaign(campaign(Wander(Distribution.fixed(0.0, "offset"))), seed=5)
    plain = run_campaign(campaign(None), seed=5)
    np.testing.assert_array_equal(still.frequencies, plain.frequencies)
