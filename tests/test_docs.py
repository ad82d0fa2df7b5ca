"""The documentation (mkdocs + mkdocstrings API reference) builds without a warning."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_docs_build_strictly(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(tmp_path / "site")], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "index.html").read_text()
    # the reference is generated from the docstrings, not hand-written
    assert "Simulate vehicles crossing a bridge" in api and "simulate_batch" in api
    # docs/files.md's key reference is made by the build hook from the schema
    files = (tmp_path / "site" / "files" / "index.html").read_text()
    assert "<code>pitch_inertia</code>" in files and "key reference -->" not in files


def test_every_page_of_the_site_is_in_its_navigation():
    # mkdocs builds every .md under docs/ (but the excluded folders) whether or not the nav
    # lists it; a page outside the nav is one a reader cannot reach
    import yaml

    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    listed = {page for item in config["nav"] for page in item.values()}
    excluded = [line.strip().rstrip("/") for line in config["exclude_docs"].splitlines()
                if line.strip()]
    pages = {str(p.relative_to(ROOT / "docs")) for p in (ROOT / "docs").rglob("*.md")
             if not any(p.relative_to(ROOT / "docs").parts[0] == e for e in excluded)}
    assert pages - listed == set()


def test_docstrings_use_the_sites_cross_reference_syntax():
    # Sphinx roles (:meth:`x`) are printed literally by mkdocstrings; cross-references are
    # written [text][driveby.name], which the strict build resolves (or fails on).
    import re

    roles = re.compile(r":(meth|func|class|mod|data|attr|obj|exc):`")
    bad = [f"{p.relative_to(ROOT)}:{i + 1}" for p in (ROOT / "src").rglob("*.py")
           for i, line in enumerate(p.read_text().splitlines()) if roles.search(line)]
    assert not bad, bad


def test_the_bad_input_table_quotes_real_messages():
    # every quoted message fragment of docs/command-line.md's table occurs in the source
    import re

    text = (ROOT / "docs" / "command-line.md").read_text()
    table = text[text.index("## Bad input"):]
    rows = [line.split("|")[-2] for line in table.splitlines()
            if line.startswith("|") and not line.startswith(("| input", "|---"))]
    quoted = [q for row in rows for q in re.findall(r'"([^"]+)"', row)]
    assert len(quoted) > 20
    source = "\n".join(p.read_text() for p in (ROOT / "src").rglob("*.py"))
    # messages are f-strings: compare with the placeholders' braces and backticks as written
    missing = [q for q in quoted if q not in source and q.replace("`", "") not in source]
    assert not missing, missing


def test_the_readme_tour_runs(tmp_path, monkeypatch):
    # every python block of the README, in order, in one namespace (the tour builds on
    # itself): what a user copies must run
    import re
    import warnings

    import driveby as db

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 4
    monkeypatch.chdir(tmp_path)  # res.to_netcdf("run.nc") writes here
    ns: dict = {}
    with warnings.catch_warnings():
        # the tour's runs warn as a user's would (a coarse dt, a spacing near a null)
        warnings.simplefilter("ignore", db.TimeStepWarning)
        warnings.simplefilter("ignore", db.PairWarning)
        for i, block in enumerate(blocks):
            exec(compile(block, f"README python block {i}", "exec"), ns)
    assert (tmp_path / "run.nc").is_file()
