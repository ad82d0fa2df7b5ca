import json
import subprocess
import sys

import numpy as np
import pytest

from driveby.app import cli, demo


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("d") / "out"
    assert cli.main(["demo", "--out", str(out), "--quiet"]) == 0
    return out


def test_demo_writes_figures_results_and_summary(demo_dir):
    names = sorted(p.name for p in demo_dir.iterdir())
    for c in "ABC":
        assert f"case1_class_{c}.png" in names and f"case1_class_{c}.nc" in names
    assert "summary.json" in names and "summary.txt" in names
    assert not [n for n in names if n.endswith(".tmp")]
    assert not [p for p in demo_dir.parent.iterdir() if p.name.startswith(".out")]


def test_demo_summary_agrees_with_the_library(demo_dir):
    summary = json.loads((demo_dir / "summary.json").read_text())
    res, spec, exp = demo.case1("A")
    got = summary["classes"]["A"]
    assert got["dt_s"] == res.dt
    assert got["max_abs_acceleration_m_per_s2"] == pytest.approx(
        float(np.max(np.abs(res.vehicle_acceleration[0]))), rel=1e-12)
    f_peak = got["peaks"]["vehicle"]["frequency_hz"]
    assert f_peak == pytest.approx(spec.peak(1.8, 2.3)[0])
    # class A: vehicle and first bridge frequency within 1/T of their expected values
    assert abs(f_peak - exp.vehicle[0]) <= spec.resolution
    assert abs(got["peaks"]["bridge_1"]["frequency_hz"] - exp.bridge[0]) <= 0.0333 + spec.resolution


def test_existing_output_needs_force(demo_dir, capsys):
    assert cli.main(["demo", "--out", str(demo_dir), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--force" in err[0]


def test_console_script_bad_usage_exits_2_without_traceback():
    proc = subprocess.run([sys.executable, "-m", "driveby.app.cli", "demo", "--bogus"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "--bogus" in proc.stderr


def test_each_commands_help_gives_its_own_examples_and_one_quiet(capsys):
    # a subcommand's --help ends with its examples only (driveby --help with all of them),
    # and --quiet reads the same wherever it is
    from driveby.app.cli import COMMAND_EXAMPLES, QUIET

    assert cli.main(["--help"]) == 0
    everything = capsys.readouterr().out
    for command, lines in COMMAND_EXAMPLES.items():
        assert cli.main([command, "--help"]) == 0
        shown = capsys.readouterr().out
        assert all(line in shown and line in everything for line in lines)
        others = [line for c, ls in COMMAND_EXAMPLES.items() if c != command for line in ls]
        assert not any(line in shown for line in others), command
        if "--quiet" in shown:
            assert " ".join(QUIET.split()) in " ".join(shown.split()), command
