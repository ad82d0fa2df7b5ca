"""Identification methods declared once, and the outcome vocabulary shared by every reader."""

import numpy as np
import pytest

from driveby.analysis import _methods as dm
from driveby.app import report, sweep
from driveby.app.sweep import run as sweep_run
from driveby.app.sweep import storage


def test_the_accepted_band_is_the_coupled_band_widened_by_a_resolution_cell():
    low, high = dm.accepted(15.0, [3.83, 34.46], [3.88, 34.47])  # 1/T = 1/15 Hz
    np.testing.assert_allclose(low, [3.83 - 1 / 15, 34.46 - 1 / 15])
    np.testing.assert_allclose(high, [3.88 + 1 / 15, 34.47 + 1 / 15])


def test_the_band_holds_the_coupled_frequency_at_every_position():
    import driveby as db

    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    car = db.SprungMass(1000.0, 1000.0 * (2 * np.pi * 6.0) ** 2)  # above f_b,1: pulls it down
    low, high = db.analysis.coupled_frequency_band(bridge, [car, car], [0.0, 3.0], 3)
    mean = db.expected_identified_frequencies(bridge, [car, car], [0.0, 3.0], 3)
    x = np.linspace(0.0, 30.0, 41)
    along = db.coupled_frequencies(bridge, [car, car], np.stack([x, x + 3.0]), 3)
    np.testing.assert_array_equal(low, along.min(axis=0))
    np.testing.assert_array_equal(high, along.max(axis=0))
    assert np.all(low < mean) and np.all(mean < high)
    assert high[0] == pytest.approx(3.829, abs=0.02) and low[0] < 3.6  # ends bare, dips


@pytest.mark.parametrize("available, detected, f, want", [
    (False, False, np.nan, "unavailable"), (True, False, np.nan, "hidden"),
    (True, True, 3.95, "identified"), (True, True, 3.80, "identified"),
    (True, True, 4.73, "misidentified"), (True, True, 3.0, "misidentified")])
def test_outcome(available, detected, f, want):
    assert dm.outcome(available, detected, f, 3.8, 4.0) == want


def _sine_point(freqs):
    """A sweep point whose single-vehicle record is a sum of sines (Hz) in light noise."""
    spec = sweep.parse_spec({"bridge": {"n_elements": 10}, "grid": {"speed": [10.0]}})
    point = spec.points()[0]
    bridge = sweep.spec.base_bridge(spec, point)
    car = sweep.spec.point_vehicle(spec, point)
    t = np.arange(0, 3.0, 0.005)  # 30 m at 10 m/s
    rng = np.random.default_rng(4)
    a = sum(np.sin(2 * np.pi * f * t) for f in freqs) + 1e-3 * rng.standard_normal(t.size)
    # per mode: the average over the crossing, the lowest and highest values during it
    coupled = np.array([[3.9, 15.4, 34.5], [3.85, 15.38, 34.49], [3.95, 15.42, 34.51]])
    records = {m.name: (t, a) for m in dm.methods()}
    measured = sweep_run._Measured(point, {"point": 0}, records,
                                   {m.name: coupled for m in dm.methods()})
    return spec, bridge, car, measured


def test_a_detection_off_the_coupled_frequency_is_a_misidentification():
    # 10 m/s, 3 s on the bridge: the search window is v/(2L) + 2/T = 0.83 Hz wide each
    # side, the accepted band the coupled one widened by 1/T = 0.33 Hz. Mode 1: a strong
    # line 0.6 Hz above the coupled 3.9 Hz (where a driving harmonic sits): detected, but
    # misidentified; mode 2: on the coupled 15.4 Hz: identified; mode 3: nothing near
    # 34.5 Hz: hidden
    spec, bridge, car, m = _sine_point([3.9 + 0.6, 15.4])
    (row,) = sweep_run._identify_rows(spec, bridge, car, [m])
    single = dm.methods()[0]
    assert row[single.column("outcome", 1)] == "misidentified"
    assert row[single.column("identified", 1)] == 0 and row[single.column("detected", 1)] == 1
    # the peak of a 3 s record is located to a fraction of 1/T
    assert row[single.column("coupled_error", 1)] == pytest.approx(0.6, abs=0.1)
    assert row[single.column("outcome", 2)] == "identified"
    assert row[single.column("outcome", 3)] == "hidden"
    assert row[single.column("accepted_high", 1)] == pytest.approx(3.95 + 1 / 3, rel=0.01)


def _doubled(crossing):
    t, a, x = crossing.single
    on = (x >= 0) & (x <= crossing.bridge_length)
    return t[on], 2.0 * a[on]


@pytest.fixture
def toy():
    method = dm.register(dm.Method("toy", "toy method", "the body acceleration, doubled",
                                   "single", _doubled))
    yield method
    dm.unregister("toy")


def test_a_registered_method_reaches_the_rows_and_the_report(tmp_path, toy):
    spec = sweep.parse_spec({"bridge": {"n_elements": 10},
                             "grid": {"speed": [4.0], "seed": [1, 2], "road_class": ["A"]}})
    rows = sweep.evaluate_points(spec, spec.points())
    for col in toy.columns(spec.n_modes):
        assert col.name in rows[0], col.name
    single = dm.methods()[0]
    for r in rows:  # doubling a record changes no frequency and no visibility
        assert r[toy.column("outcome", 1)] == r[single.column("outcome", 1)]
        assert r[toy.column("visibility", 1)] == pytest.approx(r[single.column("visibility", 1)],
                                                               abs=1e-9)
    d = tmp_path / "runs"
    d.mkdir()
    storage.write_part(d, rows, 0, sweep=storage.mark_sweep(d, spec))
    page = report.write_report(d).read_text()
    assert "toy method" in page and "the body acceleration, doubled" in page
    assert page.count("toy method: P(") == 0  # titles are drawn into the figures, not text
    with pytest.raises(sweep_run.InputError, match="new identifier"):
        dm.register(dm.Method("toy", "again", "", "single", _doubled))


def test_a_method_declares_its_own_prediction_and_is_judged_against_it():
    # a method that expects the bridge 5 % below its coupled frequency (say, it reads it
    # through a softer path): the sweep's accepted band is its prediction's, not the
    # vehicle's; the built-in methods keep the coupled prediction of their own vehicles
    import driveby as db

    def softer(bridge, vehicles, offsets, n):
        mean, low, high = dm.methods()[0].prediction(bridge, vehicles, offsets, n)
        return 0.95 * mean, 0.95 * low, 0.95 * high

    method = dm.register(dm.Method("softer", "softer", "the body acceleration", "single",
                                   dm.methods()[0].record, predict=softer))
    try:
        spec = sweep.parse_spec({"bridge": {"n_elements": 10},
                                 "grid": {"speed": [4.0], "road_class": ["A"]}})
        point = spec.points()[0]
        (row,) = sweep.evaluate_points(spec, [point])
        single = dm.methods()[0]
        b, car = sweep.spec.base_bridge(spec, point), sweep.spec.point_vehicle(spec, point)
        _, low, high = single.prediction(b, [car], [0.0], spec.n_modes)
        for k in range(spec.n_modes):  # the same record, so the same widening 1/T
            cell = row[single.column("accepted_high", k + 1)] - high[k]
            assert cell == pytest.approx(low[k] - row[single.column("accepted_low", k + 1)])
            assert row[method.column("accepted_high", k + 1)] == pytest.approx(
                0.95 * high[k] + cell, rel=1e-12)
            assert row[method.column("accepted_low", k + 1)] == pytest.approx(
                0.95 * low[k] - cell, rel=1e-12)
        bridge = db.presets.paper_bridge(10)
        car = db.presets.case1_vehicle()
        own = dm.methods()[1].prediction(bridge, [car, car, car], [0.0, 5.0, 10.0], 2)
        pair = db.analysis.coupled_crossing(bridge, [car, car], [0.0, 5.0], 2)
        np.testing.assert_array_equal(own, [pair.mean, pair.low, pair.high])
        # a prediction of the wrong shape, or one that fails, is named
        bad = dm.Method("bad", "bad", "", "single", _doubled, predict=lambda *a: (1.0, 2.0))
        with pytest.raises(db.InputError, match="'bad': predict must return"):
            bad.prediction(bridge, [car], [0.0], 2)
        boom = dm.Method("boom", "boom", "", "single", _doubled,
                         predict=lambda *a: 1 / 0)
        with pytest.raises(db.InputError, match="'boom': its prediction failed: division"):
            boom.prediction(bridge, [car], [0.0], 2)
        with pytest.raises(db.InputError, match="reads 2 connected vehicles; the convoy has 1"):
            dm.methods()[1].prediction(bridge, [car], [0.0], 2)
    finally:
        dm.unregister("softer")


def test_a_trucks_record_lasts_until_its_rear_axle_leaves():
    # one definition of "on the bridge" for every reader: front contact at 0 to rear
    # contact at L; a 12.8 m truck's record on a 30 m bridge spans 42.8 m of front travel
    import driveby as db

    truck = db.Truck.preset("vbi2d-2A3-A01")
    x = np.linspace(-10.0, 60.0, 7001)  # front contact, 1 cm apart
    t = x / 10.0
    crossing = dm.Measurement((t, np.sin(t), x), None, truck, 30.0)
    tt, _ = dm.methods()[0].record(crossing)
    front = tt * 10.0
    assert front[0] == pytest.approx(0.0, abs=1e-9)
    assert front[-1] == pytest.approx(30.0 + truck.length, abs=0.01)  # one sample spacing
    res_rule = db.model.vehicle_on_bridge(x, x - truck.length, 30.0)
    assert res_rule.sum() == tt.size


def test_a_sweeps_identity_holds_its_instrument_and_its_methods(toy):
    # two sweeps that differ only in their [sensor] are two sweeps (a resume of one into
    # the other's directory is refused); a method registered beside the built-ins (a
    # plugin) is part of the identity, whose rows carry its columns; a sweep.json so
    # written reads back
    import json

    base = {"bridge": {"n_elements": 10}, "grid": {"speed": [4.0]}}
    quiet = sweep.parse_spec(base)
    noisy = sweep.parse_spec(base | {"sensor": {"sampling_rate": 200.0, "noise_rms": 0.01}})
    assert sweep.spec_json(quiet) != sweep.spec_json(noisy)
    assert json.loads(sweep.spec_json(noisy))["sensor"]["noise_rms"] == 0.01
    with_toy = json.loads(sweep.spec_json(quiet))
    assert with_toy["methods"] == ["single", "pair", "contact", "toy"]
    assert len(sweep.parse_spec(with_toy).points()) == 1
    dm.unregister("toy")
    assert "methods" not in json.loads(sweep.spec_json(quiet))  # the built-ins: 0.1's id


def test_every_record_an_estimator_reads_is_declared():
    # an estimator reads a method's record or a declared sensor array's (several sensors
    # at one instant); the sweep drives as many connected vehicles as the arrays it needs
    from driveby.analysis import estimators, sensor_arrays

    declared = {m.name for m in dm.methods()} | {a.name for a in sensor_arrays()}
    assert {e.record for e in estimators()} <= declared
    assert {a.name: a.vehicles for a in sensor_arrays()} == {"sensors": 2, "residuals": 3}
    spec = sweep.parse_spec({"bridge": {"n_elements": 10}, "grid": {"speed": [4.0]},
                             "run": {"estimators": ["shape_residuals"]}})
    assert sweep_run._connected(spec) == 3
    assert sweep_run._connected(sweep.parse_spec({"grid": {"speed": [4.0]}})) == 2
