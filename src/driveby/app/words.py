"""How numbers are written for a reader, in every command's output: a value that was not
found is "none", never "nan"; an interval is "[low, high]" (a dash would read as a minus
sign when an end is negative)."""

from __future__ import annotations

import math

__all__ = ["interval", "value"]


def value(x: float, fmt: str = ".3f") -> str:
    """``x`` formatted by ``fmt``, or "none" where it is NaN or infinite."""
    return format(x, fmt) if math.isfinite(x) else "none"


def interval(low: float, high: float, fmt: str = ".3f") -> str:
    """``"[low, high]"``, each end by ``fmt`` ("none" where it is not finite)."""
    return f"[{value(low, fmt)}, {value(high, fmt)}]"
