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
import os
import shutil
import stat
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from ..validation import InputError
from .manifest import (
    MANIFEST,
    foreign_contents,
    forget_files,
    hold,
    is_bound,
    listed_sha256,
    listed_unchanged,
    locked,
    new_manifest,
    read_manifest,
    record_files,
    release,
    seal,
    try_lock,
    unlocked,
    write_manifest,
    write_manifest_data,
    written_by_driveby,
)
from .signals import Terminated, signals_as_interrupts

__all__ = [
    "MANIFEST",
    "NAME_LIMIT",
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

_NEW, _OLD = ".driveby-new-", ".driveby-old-"
_NAME_MAX = 255
#: The longest ``--out`` name accepted: the file system's 255 bytes less the temporary
#: prefix and mkdtemp's random part (8 characters) and a margin of 2.
NAME_LIMIT = _NAME_MAX - len(_NEW) - 10
#: Seconds to wait for another driveby process's swap in the same parent directory.
LOCK_WAIT = 10.0


class OutputWarning(UserWarning):
    """An old output could not be removed after its replacement (it is kept, renamed)."""


@contextmanager
def _parent_lock(parent: Path, option: str, raw) -> Iterator[None]:
    """Serialise swaps in one parent directory between driveby processes."""
    deadline = time.monotonic() + LOCK_WAIT
    while True:
        fd = try_lock(parent)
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
    if _protected(path.resolve()) or data is None or not is_bound(path, data):
        raise RuntimeError(f"driveby refused to delete {str(path)!r}: not a directory it wrote")
    if data.get("state") == "building":
        if not (path.name.startswith(_NEW) and unlocked(path)):
            raise RuntimeError(f"driveby refused to delete {str(path)!r}: another run builds it")
        release(path)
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
            if data is not None and data.get("target") == name and is_bound(e, data):
                found.append((e, data))
    for e, data in sorted(found, key=lambda ed: not ed[0].name.startswith(_NEW)):
        if not unlocked(e):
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
    write_manifest_data(tmp, data | {"aside": aside.name})  # for a run killed mid-swap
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
        hold(tmp)
        write_manifest_data(tmp, new_manifest(tmp, command, target=target.name,
                                                state="building"))
        yield tmp
        seal(tmp, command, target=target.name)
        with _parent_lock(target.parent, option, out):
            check_output_dir(out, force=force, inputs=inputs, option=option, replace=False)
            _swap(tmp, target, force=force, option=option, raw=out)
        release(target)
    except BaseException:
        if tmp.exists():
            try:
                write_manifest_data(tmp, (read_manifest(tmp) or {}) | {"state": "building"})
                remove_tree(tmp)
            except OSError:  # a full disk: no manifest to prove it by; an empty one goes
                release(tmp)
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
    write_manifest_data(target, data)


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
        if data is None or data.get("target") != name or not is_bound(e, data) \
                or data.get("command") != "sweep" or not unlocked(e):
            continue
        if not target.exists():
            os.rename(e, target)
            continue
        new = read_manifest(target) or {}
        if new.get("aside") != e.name or not is_bound(target, new) or not unlocked(target):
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
    if not hold(target):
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
            release(target)
            remove_tree(target)  # nothing recorded: leave nothing
        raise
    finally:
        if aside is not None:
            _settle(aside, target, out)
        release(target)


def _set_aside(target: Path, out) -> Path:
    """Rename the sweep in ``target`` aside (it stays locked by this process) and make
    ``target`` a new, empty, locked sweep directory that names it; returns where it went."""
    with _parent_lock(target.parent, "--out", out):
        _refuse_foreign("--out", out, target)  # something appeared meanwhile
        aside = Path(tempfile.mkdtemp(prefix=_OLD, dir=target.parent))
        os.rmdir(aside)  # a free name beside the target; rename() takes it
        mode = stat.S_IMODE(os.stat(target).st_mode)
        old = read_manifest(target) or {}
        write_manifest_data(target, old | {"target": target.name})
        os.rename(target, aside)
        try:
            target.mkdir(mode=mode)
            hold(target)
            write_manifest_data(target, new_manifest(target, "sweep", aside=aside.name))
        except BaseException:  # the old sweep back as it was, the new directory gone
            release(target)
            shutil.rmtree(target, ignore_errors=True)
            os.rename(aside, target)
            write_manifest_data(target, old)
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
                release(aside)
                remove_tree(aside)
            else:
                release(target)  # the new directory's lock; the old one's is kept
                _put_back(aside, target)
        except (RuntimeError, OSError) as exc:
            release(aside)
            warnings.warn(f"the sweep that was in {str(target)!r} is kept as {str(aside)!r}: "
                          f"{exc}", OutputWarning, stacklevel=3)
