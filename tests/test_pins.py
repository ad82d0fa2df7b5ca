"""constraints.txt: the pinned environment `make test`, `make demo` and CI install through.

`make test` runs ``tools/pins.py check`` (installed == pins) before the checks; these tests
check the file itself and the check's logic.
"""

import importlib.util
import re
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("pins", ROOT / "tools" / "pins.py")
pins = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pins)


def _requirements():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    reqs = [Requirement(r) for r in project["dependencies"]]
    reqs += [Requirement(r) for group in extras.values() for r in group]
    return [r for r in reqs if r.name != "driveby"]


def test_every_declared_dependency_is_pinned_within_its_range():
    pinned = pins.read_pins()
    for req in _requirements():
        name = pins.normalized(req.name)
        assert name in pinned, f"{req.name} is declared in pyproject.toml but not pinned"
        assert req.specifier.contains(pinned[name], prereleases=True), \
            f"{req.name}=={pinned[name]} is outside pyproject's {req.specifier}"


def test_the_checking_tools_and_the_build_are_pinned():
    pinned = pins.read_pins()
    for tool in ["mypy", "ruff", "pytest", "pandas-stubs", "mkdocs", "mkdocstrings",
                 "pip", "setuptools", "wheel"]:
        assert tool in pinned, tool
    # the build backend pyproject asks for is the one pinned (make installs without isolation)
    build = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]["requires"]
    for req in map(Requirement, build):
        assert req.specifier.contains(pinned[pins.normalized(req.name)])


def test_pins_are_exact_versions():
    for name, version in pins.read_pins().items():
        assert re.fullmatch(r"[0-9][0-9A-Za-z.+!-]*", version), (name, version)


def test_differences_names_each_mismatch():
    want = {"mypy": "2.5.0", "ruff": "0.17.8"}
    assert pins.differences(want, {"mypy": "2.5.0", "ruff": "0.17.8", "driveby": "0.1.0"}) == []
    found = pins.differences(want, {"mypy": "2.6.0", "extra-tool": "1.0"})
    assert found == ["mypy 2.6.0 is installed, 2.5.0 is pinned",
                     "ruff==0.17.8 is pinned but not installed",
                     "extra-tool 1.0 is installed but not pinned"]


def test_read_pins_refuses_what_is_not_a_pin(tmp_path):
    bad = tmp_path / "c.txt"
    bad.write_text("# header\nmypy>=1.10\n")
    with pytest.raises(ValueError, match=r"c.txt:2: expected name==version"):
        pins.read_pins(bad)
    bad.write_text("Mypy==1\nmypy==2\n")
    with pytest.raises(ValueError, match="pinned twice"):
        pins.read_pins(bad)


def test_freeze_keeps_the_header_and_writes_the_environment(tmp_path, monkeypatch):
    path = tmp_path / "constraints.txt"
    path.write_text("# why these pins\nold==1\n")
    monkeypatch.setattr(pins, "installed", lambda: {"b-pkg": "2", "a": "1", "driveby": "0"})
    pins.freeze(path)
    assert path.read_text() == "# why these pins\na==1\nb-pkg==2\n"
