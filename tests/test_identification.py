"""Identification on synthetic records of known content, and on the paper's Case 1."""

import numpy as np
import pytest
from scipy.stats import binom

import driveby as db
from driveby.analysis._identification import threshold_db
from driveby.validation import InputError

T_REC, DT = 15.0, 1e-3


def _record(lines, noise_rms, seed):
    t = np.arange(0.0, T_REC, DT)
    rng = np.random.default_rng(seed)
    a = sum(amp * np.cos(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi)) for f, amp in lines)
    return t, a + rng.normal(0.0, noise_rms, t.size)


def test_planted_frequencies_are_found_within_the_resolution():
    # SNR: each line of amplitude 0.02 in white noise of rms 0.1; in a 15 s, 1 kHz record
    # the noise per resolution cell is ~0.1 * sqrt(2 / 15000) = 1.2e-3 (~24 dB below)
    planted = [3.9, 15.2, 34.6]
    for seed in range(20):
        t, a = _record([(f, 0.02) for f in planted] + [(2.07, 0.1)], 0.1, seed)
        idn = db.identify(t, a, expected=[3.8, 15.3, 34.5], vehicle_frequency=2.07)
        assert np.all(idn.identified)
        assert np.all(np.abs(idn.frequencies - planted) <= idn.resolution)
        assert abs(idn.vehicle_frequency - 2.07) <= idn.resolution
        # blind: the planted lines are the strongest candidates; 2.07 Hz is excluded
        top = np.sort(idn.candidates[:3])
        assert np.all(np.abs(top - planted) <= idn.resolution)
        assert not np.any(np.abs(idn.candidates - 2.07) < idn.resolution)


def test_pure_noise_false_alarms_stay_within_the_stated_probability():
    p_fa, n = 0.05, 300
    records = [_record([], 1.0, 1000 + seed) for seed in range(n)]
    t = records[0][0]
    ids = db.identify_batch(t, [a for _, a in records], speed=2.0, bridge_length=30.0,
                            expected=[3.83, 15.3, 34.5], false_alarm=p_fa)
    per_mode = np.sum([idn.identified for idn in ids], axis=0)
    blind = sum(idn.candidates.size > 0 for idn in ids)
    # binomial: the count must not exceed the 99.9 % quantile of Bin(n, p_fa) (=27 of 300);
    # the threshold is designed conservative (measured ~1-2 % per mode and blind)
    limit = binom.ppf(0.999, n, p_fa)
    assert np.all(per_mode <= limit), per_mode
    assert blind <= limit, blind


def test_threshold_grows_with_cells_and_shrinks_with_probability():
    assert threshold_db(0.01, 10, 30) > threshold_db(0.01, 1, 30)
    assert threshold_db(0.01, 10, 30) > threshold_db(0.1, 10, 30)
    assert threshold_db(0.01, 10, 10) > threshold_db(0.01, 10, 1000)  # noisier floor
    # one cell, exact floor: amplitude ratio t with exp(-t^2 ln 2) = p
    assert threshold_db(0.5, 1) == pytest.approx(10 * np.log10(-np.log(0.5) / np.log(2)))


def test_case1_smooth_road_identifies_three_modes_and_the_vehicle(paper_bridge, case1_vehicle):
    res = db.simulate(paper_bridge, case1_vehicle, 2.0)
    fb = paper_bridge.frequencies(3)
    idn = db.identify(res.time, res.vehicle_acceleration[0], 2.0, 30.0, fb,
                      case1_vehicle.frequency)
    assert np.all(idn.identified)
    # mode 1's shifted pair merges (kind "peak": uncertainty 1/T + v/2L); modes 2 and 3
    # are corrected for the shift
    assert idn.kind[0] == "peak" and idn.kind[2] == "pair midpoint"
    assert np.all(np.abs(idn.frequencies - fb) <= idn.uncertainty)
    assert np.all(np.abs(idn.frequencies[1:] - fb[1:]) <= idn.resolution)
    assert abs(idn.vehicle_frequency - case1_vehicle.frequency) <= idn.resolution
    fam = {p.family for p in idn.peaks}
    assert {"vehicle", "shifted bridge"} <= fam


def test_case1_class_a_paper_value(paper_bridge, case1_vehicle):
    # The paper's class A (0.001e-6, literal reading) over 5 seeds. Modes 1 and 3 are
    # identified in every seed within their uncertainty. Mode 2 stands only ~6-14 dB
    # above the roughness floor and is identified in a minority of seeds (measured 1 of
    # 5): driveby does not confirm "clearly identified" for 15.27 Hz (docs).
    fb = paper_bridge.frequencies(3)
    found2 = 0
    for seed in range(1, 6):
        road = db.RoadProfile.iso8608("A", seed=seed, convention="paper", reading="literal")
        res = db.simulate(paper_bridge, case1_vehicle, 2.0, road=road)
        idn = db.identify(res.time, res.vehicle_acceleration[0], 2.0, 30.0, fb,
                          case1_vehicle.frequency)
        assert idn.identified[0] and idn.identified[2]
        ok = idn.identified
        assert np.all(np.abs(idn.frequencies[ok] - fb[ok]) <= idn.uncertainty[ok])
        assert abs(idn.vehicle_frequency - case1_vehicle.frequency) <= idn.resolution
        assert idn.visibility[1] > 0
        found2 += bool(idn.identified[1])
    assert found2 < 5


def test_sensor_model_record_is_identifiable(paper_bridge, case1_vehicle):
    res = db.simulate(paper_bridge, case1_vehicle, 2.0)
    sensor = db.Sensor(sampling_rate=200.0, noise_rms=2e-5)
    t, a = sensor.record(res.time, res.vehicle_acceleration[0], seed=3)
    assert np.allclose(np.diff(t), 1 / 200.0)
    _, a2 = sensor.record(res.time, res.vehicle_acceleration[0], seed=3)
    assert np.array_equal(a, a2)  # seeded
    idn = db.identify(t, a, 2.0, 30.0, paper_bridge.frequencies(2), case1_vehicle.frequency)
    assert idn.identified[0]  # 1.5e-3 line vs 2e-5 rms noise over 3000 samples
    # the anti-alias filter removes what would alias: a 330 Hz tone (-> 70 Hz at 200 Hz
    # sampling) is attenuated by (330/80)^8 ~ 8e4 by the 4th-order Butterworth at 80 Hz
    tone = np.sin(2 * np.pi * 330.0 * res.time)
    _, a_tone = db.Sensor(sampling_rate=200.0).record(res.time, tone)
    assert np.std(a_tone[200:]) < 0.01
    assert np.std(np.interp(t, res.time, tone)) > 0.5  # what plain sampling would give


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda t, a: (t, np.where(np.arange(t.size) == 50, np.nan, a)), "gap"),
        (lambda t, a: (t ** 1.01, a), "not uniform"),
        (lambda t, a: (t, a[:-3]), "one length"),
        (lambda t, a: (t[:600], a[:600]), "too short"),  # 1/T = 1.7 Hz vs 1.7 Hz apart
    ],
)
def test_bad_records_are_refused(make, match):
    t, a = _record([(3.9, 1.0)], 0.1, 0)
    tt, aa = make(t, a)
    with pytest.raises(db.InputError, match=match):
        db.identify(tt, aa, expected=[3.8, 15.3], vehicle_frequency=2.07)


def test_non_uniform_record_can_be_resampled():
    t, a = _record([(3.9, 1.0)], 0.01, 0)
    jitter = t + np.random.default_rng(1).uniform(-2e-4, 2e-4, t.size)
    idn = db.identify(np.sort(jitter), a, expected=[3.8], resample=True)
    assert idn.identified[0] and abs(idn.frequencies[0] - 3.9) <= idn.resolution


def test_windowed_floor_equals_the_whole_spectrum_mask():
    # the floor looks only at its window's slice; the result must be that of a mask over
    # the whole spectrum (median of |A| within the band, exclusions removed), exactly, for
    # every record of a stack
    from driveby.analysis._detection import HANN_CORRELATION, ZERO_PAD, floor_rows
    from driveby.analysis._spectra import stacked_spectra

    rng = np.random.default_rng(5)
    t = np.arange(0, 12, 0.005)
    f, amps, _ = stacked_spectra(t, rng.normal(size=(3, t.size)), window="hann",
                                 zero_pad=ZERO_PAD)
    for centre, half, exclude in [(3.0, 1.5, [(2.9, 3.1)]), (0.7, 1.5, []),
                                  (40.0, 2.0, [(39.0, 39.5), (40.5, 41.0)])]:
        sel = (np.abs(f - centre) <= half) & (f > 0)
        for lo, hi in exclude:
            sel &= ~((f >= lo) & (f <= hi))
        floors, cells = floor_rows(f, amps, centre, half, exclude)
        for a, floor in zip(amps, floors, strict=True):
            assert floor == float(np.median(a[sel]))
        assert cells == np.count_nonzero(sel) / ZERO_PAD / HANN_CORRELATION


def test_blind_floors_are_medians_on_the_grid_of_independent_cells():
    # the sliding-window floors of all peaks of all records (in any order) against a mask
    # and a median per peak over every ZERO_PAD-th bin (the cells ~1/T apart), written out
    # directly: the same numbers exactly
    from driveby.analysis._detection import HANN_CORRELATION, ZERO_PAD, blind_floors
    from driveby.analysis._spectra import stacked_spectra

    rng = np.random.default_rng(8)
    t = np.arange(0, 10, 0.005)
    f, amps, _ = stacked_spectra(t, rng.normal(size=(2, t.size)), window="hann",
                                 zero_pad=ZERO_PAD)
    idx = np.tile(np.arange(3, f.size - 3, 37), 2)
    rows = np.repeat([0, 1], idx.size // 2)
    shuffle = rng.permutation(idx.size)  # the sliding window sorts them itself
    idx, rows = idx[shuffle], rows[shuffle]
    res, duration = 0.1, 10.0
    veh = [(2.0, 2.2)]
    floors, cells = blind_floors(f, amps, rows, idx, 1.5, 2 * res, duration, veh)
    g = f[::ZERO_PAD]
    for r, i, fl, c in zip(rows, idx, floors, cells, strict=True):
        fi = f[i]
        sel = (np.abs(g - fi) <= 1.5) & (g > 0) & ~((g >= fi - 2 * res) & (g <= fi + 2 * res))
        sel &= ~((g >= 2.0) & (g <= 2.2))
        if np.count_nonzero(sel) < 8:
            assert np.isnan(fl) and c == 0
            continue
        assert fl == float(np.median(amps[r, ::ZERO_PAD][sel]))
        assert c == pytest.approx(np.count_nonzero(sel) * (g[1] - g[0]) * duration
                                  / HANN_CORRELATION, rel=1e-12)


def test_a_batch_equals_one_record_at_a_time():
    # identify_batch stacks the records (one FFT, array windows and floors); each result
    # must be identify's for that record, bit for bit
    t = np.arange(0, 15, 0.005)
    rng = np.random.default_rng(3)
    recs = [np.sin(2 * np.pi * 3.9 * t) + s * rng.normal(size=t.size)
            + 0.3 * np.sin(2 * np.pi * 2.07 * t) for s in (0.05, 0.5, 2.0, 0.0)]
    batch = db.identify_batch(t, recs, 2.0, 30.0, [3.83, 15.3], 2.07, false_alarm=0.05)
    for rec, got in zip(recs, batch, strict=True):
        one = db.identify(t, rec, 2.0, 30.0, [3.83, 15.3], 2.07, false_alarm=0.05)
        for name in ("frequencies", "peak_frequencies", "visibility", "threshold",
                     "identified", "uncertainty", "candidates", "candidate_visibility"):
            assert np.array_equal(getattr(got, name), getattr(one, name), equal_nan=True), name
        assert got.kind == one.kind and got.peaks == one.peaks
        assert np.array_equal(got.spectrum.amplitude, one.spectrum.amplitude)
        assert got.vehicle_frequency == one.vehicle_frequency


def test_records_each_about_its_own_expected_frequencies():
    # identified_frequencies (a campaign's passes at their temperatures): one FFT call for
    # the stack, each record's windows about its own expected frequencies; each row must
    # be identify's frequencies for that record and its expected (NaN where not
    # identified), bit for bit
    from driveby.analysis._identification import identified_frequencies

    t = np.arange(0, 15, 0.005)
    rng = np.random.default_rng(4)
    truth = (3.75, 3.9, 3.9, 4.0)
    recs = np.stack([np.sin(2 * np.pi * f * t) + s * rng.normal(size=t.size)
                     for f, s in zip(truth, (0.05, 0.5, 50.0, 0.1), strict=True)])
    expected = np.array([[3.7, 15.0], [3.85, 15.4], [3.85, 15.4], [4.05, 16.0]])
    got = identified_frequencies(t, recs, 2.0, 30.0, expected, 2.07)
    for r in range(4):
        one = db.identify(t, recs[r], 2.0, 30.0, expected[r], 2.07)
        assert np.array_equal(got[r], np.where(one.identified, one.frequencies, np.nan),
                              equal_nan=True)
    assert np.isnan(got[2, 0]) and np.all(np.isfinite(got[[0, 1, 3], 0]))  # 50x noise: lost
    with pytest.raises(InputError, match="one row per record"):
        identified_frequencies(t, recs, 2.0, 30.0, expected[:2], 2.07)


def test_batch_names_the_bad_record():
    t = np.arange(0, 5, 0.01)
    a = np.ones((3, t.size))
    a[2, 40] = np.nan
    with pytest.raises(InputError, match="row 2 has NaN or inf at sample 40"):
        db.identify_batch(t, a)
    with pytest.raises(InputError, match="n_records, n_samples"):
        db.identify_batch(t, a[0])


def test_sensor_is_a_causal_butterworth_then_sampling_then_noise():
    # the recorded signal against the three steps written out with scipy directly; the
    # filter design is cached per (order, cut-off, rate), so a second sensor of the same
    # design and one of another cut-off must both still match their own direct computation
    from scipy.signal import butter, sosfilt

    t = np.arange(0, 4, 1e-3)
    a = np.sin(2 * np.pi * 3 * t) + 0.2 * np.sin(2 * np.pi * 180 * t) + 0.5
    for cutoff in (None, 60.0, None):
        sensor = db.Sensor(sampling_rate=250.0, noise_rms=0.01, cutoff=cutoff)
        t2, got = sensor.record(t, a, seed=7)
        sos = butter(4, 100.0 if cutoff is None else cutoff, btype="low", fs=1000.0,
                     output="sos")
        want = np.interp(t2, t, sosfilt(sos, a - a[0]) + a[0])
        want += np.random.default_rng(7).normal(0.0, 0.01, t2.size)
        assert np.array_equal(t2, np.arange(0, t[-1] + 1e-12, 1 / 250.0))
        assert np.allclose(got, want, rtol=0, atol=1e-12)


def test_modes_are_computed_once_and_handed_out_as_copies():
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    first = bridge.modal_analysis(3)
    first.frequencies[0] = 0.0
    first.vertical_shapes[:] = 0.0
    again = bridge.modal_analysis(3)
    assert again.frequencies[0] == pytest.approx(3.8288, rel=1e-4)
    assert np.abs(again.vertical_shapes).max() > 0
    # the first two of three modes equal a two-mode analysis
    assert np.allclose(bridge.modal_analysis(2).frequencies, again.frequencies[:2], rtol=1e-12)


def test_a_batch_larger_than_one_stack_is_identified_in_pieces(monkeypatch):
    # STACK_VALUES bounds the spectra held at once: with room for two records a stack, five
    # records go in three pieces and each result is still identify's for its record
    import driveby.analysis._identification as ident

    t = np.arange(0, 8, 0.005)
    monkeypatch.setattr(ident, "STACK_VALUES", 2 * ident.ZERO_PAD * t.size)
    rng = np.random.default_rng(4)
    recs = [np.sin(2 * np.pi * (3.5 + 0.1 * k) * t) + 0.3 * rng.normal(size=t.size)
            for k in range(5)]
    got = db.identify_batch(t, recs, expected=[3.7])
    assert len(got) == 5
    for rec, g in zip(recs, got, strict=True):
        one = db.identify(t, rec, expected=[3.7])
        assert np.array_equal(g.frequencies, one.frequencies, equal_nan=True)
        assert np.array_equal(g.candidates, one.candidates)


def test_a_resampled_batch_equals_each_record_resampled():
    # jittered stamps whose uniform grid happens to have as many samples as the record
    # (seed 6): the rows must still be interpolated onto it, as identify does for each
    t = np.arange(0, 15, 0.005)
    jittered = np.sort(t + np.random.default_rng(6).uniform(-2e-4, 2e-4, t.size))
    tu, _ = db.analysis._identification.check_record(jittered, np.zeros(t.size), resample=True)
    assert tu.size == t.size  # the case that must not be mistaken for "not resampled"
    rng = np.random.default_rng(2)
    recs = [np.sin(2 * np.pi * f * jittered) + 0.2 * rng.normal(size=t.size) for f in (3.9, 3.7)]
    batch = db.identify_batch(jittered, recs, expected=[3.8], resample=True)
    for rec, got in zip(recs, batch, strict=True):
        one = db.identify(jittered, rec, expected=[3.8], resample=True)
        assert np.array_equal(got.spectrum.amplitude, one.spectrum.amplitude)
        assert np.array_equal(got.frequencies, one.frequencies, equal_nan=True)
