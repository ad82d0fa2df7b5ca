"""simulate_batch against simulate (the same equations, many right-hand sides)."""

import warnings

import numpy as np
import pytest

import driveby as db


@pytest.fixture(scope="module")
def setting():
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 12, damping_ratio=0.01)
    cars = [db.SprungMass(1000.0, 170e3, 2e3),
            db.QuarterCar(500.0, 60.0, 90e3, 1e3, 8e5, 50.0)]
    roads = [db.RoadProfile.iso8608("C", seed=s) for s in range(5)]
    roads.append(db.RoadProfile.smooth())
    return bridge, cars, roads


@pytest.mark.parametrize("start", ["on-bridge", "approach"])
def test_batch_equals_single_runs(setting, start):
    bridge, cars, roads = setting
    kw = dict(offsets=[0.0, 4.0], start=start)
    if start == "approach":
        kw["approach_length"] = 2.0
    batch = db.simulate_batch(bridge, cars, 4.0, roads=roads, chunk_size=4,
                              keep=("vehicle_acceleration", "vehicle_displacement"), **kw)
    assert batch.vehicle_acceleration.shape == (len(roads), 2, batch.time.size)
    for k in (0, 3, 5):
        single = db.simulate(bridge, cars, 4.0, road=roads[k], **kw)
        assert np.array_equal(single.time, batch.time)
        for name in ("vehicle_acceleration", "vehicle_displacement"):
            a, b = getattr(batch, name)[k], getattr(single, name)
            # same algebra, different operation order: round-off (measured ~1e-11)
            assert np.max(np.abs(a - b)) < 1e-8 * np.max(np.abs(b)), name
        np.testing.assert_allclose(batch.front_contact_x, single.front_contact_x)


def test_batch_without_dashpots_under_the_contacts_equals_single_runs():
    # no contact dashpot (an undamped sprung mass, a quarter car without tyre damping): the
    # batch does not evaluate the road's slope (it enters only as c_j v r'), the single run
    # does; histories equal to round-off as above, displacements recorded only when kept
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 12)
    cars = [db.SprungMass(1000.0, 170e3), db.QuarterCar(500.0, 60.0, 90e3, 1e3, 8e5, 0.0)]
    roads = [db.RoadProfile.iso8608("C", seed=s) for s in range(3)]
    batch = db.simulate_batch(bridge, cars, 4.0, offsets=[0.0, 4.0], roads=roads)
    assert batch.vehicle_displacement is None
    for k in (0, 2):
        single = db.simulate(bridge, cars, 4.0, offsets=[0.0, 4.0], road=roads[k])
        a, b = batch.vehicle_acceleration[k], single.vehicle_acceleration
        assert np.max(np.abs(a - b)) < 1e-8 * np.max(np.abs(b))


def test_reduce_streams_without_keeping(setting):
    bridge, cars, roads = setting
    peaks = db.simulate_batch(bridge, cars, 4.0, offsets=[0.0, 4.0], roads=roads, keep=(),
                              chunk_size=2,
                              reduce=lambda c: (c.first_road, np.max(np.abs(c.vehicle_acceleration),
                                                                axis=2)))
    assert peaks.vehicle_acceleration is None
    assert [start for start, _ in peaks.reduced] == [0, 2, 4]
    stacked = np.concatenate([m for _, m in peaks.reduced])
    full = db.simulate_batch(bridge, cars, 4.0, offsets=[0.0, 4.0], roads=roads)
    np.testing.assert_allclose(stacked, np.max(np.abs(full.vehicle_acceleration), axis=2))


def test_batch_bad_input(setting):
    bridge, cars, _ = setting
    with pytest.raises(db.InputError, match="roads"):
        db.simulate_batch(bridge, cars[0], 2.0, roads=[])
    with pytest.raises(db.InputError, match="keep"):
        db.simulate_batch(bridge, cars[0], 2.0, roads=[db.RoadProfile.smooth()], keep=("x",))
    with warnings.catch_warnings():
        warnings.simplefilter("error", db.TimeStepWarning)
        with pytest.raises(db.TimeStepWarning):
            db.simulate_batch(bridge, cars[0], 2.0, roads=[db.RoadProfile.smooth()], dt=0.05)


@pytest.mark.parametrize("kind", ["simple, damped", "continuous, damped", "trucks"])
def test_modal_kernel_equals_the_banded_one(monkeypatch, kind):
    # the modal batch kernel is the banded one in the bridge's modal coordinates (all modes
    # kept): vehicle histories equal to round-off (measured ~1e-10 of the peak; 1e-8 as in
    # the batch-vs-single check above), on one span, three spans and a two-body truck
    import driveby.solver._batch as batch_module

    if kind == "continuous, damped":
        bridge = db.Bridge.continuous([20.0, 25.0, 20.0], 3e10, 0.9, 5000.0, 1.5, 6,
                                      damping_ratio=0.02)
        vehicles, offsets = [db.SprungMass(1000.0, 170e3, 2e3)], [0.0]
    elif kind == "trucks":
        bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 10)
        vehicles, offsets = [db.Truck.preset("vbi2d-2axle-E01")], [0.0]
    else:
        bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 12,
                                            damping_ratio=0.01)
        vehicles = [db.SprungMass(1000.0, 170e3, 2e3),
                    db.QuarterCar(500.0, 60.0, 90e3, 1e3, 8e5, 50.0)]
        offsets = [0.0, 4.0]
    roads = [db.RoadProfile.iso8608("B", seed=s) for s in range(3)]
    system = db.solver.assemble(bridge, vehicles, 6.0, offsets, roads)
    assert db.solver._modes.modal_basis(system) is not None  # the modal path applies
    runs = {}
    for modal in (True, False):
        monkeypatch.setattr(batch_module, "MODAL", modal)
        runs[modal] = db.simulate_batch(bridge, vehicles, 6.0, offsets=offsets, roads=roads,
                                        keep=("vehicle_acceleration", "vehicle_displacement"))
    for name in ("vehicle_acceleration", "vehicle_displacement"):
        a, b = getattr(runs[True], name), getattr(runs[False], name)
        assert np.max(np.abs(a - b)) < 1e-8 * np.max(np.abs(b)), name


def test_modal_basis_refuses_a_damping_its_modes_do_not_diagonalise():
    # a dashpot at one DOF (not Rayleigh) couples the modes: the modal kernel must not be
    # used (None), while the bridge's own Rayleigh damping is diagonal in them
    from types import SimpleNamespace

    from driveby.solver._modes import modal_basis

    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 8, damping_ratio=0.02)
    system = db.solver.assemble(bridge, db.SprungMass(1000.0, 170e3), 4.0,
                         roads=[db.RoadProfile.smooth()])
    phi, d, c, to_modal = modal_basis(system)
    nb = system.n_bridge_dof
    assert np.allclose(to_modal @ phi, np.eye(nb), atol=1e-10)  # Phi^T M Phi = I
    assert np.all(c > 0) and np.all(d > 0)
    local = np.zeros_like(system.matrices.cband)
    local[0, nb // 2] = 5e4  # one dashpot to ground at a mid-span DOF
    lumped = SimpleNamespace(matrices=system.matrices._replace(cband=local), n_bridge_dof=nb)
    assert modal_basis(lumped) is None


def test_what_is_kept_is_what_a_full_run_records(setting):
    # the kernel writes straight into the kept arrays and skips what nobody keeps: keeping
    # one of the two histories must give exactly the full run's (same kernel, same order)
    bridge, cars, roads = setting
    kw = dict(offsets=[0.0, 4.0], roads=roads[:3], chunk_size=2)
    full = db.simulate_batch(bridge, cars, 4.0, keep=KEEP_BOTH, **kw)
    only = db.simulate_batch(bridge, cars, 4.0, keep=("vehicle_displacement",), **kw)
    assert only.vehicle_acceleration is None
    assert np.array_equal(only.vehicle_displacement, full.vehicle_displacement)


KEEP_BOTH = ("vehicle_acceleration", "vehicle_displacement")


@pytest.mark.parametrize("kind", ["damped, rough", "truck, approach", "continuous, quarter car"])
def test_a_single_run_steps_in_modal_coordinates_as_the_banded_kernel(monkeypatch, kind):
    # simulate picks the modal kernel where the bridge's damping is classical; every
    # history it returns equals the banded single-road kernel's to round-off: measured
    # 1e-10 (vehicle, contacts) to 4e-8 (the bridge's DOF accelerations of a truck run,
    # the highest modes' round-off through Phi); 1e-7 of each history's peak asserted
    from driveby.solver import _simulate

    if kind == "damped, rough":
        bridge = db.presets.paper_bridge(damping_ratio=0.02)
        vehicle, speed = db.presets.case1_vehicle(), 5.0
        kw = {"road": db.RoadProfile.iso8608("B", seed=1)}
    elif kind == "truck, approach":
        bridge, vehicle, speed = db.presets.paper_bridge(), db.Truck.preset("vbi2d-2axle-E01"), 10.0
        kw = {"start": "approach", "approach_length": 2.0}
    else:
        bridge = db.Bridge.continuous([20.0, 25.0], 3e10, 0.9, 5000.0, 1.5, 8, damping_ratio=0.01)
        vehicle, speed = db.QuarterCar(500.0, 60.0, 90e3, 1e3, 8e5, 50.0), 5.0
        kw = {"road": db.RoadProfile.iso8608("C", seed=3)}
    assert db.solver._modes.modal_basis(
        db.solver.assemble(bridge, vehicle, speed, roads=[kw.get("road", db.RoadProfile.smooth())],
                           options=db.RunOptions(**{k: v for k, v in kw.items() if k != "road"}))
    ) is not None
    monkeypatch.setattr(_simulate, "MODAL", False)
    banded = db.simulate(bridge, vehicle, speed, **kw)
    monkeypatch.setattr(_simulate, "MODAL", True)
    modal = db.simulate(bridge, vehicle, speed, **kw)
    for name in ("vehicle_acceleration", "vehicle_displacement", "contact_force",
                 "contact_displacement", "contact_velocity", "contact_acceleration",
                 "bridge_dof_displacement", "bridge_dof_velocity", "bridge_dof_acceleration"):
        a, b = getattr(banded, name), getattr(modal, name)
        if a is None:  # an undamped bridge keeps no velocities, either way
            assert b is None, name
            continue
        assert np.max(np.abs(a - b)) <= 1e-7 * np.max(np.abs(a)), name
    for i, states in enumerate(banded.vehicle_states):
        assert np.max(np.abs(states.acceleration - modal.vehicle_states[i].acceleration)) <= \
            1e-7 * np.max(np.abs(states.acceleration))
    x = bridge.midspans[0]
    m0, m1 = banded.bending_moment(x), modal.bending_moment(x)
    assert np.max(np.abs(m0 - m1)) <= 1e-7 * np.max(np.abs(m0))


def test_the_bridge_histories_of_a_modal_run_are_its_own_on_a_second_pass():
    # a modal single run records its vehicles and contacts; the bridge's DOF histories are
    # computed when first asked for, by running the same inputs again while recording the
    # modal displacements (`_replay_modal`): the same kernel on the same numbers, so the
    # same histories to the bit as a first pass that records them
    from driveby.solver import _simulate

    bridge = db.presets.paper_bridge(n_elements=10, damping_ratio=0.02)
    road = db.RoadProfile.iso8608("B", seed=2)
    res = db.simulate(bridge, db.presets.case1_vehicle(), 5.0, road=road)
    system = db.solver.assemble(bridge, db.presets.case1_vehicle(), 5.0, roads=[road])
    modes = db.solver._modes.modal_basis(system)
    under = road.derivatives(system.contact_x, (0, 1, 2))
    state = system.initial_state(under[0][:, 0], under[1][:, 0])
    nt, nb = system.time.size, system.n_bridge_dof
    first_pass = np.empty((nt, nb))
    _simulate._modal_pass(system, modes, under, state,
                          (first_pass, np.empty((3, 0, 0)), np.empty((6, 1, 0))), None)
    assert np.array_equal(res.bridge_dof_displacement, first_pass @ modes[0].T)
    assert res.bridge_dof_velocity is not None  # a damped bridge: its rates, replayed


@pytest.mark.parametrize("n_cars", [1, 2, 3])
def test_realizations_of_their_own_stiffness_equal_single_runs(setting, n_cars):
    # stiffness_factors: each column its own modal stiffness and damping in the shared
    # modes (and its own S: closed forms for one and two contacts, LU for more); each
    # equals simulate on its own bridge at the batch's step (the stiffest bridge's rule).
    # The quarter car has two contacts' worth of DOFs and one contact; three vehicles give
    # three contacts. Round-off bound as above (measured ~1e-10).
    bridge, cars, roads = setting
    fleet = [cars[0], cars[1], cars[0]][:n_cars]
    offsets = [0.0, 4.0, 8.0][:n_cars]
    factors = [0.97, 1.0, 1.04, 0.97]
    batch = db.simulate_batch(bridge, fleet, 4.0, offsets, roads=roads[:4],
                              stiffness_factors=factors)
    stiffest = bridge.with_rigidity(bridge.flexural_rigidity * 1.04, bridge.axial_rigidity * 1.04)
    assert batch.dt == db.simulate(stiffest, fleet, 4.0, offsets, road=roads[0]).dt
    for k, f in enumerate(factors):
        own = bridge.with_rigidity(bridge.flexural_rigidity * f, bridge.axial_rigidity * f)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", db.TimeStepWarning)  # finer than its own rule
            single = db.simulate(own, fleet, 4.0, offsets, road=roads[k], dt=batch.dt)
        a, b = batch.vehicle_acceleration[k], single.vehicle_acceleration
        assert np.max(np.abs(a - b)) < 1e-8 * np.max(np.abs(b))
    # a factor changes the answer (the check above is not vacuous)
    plain = db.simulate_batch(bridge, fleet, 4.0, offsets, roads=roads[:4], dt=batch.dt)
    assert np.max(np.abs(plain.vehicle_acceleration[0] - batch.vehicle_acceleration[0])) > 1e-4 * \
        np.max(np.abs(plain.vehicle_acceleration[0]))


def test_stiffness_factors_on_bridges_that_share_no_modes_run_apart():
    # support springs do not scale with E: the modes differ, so each factor is its own
    # batch (at the stiffest's step, put back in order); the same numbers as single runs
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 12,
                                        damping_ratio=0.01).with_rigidity(
        np.full(12, 27.5e9 * 0.175), support_springs=(1e9, 0.0))
    car = db.SprungMass(1000.0, 170e3, 2e3)
    roads = [db.RoadProfile.iso8608("B", seed=s) for s in range(3)]
    factors = [0.95, 1.05, 0.95]
    got = []
    batch = db.simulate_batch(bridge, car, 5.0, roads=roads, stiffness_factors=factors,
                              reduce=lambda part: (part.first_road, part.n_roads), chunk_size=2)
    assert batch.reduced == [(0, 2), (2, 1)]
    for k, f in enumerate(factors):
        own = bridge.with_rigidity(bridge.flexural_rigidity * f, bridge.axial_rigidity * f)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", db.TimeStepWarning)
            single = db.simulate(own, car, 5.0, road=roads[k], dt=batch.dt)
        got.append(np.max(np.abs(batch.vehicle_acceleration[k, 0] - single.vehicle_acceleration[0]))
                   / np.max(np.abs(single.vehicle_acceleration)))
    assert max(got) < 1e-8


def test_a_modal_truncation_converges_to_the_full_basis(setting):
    # bridge_modes: the lowest modes only. The left-out modes' static part falls as n^-4
    # (a simply supported beam's point-load series; the slope's as n^-3), so the error
    # falls fast with the modes kept (measured on this 24-DOF bridge, class C, 5 m/s:
    # 3.1e-4, 4.7e-5, 6.5e-6 of the peak at 3, 6, 12 modes; bounds 3x those); all modes
    # kept is the full basis exactly
    bridge, cars, roads = setting
    full = db.simulate_batch(bridge, cars[0], 5.0, roads=roads[:2])
    scale = np.max(np.abs(full.vehicle_acceleration))
    err = [np.max(np.abs(db.simulate_batch(bridge, cars[0], 5.0, roads=roads[:2],
                                           bridge_modes=k).vehicle_acceleration
                         - full.vehicle_acceleration)) / scale for k in (3, 6, 12)]
    assert err[0] > err[1] > err[2] > 0
    assert err[0] < 1e-3 and err[1] < 1.5e-4 and err[2] < 2e-5
    assert np.array_equal(db.simulate_batch(bridge, cars[0], 5.0, roads=roads[:2],
                                            bridge_modes=99).vehicle_acceleration,
                          full.vehicle_acceleration)


def test_stiffness_factors_and_modes_refuse_bad_input(setting):
    bridge, cars, roads = setting
    for bad, match in (([1.0], "one factor per road"), ([1.0, -1.0], r"stiffness_factors\[1\]"),
                       ([1.0, np.nan], r"stiffness_factors\[1\]"), ("ab", "numbers > 0")):
        with pytest.raises(db.InputError, match=match):
            db.simulate_batch(bridge, cars[0], 5.0, roads=roads[:2], stiffness_factors=bad)
    with pytest.raises(db.InputError, match="`bridge_modes` must be an integer"):
        db.simulate_batch(bridge, cars[0], 5.0, roads=roads[:2], bridge_modes=0)
