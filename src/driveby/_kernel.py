"""The time-stepping loop of the VBI solver, compiled with numba.

Only linear algebra lives here; the model (matrices, shape functions at every step, road
under every contact) is prepared by :mod:`driveby.solver`.

Per step the coupled system of Eq. (6) in Newmark's effective form is

    [A_b + U_n   B_bv] [x_b]   [r_b]
    [B_vb        A_vv] [x_v] = [r_v]

with A_b = K_b + a0 M_b + a1 C_b constant (factored once, banded Cholesky), A_vv constant
(the vehicles' own matrices plus their contact springs) and the coupling U_n, B_bv, B_vb
of rank <= n_contacts (only the shape functions N, N' of the contacts move). Eliminating
the vehicle DOFs and applying the Sherman-Morrison-Woodbury identity costs one banded
solve plus one per contact on the bridge: O(n_dof * bandwidth) per step, not O(n_dof^3).

Contact j (spring k_j, dashpot c_j, attachment a_j, static load W_j) contributes, with
kappa_j = k_j + a1 c_j, g_j = kappa_j N_j^T x_b + c_j v N'_j^T x_b:
    vehicle rows: A_vv x_v - sum_j a_j g_j = r_v,
    bridge rows:  A_b x_b + sum_j N_j (g_j - kappa_j a_j^T x_v) = r_b.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _band_matvec(band, x, out):
    """out += A x for symmetric A in lower band storage band[d, j] = A[j + d, j]."""
    p1, n = band.shape
    for j in range(n):
        xj = x[j]
        out[j] += band[0, j] * xj
        for d in range(1, p1):
            i = j + d
            if i >= n:
                break
            a = band[d, j]
            out[i] += a * xj
            out[j] += a * x[i]


@njit(cache=True)
def _chol_solve(chol, b, out, first=0):
    """Solve L L^T out = b with L in lower band storage (scipy's cholesky_banded).

    ``first``: b[:first] == 0, so the forward sweep starts there.
    """
    p1, n = chol.shape
    for i in range(first):
        out[i] = 0.0
    for i in range(first, n):
        s = b[i]
        for d in range(1, p1):
            k = i - d
            if k < 0:
                break
            s -= chol[d, k] * out[k]
        out[i] = s / chol[0, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for d in range(1, p1):
            k = i + d
            if k >= n:
                break
            s -= chol[d, i] * out[k]
        out[i] = s / chol[0, i]


@njit(cache=True)
def _contact_column(chol, edofs, e, nwq, phi, out):
    """out = A_b^-1 N for a contact on element e with shape-function values nwq (4)."""
    phi[:] = 0.0
    first = phi.size
    for q in range(4):
        d = edofs[e, q]
        if d >= 0:
            phi[d] = nwq[q]
            first = min(first, d)
    _chol_solve(chol, phi, out, first)


@njit(cache=True)
def _small_solve(a, b, out):
    """Solve the small dense system a out = b (Gauss, partial pivoting; a, b overwritten)."""
    n = b.size
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[p, c]):
                p = r
        if p != c:
            for k in range(n):
                a[c, k], a[p, k] = a[p, k], a[c, k]
            b[c], b[p] = b[p], b[c]
        for r in range(c + 1, n):
            f = a[r, c] / a[c, c]
            if f != 0.0:
                for k in range(c, n):
                    a[r, k] -= f * a[c, k]
                b[r] -= f * b[c]
    for r in range(n - 1, -1, -1):
        s = b[r]
        for k in range(r + 1, n):
            s -= a[r, k] * out[k]
        out[r] = s / a[r, r]


@njit(cache=True)
def _contact_outputs(m, nb, u, ud, udd, elem, edofs, nw, ns, nss, att, kc, cc, wc,
                     vel, acc, rr, rp, rpp, out_uc, out_vc, out_ac, out_f):
    """Contact displacement, velocity, acceleration and force at step m."""
    nc = kc.size
    nv = att.shape[1]
    v = vel[m]
    a = acc[m]
    for j in range(nc):
        w = 0.0
        wd = 0.0
        wdd = 0.0
        sl = 0.0
        sld = 0.0
        cu = 0.0
        e = elem[j, m]
        if e >= 0:
            for q in range(4):
                d = edofs[e, q]
                if d >= 0:
                    w += nw[j, m, q] * u[d]
                    wd += nw[j, m, q] * ud[d]
                    wdd += nw[j, m, q] * udd[d]
                    sl += ns[j, m, q] * u[d]
                    sld += ns[j, m, q] * ud[d]
                    cu += nss[j, m, q] * u[d]
        uc = w + rr[j, m]
        vc = wd + v * sl + v * rp[j, m]
        ac = wdd + 2.0 * v * sld + v * v * cu + a * sl + v * v * rpp[j, m] + a * rp[j, m]
        qa = 0.0
        qad = 0.0
        for k in range(nv):
            qa += att[j, k] * u[nb + k]
            qad += att[j, k] * ud[nb + k]
        out_uc[j, m] = uc
        out_vc[j, m] = vc
        out_ac[j, m] = ac
        out_f[j, m] = -wc[j] + kc[j] * (qa - uc) + cc[j] * (qad - vc)


@njit(cache=True)
def _record(m, keep_bridge, nb, u, ud, udd, out_ub, out_ab, out_q, out_qd, out_qdd):
    if keep_bridge:
        for i in range(nb):
            out_ub[m, i] = u[i]
            out_ab[m, i] = udd[i]
    for k in range(out_q.shape[1]):
        out_q[m, k] = u[nb + k]
        out_qd[m, k] = ud[nb + k]
        out_qdd[m, k] = udd[nb + k]


@njit(cache=True)
def integrate(coef, chol, mband, cband, edofs, elem, nw, ns, nss,
              mv, cv, avv_inv, att, z, dmat, kc, cc, wc,
              vel, acc, rr, rp, rpp, u, ud, udd,
              out_ub, out_ab, out_q, out_qd, out_qdd, out_uc, out_vc, out_ac, out_f):
    """March Newmark from step 0 to nt-1; ``u, ud, udd`` hold the initial state.

    ``out_ub`` and ``out_ab`` may have zero rows (bridge history not stored).
    """
    a0, a1, a2, a3, a4, a5, a6, a7 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5], \
        coef[6], coef[7]
    nt = vel.size
    nb = chol.shape[1]
    nc = kc.size
    nv = mv.shape[0]
    ntot = nb + nv
    keep_bridge = out_ub.shape[0] == nt
    kappa = kc + a1 * cc
    hm = np.zeros(ntot)
    hc = np.zeros(ntot)
    rb = np.zeros(nb)
    rv = np.zeros(nv)
    y0 = np.zeros(nb)
    yv = np.zeros(nv)
    phi = np.zeros(nb)
    ymat = np.zeros((nc, nb))
    h = np.zeros(nc)
    py = np.zeros((nc, nc))
    smat = np.zeros((nc, nc))
    srhs = np.zeros(nc)
    g = np.zeros(nc)
    fvec = np.zeros(nc)
    xnew = np.zeros(ntot)
    on = np.zeros(nc, dtype=np.bool_)
    damped_bridge = np.any(cband != 0.0)

    _record(0, keep_bridge, nb, u, ud, udd, out_ub, out_ab, out_q, out_qd, out_qdd)
    _contact_outputs(0, nb, u, ud, udd, elem, edofs, nw, ns, nss, att, kc, cc, wc,
                     vel, acc, rr, rp, rpp, out_uc, out_vc, out_ac, out_f)
    for n in range(nt - 1):
        m = n + 1
        vs = vel[m]
        for i in range(ntot):
            hm[i] = a0 * u[i] + a2 * ud[i] + a3 * udd[i]
            hc[i] = a1 * u[i] + a4 * ud[i] + a5 * udd[i]
        # ---- right-hand side: inertia and damping history, loads (Eq. 4 RHS)
        rb[:] = 0.0
        _band_matvec(mband, hm[:nb], rb)
        if damped_bridge:
            _band_matvec(cband, hc[:nb], rb)
        for k in range(nv):
            s = 0.0
            for l in range(nv):
                s += mv[k, l] * hm[nb + l] + cv[k, l] * hc[nb + l]
            rv[k] = s
        for j in range(nc):
            e = elem[j, m]
            on[j] = e >= 0
            delta = 0.0  # a_j^T hc_v - N_j^T hc_b: damper history
            for k in range(nv):
                delta += att[j, k] * hc[nb + k]
            if on[j]:
                for q in range(4):
                    d = edofs[e, q]
                    if d >= 0:
                        delta -= nw[j, m, q] * hc[d]
            road = kc[j] * rr[j, m] + cc[j] * vs * rp[j, m]
            for k in range(nv):
                rv[k] += att[j, k] * (road + cc[j] * delta)
            if on[j]:
                fb = -wc[j] - road - cc[j] * delta
                for q in range(4):
                    d = edofs[e, q]
                    if d >= 0:
                        rb[d] += nw[j, m, q] * fb
        # ---- condensation of the vehicle DOFs and low-rank update of the bridge
        _chol_solve(chol, rb, y0)
        for k in range(nv):
            s = 0.0
            for l in range(nv):
                s += avv_inv[k, l] * rv[l]
            yv[k] = s
        for j in range(nc):
            s = 0.0
            for k in range(nv):
                s += att[j, k] * yv[k]
            h[j] = kappa[j] * s
            if on[j]:
                _contact_column(chol, edofs, elem[j, m], nw[j, m], phi, ymat[j])
        # P_j x = kappa_j N_j^T x + c_j v N'_j^T x
        for j in range(nc):
            srhs[j] = 0.0
            for l in range(nc):
                py[j, l] = 0.0
            if not on[j]:
                continue
            e = elem[j, m]
            for q in range(4):
                d = edofs[e, q]
                if d >= 0:
                    pj = kappa[j] * nw[j, m, q] + cc[j] * vs * ns[j, m, q]
                    srhs[j] += pj * y0[d]
                    for l in range(nc):
                        if on[l]:
                            py[j, l] += pj * ymat[l, d]
        for j in range(nc):
            for l in range(nc):
                srhs[j] += py[j, l] * h[l]  # py[j, l] = 0 unless both are on the bridge
                s = 1.0 if j == l else 0.0
                for k in range(nc):
                    if on[k]:
                        s += py[j, k] * ((1.0 if k == l else 0.0) - dmat[k, l])
                smat[j, l] = s
        _small_solve(smat, srhs, g)
        for j in range(nc):
            s = h[j]
            for l in range(nc):
                s -= ((1.0 if j == l else 0.0) - dmat[j, l]) * g[l]
            fvec[j] = s
        for i in range(nb):
            s = y0[i]
            for j in range(nc):
                if on[j]:
                    s += ymat[j, i] * fvec[j]
            xnew[i] = s
        for k in range(nv):
            s = yv[k]
            for j in range(nc):
                s += z[k, j] * g[j]
            xnew[nb + k] = s
        # ---- Newmark update
        for i in range(ntot):
            acc_new = a0 * (xnew[i] - u[i]) - a2 * ud[i] - a3 * udd[i]
            ud[i] = ud[i] + a6 * udd[i] + a7 * acc_new
            udd[i] = acc_new
            u[i] = xnew[i]
        _record(m, keep_bridge, nb, u, ud, udd, out_ub, out_ab, out_q, out_qd, out_qdd)
        _contact_outputs(m, nb, u, ud, udd, elem, edofs, nw, ns, nss, att, kc, cc, wc,
                         vel, acc, rr, rp, rpp, out_uc, out_vc, out_ac, out_f)
