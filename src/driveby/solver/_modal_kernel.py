"""The batch step loop in the bridge's modal coordinates (full basis: exact), compiled.

With Phi the bridge's modes of (A_b, M_b) — A_b = K_b + a0 M_b + a1 C_b, Phi^T M_b Phi = I,
Phi^T A_b Phi = diag(d) — and a classical bridge damping (Phi^T C_b Phi = diag(c)), the
bridge DOFs u_b = Phi q turn the step's banded solve and banded products into
diagonal ones, and each contact's 4-DOF shape vector N_j into the dense row Phi^T N_j.
Newmark's update is linear, so it commutes with the change of coordinates: the step is
that of ``_batch_kernel`` (same algebra, `driveby.solver._steps`), in other coordinates,
and the vehicles' histories agree with it to round-off. By default all modes are kept
(exact); a batch may keep only the lowest (``phi`` with fewer columns: a modal
truncation, `simulate_batch`'s ``bridge_modes``). Two extensions of the batch: each
realization (column) may have its own modal stiffness and damping (``dvec``, ``cmod``
(n_modes, n_columns): bridges whose stiffness differs by a uniform factor share their
modes, `simulate_batch`'s ``stiffness_factors``), and then its own coupling matrix S per
step (a few flops a mode and contact pair). Per realization and step the bridge costs
~15 flops a mode (plus 3 a mode and contact) instead of ~30 a DOF, with no sequential
triangular sweeps, and each mode's state is read twice and written once (two passes over
the modes instead of ten: the working set of a chunk of realizations stays in the
cache).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._cache import drop_stale
from ._steps import (
    add_py_cols,
    add_py_stack,
    contact_forces_cols,
    contact_forces_solved,
    contact_inputs_cols,
    contact_kappa,
    coupling_entry,
    coupling_matrix,
    dimensions,
    effective_cols,
    invert_cols,
    known_contact_load,
    newmark_update_cols,
    p_coefficient,
    record_cols,
    solve_stack,
    state_cols,
    vehicle_contact_cols,
    vehicle_displacement_cols,
    vehicle_load_cols,
    vehicle_solve_cols,
    work_cols,
)

drop_stale(__file__, ("_steps",))  # its helpers are compiled into this module

__all__ = ["integrate_modal", "integrate_modal_serial", "march", "replay_rates"]

#: LLVM's fast-math flags of the step: sums reassociated (the mode passes vectorise) and
#: multiply-adds fused, measured 1.2x on a Case 1 run; not "nnan"/"ninf", which would let
#: the compiler assume that an overflow cannot happen (`check_finite` must see it).
FAST = {"reassoc", "contract", "nsz", "arcp"}


@njit(cache=True, inline="always")
def _modal_rows(s, phi, m, kappa, on, nwm, pjm):
    """The rows Phi^T N_j (``nwm``) and P_j Phi (``pjm``) of the contacts on the bridge at
    step m (each one pass over the modes), and which contacts are on it (``on``)."""
    nc = kappa.size
    nb = phi.shape[1]
    for j in range(nc):
        e = s.elem[j, m]
        on[j] = e >= 0
        if on[j]:
            # the element's four DOFs, a restrained one as row 0 with weight 0
            d0, d1, d2, d3 = s.edofs[e, 0], s.edofs[e, 1], s.edofs[e, 2], s.edofs[e, 3]
            w0 = s.nw[j, m, 0] if d0 >= 0 else 0.0
            w1 = s.nw[j, m, 1] if d1 >= 0 else 0.0
            w2 = s.nw[j, m, 2] if d2 >= 0 else 0.0
            w3 = s.nw[j, m, 3] if d3 >= 0 else 0.0
            kj, cj, vj = kappa[j], s.cc[j], s.vel[j, m]
            p0 = p_coefficient(kj, cj, vj, w0, s.ns[j, m, 0]) if d0 >= 0 else 0.0
            p1 = p_coefficient(kj, cj, vj, w1, s.ns[j, m, 1]) if d1 >= 0 else 0.0
            p2 = p_coefficient(kj, cj, vj, w2, s.ns[j, m, 2]) if d2 >= 0 else 0.0
            p3 = p_coefficient(kj, cj, vj, w3, s.ns[j, m, 3]) if d3 >= 0 else 0.0
            r0, r1, r2, r3 = phi[max(d0, 0)], phi[max(d1, 0)], phi[max(d2, 0)], phi[max(d3, 0)]
            for i in range(nb):
                nwm[j, i] = w0 * r0[i] + w1 * r1[i] + w2 * r2[i] + w3 * r3[i]
                pjm[j, i] = p0 * r0[i] + p1 * r1[i] + p2 * r2[i] + p3 * r3[i]


@njit(cache=True, inline="always")
def _modal_coupling(s, on, nwm, pjm, inv_d, py, smat, piv):
    """``_steps.coupling`` in modal coordinates from the rows of `_modal_rows`:
    P Y = P_j Phi diag(1/d) Phi^T N_l and the LU factors of S, for one column's 1/d."""
    nc = on.size
    nb = inv_d.size
    for j in range(nc):
        for l in range(nc):
            acc = 0.0
            if on[j] and on[l]:
                for i in range(nb):
                    acc += pjm[j, i] * nwm[l, i] * inv_d[i]
            py[j, l] = acc
    coupling_matrix(s, on, py, smat, piv)


@njit(cache=True, inline="always")
def _coupling_cols(s, on, nwm, pjm, inv_d, pyc, sinv):
    """`_modal_coupling` for columns of their own modal stiffness (``inv_d`` (nb, nr)),
    vectorised over the columns: (P Y)_r into ``pyc`` (nc, nc, nr) and S_r^-1 into
    ``sinv`` (nc, nc, nr), S_r = I + (P Y)_r (I - D) (closed form for one or two
    contacts, LU with partial pivoting for more)."""
    nc, nb = nwm.shape
    nr = inv_d.shape[1]
    for j in range(nc):
        for l in range(nc):
            for r in range(nr):
                pyc[j, l, r] = 0.0
            if on[j] and on[l]:
                for i in range(nb):
                    w = pjm[j, i] * nwm[l, i]
                    for r in range(nr):
                        pyc[j, l, r] += w * inv_d[i, r]
    for j in range(nc):  # S into sinv, as `coupling_matrix` forms it
        for l in range(nc):
            for r in range(nr):
                sinv[j, l, r] = coupling_entry(pyc[j, :, r], s.dmat, on, j, l)
    invert_cols(sinv)


@njit(cache=True, inline="always")
def _record_state(out_modal, out_vehicle, m, u, ud, udd, nb):
    """Realization 0's state at step m: its bridge's modal displacements into
    ``out_modal`` (nt, nb) (the rates follow from them: `replay_rates`) and its vehicles'
    u, u', u'' into ``out_vehicle`` (3, nt, n_vehicle_dof); nothing when they have no time
    axis."""
    if out_modal.shape[0] > m:
        for i in range(nb):
            out_modal[m, i] = u[i, 0]
    if out_vehicle.shape[1] > m:
        for i in range(out_vehicle.shape[2]):
            out_vehicle[0, m, i] = u[nb + i, 0]
            out_vehicle[1, m, i] = ud[nb + i, 0]
            out_vehicle[2, m, i] = udd[nb + i, 0]


@njit(cache=True, fastmath=FAST)
def replay_rates(coef, modal, ud0, udd0, out_ud, out_udd):
    """The modal velocities and accelerations (nt, nb) of a recorded run from its modal
    displacements ``modal`` and the rates at step 0: Newmark's update of `_pass_b_one`,
    the same operations under the same flags (the run's numbers to round-off)."""
    a0, a2, a3, a6, a7 = coef[0], coef[2], coef[3], coef[6], coef[7]
    nt, nb = modal.shape
    for i in range(nb):
        out_ud[0, i] = ud0[i]
        out_udd[0, i] = udd0[i]
    for m in range(1, nt):
        for i in range(nb):
            acc_new = (a0 * (modal[m, i] - modal[m - 1, i]) - a2 * out_ud[m - 1, i]
                       - a3 * out_udd[m - 1, i])
            out_ud[m, i] = out_ud[m - 1, i] + a6 * out_udd[m - 1, i] + a7 * acc_new
            out_udd[m, i] = acc_new


@njit(cache=True, inline="always")
def _record_contacts(out_contact, s, phi, m, u, ud, udd):
    """The bridge under each contact at step m, for realization 0: deflection, its rate and
    acceleration, slope, slope rate and curvature (``out_contact`` (6, n_contacts, nt);
    nothing when it has no time axis), from the modal state (the element's four DOFs by
    Phi)."""
    if out_contact.shape[2] <= m:
        return
    nb = phi.shape[1]
    for j in range(s.kc.size):
        w = wd = wdd = sl = sld = cu = 0.0
        e = s.elem[j, m]
        if e >= 0:
            for q in range(4):
                d = s.edofs[e, q]
                if d >= 0:
                    x = xd = xdd = 0.0
                    for i in range(nb):
                        p = phi[d, i]
                        x += p * u[i, 0]
                        xd += p * ud[i, 0]
                        xdd += p * udd[i, 0]
                    nw, ns, nss = s.nw[j, m, q], s.ns[j, m, q], s.nss[j, m, q]
                    w += nw * x
                    wd += nw * xd
                    wdd += nw * xdd
                    sl += ns * x
                    sld += ns * xd
                    cu += nss * x
        out_contact[0, j, m] = w
        out_contact[1, j, m] = wd
        out_contact[2, j, m] = wdd
        out_contact[3, j, m] = sl
        out_contact[4, j, m] = sld
        out_contact[5, j, m] = cu


@njit(cache=True, inline="always")
def _pass_a_one(coef, u, ud, udd, cmod, inv_d, on, nwm, pjm, hcb, rb, dsum, g):
    """Pass A of `march` for one realization: the modes' effective loads y0 = rb, then
    N_j^T hc and P_j y0."""
    a0, a1, a2, a3, a4, a5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    nb = inv_d.size
    for i in range(nb):
        x, xd, xdd = u[i, 0], ud[i, 0], udd[i, 0]
        hc_i = a1 * x + a4 * xd + a5 * xdd
        hcb[i] = hc_i
        rb[i, 0] = (a0 * x + a2 * xd + a3 * xdd + cmod[i] * hc_i) * inv_d[i]
    for j in range(on.size):
        if on[j]:
            acc_d = 0.0
            acc_g = 0.0
            for i in range(nb):
                acc_d += nwm[j, i] * hcb[i]
                acc_g += pjm[j, i] * rb[i, 0]
            dsum[j, 0] = acc_d
            g[j, 0] = acc_g


@njit(cache=True, inline="always")
def _pass_b_one(coef, u, ud, udd, inv_d, on, nwm, load, rb):
    """Pass B of `march` for one realization: the contacts' loads through A_b^-1, then
    Newmark's update of the modes (the operations of `replay_rates`)."""
    a0, a2, a3, a6, a7 = coef[0], coef[2], coef[3], coef[6], coef[7]
    nb = inv_d.size
    for j in range(on.size):
        if on[j]:
            f = load[j, 0]
            for i in range(nb):
                rb[i, 0] += nwm[j, i] * inv_d[i] * f
    for i in range(nb):
        x_new = rb[i, 0]
        acc_new = a0 * (x_new - u[i, 0]) - a2 * ud[i, 0] - a3 * udd[i, 0]
        ud[i, 0] = ud[i, 0] + a6 * udd[i, 0] + a7 * acc_new
        udd[i, 0] = acc_new
        u[i, 0] = x_new


@njit(cache=True, fastmath=FAST)
def march(lo, hi, s, phi, dvec, cmod, rr, rp, u0, ud0, udd0, body, out_acc, out_disp,
          out_modal, out_vehicle, out_contact, first, last):
    """Realizations lo..hi-1 of ``integrate_modal`` from step ``first`` to ``last`` - 1 on
    the calling thread (`integrate_modal_serial`'s arguments)."""
    # The step of ``_batch_kernel`` with the bridge diagonal, arranged so that each mode's
    # row is read twice a step and written once (the bridge is most of the state):
    #   pass A, mode by mode: y0 = (h_m + c h_c) / d and its sums under the contacts,
    #     N_j^T hc (the bridge's part of the dashpot term) and P_j y0;
    #   the contacts and vehicles (small);
    #   pass B, mode by mode: u_new = y0 + sum_j (Phi^T N_j / d) (f_road,j + f_j) — the
    #     contact loads of the right-hand side and the coupling forces together, since
    #     A^-1 N_j f enters both the same way — then Newmark's update of the mode.
    nt, _, nc, nv = dimensions(s)
    nb = phi.shape[1]  # the modes kept (all: exact; fewer: a truncation)
    nr = hi - lo
    coef = s.coef
    a0, a1, a2, a3, a4, a5, a6, a7 = (coef[0], coef[1], coef[2], coef[3], coef[4], coef[5],
                                      coef[6], coef[7])
    kappa = contact_kappa(s)
    u, ud, udd = state_cols(lo, hi, u0, ud0, udd0)
    hm, hc, rb, rv, yv, h, g, delta, road, _, _, _, on = work_cols(nb, nv, nc, nr)
    load = np.zeros((nc, nr))  # the contacts' loads on the bridge, then load + force
    dsum = np.zeros((nc, nr))  # N_j^T hc of the bridge
    hci = np.empty(nr)
    hcb = np.empty(nb)  # the bridge's damping history of one realization
    nwm = np.zeros((nc, nb))
    pjm = np.zeros((nc, nb))
    # dvec, cmod (nb, 1): shared by every column; (nb, n_columns): each column its own
    # (then each its own S: st = 1)
    st = 1 if dvec.shape[1] > 1 else 0
    cols = np.arange(lo, hi) if st else np.zeros(1, dtype=np.int64)
    inv_d = np.empty((nb, cols.size))  # the chunk's columns, (nb, 1) when shared
    cm = np.empty((nb, cols.size))
    for k in range(cols.size):
        for i in range(nb):
            inv_d[i, k] = 1.0 / dvec[i, cols[k]]
            cm[i, k] = cmod[i, cols[k]]
    py = np.zeros((nc, nc))  # shared: one P Y and S for every column
    smat = np.zeros((nc, nc))
    piv = np.zeros(nc, dtype=np.int64)
    pyc = np.zeros((nc, nc, nr * st))  # each column its own: (P Y)_r and S_r^-1
    sinv = np.zeros((nc, nc, nr * st))
    gw = np.zeros((nc, nr))
    inv_d1 = inv_d[:, 0].copy()  # one column's (the pass over the modes of `_pass_a_one`)
    cm1 = cm[:, 0].copy()
    if first == 0:
        record_cols(out_acc, out_disp, lo, 0, u, udd, nb, body)
        _record_state(out_modal, out_vehicle, 0, u, ud, udd, nb)
        _record_contacts(out_contact, s, phi, 0, u, ud, udd)
    for n in range(first, min(last, nt) - 1):
        m = n + 1
        _modal_rows(s, phi, m, kappa, on, nwm, pjm)
        if st == 0:
            _modal_coupling(s, on, nwm, pjm, inv_d1, py, smat, piv)
        else:
            _coupling_cols(s, on, nwm, pjm, inv_d, pyc, sinv)
        for j in range(nc):
            for r in range(nr):
                dsum[j, r] = 0.0
                g[j, r] = 0.0
        if nr == 1:  # one realization: loops over the modes alone (vectorised)
            _pass_a_one(coef, u, ud, udd, cm1, inv_d1, on, nwm, pjm, hcb, rb, dsum, g)
        else:
            for i in range(nb):  # pass A: M_b = I, C_b = diag(cmod), A_b = diag(dvec)
                if st == 0:
                    c = cm[i, 0]
                    di = inv_d[i, 0]
                    for r in range(nr):
                        x, xd, xdd = u[i, r], ud[i, r], udd[i, r]
                        hc_ir = a1 * x + a4 * xd + a5 * xdd
                        hci[r] = hc_ir
                        rb[i, r] = (a0 * x + a2 * xd + a3 * xdd + c * hc_ir) * di
                else:  # each column its own modal stiffness and damping
                    for r in range(nr):
                        x, xd, xdd = u[i, r], ud[i, r], udd[i, r]
                        hc_ir = a1 * x + a4 * xd + a5 * xdd
                        hci[r] = hc_ir
                        rb[i, r] = (a0 * x + a2 * xd + a3 * xdd + cm[i, r] * hc_ir) * inv_d[i, r]
                for j in range(nc):
                    if on[j]:
                        w = nwm[j, i]
                        p = pjm[j, i]
                        for r in range(nr):
                            dsum[j, r] += w * hci[r]
                            g[j, r] += p * rb[i, r]
        effective_cols(coef, u, ud, udd, hm, hc, nb)  # the vehicles' rows
        vehicle_load_cols(s, hm, hc, nb, rv)
        for j in range(nc):
            contact_inputs_cols(s, j, m, lo, rr, rp, hc, nb, dsum[j], delta, road)
            vehicle_contact_cols(s, j, rv, road, delta)
            for r in range(nr):
                load[j, r] = known_contact_load(s.wc[j], s.cc[j], road[r],
                                                delta[r]) if on[j] else 0.0
        vehicle_solve_cols(s, kappa, rv, yv, h)
        if st == 0:
            add_py_cols(py, load, g)  # g = P y0 + P Y load (py is zero off the bridge)
            add_py_cols(py, h, g)
            contact_forces_cols(s, smat, piv, g, h)
        else:
            add_py_stack(pyc, load, g)
            add_py_stack(pyc, h, g)
            solve_stack(sinv, g, gw)
            contact_forces_solved(s, g, h)
        for j in range(nc):
            if on[j]:
                for r in range(nr):
                    load[j, r] += h[j, r]
        if nr == 1:
            _pass_b_one(coef, u, ud, udd, inv_d1, on, nwm, load, rb)
        else:
            for i in range(nb):  # pass B
                for j in range(nc):
                    if on[j]:
                        if st == 0:
                            y = nwm[j, i] * inv_d[i, 0]
                            for r in range(nr):
                                rb[i, r] += y * load[j, r]
                        else:
                            w = nwm[j, i]
                            for r in range(nr):
                                rb[i, r] += w * inv_d[i, r] * load[j, r]
                for r in range(nr):  # newmark_update_cols' formula, fused into the pass (a
                    # helper on row views measured 1.5-2.3x slower for one realization a thread)
                    x_new = rb[i, r]
                    acc_new = a0 * (x_new - u[i, r]) - a2 * ud[i, r] - a3 * udd[i, r]
                    ud[i, r] = ud[i, r] + a6 * udd[i, r] + a7 * acc_new
                    udd[i, r] = acc_new
                    u[i, r] = x_new
        vehicle_displacement_cols(s, yv, g, hm, nb)
        newmark_update_cols(coef, hm, u, ud, udd, nb)
        record_cols(out_acc, out_disp, lo, m, u, udd, nb, body)
        _record_state(out_modal, out_vehicle, m, u, ud, udd, nb)
        _record_contacts(out_contact, s, phi, m, u, ud, udd)
    for r in range(nr):  # the state reached, for a run integrated in pieces
        for i in range(u.shape[0]):
            u0[lo + r, i] = u[i, r]
            ud0[lo + r, i] = ud[i, r]
            udd0[lo + r, i] = udd[i, r]


@njit(cache=True, parallel=True)
def integrate_modal(s, phi, dvec, cmod, rr, rp, u0, ud0, udd0, body, out_acc, out_disp,
                    n_split):
    """``_batch_kernel.integrate_batch`` in modal coordinates: ``phi`` (n_bridge_dof,
    n_modes) the modes kept (columns), ``dvec`` diag(Phi^T A_b Phi) and ``cmod``
    diag(Phi^T C_b Phi), each (n_modes, 1) for every realization or (n_modes,
    n_realizations) one column each; the bridge rows of ``u0, ud0, udd0`` are modal
    coordinates (n_modes of them)."""
    total = rr.shape[0]
    for c in prange(n_split):
        lo = c * total // n_split
        hi = (c + 1) * total // n_split
        if hi > lo:
            march(lo, hi, s, phi, dvec, cmod, rr, rp, u0, ud0, udd0, body, out_acc, out_disp,
                   np.zeros((0, 0)), np.zeros((3, 0, 0)), np.zeros((6, 0, 0)), 0, rr.shape[2])


@njit(cache=True)
def integrate_modal_serial(s, phi, dvec, cmod, rr, rp, u0, ud0, udd0, body, out_acc,
                           out_disp, out_modal, out_vehicle, out_contact, first, last):
    """``integrate_modal`` on the calling thread only; ``out_modal`` (nt, n_bridge_dof),
    ``out_vehicle`` (3, nt, n_vehicle_dof) and ``out_contact`` (6, n_contacts, nt) take the
    first realization's modal displacements, vehicle states and the bridge under its
    contacts at every step (a single run), or have no time axis. Steps ``first`` to
    ``last`` - 1, from the state in u0, ud0, udd0 at step ``first``, which are left holding
    step ``last`` - 1 (a run in consecutive pieces: first = previous last - 1)."""
    march(0, rr.shape[0], s, phi, dvec, cmod, rr, rp, u0, ud0, udd0, body, out_acc,
           out_disp, out_modal, out_vehicle, out_contact, first, last)
