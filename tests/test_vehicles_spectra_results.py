import json
import warnings

import numpy as np
import pytest
import xarray as xr
from numpy.testing import assert_allclose

import driveby as db


# ------------------------------------------------------------------ vehicles
def test_sprung_mass_frequency_and_static_load():
    car = db.SprungMass(1000.0, 170e3)
    assert car.frequencies()[0] == pytest.approx(np.sqrt(170.0) / (2 * np.pi))
    assert car.static_contact_loads() == pytest.approx([9810.0])


def test_quarter_car_frequencies_match_the_two_dof_formula():
    mb, ma, ks, kt = 400.0, 50.0, 20e3, 200e3
    qc = db.QuarterCar(body_mass=mb, axle_mass=ma, suspension_stiffness=ks,
                       suspension_damping=0.0, tyre_stiffness=kt)
    # det(K - w^2 M) = 0: mb ma w^4 - (ks (mb + ma) + kt mb) w^2 + ks kt = 0
    a, b, c = mb * ma, -(ks * (mb + ma) + kt * mb), ks * kt
    w2 = np.sort(np.roots([a, b, c]).real)
    assert_allclose(qc.frequencies(), np.sqrt(w2) / (2 * np.pi), rtol=1e-10)
    assert qc.static_contact_loads().sum() == pytest.approx((mb + ma) * 9.81)


def test_half_car_static_axle_loads_follow_the_lever_rule():
    hc = db.HalfCar(body_mass=1500.0, pitch_inertia=2000.0, axle_mass=(80.0, 90.0),
                    front_distance=1.0, rear_distance=2.0, suspension_stiffness=(40e3, 30e3),
                    suspension_damping=0.0, tyre_stiffness=2e5)
    front, rear = hc.static_contact_loads()
    assert front == pytest.approx(1500 * 9.81 * 2 / 3 + 80 * 9.81)
    assert rear == pytest.approx(1500 * 9.81 * 1 / 3 + 90 * 9.81)
    assert_allclose(hc.contact_offsets, [0.0, 3.0])
    assert hc.n_dof == 4 and hc.frequencies().size == 4


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: db.SprungMass(-1.0, 1.0), "mass"),
        (lambda: db.SprungMass(1.0, 0.0), "stiffness"),
        (lambda: db.SprungMass(1.0, 1.0, -2.0), "damping"),
        (lambda: db.SprungMass(float("inf"), 1.0), "mass"),
        (lambda: db.QuarterCar(1.0, 1.0, 1.0, -1.0, 1.0), "suspension_damping"),
        (lambda: db.HalfCar(1.0, 1.0, (1.0, 1.0, 1.0), 1.0, 1.0, 1.0, 0.0, 1.0), "axle_mass"),
    ],
)
def test_bad_vehicle_input(make, match):
    with pytest.raises(db.InputError, match=match):
        make()


# ------------------------------------------------------------------ spectra
@pytest.mark.parametrize("window", [None, "hann"])
def test_amplitude_spectrum_recovers_a_sinusoid(window):
    t = np.arange(0, 10.0, 1e-3)
    y = 0.3 * np.sin(2 * np.pi * 5.0 * t) + 0.1 * np.cos(2 * np.pi * 12.0 * t)
    spec = db.amplitude_spectrum(t, y, window=window, zero_pad=4)
    # 5 and 12 Hz are bin centres (1/T = 0.1 Hz): amplitudes exact up to leakage < 1e-3
    assert spec.peak(4, 6) == pytest.approx((5.0, 0.3), rel=2e-3)
    assert spec.peak(11, 13) == pytest.approx((12.0, 0.1), rel=2e-3)
    assert spec.resolution == pytest.approx(0.1)


def test_expected_frequencies_of_the_paper_case(paper_bridge, case1_vehicle):
    exp = db.expected_frequencies(paper_bridge, case1_vehicle, 2.0)
    assert_allclose(exp.driving[:, 1], [2 / 30, 4 / 30, 6 / 30])  # n v / L
    assert_allclose(exp.driving[:, 0], 0.0)
    assert_allclose(exp.shifted_upper - exp.shifted_lower, [2 / 30, 4 / 30, 6 / 30])
    assert exp.vehicle[0] == pytest.approx(case1_vehicle.frequency)
    road = db.RoadProfile.iso8608("A", seed=1, convention="paper", reading="literal")
    lo, hi = db.expected_frequencies(paper_bridge, case1_vehicle, 2.0, road).roughness_band
    assert lo == pytest.approx(1.02 * 2 / (2 * np.pi)) and hi == pytest.approx(99.98 * 2 / (2 * np.pi))


def test_spectrum_rejects_bad_records():
    with pytest.raises(db.InputError, match="uniformly"):
        db.amplitude_spectrum([0, 1, 2, 4, 5], [0, 1, 0, 1, 0])
    with pytest.raises(db.InputError, match="finite"):
        db.amplitude_spectrum(np.arange(5.0), [0, np.nan, 0, 1, 0])


# ------------------------------------------------------------------ results
@pytest.fixture(scope="module")
def convoy_result(paper_bridge):
    road = db.RoadProfile.iso8608("A", seed=1)
    cars = [db.SprungMass(1000.0, 170e3), db.QuarterCar(1000.0, 100.0, 170e3, 1e3, 1e6)]
    return db.simulate(paper_bridge, cars, 2.0, offsets=[0.0, 3.0], road=road)


def test_result_shapes_and_contact_positions(convoy_result):
    r = convoy_result
    nt = r.time.size
    assert r.vehicle_acceleration.shape == (2, nt)
    assert r.front_contact_x.shape == (2, nt)
    assert_allclose(r.front_contact_x[:, 0], [0.0, 3.0])
    assert r.front_contact_x[0, -1] == pytest.approx(30.0)  # ends as the rear reaches L
    assert r.vehicle(1).dof_names == ("body", "axle")
    # bridge displacement at a node equals the nodal DOF
    node = 10
    dof = r.bridge.element_dofs[node - 1, 2]
    assert_allclose(r.bridge_displacement(r.bridge.node_positions[node]),
                    r.bridge_dof_displacement[:, dof])
    assert r.midspan_displacement.shape == (1, nt)


def test_equilibrium_of_the_static_limit(paper_bridge):
    # very slow crossing: the midspan deflection under the vehicle at midspan is the
    # static P L^3 / (48 EI) (docs/verification.md), within the small dynamic part
    res = db.simulate(paper_bridge, db.SprungMass(1000.0, 170e3), 0.2)
    i = np.argmin(np.abs(res.front_contact_x[0] - 15.0))
    assert -res.bridge_displacement(15.0)[i] == pytest.approx(1.14662e-3, rel=0.01)
    assert not res.lift_off.any()
    # contact force balances weight plus vehicle inertia at every step: m q'' = -(F + W)
    assert_allclose(res.contact_force[0] + 9810.0, -1000.0 * res.vehicle_acceleration[0],
                    atol=1e-6 * 9810.0)


def test_netcdf_round_trip(convoy_result, tmp_path):
    path = tmp_path / "run.nc"
    convoy_result.to_netcdf(path)
    ds = xr.open_dataset(path, engine="scipy")
    assert_allclose(ds["vehicle_acceleration"].values, convoy_result.vehicle_acceleration)
    assert ds["vehicle_acceleration"].attrs["units"] == "m s-2"
    assert ds.attrs["start"] == "on-bridge"
    assert json.loads(ds.attrs["offsets"]) == [0.0, 3.0]
    ds.close()
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left behind


def test_rigid_bridge_has_no_bridge_response(paper_bridge):
    res = db.simulate(paper_bridge, db.SprungMass(1000.0, 170e3), 2.0, rigid_bridge=True,
                      road=db.RoadProfile.iso8608("A", seed=1))
    assert np.all(res.bridge_displacement(15.0) == 0)
    assert res.time_step_rule.bridge == np.inf


# ------------------------------------------------------------------ simulate: bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(speed=-2.0), "speed"),
        (dict(speed=float("nan")), "speed"),
        (dict(offsets=[0.0, 3.0]), "one value per vehicle"),
        (dict(vehicles="car"), "vehicles"),
        (dict(start="flying"), "start"),
        (dict(dt=0.0), "dt"),
        (dict(road=db.RoadProfile.from_samples([0.0, 10.0], [0.0, 0.0])), "cover"),
        (dict(approach_length=5.0), "approach"),
    ],
)
def test_bad_simulate_input(paper_bridge, kwargs, match):
    args = dict(vehicles=db.SprungMass(1000.0, 170e3), speed=2.0) | kwargs
    with pytest.raises(db.InputError, match=match):
        db.simulate(paper_bridge, **args)


@pytest.mark.parametrize(
    "offsets, match",
    [([1.0, 3.0], "offsets\\[0\\]"), ([0.0, -3.0], "increasing"), ([0.0, 31.0], "< the bridge")],
)
def test_bad_offsets(paper_bridge, offsets, match):
    car = db.SprungMass(1000.0, 170e3)
    with pytest.raises(db.InputError, match=match):
        db.simulate(paper_bridge, [car, car], 2.0, offsets=offsets)


def test_decelerating_convoy_that_stops_is_refused(paper_bridge):
    with pytest.raises(db.InputError, match="stops"):
        db.simulate(paper_bridge, db.SprungMass(1000.0, 170e3),
                    db.ConstantAcceleration(2.0, -0.1))


def test_seeded_runs_are_reproducible(paper_bridge):
    car = db.SprungMass(1000.0, 170e3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        a = db.simulate(paper_bridge, car, 2.0, road=db.RoadProfile.iso8608("C", seed=5), dt=1e-3)
        b = db.simulate(paper_bridge, car, 2.0, road=db.RoadProfile.iso8608("C", seed=5), dt=1e-3)
    assert np.array_equal(a.vehicle_acceleration, b.vehicle_acceleration)


# ------------------------------------------------------------------ more models
def test_two_span_quasi_static_deflection_matches_beam_theory():
    # load P at the middle of span 1 of two equal continuous spans: support moment
    # 3 P l / 32, deflection under the load P l^3 / EI (1/48 - 3/512) = 23 P l^3 / (1536 EI)
    span, ei = 20.0, 27.5e9 * 0.175
    bridge = db.Bridge.continuous([span, span], E=27.5e9, I=0.175, mass_per_length=1000.0,
                                  area=2.0, elements_per_span=10)
    res = db.simulate(bridge, db.SprungMass(1000.0, 1.0), 0.2)  # slow moving force
    i = np.argmin(np.abs(res.front_contact_x[0] - span / 2))
    exact = 23 * 9810.0 * span**3 / (1536 * ei)
    # v = 0.2 m/s against f_1 = 7.4 Hz: dynamic part ~ v / (2 f_1 L) ~ 0.1 %; allow 1 %
    assert -res.midspan_displacement[0, i] == pytest.approx(exact, rel=0.01)
    # the second span lifts while the first is loaded
    assert res.midspan_displacement[1, i] > 0


def test_speed_history_equals_constant_acceleration(paper_bridge):
    car = db.SprungMass(1000.0, 170e3)
    t = np.linspace(0.0, 20.0, 401)
    hist = db.SpeedHistory(t, 2.0 + 0.25 * t)
    const = db.ConstantAcceleration(2.0, 0.25)
    assert hist.time_to_travel(30.0) == pytest.approx(const.time_to_travel(30.0), rel=1e-9)
    a = db.simulate(paper_bridge, car, hist, dt=5e-4)
    b = db.simulate(paper_bridge, car, const, dt=5e-4)
    assert_allclose(a.front_contact_x, b.front_contact_x, atol=1e-9)
    assert_allclose(a.vehicle_acceleration, b.vehicle_acceleration, atol=1e-9)


def test_one_response_type_per_thing():
    # a single run's vehicles carry their DOFs by name; a batch's chunks handed to reduce
    # are BatchResults of those roads (the same numbers as the kept arrays: same kernel,
    # same chunk); amplification is the analysis function's, which the method calls
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 8)
    car = db.QuarterCar(500.0, 60.0, 90e3, 1e3, 8e5, 50.0)
    res = db.simulate(bridge, car, 10.0)
    states = res.vehicle_states[0]
    assert isinstance(states, db.solver.VehicleResponse)
    assert states.dof_names == ("body", "axle")
    assert np.array_equal(states.acceleration[0], res.vehicle_acceleration[0])
    amp = db.analysis.dynamic_amplification(res)
    assert np.array_equal(amp.deflection, res.dynamic_amplification().deflection)
    roads = [db.RoadProfile.iso8608("B", seed=s) for s in range(5)]
    seen = []
    batch = db.simulate_batch(bridge, car, 10.0, roads=roads, chunk_size=2, threads=1,
                              keep=("vehicle_acceleration",), reduce=seen.append)
    assert [c.first_road for c in seen] == [0, 2, 4] and [c.n_roads for c in seen] == [2, 2, 1]
    assert all(isinstance(c, db.BatchResult) for c in seen)
    got = np.concatenate([c.vehicle_acceleration for c in seen])
    assert np.array_equal(got, batch.vehicle_acceleration)
    assert np.array_equal(seen[1].front_contact_x, batch.front_contact_x)
