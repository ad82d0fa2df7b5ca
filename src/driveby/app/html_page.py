"""The one HTML page of driveby's reports (sweeps, ``reproduce``, ``simulate``): a
self-contained page, figures embedded as PNG."""

from __future__ import annotations

import html
from collections.abc import Iterable, Sequence

__all__ = ["figure", "figure_png", "page", "table"]

_STYLE = ("body{font-family:sans-serif;max-width:1200px;margin:auto}img{max-width:100%}"
          "td,th{border:1px solid #bbb;padding:3px 6px}table{border-collapse:collapse;"
          "margin:8px 0}")


def page(title: str, parts: Iterable[str]) -> str:
    """A whole page: ``title`` (text) and ``parts`` (HTML fragments, in order)."""
    return ("<!doctype html><html><head><meta charset='utf-8'><title>"
            f"{html.escape(title)}</title><style>{_STYLE}</style></head><body>"
            + "".join(parts) + "</body></html>")


def figure(fig, alt: str) -> str:
    """An ``<img>`` holding a matplotlib figure as a base64 PNG (the figure is closed)."""
    from .plotting import png_base64

    return figure_png(png_base64(fig), alt)


def figure_png(png_base64: str, alt: str) -> str:
    """An ``<img>`` of an already encoded PNG."""
    return f"<img alt='{html.escape(alt)}' src='data:image/png;base64,{png_base64}'>"


def table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A table of text cells (escaped)."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>"
                   for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"
