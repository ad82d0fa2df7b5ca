"""The step loop of one run (one road), compiled with numba.

The algebra of a step is described in `driveby.solver._steps`; the road-independent
part of it (`coupling`) is shared with the batch kernel. This
loop builds the right-hand side of one state vector, solves, updates Newmark's state and
records every DOF and the contact quantities.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._cache import drop_stale
from ._steps import (
    attached,
    band_matvec,
    chol_solve,
    contact_force,
    contact_kappa,
    contact_kinematics,
    coupling,
    damper_history,
    dimensions,
    known_contact_load,
    lu_solve_cols,
    road_load,
    tyre_force,
    vehicle_load_cols,
    vehicle_side_load,
)

drop_stale(__file__, ("_steps",))  # its helpers are compiled into this module

__all__ = ["integrate"]


@njit(cache=True)
def _contact_outputs(m, nb, u, ud, udd, s, rr, rp, rpp, out_uc, out_vc, out_ac, out_f):
    """Contact displacement, velocity, acceleration and force at step m."""
    nc = s.kc.size
    nv = s.att.shape[1]
    for j in range(nc):
        v = s.vel[j, m]
        a = s.acc[j, m]
        w = 0.0
        wd = 0.0
        wdd = 0.0
        sl = 0.0
        sld = 0.0
        cu = 0.0
        e = s.elem[j, m]
        if e >= 0:
            for q in range(4):
                d = s.edofs[e, q]
                if d >= 0:
                    w += s.nw[j, m, q] * u[d]
                    wd += s.nw[j, m, q] * ud[d]
                    wdd += s.nw[j, m, q] * udd[d]
                    sl += s.ns[j, m, q] * u[d]
                    sld += s.ns[j, m, q] * ud[d]
                    cu += s.nss[j, m, q] * u[d]
        uc, vc, ac = contact_kinematics(w, wd, wdd, sl, sld, cu, rr[j, m], rp[j, m],
                                        rpp[j, m], v, a)
        qa = 0.0
        qad = 0.0
        for k in range(nv):
            qa += s.att[j, k] * u[nb + k]
            qad += s.att[j, k] * ud[nb + k]
        out_uc[j, m] = uc
        out_vc[j, m] = vc
        out_ac[j, m] = ac
        out_f[j, m] = tyre_force(s.wc[j], s.kc[j], s.cc[j], qa - uc, qad - vc)


@njit(cache=True)
def _record(m, keep_bridge, nb, u, ud, udd, out_ub, out_vb, out_ab, out_q, out_qd, out_qdd):
    if keep_bridge:
        for i in range(nb):
            out_ub[m, i] = u[i]
            out_ab[m, i] = udd[i]
        if out_vb.shape[0] > m:  # velocities only where they are kept (a damped bridge)
            for i in range(nb):
                out_vb[m, i] = ud[i]
    for k in range(out_q.shape[1]):
        out_q[m, k] = u[nb + k]
        out_qd[m, k] = ud[nb + k]
        out_qdd[m, k] = udd[nb + k]


@njit(cache=True)
def integrate(s, rr, rp, rpp, u, ud, udd,
              out_ub, out_vb, out_ab, out_q, out_qd, out_qdd, out_uc, out_vc, out_ac, out_f,
              first, last):
    """March Newmark from step ``first`` to step ``last`` - 1; ``u, ud, udd`` hold the state
    at step ``first`` (the initial state for 0) and are left holding step ``last`` - 1, so
    that a run can be integrated in consecutive pieces (first = the previous last - 1).

    ``s`` is a ``StepMatrices``; ``rr, rp, rpp`` (n_contacts, nt) the road's elevation,
    slope and curvature under the contacts. ``out_ub``, ``out_vb`` and ``out_ab`` may have
    zero rows (bridge history not stored; ``out_vb`` is kept for a damped bridge only).
    Step 0 is recorded when ``first`` is 0.
    """
    a0, a1, a2, a3, a4, a5, a6, a7 = s.coef  # Newmark's constants (Newmark.constants)
    nt, nb, nc, nv = dimensions(s)
    ntot = nb + nv
    keep_bridge = out_ub.shape[0] == nt
    kappa = contact_kappa(s)
    hm = np.zeros(ntot)
    hc = np.zeros(ntot)
    rb = np.zeros(nb)
    rv = np.zeros(nv)
    y0 = np.zeros(nb)
    yv = np.zeros(nv)
    phi = np.zeros(nb)
    ymat = np.zeros((nc, nb))
    h = np.zeros(nc)
    pj = np.zeros((nc, 4))
    py = np.zeros((nc, nc))
    smat = np.zeros((nc, nc))
    piv = np.zeros(nc, dtype=np.int64)
    g = np.zeros((nc, 1))
    xnew = np.zeros(ntot)
    on = np.zeros(nc, dtype=np.bool_)
    damped_bridge = np.any(s.cband != 0.0)
    hm2, hc2 = hm.reshape((ntot, 1)), hc.reshape((ntot, 1))  # views as one column
    rv2, yv2 = rv.reshape((nv, 1)), yv.reshape((nv, 1))

    if first == 0:
        _record(0, keep_bridge, nb, u, ud, udd, out_ub, out_vb, out_ab, out_q, out_qd, out_qdd)
        _contact_outputs(0, nb, u, ud, udd, s, rr, rp, rpp, out_uc, out_vc, out_ac, out_f)
    for n in range(first, min(last, nt) - 1):
        m = n + 1
        coupling(s, m, kappa, on, phi, ymat, pj, py, smat, piv)
        for i in range(ntot):
            hm[i] = a0 * u[i] + a2 * ud[i] + a3 * udd[i]
            hc[i] = a1 * u[i] + a4 * ud[i] + a5 * udd[i]
        # ---- right-hand side: inertia and damping history, loads (Eq. 4 RHS)
        rb[:] = 0.0
        band_matvec(s.mband, hm[:nb], rb)
        if damped_bridge:
            band_matvec(s.cband, hc[:nb], rb)
        vehicle_load_cols(s, hm2, hc2, nb, rv2)
        for j in range(nc):
            e = s.elem[j, m]
            bridge = 0.0  # N_j^T hc_b
            if on[j]:
                for q in range(4):
                    d = s.edofs[e, q]
                    if d >= 0:
                        bridge += s.nw[j, m, q] * hc[d]
            delta = damper_history(attached(s.att, j, hc2, nb, 0), bridge)
            road = road_load(s.kc[j], s.cc[j], s.vel[j, m], rr[j, m], rp[j, m])
            for k in range(nv):
                rv[k] += vehicle_side_load(s.att[j, k], s.cc[j], road, delta)
            if on[j]:
                fb = known_contact_load(s.wc[j], s.cc[j], road, delta)
                for q in range(4):
                    d = s.edofs[e, q]
                    if d >= 0:
                        rb[d] += s.nw[j, m, q] * fb
        # ---- condensation of the vehicle DOFs and low-rank update of the bridge
        chol_solve(s.chol, rb, y0)
        for k in range(nv):
            acc = 0.0
            for l in range(nv):
                acc += s.avv_inv[k, l] * rv[l]
            yv[k] = acc
        for j in range(nc):
            h[j] = kappa[j] * attached(s.att, j, yv2, 0, 0)
        for j in range(nc):
            acc = 0.0
            if on[j]:
                e = s.elem[j, m]
                for q in range(4):
                    d = s.edofs[e, q]
                    if d >= 0:
                        acc += pj[j, q] * y0[d]
            for l in range(nc):
                acc += py[j, l] * h[l]  # py[j, l] = 0 unless both are on the bridge
            g[j, 0] = acc
        lu_solve_cols(smat, piv, g)
        for j in range(nc):
            h[j] = contact_force(h[j], s.dmat, g, j, 0)  # h now holds f
        for i in range(nb):
            acc = y0[i]
            for j in range(nc):
                if on[j]:
                    acc += ymat[j, i] * h[j]
            xnew[i] = acc
        for k in range(nv):
            acc = yv[k]
            for j in range(nc):
                acc += s.z[k, j] * g[j, 0]
            xnew[nb + k] = acc
        # ---- Newmark update
        for i in range(ntot):
            acc_new = a0 * (xnew[i] - u[i]) - a2 * ud[i] - a3 * udd[i]
            ud[i] = ud[i] + a6 * udd[i] + a7 * acc_new
            udd[i] = acc_new
            u[i] = xnew[i]
        _record(m, keep_bridge, nb, u, ud, udd, out_ub, out_vb, out_ab, out_q, out_qd, out_qdd)
        _contact_outputs(m, nb, u, ud, udd, s, rr, rp, rpp, out_uc, out_vc, out_ac, out_f)
