"""Identification methods from outside driveby: the example plugin package
(examples/driveby-contact-pair) installed into a temporary folder, found through its
entry point, and run by `driveby sweep`, `driveby campaign` and `driveby identify` with no
edit to driveby; and named as "package.module:NAME" without installing.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_campaign import SMALL

import driveby as db
from driveby.analysis import Measurement, Method, method_named, methods

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "examples" / "driveby-contact-pair"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The plugin installed into a folder of its own; the environment that sees it."""
    target = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--no-build-isolation", "--target", str(target), str(PLUGIN)],
                   check=True, capture_output=True, timeout=300)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(target), *filter(None, [os.environ.get("PYTHONPATH")])]))
    return env


def _driveby(env, *args, cwd):
    return subprocess.run([sys.executable, "-m", "driveby.app.cli", *args], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_an_installed_plugin_is_a_method_of_every_command(installed, tmp_path):
    # found by its entry point: registered beside the built-in methods
    out = subprocess.run([sys.executable, "-c", "from driveby.analysis import methods; "
                          "print([(m.name, m.vehicles) for m in methods()])"], env=installed,
                         capture_output=True, text=True, check=True).stdout
    assert "('contact_pair', 2)" in out and "('single', 1)" in out
    # a sweep's rows carry its columns, its record made from the pair's run (4 points: a
    # 10 m span crossed at 10 m/s, two road classes, two seeds)
    (tmp_path / "s.toml").write_text('[bridge]\nlength = 10.0\nn_elements = 5\n[grid]\n'
                                     '"motion.speed" = [10.0]\n"road.class" = ["A", "C"]\n'
                                     '"road.seed" = [1, 2]\n')
    r = _driveby(installed, "sweep", "s.toml", "--out", "runs", "--quiet", "--workers", "1",
                 cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    from driveby.app.sweep import read_rows

    rows = read_rows(tmp_path / "runs")
    assert len(rows) == 4 and "contact_pair_outcome_1" in rows.columns
    assert set(rows["contact_pair_status"]) == {"ok"}
    assert set(rows["contact_pair_outcome_1"]) <= {"identified", "misidentified", "hidden"}
    # a campaign drives the method's two vehicles each pass (12 pairs of 4-pass campaigns)
    (tmp_path / "c.toml").write_text(CAMPAIGN.format(method="contact_pair"))
    r = _driveby(installed, "campaign", "c.toml", "--out", "c", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert summary["p_detect_counts"][0]["trials"][0] >= 1
    # identify: a two-vehicle record written by simulate, the method named on the line
    (tmp_path / "two.toml").write_text(TWO)
    r = _driveby(installed, "simulate", "two.toml", "--out", "sim", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    # simulate's report runs it on the convoy's two vehicles, three modes with outcomes
    methods_part = (tmp_path / "sim" / "report.html").read_text().split(
        "<h2>The identification methods</h2>")[1]
    row = methods_part.split("<td>contact-point pair</td>")[1].split("</table>")[0]
    assert sum(row.count(f"<td>{w}</td>") for w in ("identified", "misidentified",
                                                     "hidden")) == 3
    base = ["identify", "sim/result.csv", "--bridge-length", "30", "--speed", "2",
            "--expected", "3.83", "--method", "contact_pair"]
    r = _driveby(installed, *base, "--mass", "1000", "--stiffness", "170e3", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("contact-point pair:")
    r = _driveby(installed, *base, cwd=tmp_path)  # it needs the vehicle: said in one line
    assert r.returncode == 2 and "needs the vehicle's parameters" in r.stderr


@pytest.mark.slow
def test_a_method_named_by_module_runs_without_installing(tmp_path):
    # "driveby_contact_pair:METHOD" with the plugin's folder on the path: a campaign file
    # names it so (and its Dask-free run imports it)
    env = dict(os.environ, PYTHONPATH=str(PLUGIN))
    (tmp_path / "c.toml").write_text(CAMPAIGN.format(method="driveby_contact_pair:METHOD"))
    r = _driveby(env, "campaign", "c.toml", "--out", "c", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    (tmp_path / "bad.toml").write_text(CAMPAIGN.format(method="no_such_module:METHOD"))
    r = _driveby(env, "campaign", "bad.toml", "--out", "b", "--quiet", cwd=tmp_path)
    assert r.returncode == 2 and "cannot be imported" in r.stderr
    assert "\n" not in r.stderr.strip()


def test_a_method_declares_its_vehicles_and_needs(monkeypatch):
    # the built-ins: vehicles from their coupled prediction; a toy method of three
    # vehicles reads three connected records, which a Measurement gives or refuses
    declared = {m.name: m for m in methods()}
    assert (declared["single"].vehicles, declared["pair"].vehicles) == (1, 2)
    assert declared["contact"].vehicle_model and not declared["pair"].vehicle_model
    t = np.linspace(0.0, 1.0, 11)
    track = (t, np.sin(t), 2 * t)
    three = Measurement((), (), None, 30.0, (track, track, track))
    assert len(three.connected(3)) == 3
    with pytest.raises(db.InputError, match="no record of 2 connected vehicles"):
        three.connected(2)
    with pytest.raises(db.InputError, match="vehicles must be 1, 2 or 3"):
        Method("many", "many", "", "pair", lambda c: None, vehicles=5)
    with pytest.raises(db.InputError, match="is not registered"):
        method_named("no_such_method")
    with pytest.raises(db.InputError, match="not a driveby Method"):
        method_named("driveby.analysis:methods")
    assert "many" not in {m.name for m in methods()}  # refused when made, never registered


# test_campaign's small campaign, by the method named and two vehicles 3 m apart
CAMPAIGN = SMALL.replace("[damage]", '[identification]\nmethod = "{method}"\n'
                         "spacing = 3.0\n[damage]").replace("[0.005, 0.3]", "[0.3]")

TWO = """\
[[vehicles]]
type = "sprung_mass"
mass = 1000.0
stiffness = 170e3
[[vehicles]]
type = "sprung_mass"
mass = 1000.0
stiffness = 170e3
offset = 3.0
[road]
class = "A"
[motion]
speed = 2.0
[output]
csv = true
"""
