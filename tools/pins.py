"""The pinned environment of driveby's own checks (constraints.txt).

``python tools/pins.py check`` exits 1, naming each difference, unless the running
interpreter's installed distributions are exactly the pins: every pinned package at its
version and nothing installed that is not pinned (driveby itself aside). ``make test`` runs
it before the checks, so a green run says which versions it was green with.

``python tools/pins.py freeze`` rewrites constraints.txt's pins from the running
environment (its comment header kept): run it from a ``.venv`` the whole of ``make test``
passed in (``make pins``).
"""

from __future__ import annotations

import re
import sys
from importlib import metadata
from pathlib import Path

CONSTRAINTS = Path(__file__).resolve().parent.parent / "constraints.txt"
#: Installed but not pinned on purpose: the project itself (an editable install).
UNPINNED = {"driveby"}


def normalized(name: str) -> str:
    """A distribution's name as package indexes compare it (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def read_pins(path: Path = CONSTRAINTS) -> dict[str, str]:
    """``{normalized name: version}`` of the ``name==version`` lines of ``path``."""
    pins: dict[str, str] = {}
    for number, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        name, sep, version = line.partition("==")
        if not sep or not name.strip() or not version.strip():
            raise ValueError(f"{path.name}:{number}: expected name==version, got {raw!r}")
        key = normalized(name.strip())
        if key in pins:
            raise ValueError(f"{path.name}:{number}: {name.strip()!r} is pinned twice")
        pins[key] = version.strip()
    return pins


def installed() -> dict[str, str]:
    """``{normalized name: version}`` of the running interpreter's distributions."""
    return {normalized(d.metadata["Name"]): d.version for d in metadata.distributions()
            if d.metadata["Name"]}


def differences(pins: dict[str, str], have: dict[str, str]) -> list[str]:
    """Each way ``have`` differs from ``pins``, one line each (empty: they agree)."""
    out = []
    for name, version in sorted(pins.items()):
        if name not in have:
            out.append(f"{name}=={version} is pinned but not installed")
        elif have[name] != version:
            out.append(f"{name} {have[name]} is installed, {version} is pinned")
    out += [f"{name} {have[name]} is installed but not pinned" for name in sorted(have)
            if name not in pins and name not in UNPINNED]
    return out


def freeze(path: Path = CONSTRAINTS) -> None:
    """Rewrite the pins of ``path`` from the running environment (the header kept)."""
    header = [line for line in path.read_text(encoding="utf-8").splitlines()
              if line.startswith("#")]
    pins = [f"{name}=={version}" for name, version in sorted(installed().items())
            if name not in UNPINNED]
    tmp = path.with_suffix(".tmp")
    tmp.write_text("\n".join([*header, *pins]) + "\n", encoding="utf-8")
    tmp.replace(path)


def main(argv: list[str]) -> int:
    if argv == ["check"]:
        found = differences(read_pins(), installed())
        for line in found:
            print(f"pins: {line} (constraints.txt; `make clean test` reinstalls the pins)",
                  file=sys.stderr)
        if not found:
            print(f"pins: the {len(read_pins())} installed packages are constraints.txt's")
        return 1 if found else 0
    if argv == ["freeze"]:
        freeze()
        return 0
    print("usage: python tools/pins.py check|freeze", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
