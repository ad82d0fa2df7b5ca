"""The step loop for many road profiles at once, compiled with numba.

Every realization shares the bridge factorisation, the shape functions, the vehicles'
condensation and, per step, the road-independent block
(`coupling`); only the right-hand sides (the road under the
contacts) differ. The realizations are the innermost (contiguous) index, so each step is
a multiple-right-hand-side update, and the batch is split across threads (numba prange).
Only body accelerations and displacements are recorded.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._cache import drop_stale
from ._steps import (
    add_py_cols,
    band_matvec_cols,
    chol_solve_cols,
    contact_forces_cols,
    contact_inputs_cols,
    contact_kappa,
    coupling,
    dimensions,
    effective_cols,
    known_contact_load,
    newmark_update_cols,
    record_cols,
    state_cols,
    vehicle_contact_cols,
    vehicle_displacement_cols,
    vehicle_load_cols,
    vehicle_solve_cols,
    work_cols,
)

drop_stale(__file__, ("_steps",))  # its helpers are compiled into this module

__all__ = ["integrate_batch"]


@njit(cache=True)
def _chunk(lo, hi, s, rr, rp, u0, ud0, udd0, body, out_acc, out_disp):
    nt, nb, nc, nv = dimensions(s)
    nr = hi - lo
    kappa = contact_kappa(s)
    u, ud, udd = state_cols(lo, hi, u0, ud0, udd0)
    hm, hc, rb, rv, yv, h, g, delta, road, py, smat, piv, on = work_cols(nb, nv, nc, nr)
    y0 = np.empty((nb, nr))
    bpart = np.empty(nr)
    phi = np.zeros(nb)
    ymat = np.zeros((nc, nb))
    pj = np.zeros((nc, 4))
    damped_bridge = np.any(s.cband != 0.0)
    record_cols(out_acc, out_disp, lo, 0, u, udd, nb, body)
    for n in range(nt - 1):
        m = n + 1
        coupling(s, m, kappa, on, phi, ymat, pj, py, smat, piv)
        effective_cols(s.coef, u, ud, udd, hm, hc, 0)
        rb[:, :] = 0.0
        band_matvec_cols(s.mband, hm[:nb], rb)
        if damped_bridge:
            band_matvec_cols(s.cband, hc[:nb], rb)
        vehicle_load_cols(s, hm, hc, nb, rv)
        for j in range(nc):
            e = s.elem[j, m]
            bpart[:] = 0.0  # N_j^T hc_b, the bridge's part of the dashpot's history
            if on[j]:
                for q in range(4):
                    d = s.edofs[e, q]
                    if d >= 0:
                        for r in range(nr):
                            bpart[r] += s.nw[j, m, q] * hc[d, r]
            contact_inputs_cols(s, j, m, lo, rr, rp, hc, nb, bpart, delta, road)
            vehicle_contact_cols(s, j, rv, road, delta)
            if on[j]:
                for q in range(4):
                    d = s.edofs[e, q]
                    if d >= 0:
                        for r in range(nr):
                            rb[d, r] += s.nw[j, m, q] * known_contact_load(
                                s.wc[j], s.cc[j], road[r], delta[r])
        chol_solve_cols(s.chol, rb, y0)
        vehicle_solve_cols(s, kappa, rv, yv, h)
        for j in range(nc):
            for r in range(nr):
                acc = 0.0
                if on[j]:
                    e = s.elem[j, m]
                    for q in range(4):
                        d = s.edofs[e, q]
                        if d >= 0:
                            acc += pj[j, q] * y0[d, r]
                g[j, r] = acc
        add_py_cols(py, h, g)
        contact_forces_cols(s, smat, piv, g, h)
        # new displacements into hm (free now), then the Newmark update
        for i in range(nb):
            for r in range(nr):
                acc = y0[i, r]
                for j in range(nc):
                    if on[j]:
                        acc += ymat[j, i] * h[j, r]
                hm[i, r] = acc
        vehicle_displacement_cols(s, yv, g, hm, nb)
        newmark_update_cols(s.coef, hm, u, ud, udd, 0)
        record_cols(out_acc, out_disp, lo, m, u, udd, nb, body)


@njit(cache=True, parallel=True)
def integrate_batch(s, rr, rp, u0, ud0, udd0, body, out_acc, out_disp, n_split):
    """March all realizations (rows of rr, rp, u0, ...) from step 0 to nt-1.

    ``s`` is a ``StepMatrices``; ``rr, rp`` (n_roads, n_contacts, nt) the road's elevation
    and slope under the contacts; ``body`` the convoy's body DOFs.
    """
    total = rr.shape[0]
    for c in prange(n_split):
        lo = c * total // n_split
        hi = (c + 1) * total // n_split
        if hi > lo:
            _chunk(lo, hi, s, rr, rp, u0, ud0, udd0, body, out_acc, out_disp)


@njit(cache=True)
def integrate_serial(s, rr, rp, u0, ud0, udd0, body, out_acc, out_disp):
    """``integrate_batch`` on the calling thread only: no parallel region is entered (inside
    a Dask worker's thread, numba's parallel launch faulted in fresh memory on every call)."""
    _chunk(0, rr.shape[0], s, rr, rp, u0, ud0, udd0, body, out_acc, out_disp)
