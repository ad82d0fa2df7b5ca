"""Sweep storage and orchestration under damage: gaps, truncated parts, bad options."""

import itertools

import numpy as np
import pytest

import driveby as db
from driveby.analysis._methods import methods
from driveby.app import cli, sweep
from driveby.app.sweep import run as sweep_run

# 6 cheap points: a 10 m span of 5 elements crossed at 10 m/s
TINY = """
[bridge]
length = 10.0
n_elements = 5
[grid]
"motion.speed" = [10.0]
"road.seed" = [1, 2, 3, 4, 5, 6]
"""


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


@pytest.mark.slow
def test_gaps_and_truncated_parts_lose_no_row(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sweep_run, "SEEDS_PER_TASK", 1)  # one point per task and part
    spec = sweep.parse_spec({"bridge": {"length": 10.0, "n_elements": 5},
                             "grid": {"speed": [10.0], "seed": [1, 2, 3, 4, 5, 6]}})
    out = tmp_path / "run"
    assert sweep.run_sweep(spec, out, n_workers=1, limit=3) == 3
    parts = sorted(out.glob("part-*.nc"))
    assert [p.name for p in parts] == ["part-000000.nc", "part-000001.nc", "part-000002.nc"]
    kept = {p.name: p.read_bytes() for p in parts}
    parts[1].unlink()  # a gap: its point is lost and must be run again
    # a truncated part: named in one line, set aside, its point run again
    (out / "part-000002.nc").write_bytes(kept["part-000002.nc"][:40])
    with pytest.raises(sweep_run.InputError, match=r"part-000002\.nc"):
        sweep.read_rows(out)
    notices = []
    ran = sweep.run_sweep(spec, out, n_workers=1, notice=notices.append)
    assert ran == 5 and len(notices) == 1 and "part-000002.nc" in notices[0]
    assert (out / "part-000002.nc.unreadable").is_file()
    # nothing written before was overwritten: part 0 is byte for byte what it was
    assert (out / "part-000000.nc").read_bytes() == kept["part-000000.nc"]
    rows = sweep.read_rows(out)
    assert sorted(rows["point"].astype(int)) == list(range(6))  # every point exactly once
    assert sweep.run_sweep(spec, out, n_workers=1) == 0
    # the report of a damaged sweep: one line, status 2
    (out / "part-000000.nc").write_bytes(b"not netcdf")
    assert cli.main(["report", str(out)]) == 2
    assert "part-000000.nc" in _one_line(capsys)


def test_unreadable_sweep_json_is_named(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(TINY)
    out = tmp_path / "run"
    out.mkdir()
    from driveby.app import outputs

    outputs.write_manifest(out, "sweep")
    (out / "sweep.json").write_text('{"bridge": ')
    assert cli.main(["sweep", str(f), "--out", str(out), "--quiet"]) == 2
    assert "sweep.json" in _one_line(capsys)


def test_bad_workers_and_unreachable_scheduler_are_one_line_errors(tmp_path, capsys,
                                                                  monkeypatch):
    f = tmp_path / "s.toml"
    f.write_text(TINY)
    out = tmp_path / "run"
    assert cli.main(["sweep", str(f), "--out", str(out), "--workers", "-1", "--quiet"]) == 2
    assert "--workers" in _one_line(capsys) and not out.exists()
    monkeypatch.setattr(sweep_run, "SCHEDULER_TIMEOUT", 2)
    assert cli.main(["sweep", str(f), "--out", str(out), "--scheduler", "tcp://127.0.0.1:9",
                     "--quiet"]) == 2
    assert "--scheduler" in _one_line(capsys)
    assert not out.exists()  # nothing was recorded, so nothing is left behind


@pytest.mark.parametrize("data, match", [
    ({"run": {"false_alarm": 2}}, r"false_alarm must lie in \(0, 1\)"),
    ({"run": {"n_modes": "x"}}, "n_modes"),
    ({"run": {"dt": "abc"}}, "dt"),
    ({"run": {"convention": "metric"}}, "convention"),
    ({"grid": {"noise_rms": [0.0, -1e-3]}}, r"noise_rms\[1\]"),
    ({"grid": {"sampling_rate": [-200.0]}}, "sampling_rate"),
    ({"grid": {"approach_length": [-5.0]}}, "approach_length"),
    ({"grid": {"speed": [2.0, -1.0]}}, r"speed\[1\]"),
    ({"grid": {"road_class": ["A", "Z"]}}, "road_class"),
    ({"grid": {"spacing": [3.0, 40.0]}}, "spacing 40.0 m"),
    ({"grid": {"seed": [-1]}}, "seed"),
    ({"grid": {"vehicle_frequency": [0.0]}}, "vehicle_frequency"),
])
def test_every_value_is_checked_before_any_work(data, match, tmp_path, capsys):
    with pytest.raises(sweep_run.InputError, match=match):
        sweep.parse_spec(data)
    f = tmp_path / "s.toml"
    lines = []
    for section, table in data.items():
        lines.append(f"[{section}]")
        lines += [f"{k} = {v!r}".replace("'", '"') for k, v in table.items()]
    f.write_text("\n".join(lines) + "\n")
    assert cli.main(["sweep", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    _one_line(capsys)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("key, value", [
    ("speed", 3.5), ("vehicle_frequency", 2.5), ("stiffness", 2e5), ("road_class", "C"),
    ("spacing", 4.5), ("approach_length", 6.0), ("vehicle_damping", 0.0), ("seed", 0),
    ("noise_rms", 2e-3), ("sampling_rate", 150.0),
])
def test_every_grid_key_takes_its_grid_value_zero_included(key, value):
    # the base vehicle is damped, so a grid damping of 0.0 must not fall back to it
    spec = sweep.parse_spec({"vehicle": {"damping": 5000.0}, "grid": {key: [value]}})
    (point,) = spec.points()
    assert point[key] == value
    car = sweep.spec.point_vehicle(spec, point)
    if key == "vehicle_damping":
        assert car.damping == 0.0
    elif key == "stiffness":
        assert car.stiffness == value
    elif key == "vehicle_frequency":
        assert car.frequency == pytest.approx(value, rel=1e-12)
    else:
        assert car.damping == 5000.0  # the section's damping where the grid says nothing


def test_an_identification_that_cannot_be_made_is_recorded_with_its_reason():
    # a 20 Hz sensor cannot see f_b,3 = 34 Hz of the paper's bridge: the identification of
    # the three modes is refused, and the row says so instead of "not identified"
    spec = sweep.parse_spec({"bridge": {"n_elements": 10},
                             "grid": {"speed": [10.0], "sampling_rate": [20.0]}})
    row = sweep.evaluate_point(spec, spec.points()[0])
    assert "Nyquist" in row["single_status"] and row["single_identified_1"] == 0
    rows = __import__("pandas").DataFrame([row, row | {"single_status": "ok"}])
    table = sweep.identification_table(rows, ("speed", "road_class"), "single", 1)
    assert table["n"].tolist() == [1] and table["unavailable"].tolist() == [1]


@pytest.mark.slow
def test_a_sweep_on_a_real_scheduler_and_two_workers(tmp_path):
    # a `dask scheduler` and two `dask worker` processes on localhost, driven through
    # --scheduler: every point recorded once, the rows equal to in-process evaluation
    import socket
    import subprocess
    import sys
    import time

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host",
                               "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"],
                              cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for i in range(2):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                 "--nworkers", "1", "--local-directory", str(tmp_path / f"w{i}"),
                 "--dashboard-address", ":0"],
                cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        deadline = time.time() + 60
        while True:  # wait for both workers
            try:
                with Client(address, timeout=5) as client:
                    if len(client.scheduler_info()["workers"]) == 2:
                        break
            except OSError:
                pass
            assert time.time() < deadline, "the workers did not join"
            time.sleep(0.5)
        f = tmp_path / "s.toml"
        f.write_text(TINY)
        out = tmp_path / "run"
        assert cli.main(["sweep", str(f), "--out", str(out), "--scheduler", address,
                         "--quiet"]) == 0
        rows = sweep.read_rows(out).sort_values("point")
        assert rows["point"].astype(int).tolist() == list(range(6))
        spec = sweep.load_spec(f)
        local = sweep.evaluate_points(spec, spec.points())[3]  # the same, in this process
        got = rows.iloc[3]
        for key in ("single_visibility_1", "pair_visibility_1", "vehicle_frequency"):
            assert got[key] == pytest.approx(local[key], rel=1e-12, nan_ok=True)
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs:
            p.wait(timeout=30)


def _fake_sweep(tmp_path):
    rng = np.random.default_rng(2)
    rows = []
    for i, (c, v, s) in enumerate(itertools.product("AB", (2.0, 4.0), (1, 2, 3, 4))):
        r = {"point": i, "road_class": c, "speed": v, "seed": s, "spacing": 3.0,
             "frequency_ratio": 0.540639}
        for m in methods():
            r[m.column("status")] = "ok"
            for k in (1, 2, 3):
                got = ["identified", "misidentified", "hidden"][int(rng.integers(3))]
                r[m.column("outcome", k)] = got
                r[m.column("identified", k)] = int(got == "identified")
                r[m.column("misidentified", k)] = int(got == "misidentified")
                r[m.column("detected", k)] = int(got != "hidden")
                r[m.column("error", k)] = float(rng.normal(0.04, 0.01))
                r[m.column("coupled_error", k)] = float(rng.normal(0.0, 0.01))
        rows.append(r)
    out = tmp_path / "fake"
    out.mkdir()
    sweep.write_part(out, rows, 0)
    return out


def test_report_any_map_curves_and_where(tmp_path, capsys):
    from driveby.app import report

    out = _fake_sweep(tmp_path)
    page = report.write_report(out, x="speed", y="seed", curve="road_class",
                               where={"road_class": "A"}).read_text()
    # the asked map, its map of misidentifications, and the curves
    assert page.count("data:image/png;base64,") == 3
    assert "widened by 1/T each side" in page  # the accepted band stated
    assert "road seed × speed v (m/s)" in page and "road_class = A only" in page
    assert "Accuracy of the detected frequencies" in page
    # the grid's paths name the same columns as their labels (one grammar)
    by_path = report.write_report(out, tmp_path / "p.html", x="motion.speed", y="road.seed",
                                  curve="road.class", where={"road.class": "A"}).read_text()
    assert "road seed × speed v (m/s)" in by_path and "road_class = A only" in by_path
    assert report.tick(0.540639) == "0.541" and report.tick("B") == "B"
    assert report.label("frequency_ratio") == "f_v / f_b,1"
    assert cli.main(["report", str(out), "--where", "speed=3.0"]) == 2
    assert "no row has it" in _one_line(capsys)
    assert cli.main(["report", str(out), "--x", "speed"]) == 2
    assert "go together" in _one_line(capsys)
    assert cli.main(["report", str(out), "--curve", "colour"]) == 2
    assert "not a column" in _one_line(capsys)
    assert cli.main(["report", str(out), "--where", "speed=4", "--curve", "seed"]) == 0


@pytest.mark.parametrize("extra", [{}, {"noise_rms": [1e-3], "sampling_rate": [200.0]},
                                   {"approach_length": [5.0]}])
def test_batched_rows_equal_point_rows(extra):
    # classes A-C and three seeds in one batch (linearity in the road, the class as a
    # scale of the reference profile) against each point simulated on its own: numbers to
    # 1e-7 relative (batch vs single kernel 1e-11, the linear combination with a <= 1),
    # frequency estimates and their errors to 1e-8 Hz (an interpolated peak moves ~1e-9 Hz
    # with 1e-11 changes of the record), the subtracted pair's numbers to 1e-5 (the
    # subtraction cancels the common roughness response by up to ~1e3, amplifying the
    # relative round-off as much), every flag and status identical
    spec = sweep.parse_spec({"bridge": {"n_elements": 10},
                             "run": {"convention": "paper", "reading": "literal"},
                             "grid": {"road_class": ["A", "B", "C"], "seed": [1, 2, 3],
                                      "speed": [4.0]} | extra})
    points = spec.points()
    batched = sweep.evaluate_points(spec, points)
    for p, got in zip(points, batched, strict=True):
        ref = sweep.evaluate_point(spec, p)
        assert set(got) == set(ref)
        for key, value in ref.items():
            if isinstance(value, str) or key.endswith("_identified_1") or "identified" in key:
                assert got[key] == value, (p["point"], key)
            elif "_frequency_" in key or "_error_" in key:
                assert got[key] == pytest.approx(value, abs=1e-8, nan_ok=True), key
            else:
                rel = 1e-5 if key.startswith("pair_") else 1e-7
                assert got[key] == pytest.approx(value, rel=rel, abs=1e-12, nan_ok=True), key


def test_tasks_batch_points_that_differ_in_class_and_seed_only():
    spec = sweep.parse_spec({"grid": {"road_class": ["A", "B"], "seed": list(range(40)),
                                      "speed": [2.0, 4.0]}})
    chunks = sweep_run.tasks(spec.points(), n_workers=2)
    assert sorted(p["point"] for c in chunks for p in c) == list(range(160))  # each once
    for c in chunks:
        assert len({p["speed"] for p in c}) == 1  # one batch key per task
        assert len({p["seed"] for p in c}) <= sweep_run.SEEDS_PER_TASK
    few = sweep_run.tasks(spec.points()[:4], n_workers=2)  # one key, two seeds: split
    assert len(few) == 2


def test_error_table_median_and_p90_against_bare_and_coupled():
    import pandas as pd

    rows = pd.DataFrame({"speed": [2.0] * 10 + [4.0] * 2, "seed": range(12),
                         "single_detected_1": [1] * 9 + [0] + [1, 1],
                         "single_error_1": [0.01 * i for i in range(10)] + [0.5, -0.7],
                         "single_coupled_error_1": [-0.001 * i for i in range(10)] + [0.1, 0.3]})
    t = sweep.error_table(rows, ("speed",), "single", 1).set_index("speed")
    # speed 2: the 9 detected errors 0..0.08 -> median 0.04, p90 0.072 (numpy linear)
    assert t.loc[2.0, "n"] == 9
    assert t.loc[2.0, "bare_median"] == pytest.approx(0.04)
    assert t.loc[2.0, "bare_p90"] == pytest.approx(0.072)
    assert t.loc[2.0, "coupled_median"] == pytest.approx(0.004)
    assert t.loc[4.0, "bare_median"] == pytest.approx(0.6)  # |0.5|, |-0.7|


def test_rows_carry_the_coupled_frequency_and_both_errors():
    spec = sweep.parse_spec({"bridge": {"n_elements": 10}, "grid": {"speed": [2.0]}})
    row = sweep.evaluate_point(spec, spec.points()[0])
    assert row["coupled_frequency_1"] > 3.83 and row["pair_coupled_frequency_1"] > \
        row["coupled_frequency_1"]
    if row["single_identified_1"]:
        assert row["single_error_1"] - row["single_coupled_error_1"] == pytest.approx(
            row["coupled_frequency_1"] - 3.8288, abs=1e-3)


@pytest.mark.parametrize("key, value", [("span_length", 25.0), ("bridge_damping", 0.02),
                                        ("acceleration", 0.5), ("convention", "paper"),
                                        ("reading", "literal")])
def test_the_new_grid_keys_reach_the_model(key, value):
    from driveby.app.sweep import run as sweep_run_module

    spec = sweep.parse_spec({"bridge": {"n_elements": 10}, "grid": {key: [value]}})
    (point,) = spec.points()
    assert point[key] == value
    bridge = sweep.spec.base_bridge(spec, point)
    if key == "span_length":
        assert bridge.length == 25.0
    if key == "bridge_damping":
        assert bridge.damping_ratio == (0.02, 0.02)
    if key == "acceleration":
        assert sweep_run_module._speed(point).acceleration(0.0) == 0.5
    if key in ("convention", "reading"):
        road = sweep_run_module._road(point, "B", 1)
        assert value in road.description
    row = sweep.evaluate_point(spec, point)
    assert row[key] == value


@pytest.mark.parametrize("grid, match", [({"bridge_damping": [1.5]}, "must be < 1"),
                                         ({"acceleration": [-5.0]}, "stops a vehicle"),
                                         ({"convention": ["metric"]}, "convention"),
                                         ({"span_length": [0.0]}, "span_length")])
def test_the_new_grid_keys_are_checked(grid, match):
    with pytest.raises(sweep_run.InputError, match=match):
        sweep.parse_spec({"grid": grid})


def test_vehicle_models_as_a_grid_key():
    spec = sweep.parse_spec({
        "bridge": {"n_elements": 10},
        "models": {"light": {"type": "sprung_mass", "mass": 500.0, "stiffness": 90e3},
                   "car": {"type": "quarter_car", "body_mass": 1000.0, "axle_mass": 100.0,
                           "suspension_stiffness": 170e3, "suspension_damping": 2e3,
                           "tyre_stiffness": 1e6, "tyre_damping": 100.0}},
        "grid": {"vehicle_model": ["light", "car"], "speed": [5.0]}})
    light, car = (sweep.spec.point_vehicle(spec, p) for p in spec.points())
    assert isinstance(light, db.SprungMass) and light.mass == 500.0
    assert isinstance(car, db.QuarterCar)
    rows = sweep.evaluate_points(spec, spec.points())
    assert [r["vehicle_model"] for r in rows] == ["light", "car"]
    assert rows[1]["vehicle_frequency"] == pytest.approx(car.frequencies()[0])
    assert "axle" in rows[1]["contact_status"]  # a quarter car's contact point needs its axle
    with pytest.raises(sweep_run.InputError, match=r"no \[models\.bus\]"):
        sweep.parse_spec({"grid": {"vehicle_model": ["bus"]}})
    with pytest.raises(sweep_run.InputError, match="unknown key for quarter_car"):
        sweep.parse_spec({"models": {"q": {"type": "quarter_car", "wheels": 4}},
                          "grid": {"vehicle_model": ["q"]}})
