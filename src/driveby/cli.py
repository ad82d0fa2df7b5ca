"""Command line: ``driveby demo``, ``driveby sweep``, ``driveby report``.

Bad input prints one line and exits with status 2, without a traceback. Outputs are
written into a temporary directory beside the target and moved into place at the end,
so nothing half-written is left behind; an existing, non-empty output directory is
replaced only with ``--force``.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

EXAMPLES = """examples:
  driveby demo --out out                    # the paper's Case 1 on classes A, B, C into ./out
  driveby example-sweep > sweep.toml        # a sweep file to start from
  driveby sweep sweep.toml --out runs/s1    # run (or resume) it on a local Dask cluster
  driveby report runs/s1                    # identifiability maps -> runs/s1/report.html
"""


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (status 2)."""

    def error(self, message: str):
        print(f"driveby: error: {message} (see driveby --help)", file=sys.stderr)
        raise SystemExit(2)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="driveby", description="Drive-by bridge monitoring.",
                                epilog=EXAMPLES,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run the paper's Case 1 on classes A, B and C",
                          epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    demo.add_argument("--out", type=Path, default=Path("out"), help="output directory")
    demo.add_argument("--force", action="store_true", help="replace an existing directory")
    demo.add_argument("--quiet", action="store_true", help="print nothing on success")
    sw = sub.add_parser("sweep", help="simulate and identify every point of a sweep file",
                        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    sw.add_argument("spec", type=Path, help="sweep file (TOML)")
    sw.add_argument("--out", type=Path, required=True, help="output directory (resumed if it "
                    "holds the same sweep)")
    sw.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    sw.add_argument("--workers", type=int, default=None, help="local workers (default: cores)")
    sw.add_argument("--force", action="store_true", help="discard an existing different sweep")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    rp = sub.add_parser("report", help="render a sweep's identifiability maps as HTML",
                        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    rp.add_argument("sweep_dir", type=Path, help="directory written by driveby sweep")
    sub.add_parser("example-sweep", help="print a commented sweep file", epilog=EXAMPLES,
                   formatter_class=argparse.RawDescriptionHelpFormatter)
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from ._validation import InputError

    try:
        if args.command == "demo":
            return _demo(args)
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "report":
            from .report import write_report

            print(f"wrote {write_report(args.sweep_dir)}")
            return 0
        if args.command == "example-sweep":
            from .sweep import EXAMPLE

            print(EXAMPLE, end="")
            return 0
    except InputError as exc:
        print(f"driveby: error: {exc}", file=sys.stderr)
        return 2
    return 0


def _demo(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from . import demo
    from ._io import make_public_dir

    out: Path = args.out
    if out.exists() and not out.is_dir():
        print(f"driveby: error: --out {out} exists and is not a directory.", file=sys.stderr)
        return 2
    if out.is_dir() and any(out.iterdir()) and not args.force:
        print(f"driveby: error: --out {out} exists and is not empty; use --force to replace it.",
              file=sys.stderr)
        return 2
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    say = None if args.quiet else (lambda msg: print(msg, flush=True))
    try:
        make_public_dir(tmp)
        demo.run(tmp, progress=say)
        if out.exists():
            shutil.rmtree(out)
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if say:
        print((out / "summary.txt").read_text(), end="")
        print(f"wrote {out}/")
    return 0


def _sweep(args) -> int:
    import json

    from . import sweep

    spec = sweep.load_spec(args.spec)
    out: Path = args.out
    meta = out / "sweep.json"
    if out.exists() and any(out.iterdir()):
        same = meta.is_file() and json.loads(meta.read_text()) == json.loads(sweep._spec_json(spec))
        if not same and not args.force:
            print(f"driveby: error: --out {out} holds another sweep or other files; use --force "
                  "to replace it.", file=sys.stderr)
            return 2
        if not same:
            shutil.rmtree(out)
    workers = args.workers or max(1, __import__("os").cpu_count() or 1)
    if args.quiet:
        ran = sweep.run_sweep(spec, out, scheduler=args.scheduler, n_workers=workers)
    else:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

        with Progress("[progress.description]{task.description}", BarColumn(),
                      MofNCompleteColumn(), TimeRemainingColumn()) as bar:
            task = bar.add_task("sweep points", total=len(spec.points()))

            def progress(done, total):
                bar.update(task, completed=done, total=total)

            ran = sweep.run_sweep(spec, out, scheduler=args.scheduler, n_workers=workers,
                                  progress=progress)
        print(f"ran {ran} points; {len(sweep.read_rows(out))} of {len(spec.points())} recorded "
              f"in {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
