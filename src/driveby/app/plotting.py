"""Standard figures (matplotlib, imported lazily; physics never imports this module)."""

from __future__ import annotations

import numpy as np

from ..analysis import ExpectedFrequencies, Spectrum
from ..solver import SimulationResult
from .words import interval

__all__ = ["modal_state_table", "png_base64", "response_figure", "save", "shapes_figure",
           "spectrum_axes"]


def response_figure(result: SimulationResult, spectrum: Spectrum,
                    expected: ExpectedFrequencies | None = None, *, vehicle: int = 0,
                    title: str = "", fmax: float = 40.0, log: bool = True):
    """Acceleration history of a vehicle and its amplitude spectrum with the expected
    frequencies marked (vehicle f_v, bridge f_b,n and the shifted pair)."""
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_f) = plt.subplots(2, 1, figsize=(8, 6.5), constrained_layout=True)
    on = result.on_bridge(vehicle)
    ax_t.plot(result.time[on], result.vehicle_acceleration[vehicle][on], lw=0.6, color="C0")
    ax_t.set_xlabel("time t (s)")
    ax_t.set_ylabel("vehicle acceleration (m/s²)")
    ax_t.set_title(title)
    ax_t.grid(alpha=0.3)
    marks = []
    if expected is not None:
        marks = [(f, f"f_v = {f:.3g} Hz", "C3") for f in expected.vehicle]
        marks += [(f, f"f_b,{n + 1} = {f:.3g} Hz", "C2") for n, f in enumerate(expected.bridge)]
    spectrum_axes(ax_f, spectrum, marks, fmax=fmax, log=log)
    if expected is not None:
        for lo, hi in zip(expected.shifted_lower, expected.shifted_upper, strict=True):
            if hi <= fmax:
                ax_f.axvspan(lo, hi, color="C2", alpha=0.15, lw=0)
    return fig


#: Lines nearer than this fraction of a spectrum's axis have their labels on either side
#: (a rotated 8-point label is ~0.15 in wide: 4 % of a 4 in axis, with room to spare).
LABEL_GAP = 0.06


def spectrum_axes(ax, spectrum: Spectrum, lines=(), *, fmax: float = 40.0, title: str = "",
                  log: bool = True) -> None:
    """The one spectrum-with-lines plot: ``spectrum`` on ``ax`` up to ``fmax`` (Hz), on a
    log scale five decades deep, with a dashed, labelled line at each of ``lines``
    ((frequency Hz, label, colour))."""
    sel = (spectrum.frequency > 0) & (spectrum.frequency <= fmax)
    plot = ax.semilogy if log else ax.plot
    plot(spectrum.frequency[sel], spectrum.amplitude[sel], lw=0.8, color="C0")
    top = float(np.max(spectrum.amplitude[sel])) if np.any(sel) else 1.0
    if log and np.any(sel):
        ax.set_ylim(top * 1e-5, top * 3)
    ax.set_xlim(0, fmax)
    shown = sorted((f, label, color) for f, label, color in lines if f <= fmax)
    for i, (f, label, color) in enumerate(shown):
        ax.axvline(f, color=color, ls="--", lw=0.8)
        # a label beside its line, to the right; to the left where the next line is so
        # close (within LABEL_GAP of the axis) that the two labels would overlap
        close = i + 1 < len(shown) and shown[i + 1][0] - f < LABEL_GAP * fmax
        ax.annotate(label, (f, top), xytext=(-3 if close else 3, 0),
                    textcoords="offset points", rotation=90, va="top",
                    ha="right" if close else "left", fontsize=8, color=color)
    ax.set_xlabel("frequency f (Hz)")
    ax.set_ylabel("amplitude (m/s²)")
    if title:
        ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)


def save(fig, path) -> None:
    """Save a figure atomically (temporary file, then rename) and close it."""
    import matplotlib.pyplot as plt

    from ..io import atomic_path

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, format=str(path).rsplit(".", 1)[-1])
    finally:
        plt.close(fig)


def png_base64(fig, dpi: int = 90) -> str:
    """The figure as a base64 PNG (for self-contained HTML reports); closes the figure."""
    import base64
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def shapes_figure(ms, reference=None, reference_label: str = "FE"):
    """Identified mode shapes (a `ModeShapes`) beside the reference ones ((n_modes, n_x) at
    ``ms.x``, max |phi| = 1, or None), with the carriers' envelopes scaled to 1."""
    import matplotlib.pyplot as plt

    n = ms.shapes.shape[0]
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.2 * n), sharex=True, squeeze=False,
                             constrained_layout=True)
    for k, ax in enumerate(axes[:, 0]):
        ax.plot(ms.x, ms.shapes[k], "C0", label=f"identified ({ms.method}), "
                f"{ms.frequencies[k]:.3f} Hz")
        if reference is not None:
            ax.plot(ms.x, reference[k], "k--", lw=1, label=reference_label)
        env = ms.envelope[k] / max(np.max(ms.envelope[k]), 1e-300)
        ax.plot(ms.x, env, "C1", lw=0.8, alpha=0.7, label="carrier envelope (scaled)")
        ax.axhline(0.0, color="0.7", lw=0.5)
        ax.set_ylabel(f"mode {k + 1}")
        # beside the axes, not over the curves
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    axes[-1, 0].set_xlabel("x along the bridge (m)")
    return fig


def modal_state_table(ms, damping, reference=None) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a table of identified shapes (carrier, quality, MAC against
    ``reference`` where given) and damping ratios (with their interval or the reason there
    is none), one row per mode."""
    from ..analysis import mac

    head = ["mode", "carrier (Hz)", "shape quality"]
    head += ["MAC against FE"] if reference is not None else []
    head += ["damping ratio (%)", "95 % interval (%)"] if damping is not None else []
    rows = []
    for k in range(ms.shapes.shape[0]):
        row = [str(k + 1), f"{ms.frequencies[k]:.3f}", f"{ms.quality[k]:.3f}"]
        if reference is not None:
            row.append(f"{mac(ms.shapes[k], reference[k]):.4f}")
        if damping is not None:
            if np.isfinite(damping.ratio[k]):
                row += [f"{100 * damping.ratio[k]:.3f}",
                        interval(100 * damping.low[k], 100 * damping.high[k])]
            else:
                row += ["none", damping.reason[k]]
        rows.append(row)
    return head, rows
