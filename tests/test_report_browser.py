"""report.html in headless Chromium (Debian's package).

`make test` changes nothing outside the clone: it uses a Chromium that is installed and
otherwise skips this test with a line saying how to run it. CI (.ci/run) installs Chromium
and sets DRIVEBY_BROWSER=required, under which a missing Chromium fails the test.
"""

import os
import re
import shutil
import subprocess

import pytest

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--virtual-time-budget=10000"]
CHECK = """<script>
window.__errors = 0;
window.addEventListener('error', () => { window.__errors += 1; });
const _err = console.error; console.error = (...a) => { window.__errors += 1; _err(...a); };
window.addEventListener('load', () => {
  const imgs = Array.from(document.images);
  const broken = imgs.filter(i => !(i.complete && i.naturalWidth > 0 && i.naturalHeight > 0));
  const d = document.createElement('div'); d.id = 'driveby-check';
  d.textContent = `images=${imgs.length} broken=${broken.length} errors=${window.__errors}`;
  document.body.appendChild(d);
});
</script>"""


def _chromium():
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    required = os.environ.get("DRIVEBY_BROWSER") == "required"
    if path is None and not required:
        pytest.skip("Chromium is not installed: `sudo apt-get install chromium`, then make "
                    "test, checks report.html in a browser")
    assert path, "DRIVEBY_BROWSER=required (CI) but no chromium is on PATH"
    return path


@pytest.mark.slow
def test_report_loads_in_chromium_with_every_figure(reproduce_out, tmp_path):
    page = (reproduce_out / "report.html").read_text()
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace("</body>", CHECK + "</body>"))
    profile = tmp_path / "profile"
    dom = subprocess.run([_chromium(), *FLAGS, f"--user-data-dir={profile}", "--dump-dom",
                          probe.as_uri()], capture_output=True, text=True, timeout=180)
    found = re.search(r"images=(\d+) broken=(\d+) errors=(\d+)", dom.stdout)
    assert found, dom.stderr[-2000:]
    images, broken, errors = map(int, found.groups())
    assert images == page.count("<img") >= 8  # every figure of the report
    assert broken == 0 and errors == 0
    shot = tmp_path / "shot.png"
    subprocess.run([_chromium(), *FLAGS, f"--user-data-dir={profile}", f"--screenshot={shot}",
                    "--window-size=1200,2400", (reproduce_out / "report.html").as_uri()],
                   capture_output=True, timeout=180)
    assert shot.is_file() and shot.stat().st_size > 10_000
