"""The textbook VBI solver, written plainly: the baseline of the benchmarks.

Every step reassembles the full coupled system of paper Eq. (6) from the VBI element of
Eq. (4) (sprung masses on a simply supported FE bridge) and solves it densely with
Newmark's constant average acceleration. Only the bridge's matrices are taken from
driveby; assembly, coupling and time stepping are independent of driveby's solver, so
the tests also use it as a reference.
"""

from __future__ import annotations

import numpy as np


def simulate_plain(bridge, masses, stiffnesses, dampings, speed, offsets, road, dt, t_end,
                   g=9.81):
    """Start convention "on-bridge", constant speed; returns time, vehicle acceleration
    (n_vehicles, nt) and bridge flexural DOF displacements (nt, n_b)."""
    kb, mb, cb = bridge.matrices("flexural")
    nb = kb.shape[0]
    nv = len(masses)
    n = nb + nv
    beta, gamma = 0.25, 0.5
    nt = int(np.ceil(t_end / dt - 1e-9)) + 1
    time = np.arange(nt) * dt
    u, ud = np.zeros(n), np.zeros(n)
    edofs = bridge.element_dofs
    xn = bridge.node_positions
    # road under every vehicle at every step, evaluated once (vectorised)
    xpath = np.asarray(offsets, dtype=float)[:, None] + speed * time[None, :]
    r_all, rp_all = road.elevation(xpath), road.slope(xpath)

    m_base, c_base, k_base = (np.zeros((n, n)) for _ in range(3))
    m_base[:nb, :nb], c_base[:nb, :nb], k_base[:nb, :nb] = mb, cb, kb

    def assemble(step):
        t = time[step]
        m, c, k = m_base.copy(), c_base.copy(), k_base.copy()
        p = np.zeros(n)
        for i in range(nv):
            x = offsets[i] + speed * t
            iv = nb + i
            mv, kv, cv = masses[i], stiffnesses[i], dampings[i]
            r, rp = r_all[i, step], rp_all[i, step]
            m[iv, iv] = mv
            c[iv, iv] += cv
            k[iv, iv] += kv
            p[iv] += cv * speed * rp + kv * r
            if 0.0 <= x <= bridge.length:
                e = min(int(np.searchsorted(xn, x, side="right")) - 1, bridge.n_elements - 1)
                le = xn[e + 1] - xn[e]
                xi = (x - xn[e]) / le
                nvec = (1 - 3 * xi**2 + 2 * xi**3, le * (xi - 2 * xi**2 + xi**3),
                        3 * xi**2 - 2 * xi**3, le * (xi**3 - xi**2))
                dnvec = ((6 * xi**2 - 6 * xi) / le, 1 - 4 * xi + 3 * xi**2,
                         (6 * xi - 6 * xi**2) / le, 3 * xi**2 - 2 * xi)
                big_n = np.zeros(nb)
                big_dn = np.zeros(nb)
                for q in range(4):
                    if edofs[e, q] >= 0:
                        big_n[edofs[e, q]] = nvec[q]
                        big_dn[edofs[e, q]] = dnvec[q]
                # Eq. (4), with the bridge row's missing v restored
                c[iv, :nb] -= cv * big_n
                c[:nb, iv] -= cv * big_n
                c[:nb, :nb] += cv * np.outer(big_n, big_n)
                k[iv, :nb] -= kv * big_n + cv * speed * big_dn
                k[:nb, iv] -= kv * big_n
                k[:nb, :nb] += cv * speed * np.outer(big_n, big_dn) + kv * np.outer(big_n, big_n)
                p[:nb] -= (cv * speed * rp + kv * r + mv * g) * big_n
        return m, c, k, p

    m0, c0, k0, p0 = assemble(0)
    udd = np.linalg.solve(m0, p0 - c0 @ ud - k0 @ u)
    acc = np.zeros((nv, nt))
    disp = np.zeros((nt, nb))
    acc[:, 0] = udd[nb:]
    a0, a1 = 1 / (beta * dt * dt), gamma / (beta * dt)
    for step in range(1, nt):
        m, c, k, p = assemble(step)
        keff = k + a0 * m + a1 * c
        rhs = p + m @ (a0 * u + ud / (beta * dt) + (1 / (2 * beta) - 1) * udd) + c @ (
            a1 * u + (gamma / beta - 1) * ud + dt / 2 * (gamma / beta - 2) * udd)
        un = np.linalg.solve(keff, rhs)
        uddn = a0 * (un - u) - ud / (beta * dt) - (1 / (2 * beta) - 1) * udd
        ud = ud + dt * ((1 - gamma) * udd + gamma * uddn)
        u, udd = un, uddn
        acc[:, step] = udd[nb:]
        disp[step] = u[:nb]
    return time, acc, disp
