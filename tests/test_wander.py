"""Wheel paths across the lane (issue 18, item 1): the isotropic surface's coherence against
its defining integral, the lines drawn beside a profile against that coherence and the
profile's spectrum, and a campaign's passes on their own lines."""

import numpy as np
import pytest
from scipy.integrate import quad

import driveby as db
from driveby.campaign import Campaign, Distribution, Wander, averaged_spectrum, run_campaign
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


def test_averaging_by_frequency_lowers_the_noise_as_one_over_root_n(paper_bridge, case1_vehicle):
    # smooth deck, one speed: every pass the same crossing, its sensor noise apart. In
    # 70-90 Hz (between modes 4 and 5, the car's response negligible) the averaged power is
    # noise: the mean of N chi-squared(2) periodograms, whose spread / mean is 1/sqrt(N).
    # Bins 2/T apart (Hann: nearly independent), 30 of them: the spread is estimated to
    # ~15 %; bound 35 % (measured within 5 % for N = 4 and 64 on this seed)
    for n in (4, 64):
        c = Campaign(paper_bridge, case1_vehicle, db.RoadProfile.smooth(), n,
                     Distribution.fixed(10.0, "speed"), sensor=db.Sensor(200.0, noise_rms=0.01))
        s = averaged_spectrum(c, seed=1)
        sel = (s.frequency > 70) & (s.frequency < 90)
        p = s.power[sel][::16]
        assert p.size >= 25
        assert abs(np.std(p) / np.mean(p) * np.sqrt(n) - 1) < 0.35


def test_averaging_by_frequency_keeps_the_bridge_where_by_position_loses_it(paper_bridge,
                                                                            case1_vehicle):
    # pairs of cars 3 m apart over ISO A at speeds N(10, 2) m/s: averaged by frequency the
    # bridge's peak stays at the coupled frequency (within 1.5 %, the record's resolution
    # 1/T = 0.33 Hz read to an eighth); the pooled per-pass estimates drift with the
    # spread of speeds (the pair's spacing factor) and synchronous averaging by position
    # drifts the bridge's phase apart (measured: no peak in the window)
    road = db.RoadProfile.iso8608("A", seed=1)
    options = {"start": "approach", "approach_length": 10.0}
    c = Campaign(paper_bridge, case1_vehicle, road, 50, Distribution.normal(10.0, 2.0, "speed"),
                 sensor=db.Sensor(200.0, noise_rms=0.01), options=options, speed_step=0.25,
                 method="pair", spacing=3.0)
    runs: dict = {}
    by_f = averaged_spectrum(c, seed=1, runs=runs)
    by_x = averaged_spectrum(c, seed=1, by="position", runs=runs)
    smooth = Campaign(paper_bridge, case1_vehicle, db.RoadProfile.smooth(), 10,
                      Distribution.fixed(10.0, "speed"), sensor=db.Sensor(200.0, noise_rms=0.01),
                      options=options, method="pair", spacing=3.0)
    coupled = averaged_spectrum(smooth, seed=1).peaks[0]
    assert by_f.peaks[0] == pytest.approx(coupled, rel=0.015)
    assert not abs(by_x.peaks[0] / coupled - 1) < 0.015  # NaN or elsewhere
    pooled = run_campaign(c, seed=1, runs=runs).pooled[0]
    assert abs(pooled / coupled - 1) > abs(by_f.peaks[0] / coupled - 1)


def test_passes_on_their_own_lines_are_integrated_as_one_batch(paper_bridge, case1_vehicle,
                                                              monkeypatch):
    # the runs that differ only in their wheel path go through one simulate_passes; the
    # same frequencies as one simulate per run, to the kernels' round-off (measured 4e-12
    # Hz; bound 1e-8 Hz, far below the resolution 1/T = 0.33 Hz)
    import driveby.campaign._run as run
    import driveby.campaign._runs as runs

    road = db.RoadProfile.iso8608("A", seed=1, dn=0.01)
    c = Campaign(paper_bridge, case1_vehicle, road, 12, Distribution.fixed(10.0, "speed"),
                 sensor=db.Sensor(200.0, noise_rms=0.01), method="pair", spacing=3.0,
                 wander=Wander(Distribution.normal(0.0, 0.2, "offset"), step=0.1, seed=2))
    calls = []
    batch = runs._run_passes

    def counted(*args, **kw):
        calls.append(len(args[2]))  # the (speed, factor, road) columns
        return batch(*args, **kw)

    monkeypatch.setattr(runs, "_run_passes", counted)
    together = run_campaign(c, seed=3)
    assert calls and calls[0] == np.unique(together.offset).size > 1
    monkeypatch.setattr(run, "_batch_runs", lambda *args: None)  # one run each
    apart = run_campaign(c, seed=3)
    np.testing.assert_allclose(together.frequencies, apart.frequencies, rtol=0, atol=1e-8)
