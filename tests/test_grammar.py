"""One file grammar: a scenario's tables, a [grid] makes a sweep, a [campaign] a campaign;
0.1 files are refused naming the new spelling, and `driveby upgrade` rewrites them into
files that run the same study."""

import tomllib

import numpy as np
import pytest

import driveby as db
from driveby.app import cli, grammar, scenario, sweep
from driveby.app.campaign import load_campaign
from driveby.app.sweep import spec as sweep_spec

# the shipped paper-preset and modal-state studies as 0.1 wrote them (their grids cut)
OLD_SWEEPS = ["""\
# the paper preset (a comment the upgrade keeps)
[bridge]
length = 30.0
E = 27.5e9
I = 0.175
mass_per_length = 1000.0
area = 2.0
n_elements = 20
[vehicle]
mass = 1000.0
stiffness = 170e3
[run]
convention = "paper"
reading = "literal"
false_alarm = 0.01
[grid]
road_class = ["A", "C"]
speed = [1.0, 4.0]
vehicle_frequency = [1.5, 6.0]
seed = [1, 2]
""", """\
[bridge]
damping_ratio = 0.01
[vehicle]
mass = 1000.0
stiffness = 170e3
damping = 2600.0
[run]
convention = "iso"
reading = "standard"
false_alarm = 0.01
n_modes = 2
estimators = ["shape", "damping"]
dt = 1e-3
[grid]
road_class = ["A"]
speed = [5.0]
spacing = [7.0]
approach_length = [10.0]
noise_rms = [1e-3]
sampling_rate = [200.0]
seed = [0, 1]
"vehicle.mass" = [900.0, 1000.0]
""", """\
[models.car]
type = "sprung_mass"
mass = 1000.0
stiffness = 170e3
[models.quarter]
type = "quarter_car"
body_mass = 1000.0
axle_mass = 100.0
suspension_stiffness = 170e3
suspension_damping = 2e3
tyre_stiffness = 1e6
tyre_damping = 100.0
[grid]
vehicle_model = ["car", "quarter"]
speed = [5.0]
"""]

CAMPAIGN_OLD = """\
[[vehicles]]
type = "sprung_mass"
mass = 1000.0
stiffness = 170e3
[road]
class = "A"
[sensor]
sampling_rate = 200.0
noise_rms = 0.01
[campaign]
passes = [4]
repeats = 12
speed_mean = 5.0
method = "pair"
spacing = 3.0
[traffic]
flow = 100.0
mass_min = 1e3
mass_max = 2e3
speed_mean = 10.0
[damage]
location = 15.0
length = 3.0
severities = [0.3]
[grid]
"vehicles.mass" = [900.0, 1000.0]
"campaign.method" = ["single", "pair"]
"""


@pytest.mark.parametrize("old", OLD_SWEEPS, ids=["paper-preset", "modal-state", "models"])
def test_an_upgraded_sweep_is_the_same_sweep(tmp_path, old, capsys):
    # the engine's spec of the 0.1 file and of the upgraded one are the same text: the same
    # sweep id, points and rows (the engine is deterministic in its spec)
    f = tmp_path / "old.toml"
    f.write_text(old)
    with pytest.raises(db.InputError, match=r"(is|are) now .*driveby upgrade FILE"):
        sweep.load_spec(f)
    assert cli.main(["upgrade", str(f)]) == 0
    new = tmp_path / "new.toml"
    new.write_text(capsys.readouterr().out)
    assert grammar.old_spelling(tomllib.loads(new.read_text()), "sweep") is None
    # the file's own lines and comments where they give the same tables; several vehicle
    # models are written anew (their comments not carried, and it says so)
    if "[models." in old:
        assert "comments not carried" in new.read_text()
    else:
        assert "comments not carried" not in new.read_text()
        assert new.read_text().startswith(old.splitlines()[0])
    engine_old = sweep.parse_spec(tomllib.loads(old))
    assert sweep.spec_json(sweep.load_spec(new)) == sweep.spec_json(engine_old)
    # and upgrading again finds nothing to do
    assert cli.main(["upgrade", str(new)]) == 0
    assert "nothing to upgrade" in capsys.readouterr().err


def test_an_upgraded_campaign_is_the_same_campaign(tmp_path, capsys):
    f = tmp_path / "old.toml"
    f.write_text(CAMPAIGN_OLD)
    with pytest.raises(db.InputError, match=r"\[campaign\] method is now \[identification\]"):
        load_campaign(f)
    assert cli.main(["upgrade", str(f)]) == 0
    text = capsys.readouterr().out
    data = tomllib.loads(text)
    assert data["identification"] == {"method": "pair", "spacing": 3.0}
    assert "traffic_stream" in data and "traffic" not in data
    assert set(data["grid"]) == {"vehicles.0.mass", "identification.method"}
    new = tmp_path / "new.toml"
    new.write_text(text)
    spec = load_campaign(new)
    assert [(v, p.campaign.method, p.campaign.spacing, p.campaign.vehicle.mass)
            for v, p in spec.points] == [
        ({"vehicles.0.mass": m, "identification.method": k}, k, 3.0, m)
        for m in (900.0, 1000.0) for k in ("single", "pair")]
    assert spec.campaign.traffic.flow == 100.0


def test_a_sweep_reads_a_scenarios_tables_and_paths(tmp_path):
    # base values from the tables ([motion] speed, [road] class and seed, [identification]
    # spacing) and grid paths; the rows carry the labels the reports use
    f = tmp_path / "s.toml"
    f.write_text("""\
[bridge]
length = 12.0
elements_per_span = 6
[[vehicles]]
type = "sprung_mass"
mass = 1000.0
frequency = 2.0
[road]
class = "B"
seed = 4
[motion]
speed = 6.0
[identification]
spacing = 4.0
n_modes = 2
[grid]
"vehicles.0.damping" = [0.0, 500.0]
"bridge.E" = [2.0e10, 3.0e10]
""")
    spec = sweep.load_spec(f)
    points = spec.points()
    assert len(points) == 4 and spec.n_modes == 2
    assert {(p["speed"], p["road_class"], p["seed"], p["spacing"]) for p in points} == {
        (6.0, "B", 4, 4.0)}
    assert sorted({p["vehicle_damping"] for p in points}) == [0.0, 500.0]
    bridges = {p["bridge.E"]: sweep_spec.base_bridge(spec, p) for p in points}
    ratio = bridges[3.0e10].frequencies(1)[0] / bridges[2.0e10].frequencies(1)[0]
    assert ratio == pytest.approx(np.sqrt(1.5), rel=1e-12)  # f ~ sqrt(E)
    v = sweep_spec.point_vehicle(spec, points[0])
    assert v.frequencies()[0] == pytest.approx(2.0, rel=1e-12)


def test_one_table_builds_one_model_in_every_command(tmp_path):
    # the same [bridge], [[vehicles]] and [sensor] tables in a scenario, a sweep and a
    # campaign: the same bridge, vehicle and instrument
    tables = """\
[bridge]
spans = [12.0, 14.0]
elements_per_span = 4
damping_ratio = 0.01
[[vehicles]]
type = "quarter_car"
body_mass = 1000.0
axle_mass = 100.0
suspension_stiffness = 170e3
suspension_damping = 2e3
tyre_stiffness = 1e6
tyre_damping = 100.0
[sensor]
sampling_rate = 200.0
noise_rms = 0.01
"""
    sc = scenario.parse_scenario(tomllib.loads(tables))
    f = tmp_path / "s.toml"
    f.write_text(tables.replace("noise_rms = 0.01", "noise_rms = 0.01\n[grid]"))
    spec = sweep.load_spec(f)
    point = spec.points()[0]
    c = tmp_path / "c.toml"
    c.write_text(tables + "[campaign]\npasses = [4]\nspeed_mean = 5.0\n[damage]\n"
                 "location = 13.0\nlength = 2.0\nseverities = [0.3]\n")
    camp = load_campaign(c).campaign
    for bridge in (sweep_spec.base_bridge(spec, point), camp.bridge):
        np.testing.assert_allclose(bridge.frequencies(3), sc.bridge.frequencies(3), rtol=1e-12)
    for vehicle in (sweep_spec.point_vehicle(spec, point), camp.vehicle):
        np.testing.assert_allclose(vehicle.frequencies(), sc.vehicles[0].frequencies(),
                                   rtol=1e-12)
    assert camp.sensor.sampling_rate == 200.0 and spec.sensor["noise_rms"] == 0.01


@pytest.mark.parametrize("text, command, match", [
    ("[identification]\nspacing = 3.0\n", "simulate",
     r"\[identification\] has no effect in a scenario"),
    ("[damage]\nlength = 3.0\n", "simulate", r"\[damage\] has no effect in a scenario"),
    ("[grid]\n", "simulate", r"has a \[grid\]: it is a sweep file"),
    ("[campaign]\n", "simulate", r"has a \[campaign\]: it is a campaign file"),
    ("[campaign]\n[grid]\n", "sweep", r"has a \[campaign\]: it is a campaign file"),
    ("[grid]\n", "campaign", r"no \[campaign\]: it is a sweep file"),
])
def test_the_tables_say_which_command_reads_a_file(tmp_path, capsys, text, command, match):
    f = tmp_path / "f.toml"
    f.write_text(text)
    assert cli.main([command, str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    import re

    assert re.search(match, err), err


def test_to_toml_writes_what_it_reads():
    data = {"bridge": {"length": 30.0, "E": 2.75e10, "n_elements": 20},
            "vehicles": [{"type": "sprung_mass", "mass": 1e3}, {"mass": 2.0}],
            "identification": {"estimators": ["shape", "damping"], "spacing": 1e-3},
            "grid": {"motion.speed": [1.0, 2.0], "vehicles": [{"name": "a b", "mass": 1.0}],
                     "road.class": ["A"]},
            "nested": {"inner": {"x": True, "y": "q\"uote"}}}
    assert tomllib.loads(grammar.to_toml(data)) == data


def test_a_field_of_one_of_several_0x_vehicles_has_no_new_spelling():
    old = tomllib.loads(OLD_SWEEPS[2].replace("speed = [5.0]",
                                              'speed = [5.0]\n"models.car.mass" = [1.0, 2.0]'))
    with pytest.raises(db.InputError, match="has no spelling in this grammar"):
        grammar.upgrade(old)


def test_the_key_reference_is_made_from_the_schema(capsys):
    # driveby keys prints it, the site's docs/files.md shows it (a build hook fills the
    # marker: test_docs builds the site strictly); every key of every table has its unit
    # and meaning, declared once (a vehicle's on its dataclass field)
    from pathlib import Path

    from driveby.io import KEY_DOCS, field_docs

    page = (Path(__file__).resolve().parents[1] / "docs" / "files.md").read_text()
    assert "<!-- key reference -->" in page
    assert cli.main(["keys"]) == 0
    printed = capsys.readouterr().out
    assert printed == grammar.key_reference()
    rows = [line for line in printed.splitlines() if line.startswith("| `[")]
    assert len(rows) == len(KEY_DOCS | field_docs())
    assert "| `[[vehicles]]` | `pitch_inertia` | float | kg m^2 |" in printed


def test_a_field_declared_on_a_vehicle_reaches_every_file(tmp_path):
    # a quantity declared on the dataclass field is a file key of its type (scenario,
    # sweep and campaign), checked by the field's own check, and documented
    import dataclasses

    from driveby.io import VEHICLE_SCHEMA, vehicle_from_table
    from driveby.model import file_keys

    assert file_keys(db.SprungMass) == {
        "mass": (float, "kg", "sprung mass"),
        "stiffness": (float, "N/m", "sprung mass's spring (or frequency)"),
        "damping": (float, "N s/m", "sprung mass's dashpot")}
    assert VEHICLE_SCHEMA["half_car"]["axle_mass"] == (float, list)  # a pair field
    # the run's options are RunOptions' fields, each declared with the table it stands in
    from driveby.io import SCHEMA, run_options_from_tables

    assert file_keys(db.RunOptions, "solver") == {
        "dt": (float, "s", "time step; left out or 0: driveby's accuracy rule"),
        "rigid_bridge": (bool, "", "a bridge that does not move (the roughness alone)")}
    assert set(SCHEMA["motion"]) == {"speed", "acceleration", "start", "approach_length",
                                     "exit_length"}
    assert run_options_from_tables({"start": "approach", "approach_length": 5.0},
                                   {"dt": 0.0}) == {"start": "approach",
                                                    "approach_length": 5.0, "dt": None}
    names = [f.name for f in dataclasses.fields(db.HalfCar) if "check" in f.metadata]
    assert len(names) == 9
    with pytest.raises(db.InputError, match=r"`tyre_damping\[1\]` must be >= 0"):
        vehicle_from_table("[v]", {"type": "half_car", "body_mass": 1e3, "pitch_inertia": 1e3,
                                   "axle_mass": 50.0, "front_distance": 1.0,
                                   "rear_distance": 1.0, "suspension_stiffness": 1e5,
                                   "suspension_damping": 1e3, "tyre_stiffness": 1e6,
                                   "tyre_damping": [0.0, -1.0]})


def test_the_example_files_state_the_declared_units():
    # every key of the printed example files (scenario, sweep, campaign) is a key of the
    # schema, and where its comment opens with a unit it is the unit declared for the key
    # (on the model's field or in KEY_DOCS): the examples cannot drift from the schema
    import re

    from driveby.app.campaign import EXAMPLE as CAMPAIGN
    from driveby.app.sweep import EXAMPLE as SWEEP
    from driveby.io import KEY_DOCS, field_docs

    docs = KEY_DOCS | field_docs()
    units = {u for u, _ in docs.values() if u}
    checked = 0
    for text in (scenario.EXAMPLE, SWEEP, CAMPAIGN):
        table = None
        for line in text.splitlines():
            line = line.lstrip("# ") if re.match(r"#\s*\[", line) or re.match(
                r"#\s*\w+\s*=", line) else line
            head = re.match(r"\[\[?(\w+)\]?\]", line)
            if head:
                table = head.group(1)
                continue
            entry = re.match(r"(\w+)\s*=\s*[^#]*#\s*(\S+)", line)
            if not entry or table in (None, "grid"):
                continue
            key, first = entry.group(1), entry.group(2).rstrip(";,:")
            assert (table, key) in docs, (table, key)
            if first in units or "/" in first or "^" in first:
                want = docs[table, key][0]
                assert first == want, (table, key, first, want)
                checked += 1
    assert checked >= 15
