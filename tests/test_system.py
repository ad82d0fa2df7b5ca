"""The typed system shared by simulate and simulate_batch; one result model."""

import doctest
import importlib
import warnings

import numpy as np
import pytest

import driveby as db
from driveby import presets
from driveby.solver import run


@pytest.fixture(scope="module")
def half_car_runs():
    bridge = presets.paper_bridge(n_elements=10)
    car = db.HalfCar(body_mass=4000.0, pitch_inertia=8000.0, axle_mass=(300.0, 400.0),
                     front_distance=1.5, rear_distance=2.5, suspension_stiffness=2e5,
                     suspension_damping=5e3, tyre_stiffness=1.5e6, tyre_damping=300.0)
    road = db.RoadProfile.iso8608("B", seed=4)
    kw = dict(start="approach", approach_length=5.0, exit_length=2.0)
    single = db.simulate(bridge, car, 8.0, road=road, **kw)
    batch = db.simulate_batch(bridge, car, 8.0, roads=[road], **kw)
    return bridge, car, road, kw, single, batch


def test_a_system_assembled_once_runs_any_road(half_car_runs):
    bridge, car, road, kw, single, _ = half_car_runs
    system = db.solver.assemble(bridge, car, 8.0, roads=[road], options=db.RunOptions(**kw))
    assert system.time.size == single.time.size and system.dt == single.dt
    again = run(system, road)
    # the same system and road through the same kernel: bit-identical
    assert np.array_equal(again.vehicle_acceleration, single.vehicle_acceleration)
    smooth = run(system, db.RoadProfile.smooth())
    assert not np.allclose(smooth.vehicle_acceleration, single.vehicle_acceleration)


def test_on_the_bridge_means_the_same_for_every_result(half_car_runs):
    bridge, car, _, _, single, batch = half_car_runs
    # a half car (wheelbase 4 m) is on the bridge from its front axle reaching x = 0 to its
    # rear axle reaching x = L: longer than either axle alone
    on = single.on_bridge(0)
    assert np.array_equal(on, batch.on_bridge(0))
    x_front, x_rear = single.front_contact_x[0], single.rear_contact_x[0]
    assert np.allclose(x_front - x_rear, car.length)
    t_on = single.time[on]
    v = 8.0
    assert t_on[-1] - t_on[0] == pytest.approx((bridge.length + car.length) / v, abs=2 * single.dt)


def test_old_contact_names_are_gone_and_old_files_still_read(half_car_runs, tmp_path):
    # 0.x: the deprecated aliases are dropped; a record of driveby 0.1 (contact_position
    # per contact, with contact_vehicle) still gives each vehicle's front contact
    import xarray as xr

    from driveby.io._records import read_record

    _, _, _, _, single, batch = half_car_runs
    for obj, name in ((single, "contact_position"), (single, "contact_positions"),
                      (batch, "contact_position")):
        assert not hasattr(obj, name)
    assert single.contact_x.shape == (2, single.time.size)
    old = xr.Dataset({"time": ("time", single.time),
                      "vehicle_acceleration": (("vehicle", "time"), single.vehicle_acceleration),
                      "contact_position": (("contact", "time"), single.contact_x),
                      "contact_vehicle": ("contact", single.contact_vehicle)})
    old.to_netcdf(tmp_path / "old.nc", engine="scipy")
    rec = read_record(tmp_path / "old.nc")
    assert np.array_equal(rec.position, single.front_contact_x)


@pytest.mark.parametrize("kw, match", [
    (dict(start="middle"), "start"),
    (dict(approach_length=-1.0, start="approach"), "approach_length"),
    (dict(approach_length=5.0), "apply to start='approach' only"),
    (dict(dt=0.0), "dt"),
    (dict(gravity=-9.81), "gravity"),
    (dict(n_modes=0), "n_modes"),
    (dict(rigid_bridge="yes"), "rigid_bridge"),
    (dict(newmark=0.25), "newmark"),
])
def test_run_options_are_validated_with_the_name(kw, match):
    with pytest.raises(db.InputError, match=match):
        db.RunOptions(**kw)


def test_system_is_immutable(half_car_runs):
    bridge, car, road, kw, _, _ = half_car_runs
    system = db.solver.assemble(bridge, car, 8.0, roads=[road], options=db.RunOptions(**kw))
    with pytest.raises(AttributeError):
        system.dt = 1.0  # type: ignore[misc]


# modules whose docstrings carry examples (doctest runs them)
PUBLIC_MODULES = ["driveby.model.presets", "driveby.model._trucks", "driveby.model._sensor",
                  "driveby.solver._simulate", "driveby.solver._batch", "driveby.solver._system",
                  "driveby.solver._sources", "driveby.solver._time_step",
                  "driveby.analysis._spectra", "driveby.analysis._contact_point",
                  "driveby.analysis._identification", "driveby.analysis._pair",
                  "driveby.analysis._coupled", "driveby.analysis._detection",
                  "driveby.analysis._modal_state"]


@pytest.mark.parametrize("module", PUBLIC_MODULES)
def test_docstring_examples_run(module):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        result = doctest.testmod(importlib.import_module(module))
    assert result.attempted > 0 and result.failed == 0


def test_public_functions_have_numpydoc_sections():
    import inspect

    missing = []
    for name in db.__all__:
        obj = getattr(db, name)
        if inspect.isfunction(obj):
            doc = inspect.getdoc(obj) or ""
            missing += [f"{name}: {sec}" for sec in ("Parameters", "Returns", "Raises", "Examples")
                        if f"{sec}\n---" not in doc]
    assert not missing, missing


def test_run_options_travel_as_one_object():
    # simulate, simulate_batch and simulate_passes take the run's options as one RunOptions
    # (the same run, to the bit, as its keywords give); both at once are refused, naming
    # the keyword, unless it is left at its default
    bridge = presets.paper_bridge(n_elements=10)
    car = presets.case1_vehicle()
    road = db.RoadProfile.iso8608("B", seed=1)
    opts = db.RunOptions(start="approach", approach_length=2.0, dt=4e-4)  # finer than the rule
    a = db.simulate(bridge, car, 5.0, road=road, options=opts)
    b = db.simulate(bridge, car, 5.0, road=road, start="approach", approach_length=2.0, dt=4e-4)
    assert np.array_equal(a.vehicle_acceleration, b.vehicle_acceleration)
    c = db.simulate_batch(bridge, car, 5.0, roads=[road], options=opts)
    assert np.array_equal(c.vehicle_acceleration[0], a.vehicle_acceleration)
    passes = db.solver.simulate_passes(bridge, car, [5.0], roads=[road],
                                       options=db.RunOptions(start="approach",
                                                             approach_length=2.0))
    alone = db.solver.simulate_passes(bridge, car, [5.0], roads=[road], start="approach",
                                      approach_length=2.0)
    assert np.array_equal(passes.vehicle_acceleration, alone.vehicle_acceleration)
    with pytest.raises(db.InputError, match="`dt` and `options` are both given"):
        db.simulate(bridge, car, 5.0, options=opts, dt=1e-3)
    with pytest.raises(db.InputError, match=r"`options` must be a driveby\.RunOptions"):
        db.simulate(bridge, car, 5.0, options={"dt": 1e-3})
    with pytest.raises(db.InputError, match="steps every pass by `dx`"):
        db.solver.simulate_passes(bridge, car, [5.0], options=db.RunOptions(dt=1e-3))
    assert db.simulate(bridge, car, 5.0, options=opts, n_modes=3).time.size == a.time.size
