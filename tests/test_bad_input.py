"""Inputs never silently ignored, never a traceback: scenario keys, records, the API.

Each case here was a defect found by trying driveby as a careless user would; the table in
docs/command-line.md lists what is refused and with what message.
"""

import numpy as np
import pytest

import driveby as db
from driveby.app import cli
from driveby.app.scenario import parse_scenario

TINY_BRIDGE = {"length": 10.0, "n_elements": 5}


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


# ------------------------------------------------------------------ scenario keys
def test_road_type_is_inferred_from_iso_keys():
    sc = parse_scenario({"bridge": TINY_BRIDGE, "road": {"class": "C", "seed": 3}})
    assert not sc.road.is_smooth and "class C" in sc.road.description
    ref = db.RoadProfile.iso8608("C", seed=3)
    x = np.linspace(0.0, 10.0, 7)
    np.testing.assert_array_equal(sc.road.elevation(x), ref.elevation(x))


def test_spans_alone_mean_a_continuous_bridge():
    sc = parse_scenario({"bridge": {"spans": [12.0, 12.0], "elements_per_span": 4}})
    np.testing.assert_allclose(sc.bridge.spans, [12.0, 12.0])


@pytest.mark.parametrize("data, match", [
    ({"bridge": {"type": "continuous", "spans": [12.0, 12.0], "length": 30.0}},
     "length: has no effect"),
    ({"bridge": {"spans": [12.0, 12.0], "length": 30.0}}, "both length and spans"),
    ({"bridge": {"type": "simply_supported", "spans": [12.0]}}, "spans: has no effect"),
    ({"bridge": {"spans": ["a", 12.0]}}, "spans must be a non-empty list of numbers"),
    ({"road": {"type": "smooth", "class": "B"}}, "class: has no effect"),
    ({"road": {"type": "iso8608", "file": "p.csv"}}, "file: has no effect"),
    ({"road": {"class": "B", "file": "p.csv"}}, "give type"),
    ({"road": {"tyre_envelope": 0.2}}, "tyre_envelope: has no effect"),
    ({"road": {"class": "B", "seed": -1}}, "seed"),
    ({"vehicles": [{"type": "quarter_car", "body_mass": 1000.0}]}, "needs axle_mass"),
    ({"vehicles": [{"type": "half_car", "body_mass": 1000.0}]}, "needs pitch_inertia"),
    ({"motion": {"approach_length": 5.0}}, "apply to start='approach' only"),
])
def test_keys_without_effect_or_missing_are_named(data, match):
    with pytest.raises(db.InputError, match=match):
        parse_scenario(data)


def test_binary_scenario_and_record_files_are_one_line_errors(tmp_path, capsys):
    f = tmp_path / "case.toml"
    f.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00binary")
    assert cli.main(["simulate", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "UTF-8" in _one_line(capsys)
    r = tmp_path / "rec.csv"
    r.write_bytes(b"time,acceleration\n\xff\xfe\x00\x01")
    assert cli.main(["identify", str(r), "--bridge-length", "30", "--speed", "2"]) == 2
    assert "UTF-8" in _one_line(capsys)


# ------------------------------------------------------------------ identify
@pytest.fixture
def record(tmp_path):
    t = np.arange(0, 15, 0.01)
    a = np.sin(2 * np.pi * 3.9 * t) + 0.01 * np.random.default_rng(1).normal(size=t.size)
    f = tmp_path / "rec.csv"
    f.write_text("time,acceleration\n" + "\n".join(f"{x:.4f},{y:.6g}" for x, y in zip(t, a,
                                                                               strict=True)))
    return f, t, a


def test_identify_refuses_what_it_cannot_do(record, tmp_path, capsys):
    f, t, a = record
    base = ["identify", str(f), "--bridge-length", "30", "--speed", "2"]
    assert cli.main([*base, "--expected", "3.8,3.8"]) == 2
    assert "distinct" in _one_line(capsys)
    assert cli.main([*base, "--vehicle-frequency", "80"]) == 2
    assert "Nyquist" in _one_line(capsys)
    three = tmp_path / "three.csv"
    three.write_text("time,acceleration_0,acceleration_1,acceleration_2\n" + "\n".join(
        f"{x:.4f},{y:.6g},{y:.6g},{y:.6g}" for x, y in zip(t, a, strict=True)))
    assert cli.main(["identify", str(three), "--bridge-length", "30", "--speed", "2"]) == 2
    assert "3 vehicles" in _one_line(capsys)
    two = tmp_path / "two.csv"
    two.write_text("time,acceleration_0,acceleration_1\n" + "\n".join(
        f"{x:.4f},{y:.6g},{y:.6g}" for x, y in zip(t, a, strict=True)))
    assert cli.main(["identify", str(two), "--bridge-length", "30", "--speed", "2",
                     "--spacing", "0"]) == 2
    assert "--spacing must be > 0" in _one_line(capsys)
    # a speed whose sidebands n v / (2 L) leave the record: refused by the speed
    assert cli.main([*base[:-1], "1000", "--expected", "3.8"]) == 2
    assert "`speed` 1000 m/s shifts mode 1's lines" in _one_line(capsys)
    # a header naming a column twice: which is meant cannot be told
    dup = tmp_path / "dup.csv"
    dup.write_text("time,acceleration,acceleration\n" + "\n".join(
        f"{x:.4f},{y:.6g},{2 * y:.6g}" for x, y in zip(t, a, strict=True)))
    assert cli.main(["identify", str(dup), "--bridge-length", "30", "--speed", "2"]) == 2
    assert "names the column 'acceleration' twice" in _one_line(capsys)
    # NetCDF: two vehicles' accelerations and one position row: named, not unpacked
    import xarray as xr

    nc = tmp_path / "r2.nc"
    xr.Dataset({"acceleration": (("vehicle", "time"), np.stack([a, a])),
                "position": (("time",), 2 * t)}, coords={"time": t}).to_netcdf(nc)
    assert cli.main(["identify", str(nc), "--bridge-length", "30", "--speed", "2"]) == 2
    assert "position has 1 row(s) and acceleration 2" in _one_line(capsys)


def test_huge_values_are_refused_not_identified():
    t = np.arange(0, 15, 0.01)
    with pytest.raises(db.InputError, match="overflows"):
        db.identify(t, 1e306 * np.sin(2 * np.pi * 3.9 * t), expected=[3.9])


# ------------------------------------------------------------------ the API
@pytest.mark.parametrize("make, match", [
    (lambda: db.SprungMass(True, 170e3), "mass"),
    (lambda: db.SprungMass("1000", 170e3), "mass"),
    (lambda: db.ConstantSpeed("5"), "speed"),
    (lambda: db.RoadProfile.from_samples(["0", "1"], [0.0, 0.0]), "`x`"),
    (lambda: db.RoadProfile.iso8608("A", seed=-1), "seed"),
    (lambda: db.Bridge.simply_supported("30", 27.5e9, 0.175, 1000.0, 2.0, 10), "length"),
])
def test_the_api_takes_real_numbers_only(make, match):
    with pytest.raises(db.InputError, match=match):
        make()


def test_numpy_scalars_are_real_numbers():
    car = db.SprungMass(np.float32(1000.0), np.int64(170_000))
    assert car.mass == 1000.0 and car.stiffness == 170e3


# ------------------------------------------------------------ trucks that cannot stand
def _axle(x, body="a"):
    from driveby.model._trucks import Axle

    return Axle(x, body, 100.0, 1e5, 0.0, 1e6)


def _two_bodies(**kw):
    from driveby.model._trucks import Body

    return (Body("a", 1e3, 1e3, 1.0), Body("b", 1e3, 1e3, 5.0))


@pytest.mark.parametrize("make, match", [
    (lambda T, B, H: T(_two_bodies(), axles=(_axle(0), _axle(2), _axle(4, "b"), _axle(6, "b"))),
     "body 'b' is not joined"),
    (lambda T, B, H: T(_two_bodies(), axles=(_axle(0), _axle(2)), hinges=(H(2.5, "a", "b"),)),
     "cannot stand: 'b pitch' has no support"),
    (lambda T, B, H: T((B("a", 1e3, 1e3, 1.0),), axles=(_axle(0),)),
     "cannot stand: 'a pitch' has no support"),
    (lambda T, B, H: T(_two_bodies(), axles=(_axle(0), _axle(2), _axle(6, "b")),
                       hinges=(H(1e4, "a", "b"),)), "hinge a-b at x = 10000 m"),
    (lambda T, B, H: T((B("a", 1e3, 1e3, 1.0),), axles=(_axle(0), _axle(500))),
     "axle 2 at x = 500 m"),
])
def test_trucks_that_cannot_stand_are_refused(make, match):
    from driveby.model._trucks import Body, Hinge, Truck

    with pytest.raises(db.InputError, match=match):
        make(Truck, Body, Hinge)


def test_convoys_whose_vehicles_overlap_are_refused():
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 5)
    truck = db.Truck.preset("vbi2d-2A3-A01")  # 12.8 m from the front to the rear axle
    with pytest.raises(db.InputError, match=r"vehicle 1 .* overlaps vehicle 0"):
        db.simulate(bridge, [truck, truck], 20.0, offsets=[0.0, 5.0], start="approach",
                    approach_length=20.0)


# ---------------------------------------------------------- results that are not finite
def test_a_run_that_overflows_is_an_error_not_nan():
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 5)
    absurd = db.SprungMass(1000.0, 170e3, damping=1e30)
    with pytest.raises(db.InputError, match="overflowed: the vehicle acceleration"):
        db.simulate(bridge, absurd, 20.0)
    with pytest.raises(db.InputError, match="overflowed: the vehicle acceleration of road 0"):
        db.simulate_batch(bridge, absurd, 20.0, roads=[db.RoadProfile.smooth()])
    with pytest.raises(db.InputError, match=r"`r` must lie within -\+100 m"):
        db.RoadProfile.from_samples([0.0, 1.0, 2.0], [0.0, 1e300, 0.0])
    res = db.simulate(bridge, db.SprungMass(1000.0, 170e3), 20.0)
    with pytest.raises(db.InputError, match="must lie on the bridge"):
        res.bridge_displacement(np.nan)


@pytest.mark.parametrize("command", ["simulate", "sweep", "campaign"])
def test_toml_nested_too_deep_is_one_line(tmp_path, capsys, command):
    # 600 nested arrays: tomllib recurses past Python's limit; one line, not a traceback
    f = tmp_path / "deep.toml"
    f.write_text("a = " + "[" * 600 + "]" * 600 + "\n")
    assert cli.main([command, str(f), "--out", str(tmp_path / "o")]) == 2
    assert "nests arrays or tables too deeply" in _one_line(capsys)
    assert not (tmp_path / "o").exists()


def test_a_run_made_huge_by_a_vehicle_says_what_sets_its_step():
    # a 1e-300 kg sprung mass: its frequency sets the rule's step, and the refusal (memory)
    # names it rather than leaving the reader with a memory figure alone
    car = db.SprungMass(1e-300, 170e3)
    with pytest.raises(db.InputError, match="set by the vehicles' fastest mode"):
        db.simulate(db.presets.paper_bridge(), car, 2.0)
    with pytest.raises(db.InputError, match="`noise_rms` 1e\\+300 m/s\\^2 is above 1000"):
        db.Sensor(200.0, noise_rms=1e300)
