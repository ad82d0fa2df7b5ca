"""Background traffic (issue 18, item 2): other vehicles crossing at their own speeds and
directions, through the same solver. Checked against the moving-force series (a vehicle
going the other way), against the convoy (a traffic vehicle at the convoy's speed is a
convoy member), by mirror symmetry (the direction's sign in the tyre dashpot's terms), and
the stochastic stream against its stated flow and spacing."""

import numpy as np
import pytest
from conftest import PAPER_ANALYTIC_FREQUENCIES
from reference import fryba_midspan

import driveby as db
from driveby.campaign import Campaign, Distribution, Traffic, run_campaign
from driveby.model import TrafficVehicle
from driveby.validation import InputError

L, E, I, MBAR = 30.0, 27.5e9, 0.175, 1000.0
HEAVY = db.SprungMass(5000.0, 5000.0 * (2 * np.pi * 2.5) ** 2, 3000.0)  # damped: the c v terms


def test_a_force_crossing_the_other_way_adds_its_moving_force_series(paper_bridge):
    # two soft-sprung masses (1 N/m: constant forces), the convoy's from x = 0 at v, the
    # traffic's from x = L at 1.2 v entering at 0.3 s. The midspan deflection is the sum
    # of two Fryba series (midspan is symmetric: the direction does not change the
    # series), the second from its entry, while both forces are on the bridge. Bound as in
    # test_solver's moving-force check (0.5 % of the peak: FE frequencies and Newmark).
    v = 0.2 * 2 * PAPER_ANALYTIC_FREQUENCIES[0] * L
    other = TrafficVehicle(db.SprungMass(3000.0, 1.0), entry_time=0.3, speed=1.2 * v,
                           direction=-1)
    res = db.simulate(paper_bridge, db.SprungMass(1000.0, 1.0), v, traffic=other)
    t = res.time
    on = (t >= other.entry_time) & (t <= other.entry_time + L / other.speed)
    exact = fryba_midspan(t, 1000.0 * 9.81, v, L, E * I, MBAR)
    exact[on] += fryba_midspan(t[on] - other.entry_time, 3000.0 * 9.81, other.speed, L, E * I,
                               MBAR)
    w = res.bridge_displacement(15.0)
    assert np.max(np.abs(w[on] - exact[on])) < 5e-3 * np.max(np.abs(exact))
    # the traffic's contact goes from L to 0 at its speed, and follows the convoy's rows
    assert res.n_convoy == 1 and len(res.vehicles) == 2
    np.testing.assert_allclose(res.contact_x[1], L - other.speed * (t - 0.3), atol=1e-12)


@pytest.mark.parametrize("start, kw", [("on-bridge", {}),
                                       ("approach", dict(approach_length=18.0, exit_length=5.0))])
def test_traffic_at_the_convoys_speed_is_a_convoy_member(paper_bridge, case1_vehicle, start, kw):
    # the convoy [car, HEAVY] 8 m apart against the car with HEAVY as traffic at the same
    # speed, placed where the convoy's second vehicle is: one system, the same numbers (to
    # round-off: the contacts' order differs in no sum that matters)
    road = db.RoadProfile.iso8608("B", seed=3)
    if start == "on-bridge":
        pair = db.simulate(paper_bridge, [case1_vehicle, HEAVY], 5.0, offsets=[0.0, 8.0],
                           road=road)
        entry = -8.0 / 5.0
    else:  # the pair's front vehicle 10 m before the bridge, the car 18 m
        pair = db.simulate(paper_bridge, [case1_vehicle, HEAVY], 5.0, offsets=[0.0, 8.0],
                           road=road, start=start, approach_length=10.0, exit_length=5.0)
        entry = 10.0 / 5.0
    alone = db.simulate(paper_bridge, case1_vehicle, 5.0, road=road, start=start,
                        traffic=TrafficVehicle(HEAVY, entry, 5.0), **kw)
    assert alone.time.size == pair.time.size
    scale = np.max(np.abs(pair.vehicle_acceleration))
    np.testing.assert_allclose(alone.vehicle_acceleration, pair.vehicle_acceleration,
                               atol=1e-9 * scale, rtol=0)


def test_the_opposite_direction_mirrors_the_bridge(paper_bridge):
    # A forward and B backward, against B forward and A backward: the same run mirrored
    # (x -> L - x on a uniform simply supported span, smooth road). Both damped, so that a
    # wrong sign of the backward contact's velocity (in c v N' and c v r') would show.
    a = db.SprungMass(1000.0, 170e3, 2000.0)
    one = db.simulate(paper_bridge, a, 5.0, traffic=TrafficVehicle(HEAVY, 0.0, 5.0, -1))
    two = db.simulate(paper_bridge, HEAVY, 5.0, traffic=TrafficVehicle(a, 0.0, 5.0, -1))
    scale = np.max(np.abs(one.vehicle_acceleration))
    # 1e-8: the mirrored mesh's shape functions are evaluated at mirrored positions, to
    # round-off in x (measured 2e-9)
    np.testing.assert_allclose(one.vehicle_acceleration, two.vehicle_acceleration[::-1],
                               atol=1e-8 * scale, rtol=0)
    np.testing.assert_allclose(one.bridge_displacement(10.0), two.bridge_displacement(20.0),
                               atol=1e-8 * np.max(np.abs(one.bridge_displacement(10.0))))
    # the wrong sign, for contrast: B going forward in the mirrored run is not the same
    three = db.simulate(paper_bridge, HEAVY, 5.0, traffic=TrafficVehicle(a, -1e6, 5.0, 1))
    assert np.max(np.abs(three.vehicle_acceleration[0] - one.vehicle_acceleration[1])) > 1e-3 * scale


def test_traffic_off_the_bridge_changes_nothing_and_lane_roads_are_its_own(paper_bridge,
                                                                          case1_vehicle):
    road = db.RoadProfile.iso8608("C", seed=1)
    base = db.simulate(paper_bridge, case1_vehicle, 10.0, road=road)
    late = db.simulate(paper_bridge, case1_vehicle, 10.0, road=road,
                       traffic=TrafficVehicle(HEAVY, 100.0, 10.0))
    # one more vehicle block in the convoy's matrices: the same numbers to round-off
    assert late.time.size == base.time.size
    np.testing.assert_allclose(late.vehicle_acceleration[0], base.vehicle_acceleration[0],
                               rtol=0, atol=1e-9 * np.max(np.abs(base.vehicle_acceleration)))
    # the run's road given as the lane's equals None; another lane road is read under the
    # traffic's contacts only
    same = db.simulate(paper_bridge, case1_vehicle, 10.0, road=road,
                       traffic=TrafficVehicle(HEAVY, 0.5, 12.0, -1))
    named = db.simulate(paper_bridge, case1_vehicle, 10.0, road=road,
                        traffic=TrafficVehicle(HEAVY, 0.5, 12.0, -1, road=road))
    # (the lanes' roads are evaluated on their own contacts' grids: the harmonic sum's
    # evaluation agrees to ~1e-10, measured 3e-10 of the peak acceleration)
    np.testing.assert_allclose(named.vehicle_acceleration, same.vehicle_acceleration,
                               rtol=0, atol=1e-8 * np.max(np.abs(same.vehicle_acceleration)))
    lane = db.RoadProfile.iso8608("C", seed=2)
    other = db.simulate(paper_bridge, case1_vehicle, 10.0, road=road,
                        traffic=TrafficVehicle(HEAVY, 0.5, 12.0, -1, road=lane))
    np.testing.assert_allclose(other.road_elevation[0], same.road_elevation[0], rtol=0,
                               atol=1e-12)  # m: the evaluation's round-off, as above
    np.testing.assert_allclose(other.road_elevation[1], lane.elevation(other.contact_x[1]))
    assert not np.allclose(other.road_elevation[1], same.road_elevation[1])


def test_a_batch_with_traffic_equals_its_single_runs(paper_bridge, case1_vehicle):
    roads = [db.RoadProfile.iso8608("B", seed=s) for s in range(3)]
    lane = db.RoadProfile.iso8608("B", seed=9)
    traffic = [TrafficVehicle(HEAVY, 0.2, 12.0, -1, road=lane), TrafficVehicle(HEAVY, 1.0, 8.0)]
    batch = db.simulate_batch(paper_bridge, case1_vehicle, 10.0, roads=roads, traffic=traffic)
    for i, road in enumerate(roads):
        one = db.simulate(paper_bridge, case1_vehicle, 10.0, road=road, traffic=traffic)
        # the batch's modal kernel against the single run's: round-off (1e-9 of the peak)
        np.testing.assert_allclose(batch.vehicle_acceleration[i], one.vehicle_acceleration,
                                   rtol=0, atol=1e-9 * np.max(np.abs(one.vehicle_acceleration)))


def test_the_stream_keeps_its_flow_spacing_and_shares():
    # 1200 vehicles/h, 30 % the other way, over 20 h of arrivals (24 000 vehicles): the
    # counts within 4 sigma of Poisson's (a shifted exponential's count has a smaller
    # variance: the bound holds a fortiori); no two arrivals of a lane closer than the
    # spacing at the mean speed
    traffic = Traffic(1200.0, Distribution.fixed(2000.0, "mass"),
                      Distribution.fixed(20.0, "speed"), opposite=0.3, spacing=25.0)
    drawn = traffic.draw(np.random.default_rng(4), 20 * 3600.0, L)
    forward = np.array([t.entry_time for t in drawn if t.direction == 1])
    backward = np.array([t.entry_time for t in drawn if t.direction == -1])
    for times, share in ((forward, 0.7), (backward, 0.3)):
        expected = 1200.0 * share * 20
        assert abs(times.size - expected) < 4 * np.sqrt(expected)
        assert np.min(np.diff(times)) >= 25.0 / 20.0 - 1e-12
    f = drawn[0].vehicle.frequency
    assert f == pytest.approx(2.0) and drawn[0].vehicle.mass == 2000.0
    # the same seed, the same stream
    again = traffic.draw(np.random.default_rng(4), 20 * 3600.0, L)
    assert [t.entry_time for t in again] == [t.entry_time for t in drawn]


def test_a_campaign_with_traffic_draws_each_pass_its_own(paper_bridge, case1_vehicle):
    # heavy traffic adds moving masses and excitation: each pass its own run; the same seed
    # gives the same numbers, and a flow of 0 the campaign without traffic
    traffic = Traffic(1500.0, Distribution.uniform(2000.0, 20000.0, "mass"),
                      Distribution.normal(15.0, 2.0, "speed"))
    c = Campaign(paper_bridge, case1_vehicle, db.RoadProfile.smooth(), 6,
                 Distribution.fixed(10.0, "speed"), sensor=db.Sensor(200.0, noise_rms=0.01),
                 traffic=traffic)
    a, b = run_campaign(c, seed=2), run_campaign(c, seed=2)
    np.testing.assert_array_equal(a.frequencies, b.frequencies)
    quiet = Campaign(paper_bridge, case1_vehicle, db.RoadProfile.smooth(), 6,
                     Distribution.fixed(10.0, "speed"), sensor=db.Sensor(200.0, noise_rms=0.01))
    zero = Campaign(paper_bridge, case1_vehicle, db.RoadProfile.smooth(), 6,
                    Distribution.fixed(10.0, "speed"), sensor=db.Sensor(200.0, noise_rms=0.01),
                    traffic=Traffic(0.0, traffic.mass, traffic.speed))
    np.testing.assert_array_equal(run_campaign(zero, seed=2).frequencies,
                                  run_campaign(quiet, seed=2).frequencies)
    assert not np.array_equal(a.frequencies, run_campaign(quiet, seed=2).frequencies,
                              equal_nan=True)


@pytest.mark.parametrize("make, match", [
    (lambda: TrafficVehicle(HEAVY, 0.0, 10.0, direction=0), "`direction` must be 1 or -1"),
    (lambda: TrafficVehicle(HEAVY, 0.0, 10.0, direction=True), "`direction` must be 1 or -1"),
    (lambda: TrafficVehicle(HEAVY, 0.0, -3.0), "`speed`"),
    (lambda: TrafficVehicle("truck", 0.0, 10.0), "traffic. vehicle must be a driveby Vehicle"),
    (lambda: Traffic(20000.0, Distribution.fixed(1e3, "mass"), Distribution.fixed(5.0, "speed")),
     "denser than the bridge can hold"),
    (lambda: Traffic(100.0, Distribution.fixed(1e3, "mass"), Distribution.fixed(5.0, "speed"),
                     opposite=1.5), "`opposite` must be a share"),
    (lambda: Traffic(-1.0, Distribution.fixed(1e3, "mass"), Distribution.fixed(5.0, "speed")),
     "traffic flow"),
])
def test_bad_traffic_is_named(make, match):
    with pytest.raises(InputError, match=match):
        make()


def test_bad_traffic_in_a_run_is_named(paper_bridge, case1_vehicle):
    short = db.RoadProfile.from_samples([-1.0, 31.0], [0.0, 0.0])
    with pytest.raises(InputError, match=r"`traffic\[0\]\.road` must cover"):
        db.simulate(paper_bridge, case1_vehicle, 10.0,
                    traffic=TrafficVehicle(HEAVY, -5.0, 10.0, road=short))
    with pytest.raises(InputError, match="`traffic` must be a TrafficVehicle"):
        db.simulate(paper_bridge, case1_vehicle, 10.0, traffic=[HEAVY])


def test_the_traffic_load_is_its_mass_on_the_bridge_as_the_mode_feels_it():
    # one 12 t sprung mass crossing the 30 m span at 15 m/s from t = 1 s, over 0-5 s: on
    # the bridge for 2 s of 5 (12 t x 0.4 = 4.8 t, to the time grid's 1e-3); weighted by
    # sin^2(pi x / L), whose mean over a crossing is 1/2: 2.4 t
    from driveby.model._traffic import traffic_load

    t = np.linspace(0.0, 5.0, 50001)
    tv = TrafficVehicle(db.SprungMass(12000.0, 1e6), 1.0, 15.0, -1)
    assert traffic_load(tv, t, L) == pytest.approx(4800.0, rel=1e-3)
    assert traffic_load(tv, t, L, lambda x: np.sin(np.pi * x / L) ** 2) == pytest.approx(
        2400.0, rel=1e-3)
    assert traffic_load((), t, L) == 0.0


def test_a_run_with_traffic_is_written_with_its_traffic(paper_bridge, case1_vehicle, tmp_path):
    # the NetCDF file holds every vehicle (the convoy, then the traffic) and says what the
    # traffic was
    import xarray as xr

    res = db.simulate(paper_bridge, case1_vehicle, 10.0,
                      traffic=TrafficVehicle(HEAVY, 0.5, 12.0, -1))
    res.to_netcdf(tmp_path / "run.nc")
    ds = xr.open_dataset(tmp_path / "run.nc", engine="scipy")
    assert ds.sizes["vehicle"] == 2 and "vehicle_1_acceleration" in ds
    assert "direction -1" in ds.attrs["traffic"] and "12 m/s" in ds.attrs["traffic"]
    ds.close()
    plain = db.simulate(paper_bridge, case1_vehicle, 10.0)
    assert plain.parameters()["traffic"] == "none"


def test_a_campaigns_passes_with_traffic_are_one_passes_call(paper_bridge, case1_vehicle,
                                                             monkeypatch):
    # every pass with traffic in one simulate_passes call (each its own contacts), none by
    # simulate_batch (each pass equals its single run: test_passes)
    import driveby.solver as solver

    traffic = Traffic(1500.0, Distribution.uniform(2000.0, 20000.0, "mass"),
                      Distribution.normal(15.0, 2.0, "speed"))
    c = Campaign(paper_bridge, case1_vehicle, db.RoadProfile.smooth(), 5,
                 Distribution.normal(10.0, 1.0, "speed"), sensor=db.Sensor(200.0, noise_rms=0.01),
                 traffic=traffic, speed_step=0.5)
    calls = {"passes": [], "batch": 0}
    real = solver.simulate_passes

    def passes(*a, **kw):
        calls["passes"].append(kw.get("traffic"))
        return real(*a, **kw)

    def batch(*a, **kw):
        calls["batch"] += 1
        raise AssertionError("simulate_batch called")

    monkeypatch.setattr(solver, "simulate_passes", passes)
    monkeypatch.setattr(solver, "simulate_batch", batch)
    r = run_campaign(c, seed=3)
    with_traffic = [t for t in calls["passes"] if t is not None]
    assert calls["batch"] == 0 and len(with_traffic) == 1
    assert sum(1 for t in with_traffic[0] if t) >= 4  # the passes that drew traffic
    assert np.isfinite(r.frequencies[:, 0]).sum() >= 4
