"""Compiled building blocks of the step loop, shared by the single and the batch kernel.

The coupled system of one Newmark step (Eq. 6 in effective form) is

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

Per step, what does not depend on the road (`coupling`: which contacts are on the
bridge, the columns Y_j = A_b^-1 N_j, the rows P_j x = kappa_j N_j^T x + c_j v N'_j^T x,
and the LU factors of S = I + P Y (I - D)) is computed once for every realization; the
right-hand sides and the update are the two thin loops of ``_kernel`` (one state vector)
and ``_batch_kernel`` (one column per realization). ``coef`` holds Newmark's a0..a7
(``Newmark.constants``); the arrays are those of ``StepMatrices``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "add_py_cols",
    "add_py_stack",
    "attached",
    "band_matvec",
    "band_matvec_cols",
    "chol_solve",
    "chol_solve_cols",
    "contact_column",
    "contact_force",
    "contact_forces_cols",
    "contact_forces_solved",
    "contact_inputs_cols",
    "contact_kappa",
    "contact_kinematics",
    "coupling",
    "coupling_entry",
    "coupling_matrix",
    "damper_history",
    "dimensions",
    "effective_cols",
    "invert_cols",
    "known_contact_load",
    "lu_factor",
    "lu_solve_cols",
    "newmark_update_cols",
    "p_coefficient",
    "record_cols",
    "released",
    "road_load",
    "solve_stack",
    "state_cols",
    "tyre_force",
    "vehicle_contact_cols",
    "vehicle_displacement_cols",
    "vehicle_load_cols",
    "vehicle_side_load",
    "vehicle_solve_cols",
    "work_cols",
]


@njit(cache=True, inline="always")
def band_matvec(band, x, out):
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


@njit(cache=True, inline="always")
def chol_solve(chol, b, out, first=0):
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
        out[i] = s * (1.0 / chol[0, i])  # the reciprocal off the sweep's dependency chain
    for i in range(n - 1, -1, -1):
        s = out[i]
        for d in range(1, p1):
            k = i + d
            if k >= n:
                break
            s -= chol[d, i] * out[k]
        out[i] = s * (1.0 / chol[0, i])


@njit(cache=True, inline="always")
def contact_column(chol, edofs, e, nwq, phi, out):
    """out = A_b^-1 N for a contact on element e with shape-function values nwq (4)."""
    phi[:] = 0.0
    first = phi.size
    for q in range(4):
        d = edofs[e, q]
        if d >= 0:
            phi[d] = nwq[q]
            first = min(first, d)
    chol_solve(chol, phi, out, first)


@njit(cache=True, inline="always")
def chol_solve_cols(chol, b, out):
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


@njit(cache=True, inline="always")
def band_matvec_cols(band, x, out):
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


@njit(cache=True, inline="always")
def lu_factor(a, piv):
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


@njit(cache=True, inline="always")
def lu_solve_cols(a, piv, b):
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


# ---- the step's algebra, each expression written once: every kernel (banded, batch, modal,
# passes) composes these in its own loops (scalars, so the loops' layouts stay the kernels')


@njit(cache=True, inline="always")
def p_coefficient(kappa, c, v, w, slope):
    """kappa_j w + c_j v w': row P_j of the coupling on one bridge coordinate, from N_j's
    value w and slope w' on it (a DOF's shape functions, a mode's Phi^T N_j and Phi^T N'_j,
    or those rows times a column Y), at contact speed v (m/s)."""
    return kappa * w + c * v * slope


@njit(cache=True, inline="always")
def attached(att, j, x, first, r):
    """a_j^T x_v: the attachment of contact j applied to column r of x, whose vehicle rows
    start at ``first``."""
    acc = 0.0
    for k in range(att.shape[1]):
        acc += att[j, k] * x[first + k, r]
    return acc


@njit(cache=True, inline="always")
def damper_history(vehicle_part, bridge_part):
    """delta_j = a_j^T hc_v - N_j^T hc_b: the tyre dashpot's Newmark history, from its
    vehicle part (`attached` to hc) and its bridge part (0 off the bridge)."""
    return vehicle_part - bridge_part


@njit(cache=True, inline="always")
def vehicle_side_load(att, c, road, delta):
    """a_jk (k_j r + c_j v r' + c_j delta_j): contact j's known load on vehicle DOF k
    (``road`` is `road_load`, ``delta`` `damper_history`)."""
    return att * (road + c * delta)


@njit(cache=True, inline="always")
def released(k, l, d):
    """(I - D)_kl from D_kl."""
    return (1.0 if k == l else 0.0) - d


@njit(cache=True, inline="always")
def coupling_entry(py_j, dmat, on, j, l):
    """S_jl of S = I + P Y (I - D), from row j of P Y (``py_j``, one column's); contacts off
    the bridge (``on`` False) contribute nothing."""
    acc = 1.0 if j == l else 0.0
    for k in range(on.size):
        if on[k]:
            acc += py_j[k] * released(k, l, dmat[k, l])
    return acc


@njit(cache=True, inline="always")
def contact_force(h_j, dmat, g, j, r):
    """f_j = h_j - ((I - D) g)_j of column r, g already S^-1 g."""
    acc = h_j
    for l in range(g.shape[0]):
        acc -= released(j, l, dmat[j, l]) * g[l, r]
    return acc


@njit(cache=True, inline="always")
def coupling(s, m, kappa, on, phi, ymat, pj, py, smat, piv):
    """The road-independent part of step m, for every realization at once.

    Sets ``on[j]`` (contact j on the bridge), ``ymat[j] = A_b^-1 N_j``, ``pj[j, q]`` (the
    coefficients of P_j on the element's 4 DOFs), ``py = P Y`` and the LU factors of
    S = I + P Y (I - D) in ``smat`` and ``piv``.
    """
    nc = kappa.size
    for j in range(nc):
        e = s.elem[j, m]
        on[j] = e >= 0
        for q in range(4):
            pj[j, q] = 0.0
        if on[j]:
            for q in range(4):
                if s.edofs[e, q] >= 0:
                    pj[j, q] = p_coefficient(kappa[j], s.cc[j], s.vel[j, m], s.nw[j, m, q],
                                            s.ns[j, m, q])
            contact_column(s.chol, s.edofs, e, s.nw[j, m], phi, ymat[j])
    for j in range(nc):
        for l in range(nc):
            py[j, l] = 0.0
        if on[j]:
            e = s.elem[j, m]
            for q in range(4):
                d = s.edofs[e, q]
                if d >= 0:
                    for l in range(nc):
                        if on[l]:
                            py[j, l] += pj[j, q] * ymat[l, d]
    coupling_matrix(s, on, py, smat, piv)


@njit(cache=True, inline="always")
def coupling_matrix(s, on, py, smat, piv):
    """The LU factors of S = I + P Y (I - D) (contacts off the bridge contribute nothing)."""
    nc = py.shape[0]
    for j in range(nc):
        for l in range(nc):
            smat[j, l] = coupling_entry(py[j], s.dmat, on, j, l)
    lu_factor(smat, piv)


@njit(cache=True, inline="always")
def invert_cols(sinv):
    """S_r^-1 in place of S_r for every column r of ``sinv`` (nc, nc, nr): closed forms
    for one and two contacts, LU with partial pivoting (`lu_factor`) for more."""
    nc, nr = sinv.shape[0], sinv.shape[2]
    if nc == 1:
        for r in range(nr):
            sinv[0, 0, r] = 1.0 / sinv[0, 0, r]
    elif nc == 2:
        for r in range(nr):
            a, b, c, d = sinv[0, 0, r], sinv[0, 1, r], sinv[1, 0, r], sinv[1, 1, r]
            inv_det = 1.0 / (a * d - b * c)
            sinv[0, 0, r] = d * inv_det
            sinv[0, 1, r] = -b * inv_det
            sinv[1, 0, r] = -c * inv_det
            sinv[1, 1, r] = a * inv_det
    else:
        smat = np.empty((nc, nc))
        piv = np.zeros(nc, dtype=np.int64)
        eye = np.empty((nc, nc))
        for r in range(nr):
            for j in range(nc):
                for l in range(nc):
                    smat[j, l] = sinv[j, l, r]
                    eye[j, l] = 1.0 if j == l else 0.0
            lu_factor(smat, piv)
            lu_solve_cols(smat, piv, eye)
            for j in range(nc):
                for l in range(nc):
                    sinv[j, l, r] = eye[j, l]


@njit(cache=True, inline="always")
def add_py_stack(pyc, h, g):
    """g[:, r] += (P Y)_r h[:, r] (``pyc`` (nc, nc, nr))."""
    nc = h.shape[0]
    for j in range(nc):
        for l in range(nc):
            for r in range(h.shape[1]):
                g[j, r] += pyc[j, l, r] * h[l, r]


@njit(cache=True, inline="always")
def solve_stack(sinv, g, work):
    """g[:, r] = S_r^-1 g[:, r] (``sinv`` (nc, nc, nr); ``work`` (nc, nr))."""
    nc = g.shape[0]
    for j in range(nc):
        for r in range(g.shape[1]):
            work[j, r] = 0.0
        for l in range(nc):
            for r in range(g.shape[1]):
                work[j, r] += sinv[j, l, r] * g[l, r]
    for j in range(nc):
        for r in range(g.shape[1]):
            g[j, r] = work[j, r]


@njit(cache=True, inline="always")
def dimensions(s):
    """(nt, n_bridge_dof, n_contacts, n_vehicle_dof) of a ``StepMatrices``."""
    return s.vel.shape[1], s.chol.shape[1], s.kc.size, s.mv.shape[0]


@njit(cache=True, inline="always")
def contact_kappa(s):
    """kappa_j = k_j + a1 c_j: each contact's effective stiffness in a Newmark step."""
    return s.kc + s.coef[1] * s.cc


# ---- the column (many-realization) pieces both batch kernels share: one column per
# realization, rows the DOFs (``nb`` bridge rows, physical or modal, then the vehicles')


@njit(cache=True, inline="always")
def state_cols(lo, hi, u0, ud0, udd0):
    """(u, u', u'') of realizations lo..hi-1 (rows of u0, ...) as (n_dof, n) columns."""
    nr = hi - lo
    ntot = u0.shape[1]
    u = np.empty((ntot, nr))
    ud = np.empty((ntot, nr))
    udd = np.empty((ntot, nr))
    for r in range(nr):
        for i in range(ntot):
            u[i, r] = u0[lo + r, i]
            ud[i, r] = ud0[lo + r, i]
            udd[i, r] = udd0[lo + r, i]
    return u, ud, udd


@njit(cache=True, inline="always")
def work_cols(nb, nv, nc, nr):
    """The work arrays of a column step shared by both batch kernels: hm, hc (n_dof, nr),
    rb (nb, nr), rv, yv (nv, nr), h, g (nc, nr), delta, road (nr,), and the coupling
    system's py, smat (nc, nc), piv (nc,) and on (nc,)."""
    return (np.empty((nb + nv, nr)), np.empty((nb + nv, nr)), np.empty((nb, nr)),
            np.empty((nv, nr)), np.empty((nv, nr)), np.empty((nc, nr)), np.empty((nc, nr)),
            np.empty(nr), np.empty(nr), np.zeros((nc, nc)), np.zeros((nc, nc)),
            np.zeros(nc, dtype=np.int64), np.zeros(nc, dtype=np.bool_))


@njit(cache=True, inline="always")
def record_cols(out_acc, out_disp, lo, m, u, udd, nb, body):
    """Body accelerations and displacements of step m into the outputs; an output with
    no time axis (shape (.., .., 0)) is not recorded."""
    nr = u.shape[1]
    for k in range(body.size):
        if out_acc.shape[2] > 0:
            for r in range(nr):
                out_acc[lo + r, k, m] = udd[nb + body[k], r]
        if out_disp.shape[2] > 0:
            for r in range(nr):
                out_disp[lo + r, k, m] = u[nb + body[k], r]


@njit(cache=True, inline="always")
def effective_cols(coef, u, ud, udd, hm, hc, first):
    """Newmark's effective-load terms hm = a0 u + a2 u' + a3 u'', hc = a1 u + a4 u' + a5 u''
    of rows ``first`` onwards."""
    a0, a1, a2, a3, a4, a5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    for i in range(first, u.shape[0]):
        for r in range(u.shape[1]):
            hm[i, r] = a0 * u[i, r] + a2 * ud[i, r] + a3 * udd[i, r]
            hc[i, r] = a1 * u[i, r] + a4 * ud[i, r] + a5 * udd[i, r]


@njit(cache=True, inline="always")
def vehicle_load_cols(s, hm, hc, first, rv):
    """rv = M_v hm_v + C_v hc_v: the vehicles' effective load before their contacts (their
    rows of hm and hc start at ``first``)."""
    nv = rv.shape[0]
    for k in range(nv):
        for r in range(rv.shape[1]):
            acc = 0.0
            for q in range(nv):
                acc += s.mv[k, q] * hm[first + q, r] + s.cv[k, q] * hc[first + q, r]
            rv[k, r] = acc


# ---- the tyre contact law, written once (paper Eq. 4): contact j is a spring k_j and a
# dashpot c_j between its attachment a_j^T q and the surface beneath it, u_c,j = N_j^T q_b
# + r(x_j), u_c,j' = N_j^T q_b' + v N_j'^T q_b + v r'(x_j). Every kernel, the initial state
# and the recorded contact forces use these three (scalars in the loops, arrays in NumPy).


@njit(cache=True, inline="always")
def tyre_force(wc, kc, cc, stretch, stretch_rate):
    """F_j = -W_j + k_j (a_j^T q - u_c,j) + c_j (a_j^T q' - u_c,j'): the force of contact j
    on the surface beneath it (N, up; a weight is negative), from the spring's stretch
    a_j^T q - u_c,j (m) and its rate (m/s)."""
    return -wc + kc * stretch + cc * stretch_rate


@njit(cache=True, inline="always")
def contact_kinematics(w, wd, wdd, sl, sld, cu, r, rp, rpp, v, a):
    """(u_c, u_c', u_c'') under a contact moving at speed v and acceleration a: the
    bridge's deflection w, its rate wd and acceleration wdd at the contact, its slope sl,
    slope rate sld and curvature cu there, and the road's r, r', r'' (m, 1/m, ...):
    u_c = w + r, u_c' = w' + v (w_x + r'),
    u_c'' = w'' + 2 v w_x' + v^2 (w_xx + r'') + a (w_x + r')."""
    return (w + r, wd + v * sl + v * rp,
            wdd + 2.0 * v * sld + v * v * cu + a * sl + v * v * rpp + a * rp)


@njit(cache=True, inline="always")
def road_load(kc, cc, v, r, rp):
    """k_j r + c_j v r': the road's part of the contact law, from the elevation r (m) and
    slope r' under the contact at speed v (m/s)."""
    return kc * r + cc * v * rp


@njit(cache=True, inline="always")
def known_contact_load(wc, cc, road, delta):
    """What a Newmark step knows of F_j before its solve: -W_j - (k_j r + c_j v r') - c_j
    delta, delta the dashpot's history term (a_j^T hc_v - N_j^T hc_b); the rest of the law
    (kappa_j and the bridge's slope term) is in the coupling (`coupling`)."""
    return -wc - road - cc * delta


@njit(cache=True, inline="always")
def contact_inputs_cols(s, j, m, lo, rr, rp, hc, nb, bridge, delta, road):
    """Contact j at step m: its dashpot's history (delta, `damper_history`, from the
    bridge's part N_j^T hc_b of each column in ``bridge``) and the road's spring and
    dashpot load (road)."""
    vs = s.vel[j, m]
    for r in range(delta.size):
        delta[r] = damper_history(attached(s.att, j, hc, nb, r), bridge[r])
        road[r] = road_load(s.kc[j], s.cc[j], vs, rr[lo + r, j, m], rp[lo + r, j, m])


@njit(cache=True, inline="always")
def vehicle_contact_cols(s, j, rv, road, delta):
    """The contact's load on the vehicle it belongs to."""
    for k in range(rv.shape[0]):
        if s.att[j, k] != 0.0:
            for r in range(rv.shape[1]):
                rv[k, r] += vehicle_side_load(s.att[j, k], s.cc[j], road[r], delta[r])


@njit(cache=True, inline="always")
def vehicle_solve_cols(s, kappa, rv, yv, h):
    """yv = A_vv^-1 rv and h_j = kappa_j a_j^T yv."""
    nv = rv.shape[0]
    nr = rv.shape[1]
    for k in range(nv):
        for r in range(nr):
            acc = 0.0
            for q in range(nv):
                acc += s.avv_inv[k, q] * rv[q, r]
            yv[k, r] = acc
    for j in range(h.shape[0]):
        for r in range(nr):
            h[j, r] = kappa[j] * attached(s.att, j, yv, 0, r)


@njit(cache=True, inline="always")
def add_py_cols(py, h, g):
    """g += P Y h."""
    nc = h.shape[0]
    for j in range(nc):
        for r in range(h.shape[1]):
            acc = g[j, r]
            for l in range(nc):
                acc += py[j, l] * h[l, r]
            g[j, r] = acc


@njit(cache=True, inline="always")
def contact_forces_cols(s, smat, piv, g, h):
    """g = S^-1 g, then the contact forces f = h - (I - D) g into h."""
    lu_solve_cols(smat, piv, g)
    contact_forces_solved(s, g, h)


@njit(cache=True, inline="always")
def contact_forces_solved(s, g, h):
    """The contact forces f = h - (I - D) g into h, g already S^-1 g."""
    for j in range(h.shape[0]):  # row j needs only h[j] and g
        for r in range(h.shape[1]):
            h[j, r] = contact_force(h[j, r], s.dmat, g, j, r)


@njit(cache=True, inline="always")
def vehicle_displacement_cols(s, yv, g, hm, nb):
    """The vehicles' new displacements yv + Z g into the vehicle rows of hm."""
    nc = g.shape[0]
    for k in range(yv.shape[0]):
        for r in range(yv.shape[1]):
            acc = yv[k, r]
            for j in range(nc):
                acc += s.z[k, j] * g[j, r]
            hm[nb + k, r] = acc


@njit(cache=True, inline="always")
def newmark_update_cols(coef, hm, u, ud, udd, first):
    """Newmark's update of rows ``first`` onwards from the new displacements in hm."""
    a0, a2, a3, a6, a7 = coef[0], coef[2], coef[3], coef[6], coef[7]
    for i in range(first, u.shape[0]):
        for r in range(u.shape[1]):
            acc_new = a0 * (hm[i, r] - u[i, r]) - a2 * ud[i, r] - a3 * udd[i, r]
            ud[i, r] = ud[i, r] + a6 * udd[i, r] + a7 * acc_new
            udd[i, r] = acc_new
            u[i, r] = hm[i, r]
