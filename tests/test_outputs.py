"""--out and --force: dangerous paths refused, only driveby's own outputs replaced, atomically.

Refusals are tested with every deletion and rename patched to raise, so that a wrong
answer fails the test instead of deleting anything.
"""

import json
import os
import shutil
import signal
from pathlib import Path

import pytest

from driveby.app import cli, outputs

# A scenario that runs in well under a second: 5 elements, plain sprung mass, fast crossing.
TINY = """\
[bridge]
length = 10.0
E = 27.5e9
I = 0.175
mass_per_length = 1000.0
area = 2.0
n_elements = 5
[[vehicles]]
type = "sprung_mass"
mass = 1000.0
stiffness = 170e3
[motion]
speed = 20.0
[output]
plots = false
"""
SWEEP = """\
[bridge]
length = 10.0
n_elements = 5
[grid]
"road.seed" = [1]
"""


def _forbid_deletion(monkeypatch):
    def boom(*a, **k):
        raise AssertionError(f"a deletion or rename ran: {a}")

    for mod, name in [(shutil, "rmtree"), (os, "rmdir"), (os, "remove"), (os, "unlink"),
                      (os, "rename"), (os, "replace"), (shutil, "move")]:
        monkeypatch.setattr(mod, name, boom)


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """A current directory holding a scenario, a sweep file, a record and a user's file."""
    (tmp_path / "case.toml").write_text(TINY)
    (tmp_path / "sweep.toml").write_text(SWEEP)
    (tmp_path / "rec.csv").write_text("time,acceleration\n" + "\n".join(
        f"{i * 0.01},{(i % 7) * 0.1}" for i in range(3000)) + "\n")
    (tmp_path / "keep.txt").write_text("the user's file")
    (tmp_path / "sub").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


COMMANDS = {
    "simulate": ["simulate", "case.toml"],
    "demo": ["demo"],
    "reproduce": ["reproduce"],
    "sweep": ["sweep", "sweep.toml"],
    "identify": ["identify", "rec.csv", "--bridge-length", "30", "--speed", "2",
                 "--expected", "3.8"],
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("out, why", [("", "empty"), (".", "current directory"),
                                      ("..", "current directory"),
                                      ("sub/..", "current directory"),
                                      ("/", "current directory")])
def test_force_never_touches_cwd_its_parents_or_root(workdir, monkeypatch, capsys, command,
                                                      out, why):
    _forbid_deletion(monkeypatch)
    before = sorted(p.name for p in workdir.iterdir())
    assert cli.main([*COMMANDS[command], "--out", out, "--force"]) == 2
    assert why in _one_line(capsys)
    assert sorted(p.name for p in workdir.iterdir()) == before
    assert (workdir / "keep.txt").read_text() == "the user's file"


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_force_never_touches_home(workdir, tmp_path_factory, monkeypatch, capsys, command):
    home = tmp_path_factory.mktemp("h") / "home" / "user"  # not an ancestor of the cwd
    home.mkdir(parents=True)
    (home / ".bashrc").write_text("x")
    monkeypatch.setenv("HOME", str(home))
    _forbid_deletion(monkeypatch)
    assert cli.main([*COMMANDS[command], "--out", str(home), "--force"]) == 2
    assert "home directory" in _one_line(capsys)
    assert cli.main([*COMMANDS[command], "--out", str(home.parent), "--force"]) == 2
    assert "home directory" in _one_line(capsys)
    assert (home / ".bashrc").read_text() == "x"


@pytest.mark.parametrize("command", ["simulate", "sweep", "identify"])
def test_force_never_replaces_a_directory_holding_an_input(workdir, monkeypatch, capsys,
                                                           command):
    d = workdir / "data"
    d.mkdir()
    for name in ("case.toml", "sweep.toml", "rec.csv"):
        shutil.copy(workdir / name, d / name)
    outputs.write_manifest(d, "simulate")  # even a driveby output: it holds the input now
    argv = [COMMANDS[command][0], f"data/{COMMANDS[command][1]}", *COMMANDS[command][2:]]
    _forbid_deletion(monkeypatch)
    assert cli.main([*argv, "--out", "data", "--force"]) == 2
    assert "holds an input" in _one_line(capsys)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_force_refuses_a_directory_driveby_did_not_write(workdir, monkeypatch, capsys,
                                                         command):
    mine = workdir / "mydata"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    _forbid_deletion(monkeypatch)
    assert cli.main([*COMMANDS[command], "--out", "mydata", "--force"]) == 2
    assert "not written by driveby" in _one_line(capsys)
    assert (mine / "thesis.tex").read_text() == "years of work"


def test_without_force_a_non_empty_directory_is_refused(workdir, monkeypatch, capsys):
    _forbid_deletion(monkeypatch)
    assert cli.main(["simulate", "case.toml", "--out", "sub/..", ]) == 2
    (workdir / "o").mkdir()
    (workdir / "o" / "x").write_text("x")
    assert cli.main(["simulate", "case.toml", "--out", "o"]) == 2
    assert "--force" in capsys.readouterr().err.splitlines()[-1]


def test_symlink_file_parent_and_long_names_are_one_line_errors(workdir, monkeypatch, capsys):
    _forbid_deletion(monkeypatch)
    (workdir / "link").symlink_to(workdir / "sub")
    assert cli.main(["simulate", "case.toml", "--out", "link"]) == 2
    assert "symbolic link" in _one_line(capsys)
    assert cli.main(["simulate", "case.toml", "--out", "keep.txt/o"]) == 2
    assert "is a file" in _one_line(capsys)
    assert cli.main(["simulate", "case.toml", "--out", "keep.txt"]) == 2
    assert "not a directory" in _one_line(capsys)
    assert cli.main(["simulate", "case.toml", "--out", "n" * 250]) == 2
    assert "bytes long" in _one_line(capsys)
    assert cli.main(["sweep", "sweep.toml", "--out", "keep.txt"]) == 2
    assert "not a directory" in _one_line(capsys)


def test_read_only_parent_is_a_one_line_error(workdir, monkeypatch, capsys):
    # CI runs as root, who may write anywhere: the permission answer is patched instead
    ro = workdir / "ro"
    ro.mkdir()
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: Path(p) != ro and real_access(p, mode))
    assert cli.main(["simulate", "case.toml", "--out", "ro/o"]) == 2
    assert "permission denied" in _one_line(capsys)
    assert not (ro / "o").exists()


def test_force_replaces_drivebys_own_output_atomically(workdir):
    assert cli.main(["simulate", "case.toml", "--out", "o", "--quiet"]) == 0
    manifest = json.loads((workdir / "o" / outputs.MANIFEST).read_text())
    assert manifest["written_by"] == "driveby" and manifest["command"] == "simulate"
    old_summary = (workdir / "o" / "summary.json").stat().st_ino
    assert cli.main(["simulate", "case.toml", "--out", "o", "--force", "--quiet"]) == 0
    assert (workdir / "o" / "summary.json").stat().st_ino != old_summary  # a new output
    assert outputs.written_by_driveby(workdir / "o")
    assert not [p for p in workdir.iterdir() if p.name.startswith(".driveby")]


def _prepare_old_output(workdir) -> Path:
    """A driveby output with one more file that driveby lists as its own."""
    assert cli.main(["simulate", "case.toml", "--out", "o", "--quiet"]) == 0
    (workdir / "o" / "marker").write_text("old")
    outputs.record_files(workdir / "o", ["marker"])
    return workdir / "o"


@pytest.mark.parametrize("exc, status", [(RuntimeError("disk full"), None),
                                         (KeyboardInterrupt(), 130)])
def test_a_failed_run_leaves_the_old_output_whole(workdir, monkeypatch, capsys, exc, status):
    old = _prepare_old_output(workdir)
    names = sorted(p.name for p in old.iterdir())
    from driveby.app import scenario

    def failing(sc, out_dir):
        (Path(out_dir) / "half.nc").write_text("half")
        raise exc

    monkeypatch.setattr(scenario, "run_scenario", failing)
    if status is None:
        with pytest.raises(RuntimeError):
            cli.main(["simulate", "case.toml", "--out", "o", "--force", "--quiet"])
    else:
        assert cli.main(["simulate", "case.toml", "--out", "o", "--force", "--quiet"]) == status
        assert "interrupted" in _one_line(capsys)
    assert sorted(p.name for p in old.iterdir()) == names
    assert (old / "marker").read_text() == "old"
    assert not [p for p in workdir.iterdir() if p.name.startswith(".driveby")]


def test_sigterm_is_handled_like_sigint(workdir, monkeypatch, capsys):
    old = _prepare_old_output(workdir)
    from driveby.app import scenario

    def terminated(sc, out_dir):
        (Path(out_dir) / "half.nc").write_text("half")
        os.kill(os.getpid(), signal.SIGTERM)
        raise AssertionError("SIGTERM did not interrupt the run")

    monkeypatch.setattr(scenario, "run_scenario", terminated)
    assert cli.main(["simulate", "case.toml", "--out", "o", "--force", "--quiet"]) == 143
    assert "terminated" in _one_line(capsys)
    assert (old / "marker").read_text() == "old"
    assert not [p for p in workdir.iterdir() if p.name.startswith(".driveby")]
    assert signal.getsignal(signal.SIGTERM) is not None  # the handler was restored


def test_a_signal_whose_exception_python_ignores_is_delivered_again():
    # a SIGTERM whose handler runs inside a weakref (or gc) callback raises there, where
    # Python ignores the exception (it goes to sys.unraisablehook), and the run would go on
    # with the signals ignored (measured: a sweep, about one SIGTERM in eight); it is
    # delivered again, outside the callback, and the block is interrupted
    import sys
    import time
    import weakref

    class Held:
        pass

    def finalised(ref):
        os.kill(os.getpid(), signal.SIGTERM)
        sum(range(10**5))  # the handler runs here, inside the callback

    hook = sys.unraisablehook
    with pytest.raises(outputs.Terminated):
        with outputs.signals_as_interrupts():
            held = Held()
            ref = weakref.ref(held, finalised)
            del held
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline:
                time.sleep(0.01)
    assert ref() is None and sys.unraisablehook is hook  # the hook was restored


def test_remove_tree_refuses_what_driveby_did_not_write(tmp_path, monkeypatch):
    _forbid_deletion(monkeypatch)
    (tmp_path / "x").write_text("x")
    with pytest.raises(RuntimeError, match="refused"):
        outputs.remove_tree(tmp_path)


def test_sweep_force_replaces_only_a_driveby_sweep(workdir, monkeypatch, capsys):
    # a different driveby sweep is removed (by its list), the new one marked
    old = workdir / "runs"
    old.mkdir()
    outputs.write_manifest(old, "sweep")
    (old / "sweep.json").write_text("{}")
    outputs.record_files(old, ["sweep.json"])
    with outputs.sweep_dir("runs", same_sweep=lambda p: False, force=True) as same:
        assert same == old.resolve() and not (old / "sweep.json").exists()
    assert outputs.written_by_driveby(old)
    # the same sweep is resumed: nothing removed
    (old / "part-000000.nc").write_text("row")
    _forbid_deletion(monkeypatch)
    with outputs.sweep_dir("runs", same_sweep=lambda p: True, force=True):
        pass
    assert (old / "part-000000.nc").read_text() == "row"
