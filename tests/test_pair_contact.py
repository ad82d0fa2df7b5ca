"""Two-vehicle subtraction, spacing factor, contact-point response, separate sources."""

import warnings

import numpy as np
import pytest

import driveby as db

V = 2.0


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.PairWarning)
        return fn(*args, **kwargs)


# ------------------------------------------------------------------ synchronisation
def test_synchronisation_by_position_cancels_a_function_of_position():
    # both records are g(x(t)); the speed varies, so a time shift by s/v would not align
    def g(x):
        return np.sin(2.1 * x) + 0.3 * np.cos(7.3 * x + 1.0)

    t = np.arange(0.0, 10.0, 1e-3)
    xr = 1.0 * t + 0.1 * t**2
    xf = xr + 5.0
    pair = db.subtract_records(t, xr, g(xr), t, xf, g(xf))
    assert pair.position[0] == pytest.approx(5.0, abs=0.01)  # the common window
    # cubic interpolation at 1 ms: error ~ (k v dt)^4 / 384, tiny against 1
    assert np.max(np.abs(pair.acceleration)) < 1e-6
    assert np.max(np.abs(pair.front_time - np.interp(pair.position, xf, t))) < 1e-6


def test_records_without_common_positions_are_refused():
    t = np.arange(0.0, 1.0, 0.01)
    with pytest.raises(db.InputError, match="no common positions"):
        db.subtract_records(t, t, t, t, t + 5.0, t)
    with pytest.raises(db.InputError, match="differ in length"):
        db.subtract_records(t, t, t[:-1], t, t, t)


def test_identical_vehicles_on_a_rigid_rough_bridge_cancel_the_roughness(paper_bridge):
    car = db.SprungMass(1000.0, 170e3, 1e3)
    road = db.RoadProfile.iso8608("C", seed=2, convention="paper", reading="literal")
    res = db.simulate(paper_bridge, [car, car], V, offsets=[0.0, 3.0], road=road,
                      rigid_bridge=True)
    pair = db.subtract_pair(res)
    single = db.amplitude_spectrum(pair.time, pair.rear, window="hann")
    sub = db.amplitude_spectrum(pair.time, pair.acceleration, window="hann")
    band = (single.frequency > 5.0) & (single.frequency < 30.0)
    # away from f_v (free vibrations do not cancel), the roughness drops by > 40 dB
    ratio = np.median(sub.amplitude[band]) / np.median(single.amplitude[band])
    assert ratio < 1e-2


def test_frequency_mismatch_and_spacing_nulls_warn(paper_bridge):
    a, b = db.SprungMass(1000.0, 170e3), db.SprungMass(1000.0, 200e3)
    res = db.simulate(paper_bridge, [a, b], V, offsets=[0.0, 12.0])
    with pytest.warns(db.PairWarning) as rec:
        db.subtract_pair(res)
    text = " ".join(str(w.message) for w in rec)
    assert "frequencies differ" in text and "mode 1" in text  # s = 12 m: factor 0.17


def test_spacing_factor_values_and_recommendation(paper_bridge):
    fb = paper_bridge.frequencies(3)
    # docs/verification.md
    assert db.spacing_factor(fb[0], 3.0, V) == pytest.approx(1.44, abs=0.01)
    assert db.spacing_factor(fb[1], 3.0, V) == pytest.approx(0.17, abs=0.01)
    assert db.spacing_factor(fb[0], 12.0, V) == pytest.approx(0.17, abs=0.01)
    best, worst = db.recommend_spacings(fb, V)
    assert worst[0] > 1.0  # some spacing keeps all three modes above the single vehicle
    assert np.all(db.spacing_factor(fb, best[0], V) >= worst[0] - 1e-12)
    assert np.all(np.diff(worst) <= 1e-12)


# ------------------------------------------------------------------ the paper's examples
def _visibility_gain(bridge, cars, road_class, seeds, spacing=3.0):
    fb = bridge.frequencies(3)
    out = []
    for seed in seeds:
        road = db.RoadProfile.iso8608(road_class, seed=seed, convention="paper", reading="literal")
        res = db.simulate(bridge, cars, V, offsets=[0.0, spacing], road=road)
        pair = _quiet(db.subtract_pair, res)
        on = res.on_bridge(0)
        single = db.identify(res.time[on], res.vehicle_acceleration[0][on], V, 30.0, fb, 2.075)
        sub = db.identify(pair.time, pair.acceleration, V, 30.0, fb, 2.075)
        out.append((single, sub))
    return out


@pytest.mark.parametrize("example, front", [("2", db.SprungMass(1000.0, 170e3)),
                                            ("3", db.SprungMass(100.0, 17e3))])
def test_examples_2_and_3_subtraction_raises_first_mode_visibility(paper_bridge, example, front):
    # class C, s = 3 m, start "on-bridge", 10 seeds. Measured: raised in 10 of 10 for
    # both; the subtracted record identifies all three modes in 10 of 10.
    runs = _visibility_gain(paper_bridge, [db.SprungMass(1000.0, 170e3), front], "C", range(1, 11))
    raised = sum(sub.visibility[0] > single.visibility[0] for single, sub in runs)
    assert raised >= 8
    assert sum(bool(sub.identified[0]) for _, sub in runs) >= 8


def test_example4_spacings_give_the_first_mode(paper_bridge):
    # class A, s = 3..15 m. The subtracted record spans (L - s) / v; its first-mode peak
    # (a merged shifted pair) must lie within its uncertainty 1/T + v/(2L) of Eq. (13).
    car = db.SprungMass(1000.0, 170e3)
    road = db.RoadProfile.iso8608("A", seed=1, convention="paper", reading="literal")
    f1 = paper_bridge.frequencies(1)[0]
    for s in (3.0, 6.0, 9.0, 12.0, 15.0):
        res = db.simulate(paper_bridge, [car, car], V, offsets=[0.0, s], road=road)
        pair = _quiet(db.subtract_pair, res)
        assert pair.time[-1] - pair.time[0] == pytest.approx((30.0 - s) / V, abs=2 * res.dt)
        idn = db.identify(pair.time, pair.acceleration, V, 30.0, paper_bridge.frequencies(3),
                          2.075)
        assert idn.identified[0], s
        assert abs(idn.frequencies[0] - f1) <= idn.uncertainty[0], s


# ------------------------------------------------------------------ contact point
def _lowpass(t, y, cutoff):
    from driveby.analysis._contact_point import lowpass_taper

    n = y.size
    spec = np.fft.rfft(y - y.mean(), 2 * n)
    f = np.fft.rfftfreq(2 * n, t[1] - t[0])
    return np.fft.irfft(spec * lowpass_taper(f, cutoff), 2 * n)[:n] + y.mean()


def test_contact_point_response_removes_the_vehicle_frequency(paper_bridge):
    car = db.SprungMass(1000.0, 170e3, 500.0)
    res = db.simulate(paper_bridge, car, V)
    acc_c = db.contact_point_acceleration(res.time, res.vehicle_acceleration[0], car, cutoff=50.0)
    # the ground truth through the same 50 Hz low-pass (it holds the FE's curvature jumps
    # at the nodes, v^2 w'', and unresolved high modes)
    truth = _lowpass(res.time, res.contact_acceleration[0], 50.0)
    inner = slice(500, -500)  # FFT filtering: ends affected by the record's edges
    err = np.max(np.abs(acc_c[inner] - truth[inner])) / np.max(np.abs(truth[inner]))
    assert err < 0.05
    body = db.amplitude_spectrum(res.time, res.vehicle_acceleration[0], window="hann")
    cont = db.amplitude_spectrum(res.time, acc_c, window="hann")
    fv = car.frequency
    # the vehicle line drops by > 20 dB relative to the first bridge line
    ratio_body = body.peak(fv - 0.2, fv + 0.2)[1] / body.peak(3.6, 4.1)[1]
    ratio_cont = cont.peak(fv - 0.2, fv + 0.2)[1] / cont.peak(3.6, 4.1)[1]
    assert ratio_cont < 0.1 * ratio_body
    idn = db.identify(res.time, acc_c, V, 30.0, paper_bridge.frequencies(3))
    assert np.all(idn.identified)


def test_quarter_car_contact_point_needs_the_axle(paper_bridge):
    qc = db.QuarterCar(1000.0, 100.0, 170e3, 2e3, 1e6, 100.0)
    road = db.RoadProfile.iso8608("B", seed=1)
    res = db.simulate(paper_bridge, qc, V, road=road)
    veh = res.vehicle(0)
    acc_c = db.contact_point_acceleration(res.time, veh.acceleration[0], qc,
                                          axle_acceleration=veh.acceleration[1], cutoff=50.0)
    truth = _lowpass(res.time, res.contact_acceleration[0], 50.0)
    inner = slice(500, -500)
    assert np.max(np.abs(acc_c[inner] - truth[inner])) < 0.05 * np.max(np.abs(truth[inner]))
    with pytest.raises(db.InputError, match="axle_acceleration"):
        db.contact_point_acceleration(res.time, veh.acceleration[0], qc)


def test_pair_of_contact_responses(paper_bridge):
    car = db.SprungMass(1000.0, 170e3)
    road = db.RoadProfile.iso8608("C", seed=3, convention="paper", reading="literal")
    res = db.simulate(paper_bridge, [car, car], V, offsets=[0.0, 3.0], road=road)
    pair = _quiet(db.subtract_pair, res, response="contact")
    body = _quiet(db.subtract_pair, res)
    assert pair.time.size == body.time.size
    spec = db.amplitude_spectrum(pair.time, pair.acceleration, window="hann")
    bspec = db.amplitude_spectrum(body.time, body.acceleration, window="hann")
    # the subtracted contact response carries no vehicle-frequency free vibration
    assert spec.peak(1.9, 2.2)[1] < 0.2 * bspec.peak(1.9, 2.2)[1]


# ------------------------------------------------------------------ Section 5
def test_separate_sources_roughness_dominates(paper_bridge, case1_vehicle):
    road = db.RoadProfile.iso8608("C", seed=1, convention="paper", reading="literal")
    sep = db.separate_sources(paper_bridge, case1_vehicle, V, road)
    assert sep.road_only.rigid_bridge and sep.bridge_only.road.is_smooth
    assert sep.road_only.dt == sep.bridge_only.dt
    # Fig. 5: the vehicle is excited far more by the roughness than by the bridge
    big = np.max(np.abs(sep.road_only.vehicle_acceleration))
    small = np.max(np.abs(sep.bridge_only.vehicle_acceleration))
    assert big > 20 * small
