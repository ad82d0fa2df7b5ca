"""Standard figures (matplotlib, imported lazily; physics never imports this module)."""

from __future__ import annotations

import numpy as np

from ..analysis._spectra import ExpectedFrequencies, Spectrum
from ..solver._response import SimulationResult

__all__ = ["png_base64", "response_figure", "save", "spectrum_axes"]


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
    for f, label, color in lines:
        if f <= fmax:
            ax.axvline(f, color=color, ls="--", lw=0.8)
            ax.annotate(label, (f, top), xytext=(3, 0), textcoords="offset points",
                        rotation=90, va="top", fontsize=8, color=color)
    ax.set_xlabel("frequency f (Hz)")
    ax.set_ylabel("amplitude (m/s²)")
    if title:
        ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)


def save(fig, path) -> None:
    """Save a figure atomically (temporary file, then rename) and close it."""
    import matplotlib.pyplot as plt

    from ..io._files import atomic_path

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
