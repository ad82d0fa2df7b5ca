"""The step loop of :mod:`driveby._kernel` for many road profiles at once.

Every realization shares the bridge factorisation, the shape functions, the vehicles'
condensation and, per step, the contact solves A_b^-1 N_j and the small coupling system;
only the right-hand sides (the road under the contacts) differ. The realizations are the
innermost (contiguous) index, so each step is a multiple-right-hand-side update, and the
batch is split across threads (numba prange). The algebra is that of ``_kernel.integrate``
(see its docstring); only body accelerations and displacements are recorded.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._kernel import _contact_column


@njit(cache=True)
def _chol_solve_cols(chol, b, out):
    """Solve L L^T out[:, r] = b[:, r] for every column r (lower band storage)."""
    p1, n = chol.shape
    nr = b.shape[1]
    for i in range(n):
        for r in range(nr):
            out[i, r] = b[i, r]
        for d in range(1, p1):
            k = i - d
            if k < 0:
                break
            c = chol[d, k]
            for r in range(nr):
                out[i, r] -= c * out[k, r]
        inv = 1.0 / chol[0, i]
        for r in range(nr):
            out[i, r] *= inv
    for i in range(n - 1, -1, -1):
        for d in range(1, p1):
            k = i + d
            if k >= n:
                break
            c = chol[d, i]
            for r in range(nr):
                out[i, r] -= c * out[k, r]
        inv = 1.0 / chol[0, i]
        for r in range(nr):
            out[i, r] *= inv


@njit(cache=True)
def _band_matvec_cols(band, x, out):
    """out[:, r] += A x[:, r] for symmetric A in lower band storage."""
    p1, n = band.shape
    nr = x.shape[1]
    for j in range(n):
        a = band[0, j]
        for r in range(nr):
            out[j, r] += a * x[j, r]
        for d in range(1, p1):
            i = j + d
            if i >= n:
                break
            a = band[d, j]
            for r in range(nr):
                out[i, r] += a * x[j, r]
                out[j, r] += a * x[i, r]


@njit(cache=True)
def _lu_inplace(a, piv):
    n = a.shape[0]
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[p, c]):
                p = r
        piv[c] = p
        if p != c:
            for k in range(n):
                a[c, k], a[p, k] = a[p, k], a[c, k]
        for r in range(c + 1, n):
            a[r, c] /= a[c, c]
            f = a[r, c]
            for k in range(c + 1, n):
                a[r, k] -= f * a[c, k]


@njit(cache=True)
def _lu_solve_cols(a, piv, b):
    """Overwrite b[:, r] with a^-1 b[:, r] from the in-place LU of a."""
    n, nr = b.shape
    for c in range(n):
        p = piv[c]
        if p != c:
            for r in range(nr):
                b[c, r], b[p, r] = b[p, r], b[c, r]
    for i in range(n):
        for k in range(i):
            f = a[i, k]
            for r in range(nr):
                b[i, r] -= f * b[k, r]
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            f = a[i, k]
            for r in range(nr):
                b[i, r] -= f * b[k, r]
        inv = 1.0 / a[i, i]
        for r in range(nr):
            b[i, r] *= inv


@njit(cache=True)
def _chunk(lo, hi, coef, chol, mband, cband, edofs, elem, nw, ns, mv, cv, avv_inv, att, z,
           dmat, kc, cc, wc, vel, rr, rp, u0, ud0, udd0, body, out_acc, out_disp):
    a0, a1, a2, a3 = coef[0], coef[1], coef[2], coef[3]
    a4, a5, a6, a7 = coef[4], coef[5], coef[6], coef[7]
    nt = vel.size
    nb = chol.shape[1]
    nc = kc.size
    nv = mv.shape[0]
    ntot = nb + nv
    nr = hi - lo
    kappa = kc + a1 * cc
    u = np.empty((ntot, nr))
    ud = np.empty((ntot, nr))
    udd = np.empty((ntot, nr))
    for r in range(nr):
        for i in range(ntot):
            u[i, r] = u0[lo + r, i]
            ud[i, r] = ud0[lo + r, i]
            udd[i, r] = udd0[lo + r, i]
    hm = np.empty((ntot, nr))
    hc = np.empty((ntot, nr))
    rb = np.empty((nb, nr))
    rv = np.empty((nv, nr))
    y0 = np.empty((nb, nr))
    yv = np.empty((nv, nr))
    h = np.empty((nc, nr))
    srhs = np.empty((nc, nr))
    fvec = np.empty((nc, nr))
    delta = np.empty(nr)
    road = np.empty(nr)
    phi = np.zeros(nb)
    ymat = np.zeros((nc, nb))
    py = np.zeros((nc, nc))
    smat = np.zeros((nc, nc))
    piv = np.zeros(nc, dtype=np.int64)
    on = np.zeros(nc, dtype=np.bool_)
    pj = np.zeros((nc, 4))
    damped_bridge = False
    for i in range(cband.shape[0]):
        for j in range(cband.shape[1]):
            if cband[i, j] != 0.0:
                damped_bridge = True
    for k in range(body.size):
        for r in range(nr):
            out_acc[lo + r, k, 0] = udd[nb + body[k], r]
            out_disp[lo + r, k, 0] = u[nb + body[k], r]
    for n in range(nt - 1):
        m = n + 1
        vs = vel[m]
        for i in range(ntot):
            for r in range(nr):
                hm[i, r] = a0 * u[i, r] + a2 * ud[i, r] + a3 * udd[i, r]
                hc[i, r] = a1 * u[i, r] + a4 * ud[i, r] + a5 * udd[i, r]
        rb[:, :] = 0.0
        _band_matvec_cols(mband, hm[:nb], rb)
        if damped_bridge:
            _band_matvec_cols(cband, hc[:nb], rb)
        for k in range(nv):
            for r in range(nr):
                s = 0.0
                for q in range(nv):
                    s += mv[k, q] * hm[nb + q, r] + cv[k, q] * hc[nb + q, r]
                rv[k, r] = s
        for j in range(nc):
            e = elem[j, m]
            on[j] = e >= 0
            for r in range(nr):
                s = 0.0
                for k in range(nv):
                    s += att[j, k] * hc[nb + k, r]
                delta[r] = s
                road[r] = kc[j] * rr[lo + r, j, m] + cc[j] * vs * rp[lo + r, j, m]
            if on[j]:
                for q in range(4):
                    d = edofs[e, q]
                    if d >= 0:
                        for r in range(nr):
                            delta[r] -= nw[j, m, q] * hc[d, r]
            for k in range(nv):
                if att[j, k] != 0.0:
                    for r in range(nr):
                        rv[k, r] += att[j, k] * (road[r] + cc[j] * delta[r])
            if on[j]:
                for q in range(4):
                    d = edofs[e, q]
                    if d >= 0:
                        for r in range(nr):
                            rb[d, r] += nw[j, m, q] * (-wc[j] - road[r] - cc[j] * delta[r])
        _chol_solve_cols(chol, rb, y0)
        for k in range(nv):
            for r in range(nr):
                s = 0.0
                for q in range(nv):
                    s += avv_inv[k, q] * rv[q, r]
                yv[k, r] = s
        # shared per step: contact solves and the small coupling matrix
        for j in range(nc):
            for r in range(nr):
                s = 0.0
                for k in range(nv):
                    s += att[j, k] * yv[k, r]
                h[j, r] = kappa[j] * s
            for q in range(4):
                pj[j, q] = 0.0
            if on[j]:
                e = elem[j, m]
                for q in range(4):
                    if edofs[e, q] >= 0:
                        pj[j, q] = kappa[j] * nw[j, m, q] + cc[j] * vs * ns[j, m, q]
                _contact_column(chol, edofs, e, nw[j, m], phi, ymat[j])
        for j in range(nc):
            for l in range(nc):
                py[j, l] = 0.0
            if on[j]:
                e = elem[j, m]
                for q in range(4):
                    d = edofs[e, q]
                    if d >= 0:
                        for l in range(nc):
                            if on[l]:
                                py[j, l] += pj[j, q] * ymat[l, d]
        for j in range(nc):
            for l in range(nc):
                s = 1.0 if j == l else 0.0
                for k in range(nc):
                    if on[k]:
                        s += py[j, k] * ((1.0 if k == l else 0.0) - dmat[k, l])
                smat[j, l] = s
        _lu_inplace(smat, piv)
        for j in range(nc):
            for r in range(nr):
                s = 0.0
                if on[j]:
                    e = elem[j, m]
                    for q in range(4):
                        d = edofs[e, q]
                        if d >= 0:
                            s += pj[j, q] * y0[d, r]
                for l in range(nc):
                    s += py[j, l] * h[l, r]
                srhs[j, r] = s
        _lu_solve_cols(smat, piv, srhs)  # srhs now holds g
        for j in range(nc):
            for r in range(nr):
                s = h[j, r]
                for l in range(nc):
                    s -= ((1.0 if j == l else 0.0) - dmat[j, l]) * srhs[l, r]
                fvec[j, r] = s
        # new displacements into hm (free now), then the Newmark update
        for i in range(nb):
            for r in range(nr):
                s = y0[i, r]
                for j in range(nc):
                    if on[j]:
                        s += ymat[j, i] * fvec[j, r]
                hm[i, r] = s
        for k in range(nv):
            for r in range(nr):
                s = yv[k, r]
                for j in range(nc):
                    s += z[k, j] * srhs[j, r]
                hm[nb + k, r] = s
        for i in range(ntot):
            for r in range(nr):
                acc_new = a0 * (hm[i, r] - u[i, r]) - a2 * ud[i, r] - a3 * udd[i, r]
                ud[i, r] = ud[i, r] + a6 * udd[i, r] + a7 * acc_new
                udd[i, r] = acc_new
                u[i, r] = hm[i, r]
        for k in range(body.size):
            for r in range(nr):
                out_acc[lo + r, k, m] = udd[nb + body[k], r]
                out_disp[lo + r, k, m] = u[nb + body[k], r]


@njit(cache=True, parallel=True)
def integrate_batch(coef, chol, mband, cband, edofs, elem, nw, ns, mv, cv, avv_inv, att, z,
                    dmat, kc, cc, wc, vel, rr, rp, u0, ud0, udd0, body, out_acc, out_disp,
                    n_split):
    """March all realizations (rows of rr, rp, u0, ...) from step 0 to nt-1."""
    total = rr.shape[0]
    for c in prange(n_split):
        lo = c * total // n_split
        hi = (c + 1) * total // n_split
        if hi > lo:
            _chunk(lo, hi, coef, chol, mband, cband, edofs, elem, nw, ns, mv, cv, avv_inv,
                   att, z, dmat, kc, cc, wc, vel, rr, rp, u0, ud0, udd0, body, out_acc,
                   out_disp)
