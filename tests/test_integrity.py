"""Never destroy what driveby did not write, never mix two sweeps.

Each test drives one way a user's files could be lost, or two sweeps mixed, and checks
that driveby refuses instead. Races are driven deterministically (a hook between the last
check and the swap, a second process holding a lock, a process killed at a chosen
rename), never by sleeps. Where a wrong answer would delete something, deletion and
renaming are patched to raise.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from test_outputs import TINY, _forbid_deletion, _one_line
from test_sweep_storage import TINY as TINY_SWEEP

from driveby.app import cli, outputs, sweep
from driveby.app.sweep import run as sweep_run
from driveby.app.sweep import storage


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    (tmp_path / "case.toml").write_text(TINY)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _leftovers(d: Path) -> list[str]:
    return [p.name for p in d.iterdir() if p.name.startswith(".driveby")]


def _simulate(*extra) -> int:
    return cli.main(["simulate", "case.toml", "--quiet", *extra])


# ---------------------------------------------------------------- 1. races at --out


@pytest.mark.parametrize("force", [False, True])
@pytest.mark.parametrize("empty_at_start", [False, True])
def test_a_directory_made_at_out_during_the_run_is_never_deleted(workdir, monkeypatch, capsys,
                                                                 force, empty_at_start):
    if empty_at_start:
        (workdir / "o").mkdir()

    def someone_writes(target):  # between driveby's last check and its swap
        target.mkdir(exist_ok=True)
        (target / "note.txt").write_text("mine")

    monkeypatch.setattr(outputs, "_before_swap", someone_writes)
    assert _simulate("--out", "o", *(["--force"] if force else [])) == 2
    line = _one_line(capsys)
    assert "'o'" in line and ("appeared" in line or "not written by driveby" in line)
    assert (workdir / "o" / "note.txt").read_text() == "mine"
    assert sorted(p.name for p in (workdir / "o").iterdir()) == ["note.txt"]
    assert _leftovers(workdir) == []


def test_an_empty_directory_left_empty_is_written(workdir):
    (workdir / "o").mkdir()
    assert _simulate("--out", "o") == 0
    assert outputs.written_by_driveby(workdir / "o")


# ------------------------------------------------------- 2. --force: only driveby's own


def _driveby_output(workdir) -> Path:
    assert _simulate("--out", "o") == 0
    return workdir / "o"


def _note(o):
    (o / "note.txt").write_text("mine")
    return o, "note.txt"


def _changed(o):
    (o / "summary.json").write_text("{}")
    return o, "summary.json (changed"


def _subdirectory(o):
    (o / "mine").mkdir()
    return o, "mine/"


def _copy(o):
    shutil.copytree(o, o.parent / "figs")
    return o.parent / "figs", "another directory"


def _copy_with_a_figure(o):
    shutil.copytree(o, o.parent / "figs")
    (o.parent / "figs" / "fig.png").write_bytes(b"png")
    return o.parent / "figs", "another directory"


def _forged(o):
    d = o.parent / "mine"
    d.mkdir()
    (d / "data.txt").write_text("mine")
    (d / outputs.MANIFEST).write_text(json.dumps({"written_by": "driveby"}))
    return d, "another directory"


def _forged_and_bound(o):
    d = o.parent / "mine"
    d.mkdir()
    (d / "data.txt").write_text("mine")
    st = d.stat()
    (d / outputs.MANIFEST).write_text(json.dumps(
        {"written_by": "driveby", "directory": [st.st_dev, st.st_ino], "files": {}}))
    return d, "data.txt"


def _symlinked_manifest(o):
    d = o.parent / "mine"
    d.mkdir()
    (d / "data.txt").write_text("mine")
    (d / outputs.MANIFEST).symlink_to(o / outputs.MANIFEST)
    return d, "not a regular file"


@pytest.mark.parametrize("make", [_note, _changed, _subdirectory, _copy, _copy_with_a_figure,
                                  _forged, _forged_and_bound, _symlinked_manifest])
def test_force_refuses_anything_driveby_cannot_prove_it_wrote(workdir, monkeypatch, capsys,
                                                              make):
    target, named = make(_driveby_output(workdir))
    before = {p: p.read_bytes() for p in target.rglob("*") if p.is_file()}
    _forbid_deletion(monkeypatch)
    assert _simulate("--out", str(target.relative_to(workdir)), "--force") == 2
    line = _one_line(capsys)
    assert named in line and "--force replaces only driveby's own" in line
    assert {p: p.read_bytes() for p in target.rglob("*") if p.is_file()} == before


def test_remove_tree_deletes_by_the_list_only(workdir, monkeypatch):
    o = _driveby_output(workdir)
    (o / "late.txt").write_text("mine")  # appears after the check: deletion stops at it
    data = outputs.read_manifest(o)
    outputs._delete_listed(o, data, keep_dir=True)
    assert [p.name for p in o.iterdir() if p.name != outputs.MANIFEST] == ["late.txt"]
    with pytest.raises(RuntimeError, match=r"late\.txt"):
        outputs.remove_tree(o)
    assert (o / "late.txt").read_text() == "mine"


# ---------------------------------------------------------- 3. every input is protected


def test_force_never_deletes_a_road_file_inside_the_output(workdir, monkeypatch, capsys):
    o = _driveby_output(workdir)
    (o / "profile.csv").write_text("x,r\n0,0\n10,0.001\n20,0\n40,0\n")
    outputs.record_files(o, ["profile.csv"])  # even listed as driveby's: it is an input now
    (workdir / "road.toml").write_text(TINY + '[road]\nfile = "o/profile.csv"\n')
    _forbid_deletion(monkeypatch)
    assert cli.main(["simulate", "road.toml", "--out", "o", "--force", "--quiet"]) == 2
    line = _one_line(capsys)
    assert "holds an input" in line and "profile.csv" in line
    assert (o / "profile.csv").is_file()


# ------------------------------------------------- 4. a running sweep holds its directory

SWEEP = TINY_SWEEP  # 6 cheap points: a 10 m span of 5 elements crossed at 10 m/s


def _hold_lock(directory: Path) -> subprocess.Popen:
    """Another process holding the directory's lock, as a running sweep does."""
    code = textwrap.dedent(f"""
        import fcntl, os, sys, time
        fd = os.open({str(directory)!r}, os.O_RDONLY)
        fcntl.flock(fd, fcntl.LOCK_EX)
        print("locked", flush=True)
        sys.stdin.read()
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "locked"
    return proc


def _old_sweep(workdir) -> Path:
    """A sweep directory as driveby leaves it: manifest, sweep.json, one listed part."""
    spec = sweep.parse_spec({"bridge": {"length": 12.0, "n_elements": 5},
                             "grid": {"seed": [1, 2]}})
    d = workdir / "runs"
    d.mkdir()
    storage.write_part(d, [{"point": 0, "seed": 1}], 0, sweep=storage.mark_sweep(d, spec))
    return d


@pytest.mark.parametrize("force", [False, True])
def test_a_second_run_into_a_running_sweep_is_refused(workdir, monkeypatch, capsys, force):
    (workdir / "sweep.toml").write_text(SWEEP)
    d = _old_sweep(workdir)
    before = {p.name: p.read_bytes() for p in d.iterdir()}
    proc = _hold_lock(d)
    try:
        _forbid_deletion(monkeypatch)
        assert cli.main(["sweep", "sweep.toml", "--out", "runs", "--quiet",
                         *(["--force"] if force else [])]) == 2
        assert "in use by another driveby" in _one_line(capsys)
        assert cli.main(["report", "runs"]) == 2  # the report waits for the sweep too
        assert "in use by another driveby" in _one_line(capsys)
        with pytest.raises(sweep_run.InputError, match="in use"):
            sweep.run_sweep(sweep.parse_spec({"grid": {"seed": [1, 2]}}), d)
    finally:
        proc.stdin.close()
        proc.wait(timeout=30)
    assert {p.name: p.read_bytes() for p in d.iterdir()} == before


# ------------------------------------------- 5. parts of other sweeps, duplicates, damage

SPEC6 = {"bridge": {"length": 10.0, "n_elements": 5},
         "grid": {"speed": [10.0], "seed": [1, 2, 3, 4, 5, 6]}}


def _fake_sweep(d: Path, n_parts: int = 2) -> str:
    sid = storage.mark_sweep(d, sweep.parse_spec(SPEC6))
    for i in range(n_parts):
        storage.write_part(d, [{"point": i, "seed": i + 1, "single_identified_1": 1}], i,
                           sweep=sid)
    return sid


def _duplicate(d, sid):
    shutil.copy(d / "part-000000.nc", d / "part-000007.nc")  # a copy under a new number
    outputs.record_files(d, ["part-000007.nc"])  # even one the manifest lists
    return "part-000007.nc", "duplicate"


def _dropped_in(d, sid):
    other = d.parent / "other"
    other.mkdir()
    storage.write_part(other, [{"point": 3, "seed": 4}], 0, sweep=sid)
    shutil.copy(other / "part-000000.nc", d / "part-000005.nc")  # not in this manifest
    return "part-000005.nc", "foreign"


def _another_sweep(d, sid):
    storage.write_part(d, [{"point": 3, "seed": 4}], 5, sweep="0" * 64)
    return "part-000005.nc", "foreign"


def _point_not_in_sweep(d, sid):
    storage.write_part(d, [{"point": 17, "seed": 4}], 5, sweep=sid)
    return "part-000005.nc", "foreign"


def _bit_flip(d, sid):
    p = d / "part-000001.nc"
    data = bytearray(p.read_bytes())
    data[-3] ^= 0x10  # in the last variable's values
    p.write_bytes(bytes(data))
    return "part-000001.nc", "unreadable"


@pytest.mark.parametrize("make", [_duplicate, _dropped_in, _another_sweep, _point_not_in_sweep,
                                  _bit_flip])
def test_a_part_that_is_not_this_sweeps_is_never_read(tmp_path, capsys, make):
    d = tmp_path / "runs"
    d.mkdir()
    sid = _fake_sweep(d)
    name, kind = make(d, sid)
    rows, bad = storage.read_parts(d)
    assert [(b.path.name, b.kind) for b in bad] == [(name, kind)]
    assert sorted(rows["point"].astype(int)) == [0, 1][:2 - (kind == "unreadable")]
    assert cli.main(["report", str(d)]) == 2
    assert name in _one_line(capsys)


@pytest.mark.slow
def test_a_resume_sets_bad_parts_aside_and_records_every_point_once(tmp_path, monkeypatch,
                                                                     capsys):
    monkeypatch.setattr(sweep_run, "SEEDS_PER_TASK", 1)  # one point per task and part
    spec = sweep.parse_spec(SPEC6)
    d = tmp_path / "runs"
    assert sweep.run_sweep(spec, d, n_workers=1, limit=3) == 3
    sid = storage.sweep_id(sweep.spec_json(spec))
    _duplicate(d, sid)
    _bit_flip(d, sid)
    storage.write_part(d, [{"point": 4, "seed": 5}], 9, sweep="0" * 64)  # another sweep's
    notices: list[str] = []
    assert sweep.run_sweep(spec, d, n_workers=1, notice=notices.append) == 4  # 1, 3, 4, 5
    assert len(notices) == 3
    rows = sweep.read_rows(d)
    assert sorted(rows["point"].astype(int)) == list(range(6))  # every point exactly once
    assert sorted(p.name for p in d.glob("part-*.nc.*")) == [
        "part-000001.nc.unreadable", "part-000007.nc.duplicate", "part-000009.nc.foreign"]
    # sweep.json deleted: rebuilt from the spec, the rows kept (not "use --force")
    (d / "sweep.json").unlink()
    f = tmp_path / "s.toml"
    f.write_text(SWEEP)
    assert cli.main(["sweep", str(f), "--out", str(d), "--quiet"]) == 0
    assert (d / "sweep.json").is_file() and len(sweep.read_rows(d)) == 6
    # a finished sweep run again says so: its bar starts at what it holds, nothing runs
    capsys.readouterr()
    assert cli.main(["sweep", str(f), "--out", str(d), "--workers", "1"]) == 0
    shown = capsys.readouterr().out
    assert f"the sweep in {d}/ is complete: 6 of 6 points recorded" in shown
    assert "6/6" in shown and "0/6" not in shown and "ran 0" not in shown


# ------------------------------------------------- 6. keys accepted and then ignored


@pytest.mark.parametrize("text, match", [
    ("[[vehicles]]\nstiffness = 1e5\nfrequency = 2.0\n[grid]\n",
     r"\[vehicles\]\[0\] stiffness: has no effect"),
    ("[[vehicles]]\nmass = 500.0\n[grid]\nvehicles = [{name = \"a\", type = \"sprung_mass\", "
     "mass = 1e3, stiffness = 1e5}]\n", r"\[vehicles\]\[0\] mass: has no effect with \[grid\] "
                                        "vehicles"),
    ("[grid]\nvehicles = [{mass = 1e3}, {name = \"vehicle_0\"}]\n",
     r"vehicles\[1\] name 'vehicle_0': each vehicle needs a name of its own"),
    ("[grid]\n\"motion.speed\" = [5, 5.0]\n", r"\[grid\] \"motion.speed\": 5 and 5.0"),
    ("[grid]\n\"road.seed\" = [1, 1]\n", r"\[grid\] \"road.seed\": 1 and 1"),
    ("[motion]\nspeed = 5.0\n[grid]\n\"motion.speed\" = [6.0]\n", "set the same value"),
])
def test_keys_that_would_be_ignored_are_one_line_errors(tmp_path, capsys, text, match):
    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(sweep_run.InputError, match=match):
        sweep.load_spec(f)
    assert cli.main(["sweep", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    _one_line(capsys)
    assert not (tmp_path / "o").exists()


# ---------------------------------- 7. every check before the old sweep is touched


@pytest.mark.parametrize("text, match", [
    ("[bridge]\nn_elements = 4\n[identification]\nn_modes = 40\n", "n_modes = 40"),
    ("[grid]\n\"road.seed\" = [2147483648]\n", "must be <= 2147483647"),
    ("[bridge]\ndamping_ratio = 5.0\n", "damping ratio must be < 1"),
    ("[solver]\ndt = 1.0\n", "coarser than the accuracy rule"),  # a sweep hides warnings
])
def test_sweep_force_checks_the_new_sweep_before_removing_the_old(workdir, monkeypatch, capsys,
                                                                  text, match):
    d = _old_sweep(workdir)
    before = {p.name: p.read_bytes() for p in d.iterdir()}
    (workdir / "new.toml").write_text(text)
    _forbid_deletion(monkeypatch)
    assert cli.main(["sweep", "new.toml", "--out", "runs", "--force", "--quiet"]) == 2
    assert match in _one_line(capsys)
    assert {p.name: p.read_bytes() for p in d.iterdir()} == before


def test_sweep_force_reaches_the_scheduler_before_removing_the_old(workdir, monkeypatch,
                                                                   capsys):
    d = _old_sweep(workdir)
    before = {p.name: p.read_bytes() for p in d.iterdir()}
    (workdir / "new.toml").write_text(SWEEP)
    monkeypatch.setattr(sweep_run, "SCHEDULER_TIMEOUT", 1)
    _forbid_deletion(monkeypatch)
    assert cli.main(["sweep", "new.toml", "--out", "runs", "--force", "--quiet",
                     "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "no Dask scheduler answered" in _one_line(capsys)
    assert {p.name: p.read_bytes() for p in d.iterdir()} == before


OLD_SWEEP = "[bridge]\nlength = 10.0\nn_elements = 10\n[grid]\n\"motion.speed\" = [5.0, 6.0]\n"


def _sweep_files(d: Path) -> dict:
    return {p.name: p.read_bytes() for p in d.iterdir()}


@pytest.mark.slow
@pytest.mark.parametrize("text, match", [
    # each refused only when its point runs (a task on a worker), after the replace
    ("[bridge]\nlength = 10.0\nn_elements = 10\n[grid]\n\"motion.speed\" = [0.002]\n",
     "more than memory_limit"),
    ("[bridge]\nlength = 10.0\nn_elements = 10\n[solver]\ndt = 1e-9\n[grid]\n\"motion.speed\" = [5.0]\n",
     "this run needs about"),
])
def test_sweep_force_keeps_the_old_sweep_through_a_refusal_at_run_time(workdir, capsys, text,
                                                                      match):
    # the old sweep is set aside, not deleted, until the new one records a part: a
    # refusal before that puts it back whole (its parts, sweep.json and manifest), with
    # nothing left beside it
    (workdir / "a.toml").write_text(OLD_SWEEP)
    assert cli.main(["sweep", "a.toml", "--out", "s", "--quiet", "--workers", "1"]) == 0
    before = _sweep_files(workdir / "s")
    assert sum(n.startswith("part-") for n in before) >= 1
    (workdir / "b.toml").write_text(text)
    assert cli.main(["sweep", "b.toml", "--out", "s", "--force", "--quiet",
                     "--workers", "1"]) == 2
    assert match in _one_line(capsys)
    assert _sweep_files(workdir / "s") == before
    assert outputs.written_by_driveby(workdir / "s") and _leftovers(workdir) == []
    assert len(sweep.read_rows(workdir / "s")) == 2
    # and a replacing run that records its parts removes the old sweep
    (workdir / "c.toml").write_text(OLD_SWEEP.replace("[5.0, 6.0]", "[7.0]"))
    assert cli.main(["sweep", "c.toml", "--out", "s", "--force", "--quiet",
                     "--workers", "1"]) == 0
    assert sorted(sweep.read_rows(workdir / "s")["speed"]) == [7.0]
    assert _leftovers(workdir) == [] and outputs.written_by_driveby(workdir / "s")


SLOW_SWEEP = "[bridge]\nlength = 10.0\nn_elements = 40\n[grid]\n\"motion.speed\" = [0.05]\n"


@pytest.mark.slow
@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL])
def test_sweep_force_keeps_the_old_sweep_through_a_signal(workdir, how):
    # a replacing sweep stopped before its first part: SIGTERM puts the old sweep back
    # at once; after SIGKILL the next sweep into the directory does
    (workdir / "a.toml").write_text(OLD_SWEEP)
    assert cli.main(["sweep", "a.toml", "--out", "s", "--quiet", "--workers", "1"]) == 0
    before = _sweep_files(workdir / "s")
    (workdir / "b.toml").write_text(SLOW_SWEEP)
    proc = subprocess.Popen([sys.executable, "-m", "driveby.app.cli", "sweep", "b.toml",
                             "--out", "s", "--force", "--quiet", "--workers", "1"],
                            cwd=workdir, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not _leftovers(workdir):
        time.sleep(0.05)  # until the old sweep is aside and the new one running
    assert _leftovers(workdir) and not list((workdir / "s").glob("part-*"))
    if how == signal.SIGTERM:
        proc.send_signal(how)
        assert proc.wait(timeout=120) == 143, proc.stderr.read()
    else:
        os.killpg(proc.pid, how)  # the command and its Dask workers
        proc.wait(timeout=120)
        assert _leftovers(workdir)  # the old sweep still aside
        assert cli.main(["sweep", "a.toml", "--out", "s", "--quiet", "--workers", "1"]) == 0
    assert _sweep_files(workdir / "s") == before and _leftovers(workdir) == []
    assert outputs.written_by_driveby(workdir / "s")


# --------------------------------------- 12. a kill during the swap is finished next time

KILLED = """
import os, sys
from driveby.app import outputs
real, calls = os.rename, []

def rename(a, b):
    real(a, b)
    calls.append(b)
    if len(calls) == int(sys.argv[1]):
        os._exit(9)  # killed right after this rename

os.rename = rename
with outputs.output_dir("o", force=True, command="test") as tmp:
    (tmp / "new.txt").write_text("new")
    if sys.argv[1] == "0":
        os._exit(9)  # killed while building
"""


@pytest.mark.parametrize("killed_after", [0, 1, 2])
def test_a_run_killed_during_its_swap_is_finished_by_the_next(workdir, killed_after):
    with outputs.output_dir("o", force=False, command="test") as tmp:
        (tmp / "old.txt").write_text("old")
    script = workdir / "killed.py"
    script.write_text(KILLED)
    proc = subprocess.run([sys.executable, str(script), str(killed_after)], cwd=workdir,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 9, proc.stderr
    assert _leftovers(workdir)  # what the kill left
    if killed_after == 1:
        assert not (workdir / "o").exists()  # old aside, new not yet in place
    with outputs.output_dir("p", force=False, command="test"):
        pass  # another target: its run leaves o's leftovers alone
    assert _leftovers(workdir)
    with outputs._parent_lock(workdir, "--out", "o"):
        outputs._recover(workdir, "o")
    assert _leftovers(workdir) == []
    names = sorted(p.name for p in (workdir / "o").iterdir())
    want = "old.txt" if killed_after == 0 else "new.txt"
    assert names == [outputs.MANIFEST, want]
    assert outputs.written_by_driveby(workdir / "o")


def test_a_live_runs_temporary_directory_is_left_alone(workdir):
    tmp = workdir / ".driveby-new-live"
    tmp.mkdir()
    outputs.write_manifest_data(tmp, outputs.new_manifest(tmp, "test", target="o",
                                                            state="building"))
    proc = _hold_lock(tmp)
    try:
        with outputs._parent_lock(workdir, "--out", "o"):
            outputs._recover(workdir, "o")
        assert tmp.is_dir()
        with pytest.raises(RuntimeError, match="another run builds it"):
            outputs.remove_tree(tmp)
    finally:
        proc.stdin.close()
        proc.wait(timeout=30)
    with outputs._parent_lock(workdir, "--out", "o"):
        outputs._recover(workdir, "o")  # its builder has gone
    assert not tmp.exists()


def test_manifests_list_what_driveby_wrote(workdir):
    o = _driveby_output(workdir)
    data = outputs.read_manifest(o)
    assert data["directory"] == [o.stat().st_dev, o.stat().st_ino]
    assert set(data["files"]) == {p.name for p in o.iterdir() if p.name != outputs.MANIFEST}
    assert all(len(e["sha256"]) == 64 for e in data["files"].values())
    assert os.stat(o / outputs.MANIFEST).st_size > 0


# ------------------------------------- 8. a port that is not a Dask scheduler: no hang


@pytest.mark.parametrize("server", ["silent", "http"])
def test_a_scheduler_address_that_is_not_dask_fails_within_the_limit(tmp_path, monkeypatch,
                                                                     capsys, server):
    import http.server
    import socketserver
    import threading
    import time

    class Silent(socketserver.BaseRequestHandler):
        def handle(self):  # accepts and never answers
            self.request.recv(1 << 16)
            time.sleep(30)

    class Http(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    handler = Silent if server == "silent" else Http
    srv = socketserver.ThreadingTCPServer(("127.0.0.1", 0), handler)
    srv.daemon_threads = True
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    try:
        f = tmp_path / "s.toml"
        f.write_text(SWEEP)
        monkeypatch.setattr(sweep_run, "SCHEDULER_TIMEOUT", 1)
        start = time.monotonic()
        assert cli.main(["sweep", str(f), "--out", str(tmp_path / "o"), "--quiet",
                         "--scheduler", f"tcp://127.0.0.1:{srv.server_address[1]}"]) == 2
        # the limit (1 s) and the thread's margin (2 s), with room for a slow machine
        assert time.monotonic() - start < 10
        assert "no Dask scheduler answered" in _one_line(capsys)
        assert not (tmp_path / "o").exists()
    finally:
        srv.shutdown()
        srv.server_close()


# --------------------------------------------------- 11, 13, 15: one line, not a traceback


def test_a_second_interrupt_cannot_cut_the_clean_up_short(workdir, monkeypatch, capsys):
    import signal

    from driveby.app import scenario

    def interrupted(sc, out_dir, **kw):
        (Path(out_dir) / "half.nc").write_text("half")
        os.kill(os.getpid(), signal.SIGINT)
        raise AssertionError("SIGINT did not interrupt the run")

    real = outputs.remove_tree

    def impatient(path):  # Ctrl-C again while the temporary directory is removed
        os.kill(os.getpid(), signal.SIGINT)
        real(path)

    monkeypatch.setattr(scenario, "run_scenario", interrupted)
    monkeypatch.setattr(outputs, "remove_tree", impatient)
    assert _simulate("--out", "o") == 130
    assert "interrupted" in _one_line(capsys)
    assert _leftovers(workdir) == [] and not (workdir / "o").exists()


def test_a_full_disk_is_one_line_and_leaves_the_old_output(workdir, monkeypatch, capsys):
    import errno

    from driveby.app import scenario

    o = _driveby_output(workdir)
    before = {p.name: p.read_bytes() for p in o.iterdir()}

    def full(sc, out_dir, **kw):
        raise OSError(errno.ENOSPC, "No space left on device", str(out_dir / "result.nc"))

    monkeypatch.setattr(scenario, "run_scenario", full)
    assert _simulate("--out", "o", "--force") == 2
    assert "No space left on device" in _one_line(capsys)
    assert {p.name: p.read_bytes() for p in o.iterdir()} == before
    assert _leftovers(workdir) == []


def test_a_disk_full_before_the_first_manifest_leaves_no_temporary_directory(workdir,
                                                                            monkeypatch,
                                                                            capsys):
    # the temporary directory's own manifest cannot be written (the disk is full): the
    # directory, empty, is removed rather than left for every later run to skip
    import errno

    def full(directory, data):
        raise OSError(errno.ENOSPC, "No space left on device", str(directory))

    monkeypatch.setattr(outputs, "write_manifest_data", full)
    assert _simulate("--out", "o") == 2
    assert "No space left on device" in _one_line(capsys)
    assert _leftovers(workdir) == [] and not (workdir / "o").exists()


def test_force_over_a_read_only_output_changes_nothing(workdir, monkeypatch, capsys):
    o = _driveby_output(workdir)
    before = {p.name: p.read_bytes() for p in o.iterdir()}
    real = os.access  # CI runs as root, who may write anywhere: the answer is patched
    monkeypatch.setattr(os, "access", lambda p, mode: Path(p) != o and real(p, mode))
    _forbid_deletion(monkeypatch)
    assert _simulate("--out", "o", "--force") == 2
    assert "read-only" in _one_line(capsys)
    assert {p.name: p.read_bytes() for p in o.iterdir()} == before


def test_report_one_liners(tmp_path, monkeypatch, capsys):
    from test_sweep_storage import _fake_sweep as _full_fake_sweep

    from driveby.io import _files as files

    d = _full_fake_sweep(tmp_path)
    assert cli.main(["report", str(d), "--x", "speed", "--y", "speed"]) == 2
    assert "two different keys" in _one_line(capsys)

    def read_only(*a, **k):
        raise PermissionError(13, "Permission denied")

    import driveby.io

    monkeypatch.setattr(files, "write_text", read_only)
    monkeypatch.setattr(driveby.io, "write_text", read_only)  # as other packages reach it
    assert cli.main(["report", str(d)]) == 2
    assert "Permission denied" in _one_line(capsys)
    assert not (d / "report.html").exists()


@pytest.mark.parametrize("make, match", [
    (lambda db: db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1e-300, 2.0, 5),
     "mass_per_length` must be >= 1"),
    (lambda db: db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 3_000_000),
     "must be <= 20000 per span"),
    (lambda db: db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 10**20),
     "must be <= 20000 per span"),
    (lambda db: db.RoadProfile.iso8608("A", dn=1e-7), "at most 1000000"),
    (lambda db: db.simulate(db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 4),
                            db.SprungMass(1e3, 1.7e5), 10.0, n_modes=99), "must be <= 8"),
    (lambda db: db.expected_identified_frequencies(
        db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 4),
        db.SprungMass(1e3, 1.7e5), None, 99), "must be <= 8"),
    (lambda db: db.simulate_batch(db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 5),
                                  db.SprungMass(1e3, 1.7e5), 10.0, roads=None),
     "sequence of RoadProfile"),
    (lambda db: db.simulate(db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 5),
                            db.SprungMass(1e3, 1.7e5), 10.0, store_bridge="no"),
     "store_bridge"),
])
def test_model_guards(make, match):
    import driveby as db

    with pytest.raises(db.InputError, match=match):
        make(db)


_T = __import__("numpy").arange(0, 15, 0.005)
_A = __import__("numpy").sin(2 * 3.14159 * 3.9 * _T)


@pytest.mark.parametrize("kw, match", [
    ({"acceleration": _A + 0j}, "real numbers"), ({"acceleration": _A > 0}, "real numbers"),
    ({"acceleration": _A.astype(str)}, "real numbers"),
    ({"acceleration": __import__("numpy").ma.masked_array(_A, _A > 0.9)}, "masked"),
    ({"expected": [[3.9, 4.0]]}, "flat list"), ({"band": (1,)}, "`band` must be"),
    ({"driving_harmonics": 2.5}, "integer >= 0"), ({"driving_harmonics": -5}, "integer >= 0"),
    ({"time": __import__("numpy").concatenate([_T[:1500], _T[1500:] + 10.0]), "resample": True},
     "gap of 10"),
])
def test_identify_refuses_what_is_not_a_record(kw, match):
    import driveby as db

    args = {"time": _T, "acceleration": _A, "speed": 2.0, "bridge_length": 30.0,
            "expected": [3.9]} | kw
    with pytest.raises(db.InputError, match=match):
        db.identify(**args)
    with pytest.raises(db.InputError, match="regular array"):
        db.identify_batch(_T, [_A, _A[:-1]], expected=[3.9])


def test_a_huge_driving_harmonics_costs_nothing():
    import driveby as db

    # the harmonics above the band are not computed: the same result as the default
    one = db.identify(_T, _A, 2.0, 30.0, [3.9], driving_harmonics=10**9)
    ref = db.identify(_T, _A, 2.0, 30.0, [3.9], driving_harmonics=10**4)
    assert __import__("numpy").array_equal(one.candidates, ref.candidates)


def test_command_line_input_one_liners(tmp_path, monkeypatch, capsys):
    from driveby.io import _records as records

    one = tmp_path / "one.csv"
    one.write_text("time,acceleration\n" + "".join(f"{i * 0.01},{(i % 7) * 0.1}\n"
                                                   for i in range(3000)))
    base = ["identify", str(one), "--bridge-length", "30", "--speed", "2", "--expected", "3.8"]
    assert cli.main([*base, "--spacing", "3"]) == 2
    assert "no effect on a one-vehicle record" in _one_line(capsys)
    gap = tmp_path / "gap.csv"
    gap.write_text("time,acceleration_0,acceleration_2\n0,0,0\n0.01,1,1\n")
    assert cli.main(["identify", str(gap), "--bridge-length", "30", "--speed", "2"]) == 2
    assert "acceleration_2 but no acceleration_1" in _one_line(capsys)
    bom = tmp_path / "bom.toml"
    bom.write_bytes("\ufeff".encode() + SWEEP.encode())
    assert len(sweep.load_spec(bom).points()) == 6  # a byte-order mark is not an error
    monkeypatch.setattr(records, "MAX_CSV_BYTES", 1000)
    assert cli.main(base) == 2
    assert "CSV records up to" in _one_line(capsys)
    monkeypatch.setattr(records, "MAX_CSV_BYTES", 2**30)
    real = Path.read_text
    monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: (_ for _ in ()).throw(
        PermissionError(13, "Permission denied")) if self == one else real(self, *a, **k))
    assert cli.main(base) == 2
    assert "cannot be read: Permission denied" in _one_line(capsys)


def test_a_path_past_path_max_is_one_line(workdir, capsys):
    assert _simulate("--out", "a/" * 3000) == 2  # 6000 characters
    assert "--out" in _one_line(capsys)


def test_sweep_guards(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text("[grid]\n" + "\n".join(f'"{k}" = [{", ".join(str(1.0 + i) for i in range(100))}]'
                                        for k in ("motion.speed", "identification.spacing",
                                                  "sensor.noise_rms", "vehicles.0.stiffness")))
    with pytest.raises(sweep_run.InputError, match=r"1e\+08 points"):
        sweep.load_spec(f)
    f.write_text(SWEEP)
    assert cli.main(["sweep", str(f), "--out", str(tmp_path / "o"), "--workers", "40",
                     "--quiet"]) == 2 or os.cpu_count() >= 40
    assert "more than the" in capsys.readouterr().err


def test_a_file_that_appears_in_the_old_output_during_its_removal_is_kept(workdir,
                                                                           monkeypatch):
    o = _driveby_output(workdir)
    real = outputs._delete_listed

    def someone_writes(path, data, **kw):  # a file lands in the old output mid-removal
        (path / "late.txt").write_text("mine")
        real(path, data, **kw)

    monkeypatch.setattr(outputs, "_delete_listed", someone_writes)
    with pytest.warns(outputs.OutputWarning, match="the old one was kept"):
        assert _simulate("--out", "o", "--force") == 0
    kept = [p for p in workdir.iterdir() if p.name.startswith(".driveby-old-")]
    assert len(kept) == 1 and (kept[0] / "late.txt").read_text() == "mine"
    assert outputs.written_by_driveby(o)
