"""Internal forces of the bridge from the FE solution: bending moment, shear, reactions.

Method: equilibrium with the element's consistent loads (force recovery), not the
curvature EI w'' of the Hermite interpolation (which is only linear within an element
and so converges slowly under a wheel). For the element e holding a section x,

    f_e = K_e u_e + C_e u_e' + M_e u_e'' - F_e

are the end forces the rest of the structure applies to the element (F_e: the
consistent nodal loads of the contact forces on it). The free body from the element's
left node x_1 to the section then gives, with P_1, Q_1 = f_e[0], f_e[1] (up, counter-
clockwise), the contact forces F_j (up) at x_j in [x_1, x) and the distributed inertia
and mass-proportional damping load q = -m (w'' + alpha w') (Hermite-interpolated, the
integrals by 3-point Gauss quadrature: exact for these quartics),

    M(x) = -Q_1 + (x - x_1) P_1 + sum_j (x - x_j) F_j + int_{x_1}^{x} (x - s) q(s) ds
    V(x) = dM/dx = P_1 + sum_j F_j + int_{x_1}^{x} q(s) ds.

Signs: M is sagging positive (M = EI w'' with w up), V = dM/dx; a reaction is the force
the support exerts on the bridge, upward positive. Statically this is exact for point
loads anywhere (the Euler-Bernoulli element reproduces the nodal displacements exactly),
so M = P a b / L under a static load to round-off [`test_static_point_load_moment_and_reactions`].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model import Bridge, hermite
from ..validation import InputError, finite_array

__all__ = ["Amplification", "deflection_at", "dynamic_amplification", "section_forces",
           "static_displacements", "support_reactions"]

_GAUSS_X = np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
_GAUSS_W = np.array([5.0, 8.0, 5.0]) / 9.0


def _element_states(bridge: Bridge, e: int, *histories: np.ndarray) -> list[np.ndarray]:
    """(nt, 4) element DOF histories (zero where a DOF is restrained)."""
    dof = bridge.element_dofs[e]
    out = []
    for h in histories:
        arr = np.zeros((h.shape[0], 4))
        ok = dof >= 0
        arr[:, ok] = h[:, dof[ok]]
        out.append(arr)
    return out


def _contact_loads_on(bridge: Bridge, e: int, contact_x: np.ndarray, contact_force: np.ndarray):
    """(F_e (nt, 4) consistent nodal loads, mask (n_contacts, nt) of contacts on e)."""
    elem, xi = bridge.locate(contact_x)
    le = np.diff(bridge.node_positions)[e]
    on = elem == e
    n, _, _ = hermite(np.where(on, xi, 0.0), le)
    fe = np.einsum("jt,jtq->tq", np.where(on, contact_force, 0.0), n)
    return fe, on


def _end_forces(bridge, e, u, ud, udd, contact_x, contact_force):
    ke, me, ce = (m[e] for m in bridge.element_matrices())
    ue, ude, udde = _element_states(bridge, e, u, ud, udd)
    fe, on = _contact_loads_on(bridge, e, contact_x, contact_force)
    return ue @ ke.T + ude @ ce.T + udde @ me.T - fe, ude, udde, on


def section_forces(bridge: Bridge, x: float, u: np.ndarray, ud: np.ndarray, udd: np.ndarray,
                   contact_x: np.ndarray, contact_force: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Bending moment (N m, sagging positive) and shear force (N, V = dM/dx) at x.

    Parameters
    ----------
    bridge : Bridge
    x : float
        The section (m), on the bridge.
    u, ud, udd : ndarray
        (nt, n_flexural_dofs) bridge DOF displacement, velocity and acceleration histories.
    contact_x, contact_force : ndarray
        (n_contacts, nt) positions (m) and forces on the surface (N, up) of the contacts.

    Returns
    -------
    (ndarray, ndarray)
        M(x, t) and V(x, t), (nt,) each.

    Raises
    ------
    InputError
        x off the bridge.
    """
    xs = float(finite_array("x", x))
    if not 0.0 <= xs <= bridge.length:
        raise InputError(f"`x` must lie on the bridge [0, {bridge.length}] m, got {x!r}.")
    e = int(np.clip(np.searchsorted(bridge.node_positions, xs, side="right") - 1, 0,
                    bridge.n_elements - 1))
    x1 = bridge.node_positions[e]
    le = bridge.node_positions[e + 1] - x1
    f, ude, udde, on = _end_forces(bridge, e, u, ud, udd, contact_x, contact_force)
    moment = -f[:, 1] + (xs - x1) * f[:, 0]
    shear = f[:, 0].copy()
    left = on & (contact_x < xs)
    moment += np.sum(np.where(left, (xs - contact_x) * contact_force, 0.0), axis=0)
    shear += np.sum(np.where(left, contact_force, 0.0), axis=0)
    if xs > x1:
        alpha, _ = bridge.rayleigh_coefficients
        s = x1 + (xs - x1) * (1 + _GAUSS_X) / 2  # Gauss points on [x1, x]
        w = _GAUSS_W * (xs - x1) / 2
        n, _, _ = hermite((s - x1) / le, le)  # (3, 4)
        q = -bridge.mass_per_length[e] * (udde + alpha * ude) @ n.T  # (nt, 3)
        moment += q @ (w * (xs - s))
        shear += q @ w
    return moment, shear


def support_reactions(bridge: Bridge, u: np.ndarray, ud: np.ndarray, udd: np.ndarray,
                      contact_x: np.ndarray, contact_force: np.ndarray) -> np.ndarray:
    """(n_supports, nt) force each support exerts on the bridge (N, up positive): the
    vertical end forces of the elements meeting at the support node."""
    nodes = bridge.support_nodes
    out = np.zeros((len(nodes), u.shape[0]))
    for i, node in enumerate(nodes):
        if node > 0:
            f, *_ = _end_forces(bridge, node - 1, u, ud, udd, contact_x, contact_force)
            out[i] += f[:, 2]
        if node < bridge.n_elements:
            f, *_ = _end_forces(bridge, node, u, ud, udd, contact_x, contact_force)
            out[i] += f[:, 0]
    return out


def static_displacements(bridge: Bridge, contact_x: np.ndarray, loads: np.ndarray
                         ) -> np.ndarray:
    """(nt, n_flexural_dofs) static displacements under loads (N, up; (n_contacts,) or
    (n_contacts, nt)) standing at the contact positions of each step (K u = F)."""
    from scipy.linalg import cho_factor, cho_solve

    k, _, _ = bridge.matrices("flexural", sparse=True)
    loads = np.broadcast_to(np.asarray(loads, float).reshape(contact_x.shape[0], -1),
                            contact_x.shape)
    elem, n, _, _ = bridge.shape_functions(contact_x)
    nt = contact_x.shape[1]
    f = np.zeros((nt, k.shape[0]))
    for j in range(contact_x.shape[0]):
        for q in range(4):
            dof = np.where(elem[j] >= 0, bridge.element_dofs[np.maximum(elem[j], 0), q], -1)
            ok = dof >= 0
            np.add.at(f, (np.flatnonzero(ok), dof[ok]), n[j, ok, q] * loads[j, ok])
    if k.shape[0] > 2000:
        from scipy.sparse.linalg import splu

        return splu(k.tocsc()).solve(f.T).T
    return cho_solve(cho_factor(k.toarray()), f.T).T


def deflection_at(bridge: Bridge, x, history: np.ndarray) -> np.ndarray:
    """Histories of the bridge's deflection (or of any DOF history's interpolation: velocity,
    acceleration) at position(s) x (m), by the elements' Hermite shape functions.

    ``history`` is (nt, n_bridge_dof); returns (nt,) for a scalar x, else (len(x), nt).
    """
    xa = np.atleast_1d(np.asarray(x, dtype=float))
    if not np.all((xa >= 0) & (xa <= bridge.length)):  # NaN included
        raise InputError(f"`x` must lie on the bridge [0, {bridge.length}] m, got {x!r}.")
    e, xi = bridge.locate(xa)
    le = np.diff(bridge.node_positions)[e]
    n, _, _ = hermite(xi, le)
    dofs = bridge.element_dofs[e]
    out = np.zeros((xa.size, history.shape[0]))
    for p in range(xa.size):
        for q in range(4):
            if dofs[p, q] >= 0:
                out[p] += n[p, q] * history[:, dofs[p, q]]
    return out[0] if np.ndim(x) == 0 else out


@dataclass(frozen=True, eq=False)
class Amplification:
    """Dynamic amplification at sections ``x`` (m): ``deflection`` and ``moment`` are
    max |dynamic| / max |static| over the run; ``max_deflection`` (m) and ``max_moment``
    (N m) the dynamic maxima."""

    x: np.ndarray
    deflection: np.ndarray
    moment: np.ndarray
    max_deflection: np.ndarray
    max_moment: np.ndarray


def dynamic_amplification(result: Any, x=None) -> Amplification:
    """Dynamic amplification of deflection and bending moment of a run at sections x
    (default: every midspan): max |dynamic| / max |static| over the run, the static response
    being that of the vehicles' static axle loads standing at each step's positions.

    Parameters
    ----------
    result : SimulationResult
        A run with its bridge histories (``store_bridge=True``).
    x : float or array_like, optional
        Sections (m).

    Returns
    -------
    Amplification
    """
    bridge = result.bridge
    xs = bridge.midspans if x is None else np.atleast_1d(np.asarray(x, dtype=float))
    loads = result.static_loads()[:, None] * np.ones(result.time.size)
    us = static_displacements(bridge, result.contact_x, loads)
    zero = np.zeros_like(us)
    w_dyn = np.atleast_2d(result.bridge_displacement(xs))
    w_st = np.atleast_2d(deflection_at(bridge, xs, us))
    m_dyn = np.array([result.bending_moment(xi) for xi in xs])
    m_st = np.array([section_forces(bridge, xi, us, zero, zero, result.contact_x, loads)[0]
                     for xi in xs])

    def ratio(dynamic, static):
        return np.max(np.abs(dynamic), axis=1) / np.max(np.abs(static), axis=1)

    return Amplification(x=xs, deflection=ratio(w_dyn, w_st), moment=ratio(m_dyn, m_st),
                         max_deflection=np.max(np.abs(w_dyn), axis=1),
                         max_moment=np.max(np.abs(m_dyn), axis=1))
