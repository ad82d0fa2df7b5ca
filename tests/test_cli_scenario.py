"""driveby simulate / identify / example-scenario, and their bad-input paths."""

import json
from pathlib import Path

import numpy as np
import pytest

import driveby as db
from driveby.app import cli

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "docs" / "examples").glob("*.toml"))


def _strict_json(path):
    """A summary.json read as strict JSON: a NaN or Infinity literal fails."""
    def refuse(name):
        raise AssertionError(f"{path.name} holds the non-JSON literal {name}")

    return json.loads(path.read_text(), parse_constant=refuse)


def test_the_example_scenarios_outputs_are_strict_json_with_true_reasons(tmp_path, capsys):
    # `driveby example-scenario` (an undamped bridge): its damping cannot be had, and the
    # reasons given are the search's edge (a bound), not "too much damping"; no NaN
    # literal in summary.json (null instead), and the report's found frequencies and
    # intervals are written for a reader ("none", "[low, high]")
    assert cli.main(["example-scenario"]) == 0
    f = tmp_path / "case.toml"
    f.write_text(capsys.readouterr().out)
    assert cli.main(["simulate", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    summary = _strict_json(tmp_path / "o" / "summary.json")
    reasons = [m["damping_reason"] for v in summary["modal_state"] for m in v["modes"]]
    assert not any("too much damping" in r for r in reasons)
    assert any("outside the searched range" in r for r in reasons)
    page = (tmp_path / "o" / "report.html").read_text()
    assert "<td>nan</td>" not in page and "nan-nan" not in page


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: p.stem)
def test_documented_scenarios_run(example, tmp_path):
    out = tmp_path / "out"
    assert cli.main(["simulate", str(example), "--out", str(out), "--quiet"]) == 0
    summary = _strict_json(out / "summary.json")
    assert summary["n_steps"] > 100
    assert (out / "result.nc").is_file() and (out / "vehicle_0.png").is_file()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]
    # the run's report: one figure per vehicle and the bridge's, an identification table
    # per vehicle in the outcome vocabulary of every report
    page = (out / "report.html").read_text()
    n_vehicles = len(summary["max_abs_vehicle_acceleration_m_per_s2"])
    # each vehicle's spectrum and identified shapes, the bridge's deflection
    assert page.count("data:image/png;base64,") == 2 * n_vehicles + 1
    assert page.count("The bridge's modes from this record") == n_vehicles
    assert len(summary["modal_state"]) == n_vehicles
    vehicles_part, methods_part = page.split("<h2>The identification methods</h2>")
    assert vehicles_part.count("<th>outcome</th>") == n_vehicles
    words = ("identified", "misidentified", "hidden")
    cells = sum(vehicles_part.count(f"<td>{w}</td>") for w in words)
    assert cells == 3 * n_vehicles  # one outcome for each of three modes
    # then every registered method: an outcome for each of three modes, or one row saying
    # why it is unavailable (the pair on one vehicle, the contact point of a quarter car)
    from driveby.analysis import methods

    assert sum(methods_part.count(f"<td>{w}</td>") for w in words) \
        + 3 * methods_part.count("<td>unavailable: ") == 3 * len(methods())
    assert all(f"<td>{m.title}</td>" in methods_part for m in methods())
    if n_vehicles >= 2:  # a convoy of two: the pair's record is made
        assert "needs 2 connected vehicles" not in methods_part


def test_a_runs_report_shows_the_bridges_modes_from_the_record(tmp_path):
    # the paper's Case 1 on a smooth road at 2 m/s, 1 % Rayleigh: the report identifies,
    # from the contact-point response, the damping (the coupled system's 0.99 %: within the
    # issue's 0.2 points) and mode 1's shape with its decay modelled (MAC 0.9997 measured,
    # >= 0.99 asked), beside the FE modes
    f = tmp_path / "case.toml"
    f.write_text("[bridge]\ndamping_ratio = 0.01\n[[vehicles]]\ntype = \"sprung_mass\"\n"
                 "mass = 1000.0\nstiffness = 170e3\n[motion]\nspeed = 2.0\n")
    out = tmp_path / "out"
    assert cli.main(["simulate", str(f), "--out", str(out), "--quiet"]) == 0
    state = json.loads((out / "summary.json").read_text())["modal_state"][0]
    assert state["record"] == "contact point"
    mode1 = state["modes"][0]
    assert mode1["mac_fe"] >= 0.99 and abs(mode1["damping_ratio"] - 0.0099) < 0.002
    assert (out / "shapes_0.png").is_file()
    assert "MAC against FE" in (out / "report.html").read_text()


def test_a_scenario_states_its_traffic(tmp_path):
    # [[traffic]] tables: a 10 t sprung mass the other way; the run (NetCDF attributes, CSV
    # columns) holds it after the instrumented car, whose report and records are the car's
    # alone; its load on the bridge is in the bridge's response (10 t against the car's
    # 1 t: the midspan deflection peaks more than twice as deep)
    import xarray as xr

    base = ("[[vehicles]]\ntype = \"sprung_mass\"\nmass = 1000.0\nstiffness = 170e3\n"
            "[motion]\nspeed = 10.0\n[output]\ncsv = true\n")
    f = tmp_path / "t.toml"
    f.write_text(base + "[[traffic]]\ntype = \"sprung_mass\"\nmass = 10000.0\n"
                 "frequency = 2.0\nentry_time = 0.5\nspeed = 15.0\ndirection = -1\n")
    assert cli.main(["simulate", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    g = tmp_path / "plain.toml"
    g.write_text(base)
    assert cli.main(["simulate", str(g), "--out", str(tmp_path / "p"), "--quiet"]) == 0
    with_traffic = json.loads((tmp_path / "o" / "summary.json").read_text())
    plain = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert with_traffic["min_midspan_displacement_m"][0] < 2 * plain["min_midspan_displacement_m"][0]
    assert len(with_traffic["modal_state"]) == 1
    ds = xr.open_dataset(tmp_path / "o" / "result.nc", engine="scipy")
    assert "direction -1" in ds.attrs["traffic"] and ds.sizes["vehicle"] == 2
    ds.close()
    assert "acceleration_1" in (tmp_path / "o" / "result.csv").read_text().splitlines()[0]
    f.write_text(base + "[[traffic]]\ntype = \"sprung_mass\"\nmass = 1e4\nfrequency = 2.0\n"
                 "speed = 15.0\n")
    assert cli.main(["simulate", str(f), "--out", str(tmp_path / "o2")]) == 2
    f.write_text(base + "[[traffic]]\ntype = \"sprung_mass\"\nmass = 1e4\nfrequency = 2.0\n"
                 "entry_time = 0.0\nspeed = 15.0\ndirection = 0\n")
    assert cli.main(["simulate", str(f), "--out", str(tmp_path / "o3")]) == 2


def test_example_scenario_is_the_documented_file(capsys):
    assert cli.main(["example-scenario"]) == 0
    assert capsys.readouterr().out == EXAMPLES[[p.stem for p in EXAMPLES].index(
        "two_vehicles")].read_text()


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec")
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    car = db.SprungMass(1000.0, 170e3)
    res = db.simulate(bridge, [car, car], 2.0, offsets=[0.0, 3.0])
    rows = np.column_stack([res.time, *res.vehicle_acceleration, *res.front_contact_x])
    two = d / "two.csv"
    two.write_text("time,acceleration_0,acceleration_1,position_0,position_1\n" + "\n".join(
        ",".join(f"{v:.12g}" for v in r) for r in rows) + "\n")
    on = res.on_bridge(0)
    one = d / "one.csv"
    one.write_text("time,acceleration\n" + "\n".join(
        f"{t:.12g},{a:.12g}" for t, a in zip(res.time[on], res.vehicle_acceleration[0][on],
                                             strict=True)) + "\n")
    nc = d / "run.nc"
    res.to_netcdf(nc)
    return {"one": one, "two": two, "nc": nc, "dir": d}


@pytest.mark.parametrize("name", ["one", "two", "nc"])
def test_identify_records(records, name, tmp_path, capsys):
    out = tmp_path / "id"
    args = ["identify", str(records[name]), "--bridge-length", "30", "--speed", "2",
            "--expected", "3.83,15.32,34.46", "--vehicle-frequency", "2.075", "--out", str(out)]
    assert cli.main(args) == 0
    text = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    # smooth road: mode 1 is found within its uncertainty in every form of the record
    m1 = summary["modes"][0]
    assert m1["identified"] and abs(m1["frequency_hz"] - 3.829) <= m1["uncertainty_hz"]
    assert ("subtracted pair" in text) == (name != "one")
    assert (out / "spectrum.png").is_file() and (out / "summary.csv").is_file()


def _one_error_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize(
    "text, match",
    [
        ("[bridge]\nlenght = 30.0\n", "lenght: unknown key"),
        ("[bridge]\nlength = \"long\"\n", "length must be a number"),
        ("[[vehicles]]\ntype = \"sprung_mass\"\nmass = -1000.0\nstiffness = 1e5\n",
         "vehicles][0]"),
        ("[road]\ntype = \"iso8608\"\nclass = \"Z\"\n", "road_class"),
        ("[motion\n", "not valid TOML"),
        # a timed traffic vehicle's offset had no effect (500 m gave the same run), and a
        # boolean direction was taken for 1
        ("[[traffic]]\ntype = \"truck\"\npreset = \"vbi2d-2A3-A01\"\nentry_time = 1.0\n"
         "speed = 10.0\noffset = 500.0\n", "offset: unknown key for truck"),
        ("[[traffic]]\nmass = 1e4\nstiffness = 1e6\nentry_time = 1.0\nspeed = 10.0\n"
         "offset = 500.0\n", "offset: unknown key for sprung_mass"),
        ("[[traffic]]\nmass = 1e4\nstiffness = 1e6\nentry_time = 1.0\nspeed = 10.0\n"
         "direction = true\n", "direction must be 1"),
    ],
)
def test_simulate_bad_scenarios(tmp_path, capsys, text, match):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert cli.main(["simulate", str(f), "--out", str(tmp_path / "o")]) == 2
    assert match in _one_error_line(capsys)
    assert not (tmp_path / "o").exists()  # nothing half written


@pytest.mark.parametrize(
    "content, match",
    [
        (None, "does not exist"),
        ("time,acceleration\n0,1\n0.1,2,3\n", "malformed CSV"),
        ("time,acceleration\n" + "\n".join(f"{i * 0.01},{'nan' if i == 50 else 0.1}"
                                          for i in range(3000)) + "\n", "NaN"),
        ("time,acceleration\n" + "\n".join(f"{i * 0.01},{np.sin(i)}" for i in range(40)) + "\n",
         "too short"),
        ("time,accel\n0,1\n", "no 'acceleration'"),
    ],
)
def test_identify_bad_records(tmp_path, capsys, content, match):
    f = tmp_path / "rec.csv"
    if content is not None:
        f.write_text(content)
    args = ["identify", str(f), "--bridge-length", "30", "--speed", "2", "--expected", "3.83,15.3"]
    assert cli.main(args) == 2
    assert match in _one_error_line(capsys)


def test_a_refusal_at_run_time_prints_its_one_line_and_nothing_else(tmp_path, capsys):
    # the progress bar is a terminal's: in a pipe nothing precedes the one-line error
    f = tmp_path / "od.toml"
    f.write_text("[[vehicles]]\nmass = 1000.0\nstiffness = 170e3\ndamping = 1e30\n"
                 "[motion]\nspeed = 5.0\n")
    assert cli.main(["simulate", str(f), "--out", str(tmp_path / "o")]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "the run overflowed" in _one_error_line_of(captured.err)


def _one_error_line_of(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in lines[0], lines
    return lines[0]
