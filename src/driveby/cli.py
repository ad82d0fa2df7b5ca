"""Command line: ``driveby demo --out DIR``.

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

EXAMPLES = """example:
  driveby demo --out out        # the paper's Case 1 on classes A, B, C into ./out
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
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from ._validation import InputError

    try:
        if args.command == "demo":
            return _demo(args)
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


if __name__ == "__main__":
    sys.exit(main())
