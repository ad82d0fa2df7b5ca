"""The step loop of many passes at once, each its own speed and stiffness, compiled.

A campaign's passes differ in speed and in the bridge's stiffness (temperature), not in
the bridge's mesh, the convoy or the road. Stepped in *space* — every pass's contacts
advance by the same dx per step, pass c's step dt_c = dx / v_c — the contacts of every
pass stand at the same places at step m, so the element under each contact and its shape
functions are shared, and so are the rows Phi^T N_j, Phi^T N'_j of the bridge's modes
(which a uniform stiffness change leaves alone). What each pass (column) has of its own is
small: Newmark's constants a0..a7 of its dt_c, its speed, the contact stiffness
kappa_j = k_j + a1 c_j, the vehicles' A_vv^-1, Z and D, and the modes' diagonal
stiffness d_i and damping c_i. The step is `_modal_kernel`'s (the same algebra, the same
order; the contact law is `driveby.solver._steps`' `road_load` and `known_contact_load`,
as in every kernel) with those read per column:

    P_j Phi = kappa_j Phi^T N_j + c_j v Phi^T N'_j,  (P Y)_jl = sum_i (P_j Phi)_i (Phi^T N_l)_i / d_i,
    S = I + P Y (I - D)  (its inverse in closed form for one or two contacts).

Each column equals `simulate` of its pass at its dt_c to round-off (tests/test_passes.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._cache import drop_stale
from ._modal_kernel import FAST, march
from ._steps import (
    add_py_stack,
    attached,
    contact_force,
    coupling_entry,
    damper_history,
    invert_cols,
    known_contact_load,
    p_coefficient,
    road_load,
    solve_stack,
    state_cols,
    vehicle_contact_cols,
    vehicle_load_cols,
    vehicle_side_load,
)
from ._system import StepMatrices

drop_stale(__file__, ("_steps", "_modal_kernel"))  # helpers compiled in; FAST

__all__ = ["integrate_passes", "integrate_passes_own"]


@njit(cache=True, inline="always")
def _rows(s, phi, m, on, nwm, nsm):
    """Which contacts are on the bridge at step m, and their rows Phi^T N_j (``nwm``) and
    Phi^T N'_j (``nsm``): shared by every pass."""
    nb = phi.shape[1]
    for j in range(s.kc.size):
        e = s.elem[j, m]
        on[j] = e >= 0
        if on[j]:
            for i in range(nb):
                nwm[j, i] = 0.0
                nsm[j, i] = 0.0
            for q in range(4):
                d = s.edofs[e, q]
                if d >= 0:
                    w, sl = s.nw[j, m, q], s.ns[j, m, q]
                    row = phi[d]
                    for i in range(nb):
                        nwm[j, i] += w * row[i]
                        nsm[j, i] += sl * row[i]


@njit(cache=True, inline="always")
def _coupling(s, on, nwm, nsm, inv_d, kap, vel, dm, pyw, pys, py, sinv):
    """(P Y)_r into ``py`` and S_r^-1 into ``sinv`` (nc, nc, nr) for every column r."""
    nc, nb = nwm.shape
    nr = inv_d.shape[1]
    for j in range(nc):
        for l in range(nc):
            for r in range(nr):
                pyw[r] = 0.0
                pys[r] = 0.0
            if on[j] and on[l]:
                for i in range(nb):
                    ww = nwm[j, i] * nwm[l, i]
                    sw = nsm[j, i] * nwm[l, i]
                    for r in range(nr):
                        pyw[r] += ww * inv_d[i, r]
                        pys[r] += sw * inv_d[i, r]
            cj = s.cc[j]
            for r in range(nr):
                py[j, l, r] = p_coefficient(kap[j, r], cj, vel[r], pyw[r], pys[r])
    for j in range(nc):  # S = I + P Y (I - D), as `_steps.coupling_matrix` forms it
        for l in range(nc):
            for r in range(nr):
                sinv[j, l, r] = coupling_entry(py[j, :, r], dm[r], on, j, l)
    invert_cols(sinv)


#: Steps recorded at a time (`_flush`).
BLOCK = 64


@njit(cache=True, inline="always")
def _flush(buf, out, lo, first, count):
    """Steps first..first+count-1 of the block ``buf`` (BLOCK, n_vehicles, nr) into
    ``out`` (n, n_vehicles, nt) rows lo..; nothing when ``out`` has no time axis."""
    if out.shape[2] == 0:
        return
    for r in range(buf.shape[2]):
        for k in range(buf.shape[1]):
            for q in range(count):
                out[lo + r, k, first + q] = buf[q, k, r]


@njit(cache=True, fastmath=FAST)
def _chunk(lo, hi, s, phi, dvec, cmod, coefs, vels, kappas, avvs, zs, dmats, rr, rp, which,
           u0, ud0, udd0, body, out_acc, out_disp):
    nt = s.elem.shape[1]
    nc = s.kc.size
    nv = s.mv.shape[0]
    nb = phi.shape[1]
    nr = hi - lo
    # the chunk's columns: their own constants, laid out (.., nr) for the column loops
    a = np.empty((8, nr))
    vel = np.empty(nr)
    kap = np.empty((nc, nr))
    inv_d = np.empty((nb, nr))
    cm = np.empty((nb, nr))
    for r in range(nr):
        for k in range(8):
            a[k, r] = coefs[lo + r, k]
        vel[r] = vels[lo + r]
        for j in range(nc):
            kap[j, r] = kappas[lo + r, j]
        for i in range(nb):
            inv_d[i, r] = 1.0 / dvec[i, lo + r]
            cm[i, r] = cmod[i, lo + r]
    avv = avvs[lo:hi]
    zz = zs[lo:hi]
    dm = dmats[lo:hi]
    ntot = nb + nv
    u, ud, udd = state_cols(lo, hi, u0, ud0, udd0)
    hm = np.empty((nv, nr))
    hc = np.empty((nv, nr))
    rb = np.empty((nb, nr))
    rv = np.empty((nv, nr))
    yv = np.empty((nv, nr))
    h = np.empty((nc, nr))
    g = np.empty((nc, nr))
    gw = np.empty((nc, nr))
    gs = np.empty((nc, nr))
    dsum = np.empty((nc, nr))
    load = np.empty((nc, nr))
    delta = np.empty(nr)
    road = np.empty(nr)
    hci = np.empty(nr)
    pyw = np.empty(nr)
    pys = np.empty(nr)
    py = np.empty((nc, nc, nr))
    sinv = np.empty((nc, nc, nr))
    on = np.zeros(nc, dtype=np.bool_)
    nwm = np.zeros((nc, nb))
    nsm = np.zeros((nc, nb))
    # the histories recorded a block of steps at a time (each pass's row written in runs of
    # BLOCK steps, not one strided value a step)
    nk = body.size
    buf_a = np.empty((BLOCK, nk, nr))
    buf_u = np.empty((BLOCK, nk, nr))
    for k in range(nk):
        for r in range(nr):
            buf_a[0, k, r] = udd[nb + body[k], r]
            buf_u[0, k, r] = u[nb + body[k], r]
    one = nc == 1 and nv == 1
    py1 = np.zeros(1)  # one contact's row of P Y, and its being on the bridge (``one``)
    on1 = np.ones(1, dtype=np.bool_)
    at0, kc0, cc0, wc0 = s.att[0, 0], s.kc[0], s.cc[0], s.wc[0]
    mv0, cv0 = s.mv[0, 0], s.cv[0, 0]
    for n in range(nt - 1):
        m = n + 1
        _rows(s, phi, m, on, nwm, nsm)
        if one:  # the two sums of P Y over the modes; the rest of S in the column pass
            for r in range(nr):
                pyw[r] = 0.0
                pys[r] = 0.0
            if on[0]:
                for i in range(nb):
                    ww = nwm[0, i] * nwm[0, i]
                    sw = nsm[0, i] * nwm[0, i]
                    for r in range(nr):
                        pyw[r] += ww * inv_d[i, r]
                        pys[r] += sw * inv_d[i, r]
        else:
            _coupling(s, on, nwm, nsm, inv_d, kap, vel, dm, pyw, pys, py, sinv)
        for j in range(nc):
            for r in range(nr):
                dsum[j, r] = 0.0
                gw[j, r] = 0.0
                gs[j, r] = 0.0
        # pass A, mode by mode: y0 = (h_m + c h_c) / d, N_j^T hc and the two parts of P_j y0
        for i in range(nb):
            for r in range(nr):
                x, xd, xdd = u[i, r], ud[i, r], udd[i, r]
                hc_ir = a[1, r] * x + a[4, r] * xd + a[5, r] * xdd
                hci[r] = hc_ir
                rb[i, r] = (a[0, r] * x + a[2, r] * xd + a[3, r] * xdd
                            + cm[i, r] * hc_ir) * inv_d[i, r]
            for j in range(nc):
                if on[j]:
                    w = nwm[j, i]
                    sl = nsm[j, i]
                    for r in range(nr):
                        dsum[j, r] += w * hci[r]
                        gw[j, r] += w * rb[i, r]
                        gs[j, r] += sl * rb[i, r]
        if one:
            # one contact on a one-DOF vehicle (a sprung mass): each column's algebra in one
            # pass, its values in registers (the general loops below, with sizes 1)
            for r in range(nr):
                x, xd, xdd = u[nb, r], ud[nb, r], udd[nb, r]
                a0r, a2r, a3r = a[0, r], a[2, r], a[3, r]
                hcv = a[1, r] * x + a[4, r] * xd + a[5, r] * xdd
                vr = vel[r]
                dl = damper_history(at0 * hcv, dsum[0, r] if on[0] else 0.0)
                q = which[lo + r]
                rd0 = road_load(kc0, cc0, vr, rr[m, 0, q], rp[m, 0, q])
                rv0 = (mv0 * (a0r * x + a2r * xd + a3r * xdd) + cv0 * hcv
                       + vehicle_side_load(at0, cc0, rd0, dl))
                ld = known_contact_load(wc0, cc0, rd0, dl) if on[0] else 0.0
                yv0 = avv[r, 0, 0] * rv0
                kr = kap[0, r]
                h0 = kr * (at0 * yv0)
                py1[0] = p_coefficient(kr, cc0, vr, pyw[r], pys[r])  # P Y (zero off the bridge)
                g[0, r] = (p_coefficient(kr, cc0, vr, gw[0, r], gs[0, r]) + py1[0] * (ld + h0)
                           ) / coupling_entry(py1, dm[r], on1, 0, 0)
                g0 = g[0, r]
                f0 = contact_force(h0, dm[r], g, 0, r)
                load[0, r] = ld + f0 if on[0] else ld
                x_new = yv0 + zz[r, 0, 0] * g0
                acc_new = a0r * (x_new - x) - a2r * xd - a3r * xdd
                ud[nb, r] = xd + a[6, r] * xdd + a[7, r] * acc_new
                udd[nb, r] = acc_new
                u[nb, r] = x_new
        else:
            for j in range(nc):
                cj = s.cc[j]
                for r in range(nr):
                    g[j, r] = p_coefficient(kap[j, r], cj, vel[r], gw[j, r], gs[j, r])
            # the vehicles' effective loads, each column its own constants
            for k in range(nv):
                for r in range(nr):
                    x, xd, xdd = u[nb + k, r], ud[nb + k, r], udd[nb + k, r]
                    hm[k, r] = a[0, r] * x + a[2, r] * xd + a[3, r] * xdd
                    hc[k, r] = a[1, r] * x + a[4, r] * xd + a[5, r] * xdd
            vehicle_load_cols(s, hm, hc, 0, rv)
            # the contacts: dashpot history, the road's load (k r + c v r'), the known load
            for j in range(nc):
                kc, cc, wc = s.kc[j], s.cc[j], s.wc[j]
                for r in range(nr):
                    delta[r] = damper_history(attached(s.att, j, hc, 0, r),
                                              dsum[j, r] if on[j] else 0.0)
                    q = which[lo + r]
                    road[r] = road_load(kc, cc, vel[r], rr[m, j, q], rp[m, j, q])
                vehicle_contact_cols(s, j, rv, road, delta)
                for r in range(nr):
                    load[j, r] = known_contact_load(wc, cc, road[r], delta[r]) if on[j] else 0.0
            # yv = A_vv^-1 rv, h_j = kappa_j a_j^T yv
            for k in range(nv):
                for r in range(nr):
                    acc = 0.0
                    for q in range(nv):
                        acc += avv[r, k, q] * rv[q, r]
                    yv[k, r] = acc
            for j in range(nc):
                for r in range(nr):
                    h[j, r] = kap[j, r] * attached(s.att, j, yv, 0, r)
            # g += P Y load + P Y h; g = S^-1 g; the contact forces h - (I - D) g
            add_py_stack(py, load, g)
            add_py_stack(py, h, g)
            solve_stack(sinv, g, gw)
            for j in range(nc):
                for r in range(nr):
                    f = contact_force(h[j, r], dm[r], g, j, r)
                    h[j, r] = f
                    if on[j]:
                        load[j, r] += f
        # pass B: u_new = y0 + sum_j (Phi^T N_j / d) (load_j + f_j), then Newmark's update
        for i in range(nb):
            for j in range(nc):
                if on[j]:
                    w = nwm[j, i]
                    for r in range(nr):
                        rb[i, r] += w * inv_d[i, r] * load[j, r]
            for r in range(nr):
                x_new = rb[i, r]
                acc_new = a[0, r] * (x_new - u[i, r]) - a[2, r] * ud[i, r] - a[3, r] * udd[i, r]
                ud[i, r] = ud[i, r] + a[6, r] * udd[i, r] + a[7, r] * acc_new
                udd[i, r] = acc_new
                u[i, r] = x_new
        if not one:
            # the vehicles: yv + Z g, then Newmark's update
            for k in range(nv):
                for r in range(nr):
                    acc = yv[k, r]
                    for j in range(nc):
                        acc += zz[r, k, j] * g[j, r]
                    x_new = acc
                    row = nb + k
                    acc_new = (a[0, r] * (x_new - u[row, r]) - a[2, r] * ud[row, r]
                               - a[3, r] * udd[row, r])
                    ud[row, r] = ud[row, r] + a[6, r] * udd[row, r] + a[7, r] * acc_new
                    udd[row, r] = acc_new
                    u[row, r] = x_new
        b = m % BLOCK
        for k in range(nk):
            for r in range(nr):
                buf_a[b, k, r] = udd[nb + body[k], r]
                buf_u[b, k, r] = u[nb + body[k], r]
        if b == BLOCK - 1 or m == nt - 1:
            _flush(buf_a, out_acc, lo, m - b, b + 1)
            _flush(buf_u, out_disp, lo, m - b, b + 1)
    if nt == 1:
        _flush(buf_a, out_acc, lo, 0, 1)
        _flush(buf_u, out_disp, lo, 0, 1)
    for r in range(nr):  # the state reached (the last step's, for checks)
        for i in range(ntot):
            u0[lo + r, i] = u[i, r]


@njit(cache=True, parallel=True)
def integrate_passes(s, phi, dvec, cmod, coefs, vels, kappas, avvs, zs, dmats, rr, rp, which,
                     u0, ud0, udd0, body, out_acc, out_disp, n_split):
    """Step every pass (column) over the shared spatial grid of ``s`` (a `StepMatrices` of
    the convoy; its element and shape-function tables are every pass's). ``phi`` (n_dof,
    n_modes) the modes kept; per pass: ``dvec``, ``cmod`` (n_modes, n) the modes' diagonal
    effective stiffness and damping, ``coefs`` (n, 8) Newmark's constants, ``vels`` (n,)
    speeds, ``kappas`` (n, nc), ``avvs`` (n, nv, nv), ``zs`` (n, nv, nc), ``dmats`` (n, nc,
    nc); ``rr``, ``rp`` (nt, nc, n_roads: step-major) the roads and their slopes under the
    contacts, ``which`` (n,) each pass's road among them; ``u0``,
    ``ud0``, ``udd0`` (n, n_modes + nv) the initial states (bridge rows modal), u0 left
    holding the last. Body accelerations and displacements into ``out_acc``, ``out_disp``
    (n, n_vehicles, nt; no time axis: not recorded). ``n_split`` chunks over the cores."""
    total = vels.size
    for c in prange(n_split):
        lo = c * total // n_split
        hi = (c + 1) * total // n_split
        if hi > lo:
            _chunk(lo, hi, s, phi, dvec, cmod, coefs, vels, kappas, avvs, zs, dmats, rr, rp,
                   which, u0, ud0, udd0, body, out_acc, out_disp)


@njit(cache=True, parallel=True)
def integrate_passes_own(coefs, chol, mband, cband, edofs, elem, nw, ns, nss, mv, cv, avv, att,
                         z, dmat, kc, cc, wc, vel, acc, phi, dvec, cmod, rr, rp, u0, ud0, udd0,
                         body, out_acc, out_disp, n_split):
    """Passes each of its own contacts (traffic: other vehicles, each pass its own, at their
    own speeds): pass c's `StepMatrices` are row c of each stacked table (``elem`` (n, nc,
    nt), ``nw`` (n, nc, nt, 4), ``mv`` (n, nv, nv), ``kc`` (n, nc), ``vel`` (n, nc, nt),
    ...; contacts and DOFs beyond a pass's own are padding: off the bridge, no stiffness,
    no mass, no load), sharing the bridge's ``edofs`` and modes ``phi``; ``dvec``, ``cmod``
    (n_modes, n) its modes' effective stiffness and damping; ``rr``, ``rp`` (n, nc, nt) the
    roads under its contacts; ``u0``, ... (n, n_modes + nv) its initial state. Each pass
    is the modal kernel's single run (`march`) on its own tables: `simulate` of that pass
    to round-off. Threads over the passes (``n_split`` chunks)."""
    total = coefs.shape[0]
    none_m = np.zeros((0, 0))
    none_v = np.zeros((3, 0, 0))
    none_c = np.zeros((6, 0, 0))
    for k in prange(n_split):
        lo = k * total // n_split
        hi = (k + 1) * total // n_split
        for c in range(lo, hi):
            s = StepMatrices(coefs[c], chol, mband, cband, edofs, elem[c], nw[c], ns[c],
                             nss[c], mv[c], cv[c], avv[c], att[c], z[c], dmat[c], kc[c], cc[c],
                             wc[c], vel[c], acc[c])
            march(c, c + 1, s, phi, dvec[:, c:c + 1], cmod[:, c:c + 1], rr, rp, u0, ud0, udd0,
                  body, out_acc, out_disp, none_m, none_v, none_c, 0, elem.shape[2])
