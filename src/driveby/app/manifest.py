"""The manifest of an output directory and the locks on it: what proves a directory is
driveby's own (`driveby.app.outputs` replaces and deletes only such directories).

Every directory driveby writes carries `MANIFEST`: the command and version that wrote
it, the directory's identity (device and inode) and every file driveby wrote in it with
its size and SHA-256 (`seal`, `record_files`). `written_by_driveby` holds when the
manifest is a regular file bound to this very directory and every entry is listed and
unchanged. A sweep directory is locked (``flock``) while a run writes in it (`locked`).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import stat
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path

from ..validation import InputError

__all__ = ["HELD", "MANIFEST", "foreign_contents", "forget_files", "hold", "is_bound",
           "listed_sha256", "listed_unchanged", "locked", "new_manifest", "read_manifest",
           "record_files", "release", "seal", "try_lock", "unlocked", "write_manifest",
           "write_manifest_data", "written_by_driveby"]

#: Name of the manifest file in every output directory driveby writes.
MANIFEST = ".driveby-output.json"
#: Locks this process holds: (device, inode) -> file descriptor.
HELD: dict[tuple[int, int], int] = {}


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


def is_bound(directory: Path, data: dict) -> bool:
    try:
        return data.get("directory") == _identity(directory)
    except OSError:
        return False


def write_manifest_data(directory: Path, data: dict) -> None:
    from ..io import write_text

    write_text(Path(directory) / MANIFEST, json.dumps(data, indent=1) + "\n")


def new_manifest(directory: Path, command: str, **extra) -> dict:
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
    data = new_manifest(d, command, **extra)
    data["dirs"] = dirs
    data["files"] = {rel: _entry(d / rel) for rel in files}
    write_manifest_data(d, data)
    return data


def write_manifest(directory: str | os.PathLike, command: str) -> None:
    """Mark ``directory`` as made by driveby, listing no file yet: files are added with
    `record_files` as driveby writes them (a sweep). Whatever the directory already holds
    stays unlisted, so it is never taken for driveby's."""
    d = Path(directory)
    write_manifest_data(d, new_manifest(d, command))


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
    write_manifest_data(d, data)


def forget_files(directory: str | os.PathLike, names: Iterable[str]) -> None:
    """Drop names from the manifest (files driveby removed or set aside as not its own)."""
    d = Path(directory)
    data = read_manifest(d)
    if data is None:
        return
    for name in names:
        data.get("files", {}).pop(name, None)
    write_manifest_data(d, data)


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
    if not is_bound(d, data):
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


def try_lock(directory: Path) -> int | None:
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


def hold(directory: Path) -> bool:
    """Lock ``directory`` for this process (kept until `release`); False if another
    process holds it."""
    key = _key(directory)
    if key in HELD:
        return True
    fd = try_lock(directory)
    if fd is None:
        return False
    HELD[key] = fd
    return True


@contextmanager
def locked(directory: str | os.PathLike, what: str) -> Iterator[None]:
    """Hold ``directory``'s lock for the block (kept if this process holds it already);
    refuse, naming ``what``, if another process holds it."""
    d = Path(directory)
    mine = _key(d) in HELD
    if not hold(d):
        raise InputError(f"{what} {str(d)!r} is in use by another driveby run (it holds the "
                         "directory's lock); wait for it to finish or name another directory.")
    try:
        yield
    finally:
        if not mine:
            release(d)


def release(directory: Path) -> None:
    with contextlib.suppress(OSError):
        fd = HELD.pop(_key(directory), None)
        if fd is not None:
            os.close(fd)


def unlocked(directory: Path) -> bool:
    """True if no other process holds ``directory``'s lock (its writer is gone)."""
    if _key(directory) in HELD:
        return True
    fd = try_lock(directory)
    if fd is None:
        return False
    os.close(fd)
    return True
