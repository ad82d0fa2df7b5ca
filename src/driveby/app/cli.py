"""Command line: ``driveby demo``, ``reproduce``, ``simulate``, ``identify``, ``sweep``, ``report``.

Bad input prints one line and exits with status 2, without a traceback. Outputs are
written into a temporary directory beside the target and moved into place at the end,
so nothing half-written is left behind; an existing, non-empty output directory is
replaced only with ``--force``.
"""

from __future__ import annotations

import argparse
import errno
import sys
from pathlib import Path

__all__ = ["EXAMPLES", "main"]

#: Each command's examples (its --help ends with them; driveby --help with all).
COMMAND_EXAMPLES = {
    "demo": ["driveby demo --out out                    # the paper's Case 1 on classes A, B, C "
             "into ./out"],
    "reproduce": ["driveby reproduce --out out               # every figure and table of the "
                  "paper, report.html",
                  "driveby reproduce --out out --force       # replace an earlier reproduction"],
    "example-sweep": ["driveby example-sweep > sweep.toml        # a sweep file to start from"],
    "sweep": ["driveby sweep sweep.toml --out runs/s1    # run (or resume) it on a local Dask "
              "cluster",
              "driveby sweep sweep.toml --out runs/s1 --workers 1   # in one worker process"],
    "report": ["driveby report runs/s1                    # identifiability maps -> "
               "runs/s1/report.html",
               "driveby report runs/s1 --x speed --y road_class --out maps.html"],
    "example-scenario": ["driveby example-scenario > case.toml      # a scenario file to "
                         "start from"],
    "simulate": ["driveby simulate case.toml --out runs/c1  # one simulation: NetCDF, plots, "
                 "summary"],
    "identify": ["driveby identify rec.csv --bridge-length 30 --speed 2 --expected 3.83,15.3,34.5",
                 "driveby identify pair.csv --bridge-length 30 --speed 2 --method pair",
                 "driveby identify rec.csv --bridge-length 30 --speed 2 --expected 3.83 "
                 "--shapes --damping"],
    "example-campaign": ["driveby example-campaign > campaign.toml  # a campaign file to "
                         "start from"],
    "campaign": ["driveby campaign campaign.toml --out c1   # P(detect) of a damage, passes "
                 "needed"],
    "keys": ["driveby keys                              # every key of every table: type, unit, "
             "meaning"],
    "upgrade": ["driveby upgrade old-sweep.toml > sweep.toml # a 0.1 sweep or campaign file "
                "in the one grammar"],
}
EXAMPLES = "examples:\n" + "".join(f"  {line}\n" for lines in COMMAND_EXAMPLES.values()
                                   for line in lines)


def _command(sub, name: str, help: str) -> argparse.ArgumentParser:
    """A subcommand whose --help ends with its own examples."""
    return sub.add_parser(name, help=help, formatter_class=argparse.RawDescriptionHelpFormatter,
                          epilog="examples:\n" + "".join(f"  {line}\n"
                                                          for line in COMMAND_EXAMPLES[name]))


#: --quiet's one meaning, in every command that has it.
QUIET = "print nothing on success (no progress bar); errors still print"

_APP_PACKAGES = {"matplotlib", "dask", "distributed", "rich", "pandas"}
#: File-system failures reported in one line (a full disk, a read-only or locked place).
_FILE_SYSTEM_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM,
                       errno.ENAMETOOLONG, errno.EFBIG}


def _dir(text: str) -> Path:
    """An output directory argument; an empty string (an unset variable) is refused."""
    if not text.strip():
        raise argparse.ArgumentTypeError("is empty (an unset variable?); name an output directory")
    return Path(text)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (status 2)."""

    def error(self, message: str):
        print(f"driveby: error: {message} (see driveby --help)", file=sys.stderr)
        raise SystemExit(2)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="driveby", description="Drive-by bridge monitoring.",
                                epilog=EXAMPLES,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    from ..version import __version__

    p.add_argument("--version", action="version", version=f"driveby {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    demo = _command(sub, "demo", "run the paper's Case 1 on classes A, B and C")
    demo.add_argument("--out", type=_dir, default=Path("out"), help="output directory")
    demo.add_argument("--force", action="store_true", help="replace an existing directory")
    demo.add_argument("--quiet", action="store_true", help=QUIET)
    sw = _command(sub, "sweep", "simulate and identify every point of a sweep file")
    sw.add_argument("spec", type=Path, help="sweep file (TOML)")
    sw.add_argument("--out", type=_dir, required=True, help="output directory (resumed if it "
                    "holds the same sweep)")
    sw.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    sw.add_argument("--workers", type=int, default=None, help="local workers (default: cores)")
    sw.add_argument("--force", action="store_true", help="discard an existing different sweep")
    sw.add_argument("--quiet", action="store_true", help=QUIET)
    rp = _command(sub, "report", "render a sweep's identifiability maps as HTML")
    rp.add_argument("sweep_dir", type=Path, help="directory written by driveby sweep")
    rp.add_argument("--x", default=None, help="grid key across a map (with --y)")
    rp.add_argument("--y", default=None, help="grid key up a map (with --x)")
    rp.add_argument("--curve", default=None, help="grid key for P(identified) curves "
                    "(default speed)")
    rp.add_argument("--where", action="append", default=[], metavar="KEY=VALUE",
                    help="keep only rows with KEY = VALUE (repeatable)")
    rp.add_argument("--out", type=_dir, default=None, metavar="FILE", help="write the page "
                    "here (default: SWEEP_DIR/report.html, replacing the report driveby "
                    "wrote there)")
    rp.add_argument("--force", action="store_true", help="replace an existing --out FILE")
    rp.add_argument("--quiet", action="store_true", help=QUIET)
    _command(sub, "example-sweep", "print a commented sweep file")
    rep = _command(sub, "reproduce", "the paper's figures and tables, beside the paper")
    rep.add_argument("--out", type=_dir, default=Path("out"), help="output directory")
    rep.add_argument("--force", action="store_true", help="replace an existing directory")
    rep.add_argument("--quiet", action="store_true", help=QUIET)
    _command(sub, "example-scenario", "print a commented scenario file")
    si = _command(sub, "simulate", "run one scenario file")
    si.add_argument("scenario", type=Path, help="scenario file (TOML)")
    si.add_argument("--out", type=_dir, required=True, help="output directory")
    si.add_argument("--force", action="store_true", help="replace an existing directory")
    si.add_argument("--quiet", action="store_true", help=QUIET)
    ca = _command(sub, "campaign", "a campaign design's detection of damage (P(detect), "
                        "minimum detectable damage)")
    ca.add_argument("campaign", type=Path, help="campaign file (TOML; driveby example-campaign)")
    ca.add_argument("--out", type=_dir, required=True, help="output directory")
    ca.add_argument("--force", action="store_true", help="replace an existing directory")
    ca.add_argument("--quiet", action="store_true", help=QUIET)
    ca.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler "
                    "(a [grid]'s points run as its tasks)")
    ca.add_argument("--workers", type=int, default=None, help="local workers for a [grid]'s "
                    "points (default: one per point, at most the cores; 1: in this process)")
    _command(sub, "example-campaign", "print a commented campaign file")
    _command(sub, "keys", "print the key reference of driveby's files (docs/files.md)")
    up = _command(sub, "upgrade", "print a 0.1 sweep or campaign file in the one grammar")
    up.add_argument("file", type=Path, help="sweep or campaign file (TOML) of driveby 0.1")
    ide = _command(sub, "identify", "identify bridge frequencies in a record (CSV/NetCDF)")
    ide.add_argument("record", type=Path, help="CSV (time, acceleration[, position] or "
                     "acceleration_0/1, position_0/1) or NetCDF")
    ide.add_argument("--method", default=None, help="make the record by this identification "
                     "method (a registered name, e.g. a plugin's, or package.module:NAME): its "
                     "vehicles' records rear first, --mass/--stiffness where it needs the "
                     "vehicle")
    ide.add_argument("--column", default=None, help="identify this column/variable (e.g. a "
                     "truck's v0_wheel_2 written by simulate) instead of the body acceleration")
    ide.add_argument("--bridge-length", type=float, required=True, help="span L (m)")
    ide.add_argument("--speed", type=float, required=True, help="vehicle speed v (m/s)")
    ide.add_argument("--expected", default=None, help="comma-separated bridge frequencies (Hz)")
    ide.add_argument("--vehicle-frequency", type=float, default=None, help="f_v (Hz)")
    ide.add_argument("--spacing", type=float, default=None, help="two vehicles: spacing s (m), "
                     "used when the record has no positions")
    ide.add_argument("--mass", type=float, default=None, help="contact point: vehicle mass (kg)")
    ide.add_argument("--stiffness", type=float, default=None, help="contact point: k (N/m)")
    ide.add_argument("--vehicle-damping", type=float, default=0.0,
                     help="contact point: the vehicle's dashpot c (N s/m)")
    ide.add_argument("--false-alarm", type=float, default=None,
                     help="per mode (default: identify's)")
    ide.add_argument("--shapes", action="store_true", help="also the mode shapes of the "
                     "--expected modes along the path (least-squares demodulation)")
    ide.add_argument("--damping", action="store_true", help="also the damping ratios of the "
                     "--expected modes (decay of their carriers)")
    ide.add_argument("--bridge", type=Path, default=None, help="a TOML file with a [bridge] "
                     "table (a scenario file): its FE shapes beside the identified ones, MAC")
    ide.add_argument("--out", type=_dir, default=None, help="write spectrum.png, summary.json/.csv "
                     "(and shapes.csv, shapes.png with --shapes)")
    ide.add_argument("--force", action="store_true", help="replace an existing directory")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (0, 2 for bad input, 130/143 when
    interrupted by SIGINT/SIGTERM)."""
    from .signals import Terminated, signals_as_interrupts

    try:
        with signals_as_interrupts():
            return _main(argv)
    except Terminated:
        print("driveby: terminated; outputs are as they were before the run.", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("driveby: interrupted; outputs are as they were before the run.", file=sys.stderr)
        return 130
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.split(".")[0] in _APP_PACKAGES:
            print(f"driveby: error: the command line needs {exc.name!r}; install the app extra: "
                  "pip install 'driveby[app]'.", file=sys.stderr)
            return 2
        raise
    except OSError as exc:
        if exc.errno not in _FILE_SYSTEM_ERRORS:
            raise
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"driveby: error: cannot write{where}: {exc.strerror}; outputs are as they were "
              "before the run (a sweep keeps the rows it recorded).", file=sys.stderr)
        return 2


def _main(argv: list[str] | None) -> int:
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # usage errors (status 2) and --help (0)
        return int(exc.code or 0)
    from ..validation import InputError

    try:
        if args.command == "demo":
            return _demo(args)
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "report":
            from .report import write_report

            where = {}
            for item in args.where:
                key, sep, value = item.partition("=")
                if not sep or not key:
                    raise InputError(f"--where takes KEY=VALUE, got {item!r}.")
                where[key.strip()] = value.strip()
            default = args.sweep_dir / "report.html"
            replaced = (args.out or default).exists()
            written = write_report(args.sweep_dir, args.out, x=args.x, y=args.y,
                                   curve=args.curve, where=where, force=args.force)
            if not args.quiet:
                print(f"wrote {written}" + (" (replacing the report that was there)"
                                            if replaced else ""))
            return 0
        if args.command == "example-scenario":
            from .scenario import EXAMPLE as SCENARIO

            print(SCENARIO, end="")
            return 0
        if args.command == "reproduce":
            return _reproduce(args)
        if args.command == "simulate":
            return _simulate(args)
        if args.command == "identify":
            from .identify import run_identify

            return run_identify(args)
        if args.command == "campaign":
            return _campaign(args)
        if args.command == "example-campaign":
            from .campaign import EXAMPLE as CAMPAIGN

            print(CAMPAIGN, end="")
            return 0
        if args.command == "example-sweep":
            from .sweep import EXAMPLE

            print(EXAMPLE, end="")
            return 0
        if args.command == "upgrade":
            return _upgrade(args)
        if args.command == "keys":
            from .grammar import key_reference

            print(key_reference(), end="")
            return 0
    except InputError as exc:
        print(f"driveby: error: {exc}", file=sys.stderr)
        return 2
    return 0


def _upgrade(args) -> int:
    """Print the file in the one grammar: its own lines and comments, rewritten, where
    they give exactly the tables of the dict rewrite (`grammar.upgrade`), else those
    tables without the comments; checked as the command that reads them would, so what is
    printed runs."""
    import tomllib

    from ..io import read_toml
    from .grammar import file_kind, old_spelling, to_toml, upgrade
    from .upgrade import upgrade_text

    data = read_toml(args.file, "file")
    kind = file_kind(data)
    if kind == "scenario" or old_spelling(data, kind) is None:
        print(f"driveby: {args.file} is in the one grammar already (a {kind} file); "
              "nothing to upgrade.", file=sys.stderr)
        return 0
    new = upgrade(data)
    if kind == "sweep":
        from .grammar import sweep_tables
        from .sweep import parse_spec

        parse_spec(sweep_tables(new))
    text = upgrade_text(args.file.read_text(encoding="utf-8-sig"), kind)
    try:
        same = text is not None and tomllib.loads(text) == new
    except tomllib.TOMLDecodeError:
        same = False
    if same:
        print(text, end="")
    else:
        print(f"# upgraded by driveby upgrade from {args.file.name} (comments not carried)")
        print(to_toml(new), end="")
    return 0


def _demo(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from . import demo
    from .outputs import output_dir

    with output_dir(args.out, force=args.force, command="demo") as tmp:
        if args.quiet:
            demo.run(tmp)
        else:
            from rich.console import Console

            with Console(stderr=True).status("Case 1") as status:
                demo.run(tmp, progress=lambda msg: status.update(msg))
    if not args.quiet:
        print((args.out / "summary.txt").read_text(), end="")
        print(f"wrote {args.out}/")
    return 0


def _reproduce(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from . import reproduce
    from .outputs import output_dir

    with output_dir(args.out, force=args.force, command="reproduce") as tmp:
        if args.quiet:
            summary = reproduce.write(reproduce.build(), tmp)
        else:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

            with Progress("[progress.description]{task.description}", BarColumn(),
                          MofNCompleteColumn(), TimeElapsedColumn()) as bar:
                task = bar.add_task("reproducing", total=None)

                def say(label, done, total):
                    bar.update(task, description=f"reproducing {label}", completed=done,
                               total=total)

                summary = reproduce.write(reproduce.build(progress=say), tmp)
    if not args.quiet:
        for sec in summary.values():
            for v in sec["verdicts"]:
                print(f"  {v['verdict']:>13}: {v['claim']} ({v['numbers']})")
        print(f"wrote {args.out}/report.html")
    return 0


def _simulate(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from .outputs import output_dir
    from .scenario import load_scenario, run_scenario

    scenario = load_scenario(args.scenario)  # validate before touching the output
    with output_dir(args.out, force=args.force, command="simulate",
                    inputs=scenario.inputs) as tmp:
        if args.quiet:
            summary = run_scenario(scenario, tmp)
        else:
            from rich.progress import BarColumn, Progress, TimeElapsedColumn, TimeRemainingColumn

            with Progress("[progress.description]{task.description}", BarColumn(),
                          TimeElapsedColumn(), TimeRemainingColumn(), transient=True,
                          disable=not sys.stdout.isatty()) as bar:  # no blank line in a pipe
                task = bar.add_task("simulating", total=1.0)
                summary = run_scenario(scenario, tmp, progress=lambda f: bar.update(
                    task, completed=f, description="simulating" if f < 1 else "writing outputs"))
    if not args.quiet:
        peaks = ", ".join(f"{a:.3g}" for a in summary["max_abs_vehicle_acceleration_m_per_s2"])
        print(f"{summary['n_steps']} steps of {summary['dt_s']:.3g} s; max |vehicle "
              f"acceleration| {peaks} m/s²")
        print(f"wrote {args.out}/")
    return 0


def _campaign(args) -> int:
    import contextlib
    import os

    from ..validation import InputError
    from .campaign import load_campaign, run_campaign_file
    from .outputs import output_dir

    spec = load_campaign(args.campaign)  # validate before touching the output
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}.")
    cores = max(1, os.cpu_count() or 1)
    if args.scheduler is None and args.workers is not None and args.workers > cores:
        raise InputError(f"--workers {args.workers} is more than the {cores} cores here.")
    points = max(1, len(spec.points))
    if args.workers is not None and args.workers > 1 and points == 1:
        raise InputError(f"--workers {args.workers}: has no effect without a [grid] (one "
                         "point runs in this process; a grid's points run one per worker).")
    workers = args.workers or min(points, cores)
    with contextlib.ExitStack() as stack:
        client = None
        if args.scheduler is not None or (points > 1 and workers > 1):
            from .sweep import connect

            client = stack.enter_context(connect(args.scheduler, workers))
        tmp = stack.enter_context(output_dir(args.out, force=args.force, command="campaign",
                                             inputs=spec.inputs))
        progress = None
        if not args.quiet:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

            bar = stack.enter_context(Progress("[progress.description]{task.description}",
                                               BarColumn(), MofNCompleteColumn(),
                                               TimeElapsedColumn(), transient=True,
                                               disable=not sys.stdout.isatty()))
            task = bar.add_task("campaign: pass counts", total=None)

            def progress(done, total):
                bar.update(task, completed=done, total=total)
        summary = run_campaign_file(spec, tmp, client=client, progress=progress)
    if not args.quiet:
        for one in summary.get("points", [summary]):
            where = "".join(f"{k} = {v!r}; " for k, v in one.get("point", {}).items())
            counts = one["false_alarm_counts"]
            for i, n in enumerate(one["passes"]):
                fa = one["false_alarms"][i]
                pairs = counts["trials"][i] + counts["unavailable"][i]
                fa_text = ("too few identified passes" if fa is None else f"{fa:.2f}") + \
                    f" ({counts['trials'][i]} of {pairs} pairs)"
                print(f"{where}{n} passes: minimum detectable damage "
                      f"{one['minimum_detectable_damage_shown'][i]}; false alarms {fa_text}")
        print(f"wrote {args.out}/")
    return 0


def _sweep(args) -> int:
    import contextlib
    import json
    import os

    from ..validation import InputError
    from . import sweep
    from .outputs import sweep_dir

    spec = sweep.load_spec(args.spec)  # every check that can fail, before any file is touched
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}.")
    cores = max(1, os.cpu_count() or 1)
    if args.scheduler is None and args.workers is not None and args.workers > cores:
        raise InputError(f"--workers {args.workers} is more than the {cores} cores here (each "
                         f"worker is a process with its own memory); give at most {cores}.")
    workers = args.workers or cores
    text = sweep.spec_json(spec)

    def same_sweep(path: Path) -> bool:
        meta = path / "sweep.json"
        try:
            return json.loads(meta.read_text(encoding="utf-8")) == json.loads(text)
        except (OSError, ValueError, UnicodeDecodeError):
            pass
        # sweep.json missing or damaged: the parts tell whose they are (it is rebuilt)
        from .sweep.storage import read_parts, sweep_id

        rows = read_parts(path, expected_id=sweep_id(text), n_points=len(spec.points()))[0]
        if len(rows) or not meta.exists():
            return len(rows) > 0
        raise InputError(f"{str(meta)!r} is unreadable (truncated?) and no part in "
                         f"{str(path)!r} belongs to this sweep; use --force to replace it.")

    with contextlib.ExitStack() as stack:
        clients: list = []

        def connect() -> None:  # before an old sweep is replaced: it may fail
            clients.append(stack.enter_context(sweep.connect(args.scheduler, workers)))

        out = stack.enter_context(sweep_dir(args.out, same_sweep=same_sweep, force=args.force,
                                            inputs=[args.spec], before_replace=connect))
        return _run_sweep(args, spec, out, clients[0] if clients else None, workers)


def _run_sweep(args, spec, out: Path, client, workers: int) -> int:
    from . import sweep

    def notice(message: str) -> None:
        print(f"driveby: {message}", file=sys.stderr)

    kw = dict(scheduler=args.scheduler, n_workers=workers, notice=notice, client=client)
    if args.quiet:
        sweep.run_sweep(spec, out, **kw)
    else:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

        with Progress("[progress.description]{task.description}", BarColumn(),
                      MofNCompleteColumn(), TimeRemainingColumn()) as bar:
            task = bar.add_task("sweep points", total=len(spec.points()))

            def progress(done, total):
                bar.update(task, completed=done, total=total)

            ran = sweep.run_sweep(spec, out, progress=progress, **kw)
        recorded, total = len(sweep.read_rows(out)), len(spec.points())
        if ran == 0 and recorded == total:
            print(f"the sweep in {args.out}/ is complete: {recorded} of {total} points "
                  "recorded, nothing to run")
        else:
            print(f"ran {ran} points; {recorded} of {total} recorded in {args.out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
