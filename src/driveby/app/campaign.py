"""``driveby campaign``: a campaign design's detection of damage, from a file.

The file is a scenario's tables (``[bridge]``, one ``[[vehicles]]`` entry, ``[road]``,
``[motion]``, ``[solver]``, ``[sensor]``, ``[identification]``: the method and its
vehicles' spacing) and more (``io._schema.CAMPAIGN_SCHEMA``, the one grammar of
`driveby.app.grammar`): ``[campaign]`` (pass counts, repeats, the speed distribution,
false-alarm rate, target, seed), ``[temperature]`` (optional: the stiffness law and the
season), ``[damage]`` (the zone and the severities tried), and optionally
``[traffic_stream]`` (background traffic drawn per pass) and ``[wander]`` (each pass's
wheel path across the lane). The output directory
gets ``summary.json``, ``curve.csv`` (P(detect) per pass count and severity, with Wilson
intervals) and ``report.html`` (P(detect) against severity, the minimum detectable damage
against passes, the healthy and damaged statistics beside their threshold).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..io import (
    CAMPAIGN_SCHEMA,
    SCHEMA,
    bridge_from_table,
    check_table,
    road_from_table,
    run_options_from_tables,
    typed,
    vehicle_from_table,
    wrap,
)
from ..validation import InputError
from .examples import CAMPAIGN as EXAMPLE

__all__ = ["EXAMPLE", "CampaignFile", "load_campaign", "run_campaign_file"]



@dataclass(frozen=True)
class CampaignFile:
    """A checked campaign file: the healthy campaign, the damage and the curve's settings."""

    campaign: Any
    location: float
    length: float
    severities: tuple[float, ...]
    passes: tuple[int, ...]
    repeats: int
    false_alarm: float
    target: float
    seed: int
    baseline_passes: int | None
    inputs: tuple[Path, ...]
    #: The ``[grid]``'s points: (the point's values by "table.key", its file checked).
    points: tuple = ()
    #: Campaign pairs of the shape detector and located zone (0: not run).
    shape_repeats: int = 0


#: Most points a ``[grid]`` may make (each runs a whole detection curve).
MAX_GRID_POINTS = 64


def load_campaign(path) -> CampaignFile:
    """Read and validate a campaign file (`EXAMPLE`); every error names its table and key.

    A ``[grid]`` table of ``"table.key" = [values]`` entries (any key of the file's tables,
    ``vehicles.key`` for the vehicle, or ``vehicles`` = [tables]: whole vehicle tables, to
    compare vehicle types) makes the product of its lists: each point is the file with
    those values set, checked as a file of its own (its errors name the point).
    """
    import copy
    import itertools
    import math

    from ..io import read_toml
    from .grammar import refuse_old, refuse_vehicles_twice

    p = Path(path)
    data = read_toml(p, "campaign file")
    if "campaign" not in data:
        kind = "sweep" if "grid" in data else "scenario"
        raise InputError(f"this file has no [campaign]: it is a {kind} file (driveby "
                         f"{'sweep' if kind == 'sweep' else 'simulate'} FILE --out DIR).")
    refuse_old(data, "campaign")
    grid = data.pop("grid", None)
    base = _from_data(data, p)
    if grid is None:
        return base
    if not isinstance(grid, dict) or not grid:
        raise InputError("[grid] must be a table of \"table.key\" = [values] entries.")
    known = (*SCHEMA, *CAMPAIGN_SCHEMA, "vehicles")
    for key, values in grid.items():
        table, _, name = key.partition(".")
        if table == "vehicles" and name:
            index, _, name = name.partition(".")
            if index != "0" or not name:
                raise InputError(f"[grid] {key!r}: a campaign's one vehicle is vehicles.0 "
                                 "(vehicles.0.KEY).")
        if key == "vehicles":
            if not isinstance(values, list) or not all(isinstance(v, dict) for v in values):
                raise InputError("[grid] vehicles: must be a list of vehicle tables "
                                 "({type = ..., ...}).")
            continue
        if not name or table not in known or table == "output":
            raise InputError(f"[grid] {key!r}: a key is \"table.key\" with a table among "
                             f"{sorted(k for k in known if k != 'output')}.")
        if not isinstance(values, list) or not values:
            raise InputError(f"[grid] {key}: must be a non-empty list of values.")
    keys = list(grid)
    for key in keys:
        twice = [v for i, v in enumerate(grid[key]) if v in grid[key][:i]]
        if twice:
            raise InputError(f"[grid] {key}: {twice[0]!r} is listed twice (each value once: a "
                             "point would run twice).")
    refuse_vehicles_twice(grid)
    count = math.prod(len(grid[k]) for k in keys)  # before any point is made
    if count > MAX_GRID_POINTS:
        raise InputError(f"[grid] makes {count} points, more than {MAX_GRID_POINTS} (each "
                         "runs a whole detection curve): split the study into several files.")
    combos = itertools.product(*(grid[k] for k in keys))
    points = []
    for combo in combos:
        point = copy.deepcopy(data)
        for key, value in zip(keys, combo, strict=True):
            table, _, name = key.partition(".")
            if key == "vehicles":
                point["vehicles"] = [copy.deepcopy(value)]
            elif table == "vehicles":  # vehicles.0.KEY
                point.setdefault("vehicles", [{}])[0][name.partition(".")[2]] = value
            else:
                point.setdefault(table, {})[name] = value
        values = dict(zip(keys, combo, strict=True))
        try:
            points.append((values, _from_data(point, p)))
        except InputError as exc:
            shown = ", ".join(f"{k} = {v!r}" for k, v in values.items())
            raise InputError(f"[grid] point {shown}: {exc}") from None
    return dataclasses.replace(base, points=tuple(points))


def _from_data(data: dict, p: Path) -> CampaignFile:
    """A campaign file's tables (without ``[grid]``) checked into a `CampaignFile`."""
    from ..campaign import (
        Campaign,
        Distribution,
        Temperature,
        Traffic,
        Wander,
        curve_arguments,
        false_alarm_rate,
        target_probability,
    )
    from ..model import Sensor, StiffnessLoss, damaged, file_keys
    from .grammar import identification_table

    known = (*SCHEMA, *CAMPAIGN_SCHEMA, "vehicles")
    for key in data:
        if key == "traffic":
            raise InputError("[[traffic]] (timed vehicles, a scenario's) has no effect in a "
                             "campaign: its traffic drawn per pass is [traffic_stream].")
        if key not in known or key == "output":
            raise InputError(f"unknown section [{key}]; accepted: "
                             f"{sorted(k for k in known if k != 'output')}.")

    def table(name):
        schema = CAMPAIGN_SCHEMA.get(name, SCHEMA.get(name))
        return check_table(name, data.get(name, {}), schema)

    bridge = bridge_from_table(table("bridge"))
    raw = data.get("vehicles", [])
    if not isinstance(raw, list) or len(raw) != 1:
        raise InputError("[[vehicles]] must be one table: the campaign's vehicle.")
    vehicle = vehicle_from_table("[vehicles][0]", raw[0])
    road, inputs = road_from_table(table("road"), p.parent)
    motion, solver = table("motion"), table("solver")
    if "speed" in motion or "acceleration" in motion:
        raise InputError("[motion] speed/acceleration: a campaign draws its speeds "
                         "([campaign] speed_mean, speed_sd).")
    options = run_options_from_tables(motion, solver)
    s = table("sensor")
    if "seed" in s:
        raise InputError("[sensor] seed: has no effect in a campaign (each pass's noise is "
                         "drawn from [campaign] seed).")
    if "sampling_rate" not in s:
        raise InputError("[sensor] sampling_rate: a campaign needs its instrument (the passes "
                         "differ by its noise).")
    sensor = wrap("[sensor]", lambda: Sensor(**{k: s[k] for k in file_keys(Sensor) if k in s}))
    c = table("campaign")
    ident = identification_table(data, "campaign")
    for key in ("passes", "speed_mean"):
        if key not in c:
            raise InputError(f"[campaign] {key}: missing.")
    if "spacing" in ident:  # the pair's and the shape detector's (a grid over method keeps it)
        if not (math.isfinite(ident["spacing"]) and ident["spacing"] > 0):
            raise InputError(f"[identification] spacing must be a distance > 0 (m), got "
                             f"{ident['spacing']!r}.")
    passes = tuple(typed("[campaign] passes entry", n, int)
                   for n in typed("[campaign] passes", c["passes"], list))
    if not passes or min(passes) < 1:
        raise InputError(f"[campaign] passes must be pass counts >= 1, got {list(passes)}.")
    speed = wrap("[campaign] speed", lambda: Distribution.normal(
        c["speed_mean"], c.get("speed_sd", 0.0), "[campaign] speed") if c.get("speed_sd", 0.0)
        else Distribution.fixed(c["speed_mean"], "[campaign] speed"))
    law = None
    if "temperature" in data:
        tt = table("temperature")
        if "coefficient" not in tt or "mean" not in tt:
            raise InputError("[temperature] needs coefficient and mean.")
        law = wrap("[temperature]", lambda: Temperature(
            tt["coefficient"], Distribution.normal(tt["mean"], tt.get("sd", 0.0),
                                                   "[temperature] season"),
            tt.get("reference", tt["mean"])))
    d = table("damage")
    for key in ("location", "length", "severities"):
        if key not in d:
            raise InputError(f"[damage] {key}: missing.")
    severities = tuple(typed("[damage] severities entry", x, float) for x in d["severities"])
    for sev in severities:  # each one refused now, with the zone, if bad
        zone = wrap("[damage]", lambda sev=sev: StiffnessLoss(d["location"], d["length"], sev))
        wrap("[damage]", lambda z=zone: damaged(bridge, z))
    if not severities or any(b <= a for a, b in zip(severities, severities[1:], strict=False)):
        raise InputError(f"[damage] severities must increase, got {list(severities)}.")
    traffic = wander = None
    if "traffic_stream" in data:
        tr = table("traffic_stream")
        for key in ("flow", "mass_min", "mass_max", "speed_mean"):
            if key not in tr:
                raise InputError(f"[traffic_stream] {key}: missing.")
        traffic = wrap("[traffic_stream]", lambda: Traffic(
            tr["flow"], Distribution.uniform(tr["mass_min"], tr["mass_max"],
                                             "[traffic_stream] mass"),
            Distribution.normal(tr["speed_mean"], tr.get("speed_sd", 0.0),
                                "[traffic_stream] speed"),
            Distribution.fixed(tr.get("frequency", 2.0), "[traffic_stream] frequency"),
            tr.get("damping_ratio", 0.1), tr.get("opposite", 0.5), tr.get("spacing", 10.0)))
    if "wander" in data:
        wa = table("wander")
        if "sd" not in wa:
            raise InputError("[wander] sd: missing.")
        wander = wrap("[wander]", lambda: Wander(
            Distribution.normal(0.0, wa["sd"], "[wander] offset"), wa.get("step", 0.05),
            wa.get("seed", 0)))
    campaign = wrap("[campaign]", lambda: Campaign(
        bridge, vehicle, road, 1, speed, sensor=sensor, temperature=law, options=options,
        speed_step=c.get("speed_step"),
        temperature_step=table("temperature").get("step") if law else None,
        method=ident.get("method", "single"), spacing=ident.get("spacing", 0.0),
        traffic=traffic,
        wander=wander, bridge_modes=c.get("bridge_modes", "sensor")))
    fa = false_alarm_rate(c.get("false_alarm", 0.05), "[campaign] false_alarm")
    target = target_probability(c.get("target", 0.9), "[campaign] target")
    repeats = typed("[campaign] repeats", c.get("repeats", 50), int)
    seed = typed("[campaign] seed", c.get("seed", 1), int)
    # the curve's pass counts, repeats, baseline, seed and size: refused before any run
    wrap("[campaign]", lambda: curve_arguments(passes, repeats, c.get("baseline_passes"),
                                               len(severities), seed))
    shape_repeats = 0
    if "shape_repeats" in c and not c.get("shapes", False):
        raise InputError("[campaign] shape_repeats: has no effect without shapes = true.")
    if c.get("shapes", False):
        shape_repeats = typed("[campaign] shape_repeats", c.get("shape_repeats",
                                                               min(repeats, 10)), int)
        if not 1 <= shape_repeats <= repeats:
            raise InputError(f"[campaign] shape_repeats must be an integer in [1, repeats = "
                             f"{repeats}], got {shape_repeats!r}.")
        if ident.get("spacing", 0.0) <= vehicle.length:
            raise InputError(f"[identification] spacing must exceed the vehicle's length "
                             f"{vehicle.length:g} m for shapes (three connected vehicles), got "
                             f"{ident.get('spacing', 0.0)!r}.")
    return CampaignFile(campaign, d["location"], d["length"], severities, passes, repeats, fa,
                        target, seed, c.get("baseline_passes"),
                        (p, *inputs), shape_repeats=shape_repeats)


def run_campaign_file(spec: CampaignFile, out_dir: Path, *, client=None,
                      progress=None) -> dict:
    """Run the file's detection curve (one per ``[grid]`` point) and write its outputs
    into ``out_dir``: ``curve.csv`` (the grid's keys as leading columns), ``summary.json``
    (with a grid: the points' values and summaries, under ``"points"``), ``report.html``.
    With a Dask ``client`` (`driveby.app.sweep.connect`) each point's curves run as one
    task; the numbers are the same (every seed derives from the file's).
    ``progress(done, total)`` counts the points' pass counts (and shape detections) done:
    each as it ends in this process, a point's all at once when it ends as a task."""

    import numpy as np

    from ..io import write_csv, write_json, write_text
    from .html_page import page

    points = spec.points or (({}, spec),)
    keys = list(points[0][0])
    rows, summaries, sections = [], [], []
    units = [len(one.passes) + bool(one.shape_repeats) for _, one in points]
    done = [0]

    def advance(n: int) -> None:
        done[0] += n
        if progress is not None:
            progress(done[0], sum(units))

    advance(0)
    if client is not None:
        from distributed import as_completed

        futures = [client.submit(_point, one, pure=False) for _, one in points]
        for fut in as_completed(futures):
            advance(units[futures.index(fut)])
        computed = [f.result() for f in futures]
    else:
        computed = [_point(one, advance) for _, one in points]
    for (values, one), (curve, shapes) in zip(points, computed, strict=True):
        for r in _curve_rows(curve):
            rows.append([*values.values(), *r])
        summary = _summary(one, curve)
        heading = ", ".join(f"{k} = {v!r}" for k, v in values.items())
        sections += _report(one, curve, heading)
        if shapes is not None:
            summary["shapes"] = {
                "passes": shapes.passes, "repeats": one.shape_repeats,
                "false_alarm_rate": _rate_json(shapes.false_alarms),
                "false_alarm_counts": _counts_json([shapes.false_alarms]),
                "p_detect": [_rate_json(r) for r in shapes.rates],
                "p_detect_counts": _counts_json(shapes.rates),
                "located_median_m": [None if not np.isfinite(row).any()
                                     else float(np.nanmedian(row)) for row in shapes.located],
                "true_zone_m": [one.location - one.length / 2, one.location + one.length / 2]}
            sections += _shape_report(one, shapes)
        summaries.append({"point": values, **summary} if keys else summary)
    write_csv(out_dir / "curve.csv", [*keys, *CURVE_COLUMNS], rows)
    out = summaries[0] if not keys else {"grid": keys, "points": summaries}
    write_json(out_dir / "summary.json", out, default=str)
    if keys:  # the grid at a glance, before each point's section
        sections = [_overview(keys, summaries), *sections]
    write_text(out_dir / "report.html", page("driveby campaign", sections))
    return out


def _overview(keys: list, summaries: list) -> str:
    """A table of every grid point's false alarms and minimum detectable damage."""
    from .html_page import table

    passes = summaries[0]["passes"]
    head = [*keys, "false alarms (" + "/".join(map(str, passes)) + " passes)",
            "minimum detectable damage (" + "/".join(map(str, passes)) + " passes)"]
    rows = []
    for s in summaries:
        shown = [str(v) if not isinstance(v, dict) else v.get("type", "vehicle")
                 for v in s["point"].values()]
        counts = s["false_alarm_counts"]
        fa = "/".join("too few" if x is None else f"{x:.2f}"
                      for x in s["false_alarms"]) + " (trials " + "/".join(
                          map(str, counts["trials"])) + ")"
        mdd = "/".join(s["minimum_detectable_damage_shown"])
        rows.append([*shown, fa, mdd])
    return "<h1>driveby campaign: the grid</h1>" + table(head, rows)


def _point(spec: CampaignFile, advance=None) -> tuple:
    """One point's detection curve and, if asked, its shape detection (a task);
    ``advance(1)`` after each pass count and the shapes."""
    curve = _curve(spec, None if advance is None else lambda done, total: advance(1))
    shapes = _shapes(spec) if spec.shape_repeats else None
    if shapes is not None and advance is not None:
        advance(1)
    return curve, shapes


def _curve(spec: CampaignFile, progress=None):
    from ..campaign import detection_curve
    from ..model import StiffnessLoss, damaged

    bridge = spec.campaign.bridge
    return detection_curve(
        spec.campaign, lambda s: damaged(bridge, StiffnessLoss(spec.location, spec.length, s)),
        spec.severities, spec.passes, spec.repeats, false_alarm=spec.false_alarm,
        target=spec.target, seed=spec.seed, baseline_passes=spec.baseline_passes,
        progress=progress)


def _shapes(spec: CampaignFile):
    from ..campaign import shape_detection
    from ..model import StiffnessLoss, damaged

    bridge = spec.campaign.bridge
    return shape_detection(
        spec.campaign, lambda s: damaged(bridge, StiffnessLoss(spec.location, spec.length, s)),
        spec.severities, max(spec.passes), spec.shape_repeats, false_alarm=spec.false_alarm,
        seed=spec.seed)


def _shape_report(spec: CampaignFile, shapes) -> list:
    """The shape detector's section: its alarms per severity, the located zone against
    the true one (a histogram per severity, the zone shaded)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from .html_page import figure, table

    length = spec.campaign.bridge.length
    fig, ax = plt.subplots(figsize=(7, 3.2), constrained_layout=True)
    ax.axvspan(spec.location - spec.length / 2, spec.location + spec.length / 2,
               color="0.85", label="true zone")
    bins = np.linspace(0.0, length, 31)
    for s, row in zip(shapes.severities, shapes.located, strict=True):
        ax.hist(row[np.isfinite(row)], bins=bins.tolist(), histtype="step",
                label=f"severity {s:g}")
    ax.set_xlabel("located zone (m): the largest change of mode 1's curvature")
    ax.set_ylabel("campaign pairs")
    ax.set_xlim(0.0, length)
    ax.legend(fontsize=7)
    head = ["severity", "shape detector P(alarm)", "located zone: median (m)",
            "within the zone"]
    lo, hi = spec.location - spec.length / 2, spec.location + spec.length / 2
    rows = [["0 (healthy)", shapes.false_alarms.shown(), "", ""]]
    for s, r, row in zip(shapes.severities, shapes.rates, shapes.located, strict=True):
        ok = row[np.isfinite(row)]
        rows.append([f"{s:g}", r.shown(),
                     f"{np.median(ok):.1f}" if ok.size else "",
                     f"{np.mean((ok >= lo) & (ok <= hi)):.2f}" if ok.size else ""])
    return [f"<h2>Mode shapes over the passes ({shapes.passes} passes, "
            f"{spec.shape_repeats} pairs)</h2><p>Three connected vehicles {spec.campaign.spacing:g} m "
            "apart on each pass; the shape detector and the located zone "
            "(docs/campaigns.md: shapes over passes).</p>",
            table(head, rows), figure(fig, "the located zone against the true one")]


#: curve.csv's columns after the grid's keys: a rate below MIN_TRIALS trials has its
#: p_alarm, low and high empty and the reason in ``note``.
CURVE_COLUMNS = ["passes", "severity", "p_alarm", "low", "high", "alarms", "trials",
                 "unavailable", "note"]


def _rate_row(r) -> list:
    """A rate's columns of curve.csv (CURVE_COLUMNS from p_alarm on)."""
    shown = [r.rate, r.low, r.high] if r.enough() else ["", "", ""]
    return [*shown, r.alarms, r.trials, r.unavailable, "" if r.enough() else r.shown()]


def _rate_json(r) -> float | None:
    """A rate for summary.json: null below MIN_TRIALS trials (its counts stand beside it)."""
    return float(r.rate) if r.enough() else None


def _counts_json(rates) -> dict:
    """The trials and unavailable pairs of ``rates`` (a sequence), for summary.json."""
    return {"trials": [r.trials for r in rates], "unavailable": [r.unavailable for r in rates]}


def _curve_rows(curve) -> list:
    rows = []
    for i, n in enumerate(curve.passes):
        rows.append([int(n), 0.0, *_rate_row(curve.false_alarms[i])])
        rows += [[int(n), float(s), *_rate_row(r)]
                 for s, r in zip(curve.severities, curve.rates[i], strict=True)]
    return rows


def _summary(spec: CampaignFile, curve) -> dict:
    from ..campaign import MIN_TRIALS

    return {"passes": curve.passes.tolist(), "severities": curve.severities.tolist(),
            "p_detect": [[_rate_json(r) for r in row] for row in curve.rates],
            "p_detect_counts": [_counts_json(row) for row in curve.rates],
            "false_alarms": [_rate_json(r) for r in curve.false_alarms],
            "false_alarm_counts": _counts_json(curve.false_alarms),
            "min_trials": MIN_TRIALS,
            "minimum_detectable_damage": [None if m != m else float(m)
                                          for m in curve.minimum],
            "minimum_detectable_damage_shown": [curve.minimum_shown(i)
                                                for i in range(curve.passes.size)],
            "target": curve.target, "false_alarm": spec.false_alarm,
            "repeats": spec.repeats, "zone_m": [spec.location - spec.length / 2,
                                                spec.location + spec.length / 2]}


def _report(spec: CampaignFile, curve, heading: str = "") -> list:
    import html

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from .html_page import figure, table

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.8), constrained_layout=True)
    for i, n in enumerate(curve.passes):  # rates on too few trials are not drawn
        rates = curve.rates[i]
        p, low, high = (np.array([[r.rate, r.low, r.high] if r.enough() else [np.nan] * 3
                                  for r in rates]).T)
        line, = a.plot(curve.severities, p, "o-", ms=3, label=f"{n} passes")
        a.fill_between(curve.severities, low, high, alpha=0.15, lw=0, color=line.get_color())
    a.axhline(curve.target, color="k", lw=0.8, ls="--", label=f"target {curve.target:g}")
    a.set_xlabel("severity (fraction of EI lost in the zone)")
    a.set_ylabel("P(detect)")
    a.set_ylim(0, 1.02)
    a.grid(alpha=0.3)
    a.legend(fontsize=7)
    b.plot(curve.passes, curve.minimum, "o-")
    b.set_xscale("log")
    b.set_ylim(0.0, 1.05 * float(curve.severities[-1]))  # the severities tried, from none
    b.set_xlabel("passes per campaign")
    b.set_ylabel(f"minimum detectable severity (P >= {curve.target:g})")
    b.grid(alpha=0.3)
    curves = figure(fig, "P(detect) and the minimum detectable damage")
    fig2, axes = plt.subplots(1, len(curve.passes), figsize=(3.2 * len(curve.passes), 2.8),
                              constrained_layout=True, squeeze=False)
    for i, n in enumerate(curve.passes):
        ax = axes[0, i]
        healthy = curve.statistics[i, 0]
        worst = curve.statistics[i, -1]
        bins = np.linspace(np.nanmin(np.r_[healthy, worst, -4]),
                           np.nanmax(np.r_[healthy, worst, 4]), 30) \
            if np.isfinite(np.r_[healthy, worst]).any() else 10
        ax.hist(healthy[np.isfinite(healthy)], bins=bins, alpha=0.6, label="healthy")
        ax.hist(worst[np.isfinite(worst)], bins=bins, alpha=0.6,
                label=f"severity {curve.severities[-1]:g}")
        th = np.nanmedian(curve.thresholds[i, 0])
        if np.isfinite(th):
            ax.axvline(th, color="k", lw=0.8, ls="--", label="threshold")
        ax.set_title(f"{n} passes", fontsize=8)
        ax.set_xlabel("statistic t")
        ax.legend(fontsize=6)
    stats = figure(fig2, "the detector's statistic, healthy and damaged")
    head = ["passes", "false alarms", *[f"{s:g}" for s in curve.severities],
            "minimum detectable"]
    rows = [[str(n), curve.false_alarms[i].shown(), *[r.shown() for r in curve.rates[i]],
             curve.minimum_shown(i)] for i, n in enumerate(curve.passes)]
    c = spec.campaign
    title = "driveby campaign" + (f": {html.escape(heading)}" if heading else "")
    return [f"<h1>{title}</h1><p>{html.escape(str(spec.inputs[0]))}: "
            f"{spec.repeats} campaign pairs per cell; a zone of {spec.length:g} m at "
            f"{spec.location:g} m losing the severity's fraction of its EI; speeds "
            f"{html.escape(c.speed.kind)} ({c.speed.a:g}, {c.speed.b:g}) m/s"
            + (", the seasons' temperature compensated" if c.temperature else "")
            + (f"; traffic {c.traffic.flow:g} vehicles/h" if c.traffic else "")
            + (f"; wheel paths N(0, {c.wander.offset.b:g}) m" if c.wander else "")
            + f"; alarms at a stated {spec.false_alarm:g} false-alarm rate "
            "(docs/campaigns.md: the detector).</p>",
            table(head, rows), curves, stats]
