"""simulate_passes against simulate: passes of their own speed, stiffness and road on one
spatial grid (each pass's own time step dx / v)."""

import warnings

import numpy as np
import pytest

import driveby as db
from driveby.solver import pass_step, simulate_passes


@pytest.fixture(scope="module")
def setting():
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 12, damping_ratio=0.01)
    cars = [db.SprungMass(1000.0, 170e3, 2e3),
            db.QuarterCar(500.0, 60.0, 90e3, 1e3, 8e5, 50.0)]
    roads = [db.RoadProfile.iso8608("C", seed=s) for s in range(2)]
    return bridge, cars, roads


def _single(bridge, factor, fleet, speed, offsets, road, dt, **kw):
    own = bridge.with_rigidity(bridge.flexural_rigidity * factor, bridge.axial_rigidity * factor)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)  # finer than its own rule
        return db.simulate(own, fleet, speed, offsets, road=road, dt=dt, **kw)


@pytest.mark.parametrize("case", ["one contact", "quarter car and approach", "three contacts"])
def test_each_pass_equals_its_single_run(setting, case):
    # each pass is simulate at its own dt = dx / v on its own bridge and road: the same
    # algebra with per-pass constants (measured ~1e-10 of the peak: round-off; bound 1e-8).
    # Speeds, stiffness factors and roads all differ from pass to pass, and the contacts
    # stand at the same places at every step
    bridge, cars, roads = setting
    fleet, offsets, kw = {
        "one contact": ([cars[0]], None, {}),
        "quarter car and approach": (cars, [0.0, 4.0], dict(start="approach",
                                                           approach_length=2.0)),
        "three contacts": ([cars[0]] * 3, [0.0, 3.0, 6.0], {}),
    }[case]
    speeds = np.array([4.0, 5.0, 6.3, 4.0])
    factors = np.array([1.0, 0.97, 1.03, 1.05])
    road_of = [roads[0], roads[1], roads[0], roads[1]]
    res = simulate_passes(bridge, fleet, speeds, offsets, road_of, stiffness_factors=factors,
                          keep=("vehicle_acceleration", "vehicle_displacement"), **kw)
    np.testing.assert_allclose(res.dt * speeds, res.dx, rtol=1e-12)
    assert res.dx <= pass_step(bridge.with_rigidity(bridge.flexural_rigidity * 1.05),
                               fleet, 4.0, roads[0]) * (1 + 1e-12)
    for k in range(4):
        one = _single(bridge, factors[k], fleet, speeds[k], offsets, road_of[k], res.dt[k], **kw)
        assert one.time.size == res.n_steps
        np.testing.assert_allclose(one.time, res.time(k), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(one.contact_x, res.contact_x, rtol=0, atol=1e-9)
        for name in ("vehicle_acceleration", "vehicle_displacement"):
            a, b = getattr(res, name)[k], getattr(one, name)
            assert np.max(np.abs(a - b)) < 1e-8 * np.max(np.abs(b)), name
    # the passes differ (the equality above is not the same run four times)
    acc = res.vehicle_acceleration
    assert np.max(np.abs(acc[0] - acc[3])) > 1e-3 * np.max(np.abs(acc[0]))


def test_a_truncated_basis_converges_and_all_modes_are_exact(setting):
    bridge, cars, roads = setting
    speeds = [4.0, 6.0]
    full = simulate_passes(bridge, cars[0], speeds, roads=[roads[0]] * 2).vehicle_acceleration
    scale = np.max(np.abs(full))
    err = [np.max(np.abs(simulate_passes(bridge, cars[0], speeds, roads=[roads[0]] * 2,
                                         bridge_modes=k).vehicle_acceleration - full)) / scale
           for k in (3, 6, 12, 24)]
    # the n^-4 static part of the modes left out (as simulate_batch's truncation)
    assert err[0] > err[1] > err[2] > 0 and err[1] < 1.5e-4 and err[3] == 0.0


def test_passes_refuse_bad_input(setting):
    bridge, cars, roads = setting
    for kw, match in ((dict(speeds=[]), "non-empty"), (dict(speeds=[4.0, -1.0]), "speeds > 0"),
                      (dict(speeds=[4.0], roads=roads), "one road per pass"),
                      (dict(speeds=[4.0], stiffness_factors=[0.0]), "one factor > 0"),
                      (dict(speeds=[4.0], keep=("contact_force",)), "`keep` entries")):
        with pytest.raises(db.InputError, match=match):
            simulate_passes(bridge, cars[0], **kw)
    springs = bridge.with_rigidity(bridge.flexural_rigidity, support_springs=(1e9, 0.0))
    with pytest.raises(db.InputError, match="support springs"):
        simulate_passes(springs, cars[0], [4.0, 5.0], stiffness_factors=[1.0, 0.9])
    with pytest.warns(db.TimeStepWarning, match="coarser than the accuracy rule"):
        simulate_passes(bridge, cars[0], [4.0], dx=0.5)


def test_passes_with_traffic_are_one_call_each_equal_to_its_single_run(setting):
    # each pass its own traffic (other vehicles, their speeds, directions and lane roads):
    # its contacts are its own, integrated in one call (padding the passes' tables to the
    # most contacts and DOFs); each pass is simulate of that pass with its traffic at its
    # dt (round-off: ~1e-10 of the peak, bound 1e-8), a pass without traffic among them
    # too; the step meets every pass's rule with its traffic (faster and stiffer ones)
    from driveby.model import TrafficVehicle

    bridge, cars, roads = setting
    heavy = db.SprungMass(8000.0, 8000.0 * (2 * np.pi * 2.5) ** 2, 2e3)
    lorry = db.QuarterCar(4000.0, 300.0, 3e5, 8e3, 2e6, 200.0)
    traffic = [[TrafficVehicle(heavy, 0.5, 14.0, -1, roads[1])],
               [],
               [TrafficVehicle(heavy, 1.0, 9.0), TrafficVehicle(lorry, 2.0, 22.0, -1)]]
    speeds, factors = np.array([4.0, 5.0, 6.0]), np.array([1.0, 0.97, 1.02])
    res = simulate_passes(bridge, cars[0], speeds, roads=[roads[0]] * 3,
                          stiffness_factors=factors, traffic=traffic)
    for k in range(3):
        need = pass_step(bridge.with_rigidity(bridge.flexural_rigidity * 1.02), cars[0],
                         float(speeds[k]), roads[0], traffic=traffic[k])
        assert res.dx <= need * (1 + 1e-12)
        one = _single(bridge, factors[k], cars[0], speeds[k], None, roads[0], res.dt[k],
                      traffic=traffic[k] or None)
        a, b = res.vehicle_acceleration[k, 0], one.vehicle_acceleration[0]
        assert a.size == b.size and np.max(np.abs(a - b)) < 1e-8 * np.max(np.abs(b)), k
    # the traffic is felt: the first pass without its traffic differs
    quiet = simulate_passes(bridge, cars[0], speeds[:1], roads=[roads[0]], dx=res.dx)
    assert np.max(np.abs(quiet.vehicle_acceleration[0, 0] - res.vehicle_acceleration[0, 0])) \
        > 1e-3 * np.max(np.abs(quiet.vehicle_acceleration[0, 0]))
    # the passes' stacked contact tables are counted before any is made (the convoy's own
    # run needs ~4 MB here, the three passes' tables more than 10 MB)
    with pytest.raises(db.InputError, match="the passes' contact tables"):
        simulate_passes(bridge, cars[0], speeds, roads=[roads[0]] * 3,
                        stiffness_factors=factors, traffic=traffic, memory_limit=1e7)
    with pytest.raises(db.InputError, match="`traffic` must hold one entry"):
        simulate_passes(bridge, cars[0], speeds, traffic=traffic[:2])
    with pytest.raises(db.InputError, match="`traffic` must be a TrafficVehicle"):
        simulate_passes(bridge, cars[0], speeds, traffic=[["car"], [], []])
