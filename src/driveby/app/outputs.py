"""Output directories of the command line: refused where dangerous, replaced atomically,
and deleted only where driveby can prove it wrote every file.

Rules (docs/command-line.md, "Output directories"):

* ``--out`` is never the current directory or one of its ancestors, the home directory
  or one of its ancestors (``/`` included), a directory that holds an input of the run,
  a symbolic link, or a name longer than the file system takes.
* Every directory driveby writes carries a manifest, `MANIFEST`: the command and version
  that wrote it, the directory's identity (device and inode), and every file driveby
  wrote in it with its size and SHA-256. A directory is driveby's own only if its manifest
  is a regular file, is bound to this very directory (a copy, ``cp -r``, has another
  inode; a forged manifest has no binding) and every entry of the directory is listed and
  unchanged. Nothing else is ever deleted: `remove_tree` deletes the listed files one by
  one and then removes directories only if they are empty.
* An existing, non-empty ``--out`` is replaced only with ``--force`` and only if it is
  driveby's own; otherwise the refusal names what is not.
* Replacing is atomic and re-checked at the moment of the swap: the new output is built
  in a temporary directory beside the target (``.driveby-new-XXXX``, bound by its own
  manifest and locked by the running process), sealed (every file listed), and moved into
  place under a lock on the parent directory. A target that appeared during the run, or
  that gained a file, is never deleted: the swap refuses. A failure, an interrupt (SIGINT)
  or a termination (SIGTERM) leaves the old output whole and no temporary directory behind;
  a kill during the swap is finished by the next run into the same directory.
* A sweep directory is locked (``flock`` on the directory) for as long as a run writes in
  it: a second run, resuming or replacing, is refused with one line.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import shutil
import signal
import stat
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path

from ..validation import InputError

__all__ = [
    "MANIFEST",
    "OutputWarning",
    "Terminated",
    "check_output_dir",
    "foreign_contents",
    "forget_files",
    "listed_sha256",
    "listed_unchanged",
    "locked",
    "output_dir",
    "read_manifest",
    "record_files",
    "remove_tree",
    "seal",
    "signals_as_interrupts",
    "sweep_dir",
    "write_manifest",
    "written_by_driveby",
]

#: Name of the manifest file in every output directory driveby writes.
MANIFEST = ".driveby-output.json"
_NEW, _OLD = ".driveby-new-", ".driveby-old-"
_NAME_MAX = 255
#: The longest ``--out`` name accepted: the file system's 255 bytes less the temporary
#: prefix and mkdtemp's random part (8 characters) and a margin of 2.
NAME_LIMIT = _NAME_MAX - len(_NEW) - 10
#: Seconds to wait for another driveby process's swap in the same parent directory.
LOCK_WAIT = 10.0
#: Locks this process holds: (device, inode) -> file descriptor.
_HELD: dict[tuple[int, int], int] = {}


class Terminated(KeyboardInterrupt):
    """Raised in the main thread when the process receives SIGTERM."""


class OutputWarning(UserWarning):
    """An old output could not be removed after its replacement (it is kept, renamed)."""


@contextmanager
def signals_as_interrupts() -> Iterator[None]:
    """Within the block, SIGTERM raises `Terminated` (as SIGINT raises
    KeyboardInterrupt), so that clean-up code runs for both; once one has arrived, further
    SIGINT and SIGTERM are ignored until the block ends, so that a second Ctrl-C cannot cut
    the clean-up short."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    import sys

    raised: dict[str, int] = {}

    def _raise(signum, frame):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raised["signum"] = signum
        raise Terminated(signum) if signum == signal.SIGTERM else KeyboardInterrupt

    hook = sys.unraisablehook

    def _unraisable(info):
        # the handler ran inside a callback whose exceptions Python ignores (a gc or weakref
        # callback: seen about once in eight SIGTERMs during a sweep): the run would go on
        # with the signals ignored, so the signal is delivered again, outside it
        if isinstance(info.exc_value, KeyboardInterrupt) and "signum" in raised:
            for s in (signal.SIGINT, signal.SIGTERM):
                signal.signal(s, _raise)
            # from another thread, a moment later: the handler then runs in the main
            # thread's own code, not in this hook (where its exception is ignored too)
            threading.Timer(0.01, os.kill, (os.getpid(), raised.pop("signum"))).start()
            return
        hook(info)

    previous = {s: signal.signal(s, _raise) for s in (signal.SIGINT, signal.SIGTERM)}
    sys.unraisablehook = _unraisable
    try:
        yield
    finally:
        sys.unraisablehook = hook
        for s, handler in previous.items():
            signal.signal(s, handler)


def _version() -> str:
    from ..version import __version__

    return __version__


# ---------------------------------------------------------------------------- manifest


def _identity(path: Path) -> list[int]:
    st = os.lstat(path)
    return [st.st_dev, st.st_ino]


def _key(path: Path) -> tuple[int, int]:
    st = os.lstat(path)
    return (st.st_dev, st.st_ino)


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _walk(directory: Path) -> tuple[list[str], list[str], list[str]]:
    """(files, directories, others) below ``directory``, relative POSIX paths, symbolic
    links never followed (a link is an "other"); the top-level manifest left out."""
    files: list[str] = []
    dirs: list[str] = []
    others: list[str] = []

    def visit(d: Path, rel: str) -> None:
        with os.scandir(d) as it:
            for e in it:
                r = f"{rel}{e.name}"
                if r == MANIFEST:
                    continue
                if e.is_symlink():
                    others.append(r)
                elif e.is_dir(follow_symlinks=False):
                    dirs.append(r)
                    visit(Path(e.path), r + "/")
                elif e.is_file(follow_symlinks=False):
                    files.append(r)
                else:
                    others.append(r)

    visit(directory, "")
    return sorted(files), sorted(dirs), sorted(others)


def read_manifest(directory: str | os.PathLike) -> dict | None:
    """The manifest of ``directory`` if it is a regular file holding driveby's JSON (a
    symbolic link is not a manifest), else None. Its binding is not checked here."""
    p = Path(directory) / MANIFEST
    try:
        if not stat.S_ISREG(os.lstat(p).st_mode):
            return None
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    return data if isinstance(data, dict) and data.get("written_by") == "driveby" else None


def _bound(directory: Path, data: dict) -> bool:
    try:
        return data.get("directory") == _identity(directory)
    except OSError:
        return False


def _write_manifest_data(directory: Path, data: dict) -> None:
    from ..io import write_text

    write_text(Path(directory) / MANIFEST, json.dumps(data, indent=1) + "\n")


def _new_manifest(directory: Path, command: str, **extra) -> dict:
    return {"written_by": "driveby", "version": _version(), "command": command,
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
            "directory": _identity(directory), "state": "complete", "dirs": [], "files": {},
            **extra}


def _entry(path: Path) -> dict:
    return {"size": os.lstat(path).st_size, "sha256": _sha256(path)}


def seal(directory: str | os.PathLike, command: str, **extra) -> dict:
    """List every file of ``directory`` (all written by this run) in a new manifest bound
    to it; returns the manifest. Refuses (RuntimeError) a symbolic link or special file."""
    d = Path(directory)
    files, dirs, others = _walk(d)
    if others:
        raise RuntimeError(f"driveby wrote no {others[0]!r} (not a regular file) in {str(d)!r}")
    data = _new_manifest(d, command, **extra)
    data["dirs"] = dirs
    data["files"] = {rel: _entry(d / rel) for rel in files}
    _write_manifest_data(d, data)
    return data


def write_manifest(directory: str | os.PathLike, command: str) -> None:
    """Mark ``directory`` as made by driveby, listing no file yet: files are added with
    `record_files` as driveby writes them (a sweep). Whatever the directory already holds
    stays unlisted, so it is never taken for driveby's."""
    d = Path(directory)
    _write_manifest_data(d, _new_manifest(d, command))


def record_files(directory: str | os.PathLike, names: Iterable[str] | Mapping[str, Path], *,
                 partial: bool = False) -> None:
    """Add files driveby has written in ``directory`` to its manifest (a sweep's parts, a
    report). ``names``: file names, or a mapping of names to the file to describe them by
    (a temporary file about to take the name). ``partial``: a file being written, deletable
    whatever it holds; otherwise each is listed with its size and SHA-256. A directory
    without a manifest is left without one."""
    d = Path(directory)
    data = read_manifest(d)
    if data is None:
        return
    sources = dict(names) if isinstance(names, Mapping) else {n: d / n for n in names}
    files = data.setdefault("files", {})
    for name, source in sources.items():
        files[name] = {"partial": True} if partial else _entry(Path(source))
    _write_manifest_data(d, data)


def forget_files(directory: str | os.PathLike, names: Iterable[str]) -> None:
    """Drop names from the manifest (files driveby removed or set aside as not its own)."""
    d = Path(directory)
    data = read_manifest(d)
    if data is None:
        return
    for name in names:
        data.get("files", {}).pop(name, None)
    _write_manifest_data(d, data)


def listed_sha256(directory: str | os.PathLike) -> dict[str, str]:
    """name -> SHA-256 of every complete file the manifest lists (empty without one)."""
    data = read_manifest(directory) or {}
    return {k: v["sha256"] for k, v in data.get("files", {}).items() if "sha256" in v}


def listed_unchanged(directory: str | os.PathLike, name: str) -> bool:
    """True if the file ``name`` of ``directory`` is a regular file listed in its manifest
    and unchanged since (driveby may overwrite it)."""
    p = Path(directory) / name
    entry = ((read_manifest(directory) or {}).get("files") or {}).get(name) or {}
    try:
        return (stat.S_ISREG(os.lstat(p).st_mode) and entry.get("size") == os.lstat(p).st_size
                and entry.get("sha256") == _sha256(p))
    except OSError:
        return False


def foreign_contents(directory: str | os.PathLike) -> list[str]:
    """What in ``directory`` driveby cannot prove it wrote (empty: all of it is its own).

    Everything, when the manifest is missing, not a regular file or bound to another
    directory; otherwise every entry not listed, every file changed since it was listed,
    and every symbolic link."""
    d = Path(directory)
    data = read_manifest(d)
    if data is None:
        return [f"{MANIFEST} (missing, unreadable or not a regular file)"]
    if not _bound(d, data):
        return [f"{MANIFEST} (made for another directory: a copy, or not driveby's)"]
    listed, dirs = data.get("files", {}), set(data.get("dirs", []))
    files, subdirs, others = _walk(d)
    problems = [f"{r} (a link or special file)" for r in others]
    problems += [f"{r}/ (not written by driveby)" for r in subdirs if r not in dirs]
    for r in files:
        entry = listed.get(r)
        if entry is None:
            problems.append(f"{r} (not written by driveby)")
        elif entry.get("partial"):
            continue
        elif os.lstat(d / r).st_size != entry.get("size") or _sha256(d / r) != entry.get("sha256"):
            problems.append(f"{r} (changed since driveby wrote it)")
    return problems


def written_by_driveby(directory: str | os.PathLike) -> bool:
    """True if every entry of ``directory`` is listed, unchanged, in its bound manifest."""
    return not foreign_contents(directory)


# ------------------------------------------------------------------------------ locks


def _try_lock(directory: Path) -> int | None:
    """An exclusive ``flock`` on a directory; its descriptor, or None if another process
    holds it."""
    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return None
        raise
    return fd


def _hold(directory: Path) -> bool:
    """Lock ``directory`` for this process (kept until `_release`); False if another
    process holds it."""
    key = _key(directory)
    if key in _HELD:
        return True
    fd = _try_lock(directory)
    if fd is None:
        return False
    _HELD[key] = fd
    return True


@contextmanager
def locked(directory: str | os.PathLike, what: str) -> Iterator[None]:
    """Hold ``directory``'s lock for the block (kept if this process holds it already);
    refuse, naming ``what``, if another process holds it."""
    d = Path(directory)
    mine = _key(d) in _HELD
    if not _hold(d):
        raise InputError(f"{what} {str(d)!r} is in use by another driveby run (it holds the "
                         "directory's lock); wait for it to finish or name another directory.")
    try:
        yield
    finally:
        if not mine:
            _release(d)


def _release(directory: Path) -> None:
    with contextlib.suppress(OSError):
        fd = _HELD.pop(_key(directory), None)
        if fd is not None:
            os.close(fd)


def _unlocked(directory: Path) -> bool:
    """True if no other process holds ``directory``'s lock (its writer is gone)."""
    if _key(directory) in _HELD:
        return True
    fd = _try_lock(directory)
    if fd is None:
        return False
    os.close(fd)
    return True


@contextmanager
def _parent_lock(parent: Path, option: str, raw) -> Iterator[None]:
    """Serialise swaps in one parent directory between driveby processes."""
    deadline = time.monotonic() + LOCK_WAIT
    while True:
        fd = _try_lock(parent)
        if fd is not None:
            break
        if time.monotonic() > deadline:
            raise InputError(f"{option} {str(raw)!r}: {str(parent)!r} is locked by another "
                             f"driveby run for more than {LOCK_WAIT:g} s; try again later.")
        time.sleep(0.05)
    try:
        yield
    finally:
        os.close(fd)


# ---------------------------------------------------------------------------- deletion


def _protected(resolved: Path) -> str | None:
    """Why ``resolved`` may never be an output directory (None if it may)."""
    cwd = Path.cwd().resolve()
    if cwd == resolved or cwd.is_relative_to(resolved):
        return "is the current directory or one of its parents"
    try:
        home = Path.home().resolve()
    except (KeyError, RuntimeError):  # no home directory known
        home = None
    if home is not None and home.is_relative_to(resolved):
        return "is the home directory or one of its parents"
    return None


def _delete_listed(path: Path, data: dict, *, keep_dir: bool = False) -> None:
    """Unlink the listed files, then remove the listed directories and ``path`` itself
    where they are empty (an entry that appeared meanwhile stays, with its directory)."""
    for rel in data.get("files", {}):
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path / rel)
    for rel in sorted(data.get("dirs", []), key=lambda r: r.count("/"), reverse=True):
        with contextlib.suppress(FileNotFoundError):
            os.rmdir(path / rel)
    if keep_dir:
        return
    os.unlink(path / MANIFEST)
    os.rmdir(path)


def remove_tree(path: str | os.PathLike) -> None:
    """Delete a directory driveby can prove it wrote, and nothing else.

    Either a complete output (every entry listed and unchanged in its bound manifest: the
    listed files are unlinked, then the empty directories removed), or one of this
    module's temporary directories still being built (``.driveby-new-*`` bound to its
    manifest) whose builder is this process or has gone. Anything else is refused with a
    RuntimeError naming what is not driveby's: a guard against a bug, not a user error.
    """
    path = Path(path)
    data = read_manifest(path)
    if _protected(path.resolve()) or data is None or not _bound(path, data):
        raise RuntimeError(f"driveby refused to delete {str(path)!r}: not a directory it wrote")
    if data.get("state") == "building":
        if not (path.name.startswith(_NEW) and _unlocked(path)):
            raise RuntimeError(f"driveby refused to delete {str(path)!r}: another run builds it")
        _release(path)
        shutil.rmtree(path)
        return
    problems = foreign_contents(path)
    if problems:
        raise RuntimeError(f"driveby refused to delete {str(path)!r}: it holds "
                           f"{', '.join(problems[:3])}")
    _delete_listed(path, data)


# -------------------------------------------------------------------- path validation


def _refuse_foreign(option: str, raw, target: Path) -> None:
    """--force replaces only what driveby can prove it wrote; the refusal names the rest."""
    problems = foreign_contents(target)
    if problems:
        more = f" and {len(problems) - 3} more" if len(problems) > 3 else ""
        what = ("was not written by driveby" if read_manifest(target) is None else
                "holds what was not written by driveby, or was changed since")
        raise InputError(f"{option} {str(raw)!r} {what} ({', '.join(problems[:3])}{more}); "
                         "--force replaces only driveby's own, unchanged outputs. Remove it "
                         "yourself or name another directory.")


def _refuse_undeletable(option: str, raw, target: Path) -> None:
    """An old output whose files cannot be removed (a read-only directory) is refused before
    anything moves: otherwise the new output would land and the old one stay half-deleted."""
    dirs = [target] + [target / d for d in (read_manifest(target) or {}).get("dirs", [])]
    stuck = [d for d in dirs if not os.access(d, os.W_OK | os.X_OK)]
    if stuck:
        raise InputError(f"{option} {str(raw)!r} cannot be replaced: {str(stuck[0])!r} is "
                         "read-only (permission denied); nothing was changed.")


def check_output_dir(out: str | os.PathLike, *, force: bool, inputs: Iterable[os.PathLike] = (),
                     option: str = "--out", replace: bool = True) -> Path:
    """Validate an output directory before any work starts; return it resolved.

    Parameters
    ----------
    out : path
        The directory asked for.
    force : bool
        Whether an existing, non-empty directory written by driveby may be replaced.
    inputs : iterable of paths
        Every file the run reads: ``out`` may not hold any of them.
    option : str
        The option's name, for the messages.
    replace : bool
        False when the caller checks the existing content itself (a sweep that resumes);
        then only the path rules apply.

    Raises
    ------
    InputError
        With a one-line message naming the option, the path and the reason.
    """
    raw = Path(out)
    if str(out) == "":
        raise InputError(f"{option} is empty; name an output directory.")
    if len(raw.name.encode()) > NAME_LIMIT:
        raise InputError(f"{option} name {raw.name[:40]!r}... is {len(raw.name.encode())} bytes "
                         f"long; at most {NAME_LIMIT} are accepted.")
    try:
        if raw.is_symlink():
            raise InputError(f"{option} {str(raw)!r} is a symbolic link; name the directory "
                             "itself.")
        target = raw.resolve()
    except OSError as exc:  # a path too long for the system, a loop, ...
        raise InputError(f"{option} {str(raw)[:60]!r}...: {exc.strerror or exc}.") from None
    why = _protected(target)
    if why:
        raise InputError(f"{option} {str(raw)!r} {why}; driveby never writes over it. "
                         "Name a new directory.")
    for inp in inputs:
        p = Path(inp).resolve()
        if p.is_relative_to(target):
            raise InputError(f"{option} {str(raw)!r} holds an input of this run ({str(inp)!r}); "
                             "name another output directory.")
    if target.exists() and not target.is_dir():
        raise InputError(f"{option} {str(raw)!r} exists and is not a directory.")
    parent = next((p for p in target.parents if p.exists()), Path("/"))
    if not parent.is_dir():
        raise InputError(f"{option} {str(raw)!r}: {str(parent)!r} is a file, not a directory.")
    if not os.access(parent if not target.parent.exists() else target.parent, os.W_OK | os.X_OK):
        raise InputError(f"{option} {str(raw)!r}: cannot write in {str(target.parent)!r} "
                         "(permission denied).")
    if replace and target.is_dir() and any(target.iterdir()):
        if not force:
            raise InputError(f"{option} {str(raw)!r} exists and is not empty; use --force to "
                             "replace it.")
        _refuse_foreign(option, raw, target)
        _refuse_undeletable(option, raw, target)
    return target


# ------------------------------------------------------------------------ the swap


def _recover(parent: Path, name: str) -> None:
    """Finish or undo what a killed run left beside ``parent / name`` (under the parent's
    lock): a sealed new output whose swap was cut short is moved into place, the old output
    it replaced is removed (or put back if nothing replaced it), and a temporary directory
    whose builder has gone is removed. Only directories bound to their own manifest, made
    for this target and unlocked are touched; anything else is left alone."""
    target = parent / name
    found = []
    for e in parent.iterdir():
        if e.name.startswith((_NEW, _OLD)) and e.is_dir() and not e.is_symlink():
            data = read_manifest(e)
            if data is not None and data.get("target") == name and _bound(e, data):
                found.append((e, data))
    for e, data in sorted(found, key=lambda ed: not ed[0].name.startswith(_NEW)):
        if not _unlocked(e):
            continue  # a live run's
        if e.name.startswith(_NEW):
            if data.get("state") == "building":
                remove_tree(e)
            elif not target.exists() and written_by_driveby(e):
                os.rename(e, target)  # a swap killed between its two renames: finished
        elif not target.exists():
            os.rename(e, target)  # the old output, aside with nothing in its place: restored
        elif (read_manifest(target) or {}).get("aside") == e.name and written_by_driveby(e):
            remove_tree(e)  # the swap was done; its clean-up was not


#: Called between the last check and the swap (tests drive races through it).
_before_swap: Callable[[Path], None] | None = None


def _swap(tmp: Path, target: Path, *, force: bool, option: str, raw) -> None:
    """Move the sealed ``tmp`` to ``target`` (under the parent's lock), re-checking the
    target now: a new or empty target is taken by one rename; a non-empty one is replaced
    only with ``force`` and only if it is driveby's own."""
    if _before_swap is not None:
        _before_swap(target)
    try:
        os.rename(tmp, target)  # atomic; fails on a non-empty directory (ENOTEMPTY/EEXIST)
        return
    except OSError as exc:
        if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR, errno.EISDIR):
            raise
    if not target.is_dir() or target.is_symlink():
        raise InputError(f"{option} {str(raw)!r} was replaced by a file or link during the run; "
                         "nothing was written.")
    if not force:
        raise InputError(f"{option} {str(raw)!r} appeared or gained files during the run "
                         f"({', '.join(p.name for p in list(target.iterdir())[:3])}); nothing "
                         "was replaced. Name another directory, or use --force for driveby's "
                         "own output.")
    _refuse_foreign(option, raw, target)
    _refuse_undeletable(option, raw, target)
    aside = Path(tempfile.mkdtemp(prefix=_OLD, dir=target.parent))
    os.rmdir(aside)  # a free name beside the target; rename() takes it
    data = read_manifest(tmp) or {}
    _write_manifest_data(tmp, data | {"aside": aside.name})  # for a run killed mid-swap
    os.rename(target, aside)
    if foreign_contents(aside):  # changed between the check and the rename: put it back
        os.rename(aside, target)
        _refuse_foreign(option, raw, target)
    try:
        os.rename(tmp, target)
    except BaseException:
        os.rename(aside, target)
        raise
    try:
        remove_tree(aside)
    except (RuntimeError, OSError) as exc:  # something appeared in it: kept, never deleted
        import warnings

        warnings.warn(f"the new output is in {str(target)!r}; the old one was kept as "
                      f"{str(aside)!r}: {exc}", OutputWarning, stacklevel=2)


@contextmanager
def output_dir(out: str | os.PathLike, *, force: bool, command: str,
               inputs: Iterable[os.PathLike] = (), option: str = "--out") -> Iterator[Path]:
    """Yield a fresh temporary directory; on success it becomes ``out``.

    ``out`` is checked by `check_output_dir` first, and what an earlier, killed run
    left beside it is finished or removed. At the end the temporary directory is sealed
    (every file listed in its manifest) and swapped in by `_swap`, which checks the
    target again. On any exception (KeyboardInterrupt and `Terminated` included) the
    temporary directory is removed and ``out`` is as it was.
    """
    from ..io import make_public_dir

    inputs = list(inputs)
    target = check_output_dir(out, force=force, inputs=inputs, option=option)
    created = [p for p in reversed(target.parents) if not p.exists()]
    target.parent.mkdir(parents=True, exist_ok=True)
    with _parent_lock(target.parent, option, out):
        _recover(target.parent, target.name)
    tmp = Path(tempfile.mkdtemp(prefix=_NEW, dir=target.parent))
    try:
        make_public_dir(tmp)
        _hold(tmp)
        _write_manifest_data(tmp, _new_manifest(tmp, command, target=target.name,
                                                state="building"))
        yield tmp
        seal(tmp, command, target=target.name)
        with _parent_lock(target.parent, option, out):
            check_output_dir(out, force=force, inputs=inputs, option=option, replace=False)
            _swap(tmp, target, force=force, option=option, raw=out)
        _release(target)
    except BaseException:
        if tmp.exists():
            try:
                _write_manifest_data(tmp, (read_manifest(tmp) or {}) | {"state": "building"})
                remove_tree(tmp)
            except OSError:  # a full disk: no manifest to prove it by; an empty one goes
                _release(tmp)
                with contextlib.suppress(OSError):
                    os.rmdir(tmp)
        for p in reversed(created):  # parents made for this run, if still empty
            try:
                p.rmdir()
            except OSError:
                break
        raise


def _has_parts(directory: Path) -> bool:
    """Whether a sweep directory's manifest lists a part (its run has recorded rows)."""
    return any(name.startswith("part-") for name in listed_sha256(directory))


def _put_back(aside: Path, target: Path) -> None:
    """The old sweep set aside by a replacing run that recorded nothing: the new
    directory (driveby's own: its manifest and sweep.json) is removed and the old one
    renamed back into place, its manifest as it was."""
    remove_tree(target)
    os.rename(aside, target)
    data = read_manifest(target) or {}
    data.pop("target", None)
    _write_manifest_data(target, data)


def _recover_sweep(parent: Path, name: str) -> None:
    """Finish what a killed replacing sweep left beside ``parent / name`` (under the
    parent's lock): an old sweep set aside (``.driveby-old-*``, bound, made for this
    target, its run gone) is removed if the sweep that replaced it recorded a part, and
    otherwise put back. Anything else is left alone."""
    target = parent / name
    for e in sorted(parent.iterdir()):
        if not (e.name.startswith(_OLD) and e.is_dir() and not e.is_symlink()):
            continue
        data = read_manifest(e)
        if data is None or data.get("target") != name or not _bound(e, data) \
                or data.get("command") != "sweep" or not _unlocked(e):
            continue
        if not target.exists():
            os.rename(e, target)
            continue
        new = read_manifest(target) or {}
        if new.get("aside") != e.name or not _bound(target, new) or not _unlocked(target):
            continue
        if _has_parts(target):
            remove_tree(e)
        elif written_by_driveby(target):
            _put_back(e, target)


@contextmanager
def sweep_dir(out: str | os.PathLike, *, same_sweep: Callable[[Path], bool], force: bool,
              inputs: Iterable[os.PathLike] = (),
              before_replace: Callable[[], None] | None = None) -> Iterator[Path]:
    """A sweep's output directory, locked for the block; rows are written in it part by part.

    ``same_sweep(path)`` tells whether an existing directory holds this very sweep (it is
    then resumed). Another sweep, or other files, are replaced only with ``force`` and only
    if driveby can prove it wrote all of it; ``before_replace()`` runs first, so that a
    check that can fail (a scheduler to reach) fails before anything is moved. The sweep
    replaced is set aside beside the directory (``.driveby-old-*``, still locked), not
    deleted: it is removed when the block ends with a part of the new sweep recorded, and
    put back in place when it ends with none, whatever ended it (a refusal at run time, an
    interrupt, SIGTERM); a run killed in between is finished by the next sweep into the
    same directory. A directory another run holds is refused. Yields the resolved
    directory, marked with the manifest.
    """
    target = check_output_dir(out, force=force, inputs=inputs, replace=False)
    fresh = not target.exists()
    target.mkdir(parents=True, exist_ok=True)
    with _parent_lock(target.parent, "--out", out):
        _recover_sweep(target.parent, target.name)
    if not _hold(target):
        raise InputError(f"--out {str(out)!r} is in use by another driveby sweep (it holds the "
                         "directory's lock); wait for it to finish or name another directory.")
    aside: Path | None = None
    try:
        if not any(target.iterdir()):
            write_manifest(target, "sweep")
        elif not same_sweep(target):
            if not force:
                raise InputError(f"--out {str(out)!r} holds another sweep or other files; use "
                                 "--force to replace it.")
            _refuse_foreign("--out", out, target)
            _refuse_undeletable("--out", out, target)
            if before_replace is not None:
                before_replace()
            aside = _set_aside(target, out)
        yield target
    except BaseException:
        if aside is None and fresh and written_by_driveby(target) and not _has_parts(target):
            _release(target)
            remove_tree(target)  # nothing recorded: leave nothing
        raise
    finally:
        if aside is not None:
            _settle(aside, target, out)
        _release(target)


def _set_aside(target: Path, out) -> Path:
    """Rename the sweep in ``target`` aside (it stays locked by this process) and make
    ``target`` a new, empty, locked sweep directory that names it; returns where it went."""
    with _parent_lock(target.parent, "--out", out):
        _refuse_foreign("--out", out, target)  # something appeared meanwhile
        aside = Path(tempfile.mkdtemp(prefix=_OLD, dir=target.parent))
        os.rmdir(aside)  # a free name beside the target; rename() takes it
        mode = stat.S_IMODE(os.stat(target).st_mode)
        old = read_manifest(target) or {}
        _write_manifest_data(target, old | {"target": target.name})
        os.rename(target, aside)
        try:
            target.mkdir(mode=mode)
            _hold(target)
            _write_manifest_data(target, _new_manifest(target, "sweep", aside=aside.name))
        except BaseException:  # the old sweep back as it was, the new directory gone
            _release(target)
            shutil.rmtree(target, ignore_errors=True)
            os.rename(aside, target)
            _write_manifest_data(target, old)
            raise
    return aside


def _settle(aside: Path, target: Path, out) -> None:
    """The end of a replacing run: the old sweep removed if the new one recorded a part,
    else put back; one that cannot be (something foreign appeared) is kept, with a
    warning naming where."""
    import warnings

    with _parent_lock(target.parent, "--out", out):
        recorded = target.is_dir() and _has_parts(target)
        try:
            if recorded:
                _release(aside)
                remove_tree(aside)
            else:
                _release(target)  # the new directory's lock; the old one's is kept
                _put_back(aside, target)
        except (RuntimeError, OSError) as exc:
            _release(aside)
            warnings.warn(f"the sweep that was in {str(target)!r} is kept as {str(aside)!r}: "
                          f"{exc}", OutputWarning, stacklevel=3)
