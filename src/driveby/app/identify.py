"""``driveby identify``: a record's bridge frequencies (single vehicle, pair residual,
contact point) and, with ``--shapes``/``--damping``, the expected modes' shapes and damping
ratios; printed, and with ``--out`` written (summary, spectrum and shape figures)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["run_identify"]


def run_identify(args) -> int:
    """``driveby identify``: the frequencies of a record, and with ``--shapes`` /
    ``--damping`` the modal state of the expected modes; ``args`` the parsed command line."""

    import numpy as np

    from ..analysis import identify
    from ..io import read_record
    from ..validation import InputError
    from .words import value

    if args.out is not None:  # refuse a bad --out before any work or output
        from .outputs import check_output_dir

        check_output_dir(args.out, force=args.force, inputs=[args.record])
    rec = read_record(args.record, column=args.column)
    expected = None
    if args.expected:
        try:
            expected = [float(x) for x in args.expected.split(",")]
        except ValueError:
            raise InputError(f"--expected must be comma-separated numbers, got {args.expected!r}.") from None
    from ..analysis import methods

    # without a bridge and vehicle model there is no coupled prediction to judge the
    # frequencies against: "identified" here is the detection (Identification.identified)
    declared = {m.name: m for m in methods()}
    if args.method is not None:
        t, a, label = _method_record(args, rec)
    else:
        t, a, label = _default_record(args, rec, declared)
    fa = {} if args.false_alarm is None else {"false_alarm": args.false_alarm}
    modal = _modal_state(args, t, a, rec, expected)  # refused before any work is printed
    idn = identify(t, a, args.speed, args.bridge_length, expected, args.vehicle_frequency, **fa)
    rows = idn.mode_rows()
    print(f"{label}: {t.size} samples, {t[-1] - t[0]:.3g} s, resolution {idn.resolution:.3g} Hz")
    print(f"{'mode':>4} {'expected':>9} {'found':>9} {'vis dB':>7} {'thr dB':>7}  detected")
    for r in rows:
        print(f"{r['mode']:>4} {r['expected_hz']:9.3f} {value(r['frequency_hz']):>9} "
              f"{r['visibility_db']:7.1f} {r['threshold_db']:7.1f}  {'yes' if r['identified'] else 'no'}")
    if np.isfinite(idn.vehicle_frequency):
        print(f"vehicle frequency: {idn.vehicle_frequency:.3f} Hz")
    print("blind candidates (Hz): " + (", ".join(f"{f:.3f}" for f in idn.candidates[:8]) or "none"))
    modal_summary = _print_modal_state(modal)
    if args.out is not None:
        from ..io import write_csv, write_json
        from .outputs import output_dir

        with output_dir(args.out, force=args.force, command="identify",
                        inputs=[args.record]) as tmp:
            summary = {"record": str(args.record), "response": label, "modes": rows,
                       "vehicle_frequency_hz": float(idn.vehicle_frequency),
                       "candidates_hz": idn.candidates.tolist(),
                       "false_alarm": idn.false_alarm, "resolution_hz": idn.resolution}
            summary |= modal_summary
            write_json(tmp / "summary.json", summary)
            if modal["shapes"] is not None:
                _write_shapes(modal, tmp)
            head = list(rows[0]) if rows else ["mode"]
            write_csv(tmp / "summary.csv", head, ([r[h] for h in head] for r in rows))
            _spectrum_plot(idn, expected, tmp / "spectrum.png", label)
    return 0



def _default_record(args, rec, declared) -> tuple:
    """The record ``identify`` reads without --method: one vehicle's body, or a pair's
    residual (positions from the record or --spacing), then its contact-point response
    where --mass/--stiffness are given; with its words."""
    from ..validation import InputError

    t, acc = rec.time, rec.acceleration
    if acc.shape[0] > 2:
        raise InputError(f"{str(args.record)!r} holds {acc.shape[0]} vehicles' records; identify "
                         "takes one vehicle, or two (rear first) to subtract.")
    if args.spacing is not None and not args.spacing > 0:
        raise InputError(f"--spacing must be > 0 (m), got {args.spacing}.")
    if args.spacing is not None and acc.shape[0] == 1:
        raise InputError("--spacing has no effect on a one-vehicle record (it places the front "
                         "vehicle of a pair).")
    label = declared["single"].title
    if acc.shape[0] == 2:
        from ..analysis import subtract_records

        if rec.position is not None:
            xr, xf = rec.position
        elif args.spacing is not None:
            xr, xf = args.speed * (t - t[0]), args.speed * (t - t[0]) + args.spacing
        else:
            raise InputError("two vehicles: the record needs position_0/1 columns or --spacing.")
        pair = subtract_records(t, xr, acc[0], t, xf, acc[1])
        t, a, label = pair.time, pair.acceleration, declared["pair"].title
    else:
        a = acc[0]
    car = _flag_vehicle(args)
    if car is not None:
        from ..analysis import contact_point_acceleration

        a = contact_point_acceleration(t, a, car)
        label += ", " + declared["contact"].title
    return t, a, label


def _flag_vehicle(args):
    """The vehicle of --mass/--stiffness/--vehicle-damping (a sprung mass), or None."""
    if args.mass is None and args.stiffness is None:
        return None
    from ..io import vehicle_from_table
    from ..validation import InputError

    if args.mass is None or args.stiffness is None:
        raise InputError("the contact-point response needs both --mass and --stiffness.")
    # the flags are a vehicle table of the model vocabulary (errors name the flag)
    return vehicle_from_table("--mass/--stiffness/--vehicle-damping", {
        "type": "sprung_mass", "mass": args.mass, "stiffness": args.stiffness,
        "damping": args.vehicle_damping})


def _method_record(args, rec) -> tuple:
    """The record a method makes (`driveby.analysis.method_named`) from the file's
    vehicles (rear first; positions from the record, or the speed and --spacing); with
    its words."""
    import numpy as np

    from ..analysis import Measurement, method_named
    from ..validation import InputError

    method = method_named(args.method)
    t, acc = rec.time, rec.acceleration
    if args.spacing is not None and not args.spacing > 0:
        raise InputError(f"--spacing must be > 0 (m), got {args.spacing}.")
    if acc.shape[0] != method.vehicles:
        raise InputError(f"--method {method.name} reads {method.vehicles} vehicle(s)' records; "
                         f"{str(args.record)!r} holds {acc.shape[0]}.")
    if rec.position is not None:
        xs = np.atleast_2d(rec.position)
    elif acc.shape[0] == 1 or args.spacing is not None:
        xs = np.stack([args.speed * (t - t[0]) + k * (args.spacing or 0.0)
                       for k in range(acc.shape[0])])
    else:
        raise InputError(f"--method {method.name}: the record needs positions "
                         "(position_0, ...) or --spacing.")
    vehicle = _flag_vehicle(args)
    if method.vehicle_model and vehicle is None:
        raise InputError(f"--method {method.name} needs the vehicle's parameters: give --mass "
                         "and --stiffness (and --vehicle-damping).")
    from ..io import Record

    crossing = Measurement.of(Record(t, acc, xs), vehicle, args.bridge_length)
    try:
        t2, a2 = method.record(crossing)
    except InputError as exc:
        raise InputError(f"--method {method.name}: {exc}") from None
    return t2, a2, method.title

def _modal_state(args, t, a, rec, expected) -> dict:
    """The mode shapes and damping ratios ``identify --shapes/--damping`` asks for (None
    where not asked), with the FE shapes of ``--bridge`` along the same x."""
    import numpy as np

    from ..validation import InputError

    out: dict = {"shapes": None, "damping": None, "reference": None}
    if not (args.shapes or args.damping) and args.bridge is None:
        return out
    if args.bridge is not None and not args.shapes:
        raise InputError("--bridge gives the reference shapes of --shapes; add --shapes.")
    if not expected:
        raise InputError("--shapes/--damping need --expected: the bridge frequencies (Hz) "
                         "whose carriers are followed.")
    from ..analysis import damping_ratios, mode_shapes

    # positions along the bridge: the record's (its front contact) where it has them, else
    # v t from its first sample (the vehicle's entry), as mode_shapes takes them
    x = None
    if rec.position is not None and np.asarray(rec.position).shape[0] == 1 \
            and np.asarray(rec.position).shape[-1] == t.size:
        x = np.asarray(rec.position)[0]
    kw = {} if x is None else {"positions": x}
    if args.damping:
        out["damping"] = damping_ratios(t, a, args.speed, args.bridge_length, expected, **kw)
    if args.shapes:  # the decay the damping found taken out, its carriers reused
        decay = {} if out["damping"] is None else {"damping": out["damping"]}
        out["shapes"] = mode_shapes(t, a, args.speed, args.bridge_length, expected, **kw,
                                    **decay)
    if args.bridge is not None:
        from ..io import bridge_from_table, check_table, read_toml

        data = read_toml(args.bridge, "--bridge file")
        bridge = bridge_from_table(check_table("bridge", data.get("bridge", {})),
                                   where=f"{args.bridge} [bridge]")
        if abs(bridge.length - args.bridge_length) > 1e-9 * bridge.length:
            raise InputError(f"--bridge {args.bridge}: its length {bridge.length:g} m is not "
                             f"--bridge-length {args.bridge_length:g} m.")
        ms = out["shapes"]
        n = len(expected)
        modal = bridge.modal_analysis(n)
        fe = np.array([np.interp(ms.x, modal.node_positions, s) for s in modal.vertical_shapes])
        out["reference"] = fe / np.max(np.abs(fe), axis=1, keepdims=True)
    return out


def _print_modal_state(modal: dict) -> dict:
    """Print the shapes (at tenths of the path) and damping ratios; their summary entries."""
    import numpy as np

    from ..analysis import mac
    from .words import interval

    summary: dict = {}
    ms, d, fe = modal["shapes"], modal["damping"], modal["reference"]
    if ms is not None:
        at = np.linspace(0, ms.x.size - 1, 11).round().astype(int)
        print(f"mode shapes ({ms.method}), phi at x = " + " ".join(f"{x:.3g}" for x in ms.x[at])
              + " m:")
        rows = []
        for k in range(ms.shapes.shape[0]):
            row = {"mode": k + 1, "carrier_hz": float(ms.frequencies[k]),
                   "quality": float(ms.quality[k])}
            if fe is not None:
                row["mac"] = mac(ms.shapes[k], fe[k])
            print(f"{k + 1:>4} {ms.frequencies[k]:8.3f} Hz  " + " ".join(
                f"{v:+.2f}" for v in ms.shapes[k][at]) + f"  quality {ms.quality[k]:.3f}"
                + (f"  MAC {row['mac']:.4f}" if "mac" in row else ""))
            rows.append(row)
        summary["shapes"] = rows
    if d is not None:
        print("damping ratios (coupled system's):")
        rows = []
        for k in range(d.ratio.size):
            if np.isfinite(d.ratio[k]):
                print(f"{k + 1:>4} {d.frequencies[k]:8.3f} Hz  {100 * d.ratio[k]:.3f} % "
                      f"(95 %: {interval(100 * d.low[k], 100 * d.high[k])} %)")
            else:
                print(f"{k + 1:>4} {d.frequencies[k]:8.3f} Hz  none: {d.reason[k]}")
            rows.append({"mode": k + 1, "carrier_hz": float(d.frequencies[k]),
                         "ratio": float(d.ratio[k]), "low": float(d.low[k]),
                         "high": float(d.high[k]), "reason": d.reason[k]})
        summary["damping"] = rows
    return summary


def _write_shapes(modal: dict, out: Path) -> None:
    """shapes.csv (x and each identified shape, then the reference's) and shapes.png: the
    identified shapes beside the reference ones, with the carriers' envelopes."""
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np

    from ..io import write_csv
    from .plotting import save, shapes_figure

    ms, fe = modal["shapes"], modal["reference"]
    n = ms.shapes.shape[0]
    cols = ["x"] + [f"shape_{k + 1}" for k in range(n)]
    series = [ms.x, *ms.shapes]
    if fe is not None:
        cols += [f"fe_shape_{k + 1}" for k in range(n)]
        series += list(fe)
    write_csv(out / "shapes.csv", cols, np.column_stack(series), "{:.8g}".format)
    save(shapes_figure(ms, fe, "FE (--bridge)"), out / "shapes.png")


def _spectrum_plot(idn, expected, path: Path, label: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plotting import save, spectrum_axes

    spec = idn.spectrum
    top = min(spec.frequency[-1], 1.3 * max(expected) if expected else 50.0)
    lines = [(f, f"f_b,{k + 1}: {idn.frequencies[k]:.3f} Hz" if idn.identified[k]
              else f"f_b,{k + 1}: not detected", "C2") for k, f in enumerate(expected or [])]
    fig, ax = plt.subplots(figsize=(8, 3.8), constrained_layout=True)
    spectrum_axes(ax, spec, lines, fmax=top, title=f"{label} (Hann window)")
    save(fig, path)
