"""Identifiability maps and curves from a sweep, and their self-contained HTML report.

Each map cell (and curve point) is the fraction of seeds in which a method identified a
bridge mode, with its 95 % Wilson interval and the number of seeds. By default: road class
x speed and f_v / f_b,1 x speed maps, and curves over speed; ``x``/``y`` draw any two grid
keys as a map, ``curve`` any one as curves, the other keys aggregated or fixed by
``where`` (key = value).
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from ..analysis import TOLERANCE_CELLS, estimators, methods
from ..validation import InputError
from .html_page import figure, page
from .sweep import error_table, identification_table, read_rows

__all__ = ["LABELS", "LAYOUTS", "curve_figure", "estimate_figure", "label", "map_figure",
           "select", "tick", "write_report"]

LAYOUTS = (("road_class", "speed"), ("frequency_ratio", "speed"))
#: Axis words (with units) for the grid keys.
LABELS = {"speed": "speed v (m/s)", "frequency_ratio": "f_v / f_b,1", "road_class": "road class",
          "vehicle_frequency": "f_v (Hz)", "stiffness": "suspension stiffness k (N/m)",
          "spacing": "spacing s (m)", "approach_length": "approach length (m)",
          "vehicle_damping": "suspension damping c (N s/m)", "noise_rms": "sensor noise (m/s²)",
          "sampling_rate": "sampling rate (Hz)", "seed": "road seed"}


def label(key: str) -> str:
    """Words for a grid key on an axis."""
    return LABELS.get(key, key.replace("_", " "))


def tick(value) -> str:
    """A tick label: the value to 3 significant digits (0.540639 -> 0.541), text as is."""
    return f"{value:.3g}" if isinstance(value, float | np.floating) else str(value)


def select(rows, where: dict | None):
    """The rows where every key equals its value (values compared as the rows store them)."""
    if not where:
        return rows
    keep = np.ones(len(rows), dtype=bool)
    for key, value in where.items():
        if key not in rows.columns:
            raise InputError(f"--where {key}: not a column of this sweep; columns: "
                             f"{sorted(c for c in rows.columns if '_' not in c or c in LABELS)}.")
        col = rows[key]
        try:
            match = np.isclose(col.astype(float), float(value), rtol=1e-9, atol=0.0)
        except (TypeError, ValueError):
            match = col.astype(str) == str(value)
        if not match.any():
            raise InputError(f"--where {key}={value}: no row has it; values: "
                             f"{sorted(map(tick, col.unique()))}.")
        keep &= np.asarray(match)
    return rows[keep]


def curve_figure(rows, key: str, n_modes: int = 3):
    """P(identified) (solid, with 95 % Wilson bands) and P(misidentified) (dashed) against
    one grid key, per method (colours) and mode (panels)."""
    import matplotlib.pyplot as plt

    xs = sorted(rows[key].unique())
    fig, axes = plt.subplots(1, n_modes, figsize=(3.6 * n_modes, 3.0), constrained_layout=True,
                             squeeze=False)
    numeric = all(isinstance(x, int | float | np.number) for x in xs)
    pos = np.asarray(xs, dtype=float) if numeric else np.arange(len(xs), dtype=float)
    for k in range(n_modes):
        ax = axes[0, k]
        for c, method in enumerate(methods()):
            tab = identification_table(rows.assign(_all=0), (key, "_all"), method.name, k + 1)
            tab = tab.set_index(key).reindex(xs)
            ax.plot(pos, tab["p"], "o-", color=f"C{c}", label=method.title, ms=3)
            ax.fill_between(pos, tab["low"], tab["high"], color=f"C{c}", alpha=0.2, lw=0)
            wrong = identification_table(rows.assign(_all=0), (key, "_all"), method.name,
                                         k + 1, "misidentified").set_index(key).reindex(xs)
            ax.plot(pos, wrong["p"], "x--", color=f"C{c}", lw=0.8, ms=3)
        ax.set_xticks(pos, [tick(x) for x in xs])
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel(label(key))
        ax.set_ylabel("P(identified) —, P(misidentified) --")
        ax.set_title(f"f_b,{k + 1}", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    return fig


def estimate_figure(rows, key: str, est, n_modes: int = 3):
    """An estimator's per-mode quantities against one grid key: the median over the rows
    of each value (solid) and the 10-90 % range (shaded), quantities as rows of panels."""
    import matplotlib.pyplot as plt

    xs = sorted(rows[key].unique())
    nq = len(est.quantities)
    fig, axes = plt.subplots(nq, n_modes, figsize=(3.6 * n_modes, 2.6 * nq),
                             constrained_layout=True, squeeze=False)
    numeric = all(isinstance(x, int | float | np.number) for x in xs)
    pos = np.asarray(xs, dtype=float) if numeric else np.arange(len(xs), dtype=float)
    for a, (q, unit, meaning) in enumerate(est.quantities):
        for k in range(n_modes):
            ax = axes[a, k]
            col = est.column(q, k + 1)
            groups = [rows.loc[rows[key] == x, col].dropna().to_numpy() for x in xs]
            med = [np.median(g) if g.size else np.nan for g in groups]
            lo = [np.percentile(g, 10) if g.size else np.nan for g in groups]
            hi = [np.percentile(g, 90) if g.size else np.nan for g in groups]
            ax.plot(pos, med, "o-", ms=3)
            ax.fill_between(pos, lo, hi, alpha=0.25, lw=0)
            ax.set_xticks(pos, [tick(x) for x in xs])
            ax.set_xlabel(label(key))
            ax.set_ylabel(q + (f" ({unit})" if unit else ""), fontsize=8)
            ax.set_title(f"{est.title}: {meaning.split(' (')[0]}, mode {k + 1}", fontsize=7)
            ax.grid(alpha=0.3)
    return fig


def shapes_compared_figure(rows, key: str, n_modes: int = 3):
    """The median MAC of every shape estimator the rows hold against one grid key, one
    panel per mode (10-90 % shaded): the records compared on the same crossings."""
    import matplotlib.pyplot as plt

    ests = [e for e in estimators() if e.column("mac", 1) in rows.columns]
    xs = sorted(rows[key].unique())
    numeric = all(isinstance(x, int | float | np.number) for x in xs)
    pos = np.asarray(xs, dtype=float) if numeric else np.arange(len(xs), dtype=float)
    fig, axes = plt.subplots(1, n_modes, figsize=(3.8 * n_modes, 2.8), constrained_layout=True,
                             squeeze=False)
    for k in range(n_modes):
        ax = axes[0, k]
        for est in ests:
            groups = [rows.loc[rows[key] == x, est.column("mac", k + 1)].dropna().to_numpy()
                      for x in xs]
            med = [np.median(g) if g.size else np.nan for g in groups]
            line, = ax.plot(pos, med, "o-", ms=3, label=est.title)
            ax.fill_between(pos, [np.percentile(g, 10) if g.size else np.nan for g in groups],
                            [np.percentile(g, 90) if g.size else np.nan for g in groups],
                            alpha=0.12, lw=0, color=line.get_color())
        ax.set_xticks(pos, [tick(x) for x in xs])
        ax.set_xlabel(label(key))
        ax.set_ylabel("MAC")
        ax.set_ylim(0, 1.02)
        ax.set_title(f"mode {k + 1}", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=6)
    return fig


def _estimate_cells_html(rows, by: tuple[str, str], est, n_modes: int) -> str:
    """An estimator's map: per cell of ``by``, the median [10 %, 90 %] of its first
    quantity per mode and the number of estimates."""
    q = est.quantities[0][0]
    cols = [est.column(q, k + 1) for k in range(n_modes)]
    out = [f"<p>{html.escape(q)} per cell of {html.escape(label(by[0]))} × "
           f"{html.escape(label(by[1]))}:</p><table><tr>"
           + "".join(f"<th>{html.escape(label(b))}</th>" for b in by)
           + "".join(f"<th>mode {k + 1}</th>" for k in range(n_modes)) + "<th>n</th></tr>"]
    for cell, group in sorted(rows.groupby(list(by)), key=lambda kv: _cell_order(kv[0])):
        cells = "".join(f"<td>{html.escape(tick(v))}</td>" for v in cell)
        for c in cols:
            v = group[c].dropna().to_numpy()
            cells += (f"<td>{np.median(v):.3g} [{np.percentile(v, 10):.3g}, "
                      f"{np.percentile(v, 90):.3g}]</td>" if v.size else "<td>-</td>")
        out.append(f"<tr>{cells}<td>{len(group)}</td></tr>")
    return "".join(out) + "</table>"


def _estimates_html(rows, key: str, n_modes: int, by: tuple[str, str] | None = None) -> str:
    """The estimators' section: the shape estimators compared against ``key``; per
    estimator a figure against ``key``, a table of the median and 10-90 % range of each
    quantity over all rows, with how many were made, and its map over ``by``."""
    parts = []
    shapes = [e for e in estimators() if e.column("mac", 1) in rows.columns]
    if len(shapes) > 1 and key in rows.columns:
        parts.append("<h2>Mode shapes: the records compared</h2><p>Median MAC against the "
                     "FE mode (shaded: 10-90 %), every shape estimator on the same "
                     "crossings.</p>" + figure(shapes_compared_figure(rows, key, n_modes),
                                                f"shapes against {key}"))
    for est in estimators():
        if est.column("status") not in rows.columns:
            continue
        made = int((rows[est.column("status")] == "ok").sum())
        head = (f"<h2>{html.escape(est.title)}</h2><p>On the {html.escape(est.record)} "
                f"method's record; {made} of {len(rows)} rows estimated (the others say why "
                f"in <code>{est.column('status')}</code>). Median [10 %, 90 %].</p>")
        table = ["<table><tr><th>quantity</th>"
                 + "".join(f"<th>mode {k + 1}</th>" for k in range(n_modes)) + "</tr>"]
        for q, _, meaning in est.quantities:
            cells = []
            for k in range(n_modes):
                v = rows[est.column(q, k + 1)].dropna().to_numpy()
                cells.append(f"<td>{np.median(v):.4g} [{np.percentile(v, 10):.3g}, "
                             f"{np.percentile(v, 90):.3g}]</td>" if v.size else "<td>-</td>")
            table.append(f"<tr><td>{html.escape(q)}: {html.escape(meaning)}</td>"
                         + "".join(cells) + "</tr>")
        fig = (figure(estimate_figure(rows, key, est, n_modes), f"{est.title} against {key}")
               if key in rows.columns else "")
        cell_map = (_estimate_cells_html(rows, by, est, n_modes)
                    if by is not None and all(b in rows.columns for b in by) else "")
        parts.append(head + fig + "".join(table) + "</table>" + cell_map)
    return "".join(parts)


def map_figure(rows, by: tuple[str, str], n_modes: int = 3, outcome: str = "identified"):
    """A grid of maps: rows = methods, columns = modes; P(outcome) per cell (``outcome``
    "identified" or "misidentified")."""
    import matplotlib.pyplot as plt

    ys = sorted(rows[by[0]].unique())
    xs = sorted(rows[by[1]].unique())
    ms = methods()
    fig, axes = plt.subplots(len(ms), n_modes, figsize=(3.2 * n_modes, 2.6 * len(ms)),
                             constrained_layout=True, squeeze=False)
    cmap = "RdYlGn" if outcome == "identified" else "RdYlGn_r"
    for i, method in enumerate(ms):
        for k in range(n_modes):
            ax = axes[i, k]
            tab = identification_table(rows, by, method.name, k + 1, outcome)
            grid = np.full((len(ys), len(xs)), np.nan)
            for _, r in tab.iterrows():
                a, b = ys.index(r[by[0]]), xs.index(r[by[1]])
                grid[a, b] = r["p"]
                ax.text(b, a, f"{r['p']:.2f}\n[{r['low']:.2f}, {r['high']:.2f}]\nn={int(r['n'])}",
                        ha="center", va="center", fontsize=7)
            ax.imshow(grid, vmin=0, vmax=1, cmap=cmap, origin="lower", aspect="auto")
            ax.set_xticks(range(len(xs)), [tick(x) for x in xs])
            ax.set_yticks(range(len(ys)), [tick(y) for y in ys])
            ax.set_xlabel(label(by[1]))
            ax.set_ylabel(label(by[0]))
            ax.set_title(f"{method.title}: P(f_b,{k + 1} {outcome})", fontsize=9)
    return fig


def _cell_order(key) -> tuple:
    """Cells in numeric order where the values are numbers, text order elsewhere."""
    parts = key if isinstance(key, tuple) else (key,)
    return tuple((0, float(v), "") if isinstance(v, int | float | np.number) else (1, 0.0, str(v))
                 for v in parts)


def _accuracy_html(rows, by: tuple[str, str], n_modes: int) -> str:
    """Per cell: median / 90th percentile of |f - f_bare| and |f - f_coupled| (Hz)."""
    head = "".join(f"<th>{html.escape(label(b))}</th>" for b in by)
    out = ["<h2>Accuracy of the detected frequencies</h2><p>Per cell, over the seeds in "
           "which a peak was detected (identified or misidentified): median / 90th "
           "percentile of the error against the bare bridge's frequency and against the "
           "coupled bridge-vehicle frequency averaged over the crossing (what a drive-by "
           "test measures; docs/identification.md), in Hz.</p>"]
    for method in methods():
        out.append(f"<h3>{html.escape(method.title)}</h3><table><tr>{head}"
                   + "".join(f"<th>f_b,{k + 1} bare</th><th>f_b,{k + 1} coupled</th><th>n</th>"
                             for k in range(n_modes)) + "</tr>")
        tables = [error_table(rows, by, method.name, k + 1).set_index(list(by))
                  for k in range(n_modes)]
        keys = sorted(set().union(*(set(t.index) for t in tables)), key=_cell_order)
        for key in keys:
            cells = "".join(f"<td>{html.escape(tick(v))}</td>" for v in
                            (key if isinstance(key, tuple) else (key,)))
            for t in tables:
                if key in t.index:
                    r = t.loc[key]
                    cells += (f"<td>{r['bare_median']:.3f} / {r['bare_p90']:.3f}</td>"
                              f"<td>{r['coupled_median']:.3f} / {r['coupled_p90']:.3f}</td>"
                              f"<td>{int(r['n'])}</td>")
                else:
                    cells += "<td>–</td><td>–</td><td>0</td>"
            out.append(f"<tr>{cells}</tr>")
        out.append("</table>")
    return "".join(out)


def write_report(sweep_dir, out_file=None, *, x: str | None = None, y: str | None = None,
                 curve: str | None = None, where: dict | None = None,
                 force: bool = False) -> Path:
    """Render ``sweep_dir``'s rows as ``report.html`` (figures embedded); returns its path.

    ``x`` and ``y`` (together) draw that map instead of the default layouts; ``curve``
    draws P(identified) against one key (default: speed); ``where`` fixes keys to values
    before anything is drawn (the other keys are aggregated). By default the page is
    ``sweep_dir/report.html`` (replacing only a report driveby wrote there); an
    ``out_file`` that exists is replaced only with ``force``."""
    if out_file is not None:
        out = Path(out_file)
        if out.is_dir():
            raise InputError(f"--out {str(out)!r} is a directory; name the report's file "
                             "(e.g. report.html).")
        if out.exists() and not force:
            raise InputError(f"--out {str(out)!r} exists; use --force to replace it.")
    import matplotlib

    matplotlib.use("Agg")
    from ..io import write_text

    rows = read_rows(sweep_dir)
    if len(rows) == 0:
        raise InputError(f"{str(sweep_dir)!r} holds no sweep rows (part-*.nc).")
    from .grammar import GRID_PATHS  # a grid path names its row label (motion.speed: speed)

    x, y, curve = (GRID_PATHS.get(k, k) if k is not None else None for k in (x, y, curve))
    where = {GRID_PATHS.get(k, k): v for k, v in (where or {}).items()}
    if (x is None) != (y is None):
        raise InputError("--x and --y go together (a map needs two keys).")
    if x is not None and x == y:
        raise InputError(f"--x and --y must be two different keys, got {x!r} twice.")
    for opt, key in (("--x", x), ("--y", y), ("--curve", curve)):
        if key is not None and key not in rows.columns:
            raise InputError(f"{opt} {key}: not a column of this sweep; grid keys here: "
                             f"{sorted(k for k in LABELS if k in rows.columns)}.")
    rows = select(rows, where)
    first = methods()[0]
    n_modes = 0
    while first.column("identified", n_modes + 1) in rows.columns:
        n_modes += 1
    target = Path(out_file) if out_file else Path(sweep_dir) / "report.html"
    parts = [f"<h1>driveby sweep report</h1><p>{len(rows)} points from {html.escape(str(sweep_dir))}. "
             "Each cell: fraction of seeds in which the bridge mode was identified, its 95 % "
             "Wilson interval, and the number of seeds. <b>Identified</b>: a peak detected "
             "above the threshold (false-alarm probability as configured) between the lowest "
             "and highest coupled bridge-vehicle frequency of the mode during the crossing, "
             f"widened by {TOLERANCE_CELLS:g}/T each side (T the record's duration, 1/T its "
             "resolution); <b>misidentified</b>: detected, but outside that band (a driving "
             "harmonic, the vehicle or a roughness peak taken for the bridge), shown in the "
             "map beside each; <b>hidden</b>: nothing detected; "
             "identifications that could not be made are not trials.</p>",
             "<p>Methods: " + "; ".join(f"{html.escape(m.title)} ({html.escape(m.needs)})"
                                       for m in methods()) + ".</p>"]
    if where:
        parts.append("<p>Rows with " + html.escape(", ".join(f"{k} = {v}" for k, v in
                                                              where.items())) + " only.</p>")
    layouts: list[tuple[str, str]] = [(y, x)] if x is not None and y is not None else list(LAYOUTS)
    for by in layouts:
        if all(c in rows.columns for c in by):
            title = f"{label(by[0])} × {label(by[1])}"
            parts.append(f"<h2>{html.escape(title)}</h2>"
                         + figure(map_figure(rows, by, n_modes), title)
                         + figure(map_figure(rows, by, n_modes, "misidentified"),
                                  f"{title}, misidentified"))
    key = curve or "speed"
    if key in rows.columns:
        title = f"P(identified) against {label(key)}"
        parts.append(f"<h2>{html.escape(title)}</h2><p>Shaded: 95 % Wilson intervals.</p>"
                     + figure(curve_figure(rows, key, n_modes), title))
    if all(c in rows.columns for c in layouts[0]) and first.column("coupled_error", 1) in rows:
        parts.append(_accuracy_html(rows, layouts[0], n_modes))
    summary = ["<h2>Overall</h2><p>Fraction of rows identified / misidentified.</p>"
               "<table><tr><th>method</th>"
               + "".join(f"<th>f_b,{k + 1}</th>" for k in range(n_modes)) + "</tr>"]
    for method in methods():
        cells = "".join(f"<td>{rows[method.column('identified', k + 1)].mean():.2f} / "
                        f"{rows[method.column('misidentified', k + 1)].mean():.2f}</td>"
                        for k in range(n_modes))
        summary.append(f"<tr><td>{html.escape(method.title)}</td>{cells}</tr>")
    parts.append("".join(summary) + "</table>")
    parts.append(_estimates_html(rows, key, n_modes, layouts[0]))
    text = page("driveby sweep report", parts)
    if out_file:
        write_text(target, text)
        return target
    _write_in_sweep(Path(sweep_dir), target, text)
    return target


def _write_in_sweep(sweep_dir: Path, target: Path, page: str) -> None:
    """Write the report into its sweep's directory and list it in the manifest; a
    ``report.html`` driveby did not write there is never overwritten, and a sweep that
    another run is writing is left alone."""
    from ..io import write_text
    from .manifest import listed_unchanged, locked, record_files

    with locked(sweep_dir, "sweep directory"):
        if target.exists() and not listed_unchanged(sweep_dir, target.name):
            raise InputError(f"{str(target)!r} was not written by driveby (or was changed "
                             "since); move it away, or write the report elsewhere.")
        try:
            write_text(target, page)
        except OSError as exc:
            raise InputError(f"cannot write {str(target)!r}: {exc.strerror}.") from None
        record_files(sweep_dir, [target.name])
