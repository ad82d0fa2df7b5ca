"""Benchmark: an 18-point sweep through the command line, wall, user and system time.

The paper preset, classes A-C x speeds 1, 2, 4 m/s x 2 seeds, on the local Dask cluster
(two workers on two cores). With two source trees, each runs in its own process, one after
the other, in one invocation of this script:

    python bench/bench_sweep.py [--large N] [SRC ...]   # default: this tree's src

``--large N`` adds a sweep of 3 classes x N seeds at 2 m/s; every row also gives one
``simulate`` of the single vehicle (best of 5, same tree, same run) and the ratio of the
wall time per point to it.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SPEC = """[run]
convention = "paper"
reading = "literal"
[grid]
road_class = ["A", "B", "C"]
speed = [1.0, 2.0, 4.0]
seed = [1, 2]
"""


LARGE = """[run]
convention = "paper"
reading = "literal"
[grid]
road_class = ["A", "B", "C"]
speed = [2.0]
seed = {seeds}
"""


def in_grammar_of(src: str, text: str) -> str:
    """The sweep file as the tree at ``src`` reads it: the one grammar (since 0.3,
    ``app/grammar.py``) or 0.1's, through that tree's own ``driveby upgrade``."""
    if not (Path(src) / "driveby" / "app" / "grammar.py").is_file():
        return text
    with tempfile.TemporaryDirectory() as d:
        old = Path(d) / "old.toml"
        old.write_text(text)
        out = subprocess.run([sys.executable, "-m", "driveby.app.cli", "upgrade", str(old)],
                             capture_output=True, text=True, check=True,
                             env=dict(os.environ, PYTHONPATH=src))
    return out.stdout


def one_simulate(src: str) -> float:
    """Best of 5 single-vehicle Case 1 runs at 2 m/s on the paper's class B (the sweeps'
    base case), in a subprocess of the same tree."""
    code = ("import time, warnings; import driveby as db\n"
            "b = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)\n"
            "car = db.SprungMass(1000.0, 170e3)\n"
            "road = db.RoadProfile.iso8608('B', seed=1, convention='paper', reading='literal')\n"
            "warnings.simplefilter('ignore'); db.simulate(b, car, 2.0, road=road)\n"
            "ts = []\n"
            "for _ in range(5):\n"
            "    t0 = time.perf_counter(); db.simulate(b, car, 2.0, road=road); "
            "ts.append(time.perf_counter() - t0)\n"
            "print(min(ts))")
    out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, PYTHONPATH=src),
                         capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def run(src: str, text: str = SPEC) -> tuple[float, float, float]:
    with tempfile.TemporaryDirectory() as d:
        spec = Path(d) / "s.toml"
        spec.write_text(in_grammar_of(src, text))
        module = "driveby.app.cli" if (Path(src) / "driveby" / "app").is_dir() else "driveby.cli"
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", module, "sweep", str(spec), "--out",
                        str(Path(d) / "out"), "--quiet"], check=True,
                       env=dict(os.environ, PYTHONPATH=src))
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime, after.ru_stime - before.ru_stime


def main() -> None:
    args = sys.argv[1:]
    large = 0
    if "--large" in args:
        i = args.index("--large")
        large = int(args[i + 1])
        del args[i:i + 2]
    srcs = args or [str(Path(__file__).resolve().parents[1] / "src")]
    print("| source | points | wall (s) | user (s) | system (s) | wall per point (s) | "
          "one simulate (s) | point / simulate |")
    print("|---|---|---|---|---|---|---|---|")
    for src in srcs:
        sim = one_simulate(src)
        cases = [(18, SPEC)]
        if large:
            cases.append((3 * large, LARGE.format(seeds=list(range(large)))))
        for n, text in cases:
            wall, user, system = run(src, text)
            print(f"| {src} | {n} | {wall:.1f} | {user:.1f} | {system:.1f} | {wall / n:.3f} | "
                  f"{sim:.3f} | {wall / n / sim:.2f} |")


if __name__ == "__main__":
    main()
