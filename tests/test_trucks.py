"""Trucks built from parts: matrices by hand, VBI-2D's frequencies and axle loads, and a
crossing against an independent Newton-Euler + modal solution."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from reference import modal_vbi

import driveby as db
from driveby import presets
from driveby.model._trucks import Axle, AxleGroup, Body, Hinge, Truck

# VBI-2D's own numbers for its example trucks (their matrices on a rigid flat road,
# g = 9.81; listed in docs/verification.md)
VBI2D = {
    "vbi2d-2A3-A01": ([1.4105, 1.5891, 5.2351, 8.8508, 10.5353, 11.9807, 11.9817, 12.1271],
                      [55162.21, 105278.28, 78252.48, 77319.84, 76387.20]),
    "vbi2d-2A3-E01": ([2.5935, 3.7432, 4.7850, 16.9743, 17.6316, 17.6976, 18.0685, 20.0307],
                      [39089.84, 78750.25, 65113.14, 51952.97, 38792.79]),
    "vbi2d-2A3-G113-A01": ([1.4161, 1.5487, 4.7262, 8.8508, 10.5299, 12.0462, 32.7527],
                           [52150.10, 82472.35, 85925.85, 85925.85, 85925.85]),
    # the example trucks (not literature values): the frequencies and loads of an
    # independent planar model of the same inputs (three-axle) and of VBI-2D's matrices
    # for them (two tandems), as given with the examples
    "example-rigid-3axle-26t": ([1.1300, 1.5468, 8.8373, 10.2141, 20.0982],
                                [71456.61, 91801.70, 91801.70]),
    "example-tractor-2tandem-40t": ([1.4363, 2.3163, 6.0822, 8.9061, 10.7849, 12.1867, 19.3539,
                                     19.3539],
                                    [59420.53, 79861.31, 79861.31, 88345.18, 88345.18]),
}


@pytest.mark.parametrize("name", ["example-rigid-3axle-26t", "example-tractor-2tandem-40t"])
def test_example_trucks_say_they_are_examples(name):
    from driveby.model._trucks import PRESET_SOURCES

    assert "EXAMPLE" in Truck.preset(name).name and "not a measured vehicle" in \
        Truck.preset(name).name
    assert PRESET_SOURCES[name].startswith("EXAMPLE, not literature values")


@pytest.mark.parametrize("name", sorted(VBI2D))
def test_vbi2d_trucks_frequencies_and_axle_loads(name):
    truck = Truck.preset(name)
    freqs, loads = VBI2D[name]
    # VBI-2D prints 4-5 significant digits: agreement to half a unit of the last digit
    assert_allclose(truck.frequencies(), freqs, atol=5e-5)
    assert_allclose(truck.static_contact_loads(), loads, atol=5e-3)
    # statics: the axle loads carry the whole weight
    total = 9.81 * (sum(b.mass for b in truck.bodies) + sum(a.mass for a in truck.axles)
                    + sum(g.mass for g in truck.groups))
    assert truck.static_contact_loads().sum() == pytest.approx(total, rel=1e-12)


def test_two_axle_truck_matrices_by_hand():
    # one body (m, I, CG 2.5 m behind the front axle), axles at 0 and 5 m: d = cg - x =
    # +2.5 (front, ahead of the CG) and -2.5. Suspension extension e_j = z + d_j phi - y_j.
    truck = Truck.preset("vbi2d-2axle-E01")
    m, i_, ma, ks, cs = 10500.0, 50000.0, 900.0, 6e6, 1e4
    d1, d2 = 2.5, -2.5
    k_hand = np.array([
        [2 * ks, ks * (d1 + d2), -ks, -ks],
        [ks * (d1 + d2), ks * (d1**2 + d2**2), -ks * d1, -ks * d2],
        [-ks, -ks * d1, ks, 0.0],
        [-ks, -ks * d2, 0.0, ks]])
    mm, c, k = truck.internal_matrices()
    assert_allclose(mm, np.diag([m, i_, ma, ma]))
    assert_allclose(k, k_hand)
    assert_allclose(c, k_hand * cs / ks)
    assert_allclose(truck.contact_attachment, [[0, 0, 1, 0], [0, 0, 0, 1]])
    assert_allclose(truck.contact_offsets, [0.0, 5.0])
    # symmetric truck: each axle carries half of everything (lever rule)
    assert_allclose(truck.static_contact_loads(), 9.81 * (m / 2 + ma), rtol=1e-12)


def test_axle_group_matrices_by_hand():
    # a body on one walking beam (centre 4 m behind the front wheel... the front wheel is
    # the group's: offsets -0.6, +0.6 m) and a front axle at 0
    body = Body("b", 8000.0, 20000.0, 2.0)
    front = Axle(0.0, "b", 500.0, 3e5, 2e3, 1.5e6, 100.0)
    group = AxleGroup(4.0, "b", 1200.0, 150.0, 8e5, 4e3, (-0.6, 0.6), 2e6, 300.0)
    truck = Truck((body,), axles=(front,), groups=(group,))
    assert truck.dof_names == ("b bounce", "b pitch", "axle 1 hop", "group 1 bounce",
                               "group 1 rotation")
    # extensions: front e1 = z + 2 phi - y; group e2 = z + (2 - 4) phi - zg
    e1 = np.array([1.0, 2.0, -1.0, 0.0, 0.0])
    e2 = np.array([1.0, -2.0, 0.0, -1.0, 0.0])
    _, c, k = truck.internal_matrices()
    assert_allclose(k, 3e5 * np.outer(e1, e1) + 8e5 * np.outer(e2, e2))
    assert_allclose(c, 2e3 * np.outer(e1, e1) + 4e3 * np.outer(e2, e2))
    # wheels front to rear at 0, 3.4, 4.6 m; a group wheel 0.6 m ahead of the centre
    # rises with a nose-up rotation: z_g + 0.6 theta
    assert_allclose(truck.contact_offsets, [0.0, 3.4, 4.6])
    assert_allclose(truck.contact_attachment, [[0, 0, 1, 0, 0], [0, 0, 0, 1, 0.6],
                                               [0, 0, 0, 1, -0.6]])
    # statics by hand: body weight by the lever rule onto the front suspension (2 m ahead
    # of the CG) and the group (2 m behind): half each; the group splits equally
    w = 9.81 * np.array([8000 / 2 + 500, (8000 / 2 + 1200) / 2, (8000 / 2 + 1200) / 2])
    assert_allclose(truck.static_contact_loads(), w, rtol=1e-12)


def test_hinge_makes_the_trailer_bounce_dependent():
    truck = Truck.preset("vbi2d-2A3-A01")
    assert truck.dof_names[:3] == ("tractor bounce", "tractor pitch", "trailer pitch")
    assert truck.n_contacts == 5 and truck.length == pytest.approx(12.8)


@pytest.mark.parametrize("make, match", [
    (lambda: Truck(()), "at least one Body"),
    (lambda: Truck((Body("a", 1e3, 1e3, 0.0),)), "at least one Axle"),
    (lambda: Truck((Body("a", 1e3, 1e3, 0.0),), axles=(Axle(0.0, "x", 1e2, 1e5, 0, 1e6),)),
     "refers to body 'x'"),
    (lambda: Body("a", -1.0, 1e3, 0.0), "mass"),
    (lambda: AxleGroup(1.0, "a", 1e2, 10.0, 1e5, 0.0, (0.5,), 1e6), "two or more"),
    (lambda: Truck((Body("a", 1e3, 1e3, 0.0), Body("b", 1e3, 1e3, 5.0)),
                   axles=(Axle(0.0, "a", 1e2, 1e5, 0, 1e6),),
                   hinges=(Hinge(1.0, "b", "a"),)), "must follow"),
    (lambda: Truck.preset("lorry"), "must be one of"),
])
def test_bad_trucks_are_named(make, match):
    with pytest.raises(db.InputError, match=match):
        make()


@pytest.mark.slow
def test_tractor_semitrailer_crossing_matches_an_independent_solution():
    # VBI-2D's 25 m bridge (V01) and its A01 tractor-semitrailer from a 2 m approach at
    # 20 m/s over a 10 mm ramp on the bridge (flat under the truck at t = 0, so both start
    # at rest in equilibrium). The reference writes the truck's equations out by hand
    # (Newton-Euler, hinge force as an unknown) on 20 analytic sine modes with DOP853; it
    # shares with driveby only r(x), r'(x) and VBI-2D's published static axle loads. Bounds
    # as the other independent checks: 1 % on body acceleration (measured 0.09 %), 0.5 % on
    # midspan deflection (measured 0.005 %).
    truck = Truck.preset("vbi2d-2A3-A01")
    bridge = presets.v01_bridge(n_elements=40)
    road = db.RoadProfile.from_samples([-20.0, 8.0, 12.0, 60.0], [0.0, 0.0, 0.01, 0.01])
    res = db.simulate(bridge, truck, 20.0, start="approach", approach_length=2.0, road=road,
                      dt=2.5e-4)
    v01 = presets.V01_BRIDGE
    p = dict(m1=4500.0, m2=31450.0, i1=4604.0, i2=16302.0, cg1=0.5, cg2=8.8, hinge=2.65,
             axle_x=[0.0, 3.0, 10.6, 11.7, 12.8], axle_mass=[700.0, 1100.0, 750.0, 750.0, 750.0],
             ks=[400e3, 1e6, 750e3, 750e3, 750e3], cs=[1e3] * 5,
             kt=[1.75e6, 3.5e6, 3.5e6, 3.5e6, 3.5e6], ct=[10e3] * 5,
             static_loads=VBI2D["vbi2d-2A3-A01"][1])
    ref = modal_vbi(length=v01["length"], ei=v01["E"] * v01["I"], mbar=v01["mass_per_length"],
                    n_modes=20, vehicles=[("tractor_semitrailer", p)],
                    x0=res.front_contact_x[:, 0], position=lambda t: 20.0 * t,
                    speed=lambda t: 20.0, t_eval=res.time, road=road, max_step=1e-3)
    acc = res.vehicle_acceleration[0]
    acc_err = np.max(np.abs(acc - ref["acceleration"][0])) / np.max(np.abs(ref["acceleration"][0]))
    mid = res.bridge_displacement(v01["length"] / 2)
    mid_err = np.max(np.abs(mid - ref["midspan"])) / np.max(np.abs(ref["midspan"]))
    assert acc_err < 0.01
    assert mid_err < 0.005


# ---------------------------------------------------------------- trucks in the app layer
TRUCK_SCENARIO = """
[bridge]
length = 25.0
E = 3.5e10
I = 1.3901
mass_per_length = 18358.0
n_elements = 10
[[vehicles]]
type = "truck"
{truck}
[motion]
speed = 20.0
start = "approach"
approach_length = 1.0
[output]
csv = true
plots = false
"""
PARTS = '''name = "two-axle"
[[vehicles.bodies]]
name = "body"
mass = 10500.0
pitch_inertia = 50000.0
cg = 2.5
[[vehicles.axles]]
x = 0.0
body = "body"
mass = 900.0
suspension_stiffness = 6e6
suspension_damping = 1e4
tyre_stiffness = 1.75e6
[[vehicles.axles]]
x = 5.0
body = "body"
mass = 900.0
suspension_stiffness = 6e6
suspension_damping = 1e4
tyre_stiffness = 1.75e6'''


def test_a_truck_in_a_scenario_file_by_preset_or_by_parts(tmp_path):
    import json

    from driveby.app import cli
    from driveby.app.scenario import parse_scenario

    for text in ('preset = "vbi2d-2axle-E01"', PARTS):
        import tomllib

        sc = parse_scenario(tomllib.loads(TRUCK_SCENARIO.format(truck=text)))
        (truck,) = sc.vehicles
        assert_allclose(truck.frequencies(), Truck.preset("vbi2d-2axle-E01").frequencies())
    f = tmp_path / "truck.toml"
    f.write_text(TRUCK_SCENARIO.format(truck=PARTS))
    out = tmp_path / "out"
    assert cli.main(["simulate", str(f), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["dynamic_amplification"]["moment"][0] > 0.9
    header = (out / "result.csv").read_text().splitlines()[0].split(",")
    assert {"v0_body_pitch", "v0_wheel_0", "v0_wheel_1"} <= set(header)
    # identify any column of the record: a wheel here
    args = ["identify", str(out / "result.csv"), "--column", "v0_wheel_1", "--bridge-length",
            "25", "--speed", "20", "--expected", "4.09"]
    assert cli.main(args) == 0


@pytest.mark.parametrize("text, match", [
    ('preset = "vbi2d-2axle-E01"\nbodies = []', "has no effect with preset"),
    ('bodies = [{name = "b", mass = 1e3, pitch_inertia = 1e3}]', r"needs cg"),
    ('wheels = 3', "unknown key for truck"),
])
def test_bad_truck_tables_are_named(text, match):
    import tomllib

    from driveby.app.scenario import parse_scenario

    with pytest.raises(db.InputError, match=match):
        parse_scenario(tomllib.loads(TRUCK_SCENARIO.format(truck=text)))


def test_wheels_and_dofs_of_a_truck_and_its_axles_as_a_pair():
    truck = Truck.preset("vbi2d-2A3-A01")
    bridge = presets.v01_bridge(n_elements=10)
    res = db.simulate(bridge, truck, 20.0, start="approach", approach_length=1.0,
                      road=db.RoadProfile.iso8608("A", seed=2))
    wheels = res.wheel_acceleration(0)
    assert wheels.shape == (5, res.time.size)
    # an independent axle's wheel is its hop DOF
    assert_allclose(wheels[4], res.dof_acceleration(0, "axle 5 hop"))
    assert_allclose(res.dof_acceleration(0, 0), res.vehicle_acceleration[0])
    with pytest.raises(db.InputError, match="dof"):
        res.dof_acceleration(0, "wheel 9")
    # front and rear axle of one truck: same wheel path, 12.8 m apart
    pair = db.subtract_axles(res, 0, rear=-1, front=0)
    assert pair.time.size > 10
    with pytest.raises(db.InputError, match="behind"):
        db.subtract_axles(res, 0, rear=0, front=1)


def test_a_truck_preset_in_a_sweep():
    from driveby.app import sweep

    spec = sweep.parse_spec({"bridge": {"length": 25.0, "E": 3.5e10, "I": 1.3901,
                                        "mass_per_length": 18358.0, "n_elements": 10},
                             "vehicle": {"type": "truck", "preset": "vbi2d-2axle-E01"},
                             "grid": {"speed": [20.0], "spacing": [20.0]}})
    row = sweep.evaluate_point(spec, spec.points()[0])
    assert row["vehicle_frequency"] == pytest.approx(Truck.preset("vbi2d-2axle-E01")
                                                     .frequencies()[0])
    assert "SprungMass or a QuarterCar" in row["contact_status"]  # recorded, with its reason
    with pytest.raises(db.InputError, match="no effect for a truck"):
        sweep.parse_spec({"vehicle": {"type": "truck", "preset": "vbi2d-2axle-E01"},
                          "grid": {"vehicle_frequency": [2.0]}})


def test_one_library_of_named_models_each_with_its_source():
    lib = presets.models()
    assert {"paper-bridge", "paper-case1-vehicle", "vbi2d-V01-bridge",
            "example-rigid-3axle-26t"} <= set(lib)
    assert set(Truck.presets()) <= set(lib)  # every truck preset is in the library
    for name, entry in lib.items():
        assert entry.source and entry.kind in ("bridge", "vehicle", "truck"), name
    assert presets.model("paper-bridge").frequencies(1)[0] == pytest.approx(3.829, abs=1e-3)
    assert presets.model("paper-case1-vehicle").frequency == pytest.approx(2.075, abs=1e-3)
    with pytest.raises(db.InputError, match="must be one of"):
        presets.model("bus")
