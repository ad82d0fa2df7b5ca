"""Compiled evaluation of a harmonic road profile from its grids (see harmonic_grid.py)."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["evaluate"]


@njit(cache=True, nogil=True)
def evaluate(grids, x, origin, period, dx, k0, top, out):
    """out[d] = r^(d)(x) for d = 0..top (top <= 2), grids[p] = S^(p) for p = 0..top+1.

    r(x) = Re[exp(i k0 x) S(x)], S interpolated by cubic Hermite from S and S' (and S^(p)
    from S^(p) and S^(p+1)); derivatives by the Leibniz rule. Grid point j is at
    origin + j dx; the grid repeats with ``period`` (inf for a local grid).
    """
    n = grids.shape[1]
    ik0 = 1j * k0
    xf = x.ravel()
    o = out.reshape((out.shape[0], xf.size))
    periodic = np.isfinite(period)  # a local grid needs no wrapping (x % inf == x)
    g0, g1 = grids[0], grids[1]
    g2 = grids[min(2, grids.shape[0] - 1)]  # S'' is there when top >= 1
    # the carrier exp(i k0 x): on a local grid from its value at the cell's left point
    # times exp(i k0 t dx) by its Taylor series (|k0 dx| <= 0.01: the 7th term is < 2e-18);
    # a periodic grid is not a whole number of carrier periods, so there exp directly
    table = (not periodic) and abs(k0 * dx) <= 0.01
    carrier = np.exp(ik0 * (origin + dx * np.arange(n))) if table else np.empty(0, np.complex128)
    for m in range(xf.size):
        xm = xf[m]
        u = (((xm - origin) % period) if periodic else (xm - origin)) / dx
        i0 = int(np.floor(u))
        t = u - i0
        if periodic:
            i0 = i0 % n
            i1 = (i0 + 1) % n
        else:
            i1 = i0 + 1
        h00 = (1 + 2 * t) * (1 - t) ** 2
        h10 = dx * t * (1 - t) ** 2
        h01 = t * t * (3 - 2 * t)
        h11 = dx * t * t * (t - 1)
        s0 = h00 * g0[i0] + h10 * g1[i0] + h01 * g0[i1] + h11 * g1[i1]
        if table:
            th = k0 * dx * t
            th2 = th * th
            re = 1.0 - th2 * (0.5 - th2 * (1.0 / 24.0 - th2 / 720.0))
            im = th * (1.0 - th2 * (1.0 / 6.0 - th2 * (1.0 / 120.0 - th2 / 5040.0)))
            ph = carrier[i0] * complex(re, im)
        else:
            ph = np.exp(ik0 * xm)
        o[0, m] = (ph * s0).real
        if top >= 1:
            s1 = h00 * g1[i0] + h10 * g2[i0] + h01 * g1[i1] + h11 * g2[i1]
            o[1, m] = (ph * (ik0 * s0 + s1)).real
            if top >= 2:
                g3 = grids[3]
                s2 = h00 * g2[i0] + h10 * g3[i0] + h01 * g2[i1] + h11 * g3[i1]
                o[2, m] = (ph * (ik0 * ik0 * s0 + 2 * ik0 * s1 + s2)).real
