"""A crossing's recorded quantities are declared once (`driveby.io.VARIABLES`): NetCDF,
result.csv, the scenario report's figures and a batch's keepable set are read off them."""

import numpy as np
import pytest

import driveby as db
from driveby.app import scenario
from driveby.io import KEEPABLE, VARIABLES, Variable, variable


def test_every_declaration_is_what_the_files_hold(tmp_path):
    b = db.Bridge.simply_supported(12.0, 27.5e9, 0.175, 1000.0, 2.0, 6)
    res = db.simulate(b, db.SprungMass(1000.0, 170e3), 10.0)
    ds = res.to_dataset()
    for var in VARIABLES:
        assert ds[var.name].dims == var.dims
        assert ds[var.name].attrs == {"units": var.unit, "long_name": var.meaning}
        np.testing.assert_array_equal(ds[var.name].values, var.of(res))
    assert set(KEEPABLE) == {"vehicle_acceleration", "vehicle_displacement"}
    assert db.solver.KEEPABLE == KEEPABLE
    # a rigid bridge has no bridge histories: those variables are left out, not empty
    rigid = db.simulate(b, db.SprungMass(1000.0, 170e3), 10.0, rigid_bridge=True).to_dataset()
    assert "midspan_displacement" not in rigid and "vehicle_acceleration" in rigid


def test_a_new_declaration_reaches_netcdf_csv_and_the_report(tmp_path, monkeypatch):
    # one more declared quantity (here derived from the run: the body's jerk) is written to
    # result.nc, has result.csv columns and a figure in report.html, with nothing else
    # changed
    import driveby.io._variables as declared

    jerk = Variable("vehicle_jerk", ("vehicle", "time"), "m s-3", "body jerk, up",
                    get=lambda r: np.gradient(r.vehicle_acceleration, r.dt, axis=1),
                    csv="jerk_{i}", plot="vehicle_jerk")
    # (as an edit of the tuple in io/_variables.py would be: seen by io and by its importers)
    monkeypatch.setattr(declared, "VARIABLES", (*VARIABLES, jerk))
    monkeypatch.setattr(db.io, "VARIABLES", (*VARIABLES, jerk))
    sc = scenario.parse_scenario({"bridge": {"length": 12.0, "n_elements": 6},
                                  "motion": {"speed": 10.0}, "output": {"csv": True}})
    scenario.run_scenario(sc, tmp_path / "run")
    import xarray as xr

    with xr.open_dataset(tmp_path / "run" / "result.nc") as ds:
        assert ds["vehicle_jerk"].attrs["units"] == "m s-3"
        res_acc = ds["vehicle_acceleration"].values
        dt = float(ds["time"][1] - ds["time"][0])
        np.testing.assert_allclose(ds["vehicle_jerk"].values, np.gradient(res_acc, dt, axis=1))
    header = (tmp_path / "run" / "result.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["time", "acceleration_0", "position_0", "jerk_0"]
    assert (tmp_path / "run" / "vehicle_jerk.png").is_file()
    assert "<h2>body jerk, up</h2>" in (tmp_path / "run" / "report.html").read_text()
    assert variable("vehicle_acceleration").csv == "acceleration_{i}"


def test_every_crossing_gives_its_records_as_one_type():
    # a single run, a batch's realization and a pass are each a Record (time, each
    # vehicle's body acceleration, its front-contact x), as measured data are; a vehicle's
    # Track is the tuple every method reads (t, a, x)
    from driveby.analysis import Measurement
    from driveby.io import Record, Track
    from driveby.solver import simulate_passes

    b = db.Bridge.simply_supported(12.0, 27.5e9, 0.175, 1000.0, 2.0, 6)
    car = db.SprungMass(1000.0, 170e3)
    one = db.simulate(b, [car, car], 10.0, offsets=[0.0, 3.0])
    rec = one.record()
    assert isinstance(rec, Record) and rec.n_vehicles == 2
    t, a, x = one.track(1)
    np.testing.assert_array_equal(t, one.time)
    np.testing.assert_array_equal(a, one.vehicle_acceleration[1])
    np.testing.assert_array_equal(x, one.front_contact_x[1])
    roads = [db.RoadProfile.iso8608("A", seed=s) for s in range(2)]
    batch = db.simulate_batch(b, car, 10.0, roads=roads, dt=one.dt)
    np.testing.assert_array_equal(batch.track(0, k=1).acceleration,
                                  batch.vehicle_acceleration[1, 0])
    passes = simulate_passes(b, car, [8.0, 10.0])
    assert isinstance(passes.track(0, k=1), Track)
    np.testing.assert_array_equal(passes.record(1).time, passes.time(1))
    m = Measurement.of(rec, car, 12.0)
    assert m.single == () and len(m.pair) == 2
    for got, want in zip(m.connected(2), rec.tracks(), strict=True):
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)
    # the pair's residual is a view of the same kind: the "pair" method's record
    from driveby.analysis import methods, subtract_records

    pair = subtract_records(*one.track(0)[::2], one.track(0)[1], *one.track(1)[::2],
                            one.track(1)[1], window=(0.0, 12.0))
    t_p, a_p, x_p = pair.track()
    t_m, a_m = methods()[1].record(m)
    np.testing.assert_array_equal(x_p, pair.position)
    np.testing.assert_array_equal(t_p, t_m)
    np.testing.assert_array_equal(a_p, a_m)
    assert pair.record().n_vehicles == 1
    with pytest.raises(db.InputError, match="realization k"):
        batch.record()
    with pytest.raises(db.InputError, match="no realization index"):
        one.record(k=0)
    with pytest.raises(db.InputError, match=r"vehicle index must be in 0\.\.1"):
        rec.track(2)
