"""Compiled tables of the beam element's cubic Hermite shape functions (see
`driveby.model._bridge.hermite`, which states them)."""

from __future__ import annotations

from numba import njit

__all__ = ["tables"]


@njit(cache=True, nogil=True)
def tables(xi, le, n, dn, ddn):
    """Fill n, dn, ddn (m, 4) with N, dN/dx and d2N/dx2 at local coordinates xi (m,) of
    elements of lengths le (m,) (m); a row with le <= 0 (off the bridge) is zero."""
    for m in range(xi.size):
        lm = le[m]
        if lm <= 0.0:
            for q in range(4):
                n[m, q] = 0.0
                dn[m, q] = 0.0
                ddn[m, q] = 0.0
            continue
        x = xi[m]
        x2 = x * x
        x3 = x2 * x
        inv = 1.0 / lm
        cubic = 3.0 * x2 - 2.0 * x3  # the rising end's value (w_j)
        n[m, 0] = 1.0 - cubic
        n[m, 1] = lm * (x - 2.0 * x2 + x3)
        n[m, 2] = cubic
        n[m, 3] = lm * (x3 - x2)
        slope = 6.0 * (x - x2) * inv  # its slope
        dn[m, 0] = -slope
        dn[m, 1] = 1.0 - 4.0 * x + 3.0 * x2
        dn[m, 2] = slope
        dn[m, 3] = 3.0 * x2 - 2.0 * x
        curv = (6.0 - 12.0 * x) * inv * inv
        ddn[m, 0] = -curv
        ddn[m, 1] = (6.0 * x - 4.0) * inv
        ddn[m, 2] = curv
        ddn[m, 3] = (6.0 * x - 2.0) * inv
