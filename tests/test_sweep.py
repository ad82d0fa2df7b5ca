"""Sweeps on a local Dask cluster: kill halfway, resume, every point exactly once."""

import os
import signal
import subprocess
import sys
import time

import pytest

import driveby as db
from driveby.analysis._methods import methods
from driveby.app import cli, sweep

SPEC = """
[[vehicles]]
mass = 1000.0
stiffness = 170e3

[road]
convention = "paper"
reading = "literal"

[grid]
"road.class" = ["A", "C"]
"motion.speed" = [2.0, 3.0, 4.0, 5.0, 6.0, 8.0]
"road.seed" = [1, 2]
"""
# six speeds: six tasks (a task is every class and seed of one speed) for two workers, so
# a kill when the first part appears leaves tasks undone


@pytest.mark.slow
def test_killed_sweep_resumes_and_records_every_point_once(tmp_path, capsys):
    spec_file = tmp_path / "s.toml"
    spec_file.write_text(SPEC)
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "driveby.app.cli", "sweep", str(spec_file), "--out", str(out),
           "--workers", "2", "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not list(out.glob("part-*.nc")):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its Dask workers
    proc.wait()
    total = len(sweep.load_spec(spec_file).points())
    halfway = len(sweep.read_rows(out))
    assert 0 < halfway < total  # killed halfway, with rows already on disk
    # resume
    assert subprocess.run(cmd, capture_output=True, timeout=300).returncode == 0
    rows = sweep.read_rows(out)
    assert sorted(rows["point"].astype(int)) == list(range(total))  # once each, none missing
    # a third call finds nothing to do
    assert sweep.run_sweep(sweep.load_spec(spec_file), out) == 0
    page = out / "report.html"
    assert cli.main(["report", str(out)]) == 0 and page.is_file()
    # 2 maps, each with its map of misidentifications, and 1 curve set
    assert page.read_text().count("data:image/png;base64,") == 5
    # run again, it says what it replaces; --out FILE elsewhere is replaced only with --force
    capsys.readouterr()
    assert cli.main(["report", str(out)]) == 0
    assert "(replacing the report that was there)" in capsys.readouterr().out
    other = tmp_path / "maps.html"
    other.write_text("mine")
    assert cli.main(["report", str(out), "--out", str(other)]) == 2
    assert "exists; use --force" in capsys.readouterr().err and other.read_text() == "mine"
    assert cli.main(["report", str(out), "--out", str(other), "--force", "--quiet"]) == 0
    assert capsys.readouterr().out == "" and "driveby sweep report" in other.read_text()
    assert cli.main(["report", str(out), "--out", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_wilson_interval_known_values():
    assert sweep.wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert sweep.wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    lo, hi = sweep.wilson_interval(10, 10)
    assert hi == 1.0 and lo == pytest.approx(0.7225, abs=1e-4)


@pytest.mark.parametrize(
    "text, match",
    [
        ('[grid]\n"motion.speed" = [2.0]\nwheels = [4]\n', "'wheels': not a path a sweep"),
        ('[grid]\n"motion.speed" = 2.0\n', '"motion.speed" must be a non-empty list'),
        ('[grid]\n"road.seed" = [1.5]\n', '"road.seed" entries must be int'),
        ("[[vehicles]]\nmass = -1.0\n[grid]\n", r"\[vehicles\]\[0\].*mass"),
        ("[bogus]\n[grid]\n", "unknown section"),
        ("[grid\n", "not valid TOML"),
        # a 0.1 sweep file: its key's new spelling, and the upgrade command
        ("[vehicle]\nmass = 1.0\n[grid]\n", r"\[vehicle\] is now \[\[vehicles\]\].*upgrade"),
        ("[run]\ndt = 1e-3\n[grid]\n", r"\[run\] dt is now \[solver\] dt"),
        ("[grid]\nspeed = [2.0]\n", r'\[grid\] speed is now "motion.speed"'),
        ("[grid]\n\"vehicle.mass\" = [2.0]\n", r'is now "vehicles.0.mass"'),
        ("[[vehicles]]\n[[vehicles]]\n[grid]\n", "one table: the vehicle its methods drive"),
        ("[campaign_x]\n[grid]\n", "unknown section"),
        ("[damage]\n[grid]\n", "a campaign's: add \\[campaign\\]"),
        ("[identification]\nmethod = \"pair\"\n[grid]\n",
         "method: has no effect in a sweep .it is a campaign.s: a sweep runs every registered"),
        ('[road]\nclass = "B"\n[grid]\n"road.class" = ["A"]\n', "set the same value"),
        ('[road]\nreading = "literal"\n[grid]\n"road.reading" = ["standard"]\n',
         "set the same value"),
        ('[grid]\nvehicles = [{mass = 1e3}]\n"vehicles.0.mass" = [2e3]\n',
         "vehicles and vehicles.0.mass both set the vehicle's fields"),
    ],
)
def test_bad_sweep_files(tmp_path, text, match, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(db.InputError, match=match):
        sweep.load_spec(f)
    assert cli.main(["sweep", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_point_row_has_every_method_and_mode():
    # (the one grammar's tables, as an API user gives them: read_spec)
    spec = sweep.read_spec({"grid": {"road.class": ["A"], "sensor.noise_rms": [1e-4],
                                     "sensor.sampling_rate": [200.0]}})
    row = sweep.evaluate_point(spec, spec.points()[0])
    for method in [m.name for m in methods()]:
        for k in (1, 2, 3):
            assert f"{method}_visibility_{k}" in row and f"{method}_identified_{k}" in row
    assert row["pair_identified_1"] == 1  # class A (ISO), s = 3 m: the pair sees mode 1


def test_example_sweep_is_a_valid_file(tmp_path, capsys):
    assert cli.main(["example-sweep"]) == 0
    f = tmp_path / "ex.toml"
    f.write_text(capsys.readouterr().out)
    spec = sweep.load_spec(f)
    assert len(spec.points()) == 3 * 3 * 5
