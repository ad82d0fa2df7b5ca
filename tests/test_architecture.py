"""The package's structure: layers, no import cycles, no private names across modules.

An AST walk of src/driveby: every ``import``/``from ... import`` at any depth (function-level
imports count too) is an edge between modules.
"""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "src" / "driveby"


def _module(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _edges():
    """(importer, imported module, names) for every import inside the package."""
    for path in PKG.rglob("*.py"):
        mod = _module(path)
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    base = base[: len(base) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                if not target.startswith("driveby"):
                    continue
                names = [a.name for a in node.names]
                # "from . import x" imports the submodule x when there is one
                subs = [n for n in names if _exists(f"{target}.{n}")]
                for n in subs:
                    yield mod, f"{target}.{n}", []
                rest = [n for n in names if n not in subs]
                if rest or not subs:
                    yield mod, target, rest
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("driveby"):
                        yield mod, a.name, []


def _exists(name: str) -> bool:
    p = PKG.parent.joinpath(*name.split("."))
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file()


def _parents(name: str):
    """A module import runs the __init__ of every package above it."""
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def test_no_import_cycles():
    graph: dict[str, set[str]] = {}
    for src, dst, _ in _edges():
        if dst != src:
            graph.setdefault(src, set()).add(dst)
            for p in _parents(dst):
                if p != src and not src.startswith(p + "."):
                    graph[src].add(p)
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(n, stack):
        state[n] = 1
        for m in graph.get(n, ()):
            if state.get(m) == 1:
                cycle.extend([*stack[stack.index(m):], m] if m in stack else [n, m])
                return True
            if state.get(m) is None and visit(m, [*stack, m]):
                return True
        state[n] = 2
        return False

    for n in sorted(graph):
        if state.get(n) is None and visit(n, [n]):
            break
    assert not cycle, " -> ".join(cycle)


def test_no_private_names_imported_across_modules():
    bad = [(src, dst, n) for src, dst, names in _edges() for n in names
           if n.startswith("_") and n != "__version__"]
    assert not bad, bad


def _package(module: str) -> str:
    """The package a module belongs to: driveby.<layer> (its subpackages included)."""
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 and f"driveby.{parts[1]}" in LAYERS else module


def test_other_packages_are_reached_through_their_init_only():
    # what a package offers another is exported by its __init__; its private modules
    # (driveby.<package>._module) are its own
    bad = sorted({(src, dst) for src, dst, _ in _edges()
                  if any(p.startswith("_") for p in dst.split(".")[2:])
                  and _package(src) != _package(dst)})
    assert not bad, bad


def test_physics_never_imports_the_application_layer():
    bad = [(src, dst) for src, dst, _ in _edges()
           if not src.startswith("driveby.app") and dst.startswith("driveby.app")]
    assert not bad, bad


def test_importing_the_library_loads_no_application_package():
    import subprocess
    import sys

    code = ("import sys, driveby; heavy = [m for m in ('matplotlib', 'dask', 'distributed', "
            "'rich', 'pandas', 'xarray') if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_version_on_the_command_line(capsys):
    import driveby
    from driveby.app import cli

    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"driveby {driveby.__version__}"


#: The packages in layer order: each may import the top-level modules and the packages
#: before it, never one after it.
LAYERS = ["driveby.model", "driveby.io", "driveby.analysis", "driveby.solver", "driveby.campaign",
          "driveby.app"]
TOP_LEVEL = {"driveby", "driveby.validation", "driveby.version"}
#: Modules that are namespaces a user reaches (db.presets, db.closed_form).
PUBLIC_MODULES = {"driveby.model.presets", "driveby.analysis.closed_form"}


def _layer(module: str) -> int:
    for i, pkg in enumerate(LAYERS):
        if module == pkg or module.startswith(pkg + "."):
            return i
    return -1  # top level


def test_layers_import_downwards_only():
    bad = [(src, dst) for src, dst, _ in _edges()
           if src != "driveby" and _layer(dst) > _layer(src)]
    assert not bad, bad


def test_the_top_holds_only_errors_and_version():
    top = {_module(p) for p in PKG.glob("*.py")}
    packages = {f"driveby.{p.name}" for p in PKG.iterdir() if (p / "__init__.py").is_file()}
    assert top == TOP_LEVEL
    assert packages == set(LAYERS)


def test_implementation_modules_are_private():
    # in the library packages every module is private (reached through its package's
    # __init__) except the namespaces users reach on purpose
    public = sorted(m for p in PKG.rglob("*.py") if (m := _module(p)) and
                    0 <= _layer(m) < LAYERS.index("driveby.app") and m not in LAYERS
                    and not m.rsplit(".", 1)[1].startswith("_") and m not in PUBLIC_MODULES)
    assert not public, public


def test_the_namespace_is_what_a_user_needs():
    import types

    import driveby

    names = [n for n in driveby.__all__ if not n.startswith("__")
             and not isinstance(getattr(driveby, n), types.ModuleType)]
    # the README's names are there; internal types are one package away
    for n in ("simulate", "simulate_batch", "identify", "identify_batch", "subtract_pair",
              "Truck", "Bridge", "RoadProfile", "InputError"):
        assert n in names
    for n in ("VBISystem", "VehicleResponse", "StepMatrices", "Harmonics", "Peak"):
        assert n not in names
    assert 30 <= len(names) <= 40, len(names)  # about 30-40 (issue 16)
    assert all(hasattr(driveby, n) for n in driveby.__all__)


def test_defaults_are_written_once():
    # the default mesh, speed and false-alarm probability are each one constant: no other
    # literal default of them in the code (docstring examples aside)
    import re

    pattern = re.compile(r"(n_elements|elements_per_span)\W*(int\s*)?=\s*20\b|"
                         r"\"n_elements\",\s*20\)|false_alarm\W*(float\s*)?=\s*0\.01\b|"
                         r"get\(\"false_alarm\", 0\.01\)|get\(\"speed\", 2\.0\)|"
                         r"\"speed\": 2\.0")
    bad = []
    for path in PKG.rglob("*.py"):
        for i, line in enumerate(path.read_text().splitlines(), 1):
            if pattern.search(line) and not line.lstrip().startswith((">>>", "#")):
                bad.append(f"{path.relative_to(PKG)}:{i}: {line.strip()}")
    # (the example files a user is shown are made from the constants: f-strings)
    assert not bad, bad
