"""One model vocabulary: the same tables for scenario files, sweep files and the command
line's vehicle flags; any model field swept by its path; today's grid keys as names."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

import driveby as db
from driveby.app import cli, scenario, sweep
from driveby.app.sweep import run as sweep_run
from driveby.app.sweep import spec as sweep_spec
from driveby.io import _schema as schema

DOCS = Path(__file__).resolve().parents[1] / "docs"
# cheap points: a 10 m span of 5 elements crossed at 10 m/s
BASE = {"bridge": {"length": 10.0, "n_elements": 5}}


def _rows(spec):
    return sweep_run.evaluate_points(spec, spec.points())


def test_every_toml_under_docs_and_every_printed_example_parses(tmp_path):
    from driveby.app.campaign import EXAMPLE as CAMPAIGN_EXAMPLE
    from driveby.app.campaign import load_campaign
    from driveby.app.grammar import file_kind, old_spelling, sweep_tables

    kinds = []
    for path in sorted(DOCS.rglob("*.toml")):
        data = tomllib.loads(path.read_text())
        kind = file_kind(data)  # one grammar: the tables say which command reads it
        kinds.append(kind)
        assert old_spelling(data, kind) is None, path
        if kind == "campaign":
            load_campaign(path)
        elif kind == "sweep":
            sweep.load_spec(path)
        else:
            scenario.parse_scenario(data, base=path.parent)
    assert set(kinds) == {"scenario", "sweep", "campaign"}
    scenario.parse_scenario(tomllib.loads(scenario.EXAMPLE))
    sweep.parse_spec(sweep_tables(tomllib.loads(sweep.EXAMPLE)))
    example = tmp_path / "campaign.toml"
    example.write_text(CAMPAIGN_EXAMPLE)
    load_campaign(example)


def test_a_scenario_and_a_sweep_build_the_same_models_from_the_same_tables():
    bridge = {"type": "continuous", "spans": [10.0, 12.0], "elements_per_span": 4,
              "damping_ratio": 0.02}
    half_car = {"type": "half_car", "body_mass": 1200.0, "pitch_inertia": 1800.0,
                "axle_mass": 80.0, "front_distance": 1.2, "rear_distance": 1.4,
                "suspension_stiffness": 3e4, "suspension_damping": 2e3,
                "tyre_stiffness": 2e5, "tyre_damping": 0.0}
    sc = scenario.parse_scenario({"bridge": bridge, "vehicles": [half_car]})
    spec = sweep.parse_spec({"bridge": bridge, "vehicle": half_car,
                             "grid": {"speed": [10.0]}})
    point = spec.points()[0]
    b, v = sweep_spec.base_bridge(spec, point), sweep_spec.point_vehicle(spec, point)
    # a continuous bridge and a half car in a sweep: new, because it is one vocabulary
    assert np.allclose(b.frequencies(4), sc.bridge.frequencies(4), rtol=1e-12)
    assert np.allclose(v.frequencies(), sc.vehicles[0].frequencies(), rtol=1e-12)
    # a sprung mass given by its frequency, in either file
    sm = scenario.parse_scenario({"vehicles": [{"mass": 1000.0, "frequency": 2.0}]})
    assert sm.vehicles[0].frequency == pytest.approx(2.0, rel=1e-12)


def test_any_model_field_is_swept_by_its_path():
    # the bridge's damping, a half car's pitch inertia, a truck's suspension: fields of the
    # same tables, no grid key written for them in code; each row equals the row of a
    # sweep whose table holds that value (same model, same numbers)
    half_car = {"type": "half_car", "body_mass": 1200.0, "pitch_inertia": 1800.0,
                "axle_mass": 80.0, "front_distance": 1.2, "rear_distance": 1.4,
                "suspension_stiffness": 3e4, "suspension_damping": 2e3,
                "tyre_stiffness": 2e5, "tyre_damping": 0.0}
    spec = sweep.parse_spec(BASE | {"vehicle": half_car, "grid": {
        "speed": [10.0], "vehicle.pitch_inertia": [900.0, 3600.0],
        "bridge.damping_ratio": [0.0, 0.03]}})
    rows = _rows(spec)
    assert len(rows) == 4 and all("vehicle.pitch_inertia" in r for r in rows)
    for row in rows:
        fixed = sweep.parse_spec({
            "bridge": BASE["bridge"] | {"damping_ratio": row["bridge.damping_ratio"]},
            "vehicle": half_car | {"pitch_inertia": row["vehicle.pitch_inertia"]},
            "grid": {"speed": [10.0]}})
        ref = _rows(fixed)[0]
        for key in ("single_frequency_1", "pair_frequency_1", "vehicle_frequency"):
            assert ref[key] == pytest.approx(row[key], rel=1e-12, nan_ok=True)
    pitch = {r["vehicle.pitch_inertia"] for r in rows}
    assert pitch == {900.0, 3600.0}
    # a truck's axle by its path into the [models] table
    truck = {"type": "truck", "bodies": [{"name": "body", "mass": 8000.0,
                                          "pitch_inertia": 2.5e4, "cg": 2.0}],
             "axles": [{"x": 4.0, "body": "body", "mass": 400.0,
                        "suspension_stiffness": 4e5, "suspension_damping": 1e4,
                        "tyre_stiffness": 1.6e6, "tyre_damping": 0.0},
                       {"x": 0.0, "body": "body", "mass": 600.0,
                        "suspension_stiffness": 8e5, "suspension_damping": 2e4,
                        "tyre_stiffness": 3.2e6, "tyre_damping": 0.0}]}
    spec = sweep.parse_spec(BASE | {"models": {"t": truck}, "grid": {
        "speed": [10.0], "vehicle_model": ["t"], "spacing": [6.0],
        "models.t.axles.1.suspension_stiffness": [4e5, 1.6e6]}})
    f_v = [r["vehicle_frequency"] for r in _rows(spec)]
    assert f_v[0] < f_v[1]  # a stiffer rear suspension raises the body bounce


def test_todays_grid_keys_are_names_for_fields():
    named = sweep.parse_spec(BASE | {"grid": {"speed": [10.0], "bridge_damping": [0.02],
                                              "stiffness": [2e5]}})
    by_path = sweep.parse_spec(BASE | {"grid": {"speed": [10.0],
                                                "bridge.damping_ratio": [0.02],
                                                "vehicle.stiffness": [2e5]}})
    a, b = _rows(named)[0], _rows(by_path)[0]
    for key in ("single_frequency_1", "pair_frequency_1", "vehicle_frequency",
                "coupled_frequency_1"):
        assert a[key] == b[key] or (np.isnan(a[key]) and np.isnan(b[key]))


@pytest.mark.parametrize("grid, message", [
    ({"vehicle.tyre": [1.0]}, "[grid] vehicle.tyre[0] = 1.0: [vehicle] tyre: unknown key"),
    ({"bridge.E": [-1.0]}, "[grid] bridge.E[0] = -1.0: [bridge]: `E` must be > 0"),
    ({"bridge.n_elements": [2.5]}, "[grid] bridge.n_elements[0] = 2.5: [bridge] n_elements "
                                   "must be an integer"),
    ({"road.class": ["A"]}, "[grid] has an unknown key 'road.class'"),
    ({"bridge.E": [{"a": 1}]}, "[grid] bridge.E entries must be numbers or strings"),
    ({"bridge_damping": [0.01], "bridge.damping_ratio": [0.02]},
     "[grid] bridge_damping and bridge.damping_ratio name the same field"),
])
def test_a_bad_field_is_a_one_line_error_naming_it(grid, message):
    with pytest.raises(db.InputError) as err:
        sweep.parse_spec(BASE | {"grid": {"speed": [10.0]} | grid})
    assert str(err.value).startswith(message), str(err.value)
    assert "\n" not in str(err.value)


def test_set_field_copies_only_the_path():
    tables = {"vehicle": {"axles": [{"mass": 1.0}, {"mass": 2.0}]}, "bridge": {"E": 1.0}}
    out = schema.set_field(tables, "vehicle.axles.1.mass", 5.0)
    assert out["vehicle"]["axles"][1]["mass"] == 5.0
    assert tables["vehicle"]["axles"][1]["mass"] == 2.0  # the original is untouched
    assert out["bridge"] is tables["bridge"]
    with pytest.raises(db.InputError, match="not an index"):
        schema.set_field(tables, "vehicle.axles.7.mass", 1.0)


def test_the_command_line_vehicle_flags_are_a_vehicle_table(tmp_path, capsys):
    t = np.arange(0.0, 15.0, 1e-3)
    rec = tmp_path / "rec.csv"
    rec.write_text("time,acceleration\n" + "\n".join(f"{x},{np.sin(20 * x)}" for x in t))
    code = cli.main(["identify", str(rec), "--speed", "2", "--bridge-length", "30",
                     "--mass", "-5", "--stiffness", "1e5"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.startswith("driveby: error: --mass/--stiffness/--vehicle-damping: `mass`"), err


def test_a_sweep_takes_the_scenarios_road_motion_and_solver_tables():
    # [road] convention/reading, [motion] start, [solver] dt: the scenario's tables name the
    # settings a sweep's [run] holds, with the same result; both at once is refused
    by_run = sweep.parse_spec(BASE | {"run": {"convention": "paper", "reading": "literal",
                                              "dt": 5e-5},
                                      "grid": {"speed": [10.0]}})
    by_table = sweep.parse_spec(BASE | {"road": {"convention": "paper", "reading": "literal"},
                                        "solver": {"dt": 5e-5}, "grid": {"speed": [10.0]}})
    assert by_table.run == by_run.run
    a, b = _rows(by_run)[0], _rows(by_table)[0]
    assert a["single_frequency_1"] == b["single_frequency_1"] or (
        np.isnan(a["single_frequency_1"]) and np.isnan(b["single_frequency_1"]))
    with pytest.raises(db.InputError, match=r"\[road\] convention and \[run\] convention"):
        sweep.parse_spec(BASE | {"road": {"convention": "paper"}, "run": {"convention": "iso"},
                                 "grid": {"speed": [10.0]}})
    with pytest.raises(db.InputError, match=r"\[road\] class: unknown key"):
        sweep.parse_spec(BASE | {"road": {"class": "A"}, "grid": {"speed": [10.0]}})


def test_the_sensor_is_one_table_for_scenarios_and_sweeps(tmp_path):
    # [sensor] (sampling_rate, noise_rms, cutoff, filter_order; seed in a scenario) is the
    # same table in both: a sweep's [sensor] is every point's default, its grid keys
    # noise_rms and sampling_rate are names for sensor.noise_rms and sensor.sampling_rate
    # (the same rows either way: the same noise from the same point seeds)
    grid = {"speed": [10.0], "seed": [3]}
    base = {"bridge": {"n_elements": 6}}  # the paper's 30 m bridge: 3 s at 10 m/s
    by_name = sweep.parse_spec(base | {"grid": grid | {"noise_rms": [0.05],
                                                       "sampling_rate": [200.0]}})
    by_path = sweep.parse_spec(base | {"grid": grid | {"sensor.noise_rms": [0.05],
                                                       "sensor.sampling_rate": [200.0]}})
    by_table = sweep.parse_spec(base | {"sensor": {"noise_rms": 0.05, "sampling_rate": 200.0},
                                        "grid": grid})
    rows = [_rows(s)[0] for s in (by_name, by_path, by_table)]
    exact = _rows(sweep.parse_spec(base | {"grid": grid}))[0]
    for key in ("single_visibility_1", "pair_visibility_1"):
        assert rows[0][key] == rows[1][key] == rows[2][key], key
        assert rows[0][key] != exact[key], key  # the sensor is applied (noise changes it)
    assert rows[1]["noise_rms"] == rows[2]["noise_rms"] == 0.05  # the column says so
    for bad, message in (({"sensor": {"seed": 2}}, "[sensor] seed: a sweep draws"),
                         ({"sensor": {"noise_rms": -1.0}}, "[sensor]: `noise_rms` must be >= 0"),
                         ({"grid": grid | {"sensor.cutoff": [500.0], "sampling_rate": [200.0]}},
                          "[grid] sampling_rate = 200.0, sensor.cutoff = 500.0: [sensor]: `cutoff`")):
        with pytest.raises(db.InputError) as err:
            sweep.parse_spec(BASE | {"grid": grid} | bad)
        assert str(err.value).startswith(message), str(err.value)
    # a scenario: the report identifies from the record, recorded_i.csv holds it
    text = scenario.EXAMPLE.replace("sampling_rate = 0.0 ", "sampling_rate = 250.0").replace(
        "noise_rms = 0.0 ", "noise_rms = 0.02").replace("elements_per_span = 20 ", "elements_per_span = 6  ")
    sc = scenario.parse_scenario(tomllib.loads(text) | {"output": {"netcdf": False,
                                                                   "plots": False}})
    outs = []
    for k in range(2):
        scenario.run_scenario(sc, tmp_path / f"run{k}")
        outs.append((tmp_path / f"run{k}" / "recorded_0.csv").read_text())
    assert outs[0] == outs[1]  # the [sensor] seed: the same record twice
    t = np.loadtxt(tmp_path / "run0" / "recorded_0.csv", delimiter=",", skiprows=1)[:, 0]
    assert np.allclose(np.diff(t), 1 / 250.0)
    assert "Identified from the [sensor] record: 250 Hz" in (tmp_path / "run0" / "report.html"
                                                              ).read_text()
    with pytest.raises(db.InputError, match=r"\[sensor\] bogus: unknown key"):
        scenario.parse_scenario({"sensor": {"bogus": 1}})


def test_a_files_mesh_count_means_what_it_means_on_bridge():
    # elements_per_span for every bridge; n_elements counts the whole bridge's elements as
    # Bridge.n_elements does, so it stands only for one span: a continuous bridge's 0.1
    # n_elements (per span) is refused naming its new spelling, never silently re-read
    one = scenario.parse_scenario({"bridge": {"length": 12.0, "n_elements": 6}}).bridge
    same = scenario.parse_scenario({"bridge": {"length": 12.0, "elements_per_span": 6}}).bridge
    assert one.n_elements == same.n_elements == 6
    two = scenario.parse_scenario({"bridge": {"spans": [10.0, 12.0],
                                              "elements_per_span": 4}}).bridge
    assert two.n_elements == 8
    assert two.n_elements == db.Bridge.continuous([10.0, 12.0], 27.5e9, 0.175, 1000.0, 2.0,
                                                  elements_per_span=4).n_elements
    with pytest.raises(db.InputError, match=r"n_elements: counts the whole bridge's elements.*"
                                            r"write elements_per_span = 4"):
        scenario.parse_scenario({"bridge": {"spans": [10.0, 12.0], "n_elements": 4}})
    with pytest.raises(db.InputError, match="both n_elements and elements_per_span"):
        scenario.parse_scenario({"bridge": {"length": 12.0, "n_elements": 6,
                                            "elements_per_span": 6}})
    # the same tables in a sweep, and a sweep's grid by either path
    spec = sweep.parse_spec({"bridge": {"spans": [10.0, 12.0]},
                             "grid": {"bridge.elements_per_span": [3, 4], "speed": [10.0]}})
    assert [sweep_spec.base_bridge(spec, p).n_elements for p in spec.points()] == [6, 8]
