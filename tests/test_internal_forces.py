"""Bending moment, shear force and support reactions against beam theory and Fryba."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from reference import fryba_midspan_moment

import driveby as db
from driveby import presets
from driveby.analysis._internal_forces import section_forces, static_displacements, support_reactions

L, EI, MBAR = 30.0, 27.5e9 * 0.175, 1000.0


@pytest.mark.parametrize("a", [7.3, 15.0, 21.1])  # inside an element and at a node
def test_static_point_load_moment_and_reactions(a):
    # a static 100 kN downward load at x = a (elements 1.5 m long): beam theory, sagging,
    # M(a) = P a b / L, reactions P b / L and P a / L, shear V = dM/dx = P b / L left of
    # the load. Force recovery with
    # consistent loads is exact for Euler-Bernoulli elements: round-off bounds (1e-9)
    bridge = presets.paper_bridge(n_elements=20)
    p, b = 100e3, L - a
    x = np.array([[a]])
    load = np.array([[-p]])
    u = static_displacements(bridge, x, load)
    zero = np.zeros_like(u)
    m, _ = section_forces(bridge, a, u, zero, zero, x, load)
    assert m[0] == pytest.approx(p * a * b / L, rel=1e-9)
    for xs in (0.3 * a, a + 0.6 * b):
        ms, _ = section_forces(bridge, xs, u, zero, zero, x, load)
        exact = p * b * xs / L if xs < a else p * a * (L - xs) / L
        assert ms[0] == pytest.approx(exact, rel=1e-9)
    _, v_left = section_forces(bridge, 0.5 * a, u, zero, zero, x, load)
    assert v_left[0] == pytest.approx(p * b / L, rel=1e-9)
    r = support_reactions(bridge, u, zero, zero, x, load)
    assert_allclose(r[:, 0], [p * b / L, p * a / L], rtol=1e-9)


@pytest.mark.parametrize("alpha", [0.1, 0.5])
def test_midspan_moment_of_a_moving_force_matches_fryba(paper_bridge, alpha):
    # a sprung mass on a 1 N/m spring is a moving constant force (as in the deflection
    # test); alpha = v / (2 f_1 L). The FE moment by force recovery includes the inertia
    # of the beam: against the series, 1 % of the peak bounds the modal (20 elements) and
    # Newmark errors (measured below).
    car = db.SprungMass(1000.0, 1.0)
    f1 = (np.pi / L) ** 2 * np.sqrt(EI / MBAR) / (2 * np.pi)
    v = alpha * 2 * f1 * L
    res = db.simulate(paper_bridge, car, v)
    ref = fryba_midspan_moment(res.time, 1000.0 * 9.81, v, L, EI, MBAR)
    m = res.bending_moment(L / 2)
    err = np.max(np.abs(m - ref)) / np.max(np.abs(ref))
    assert err < 0.01, err
    # the reactions balance the load and the beam's inertia at every step, the last one
    # (contact at x = L up to round-off) included: R_1 + R_2 + F = int m w'' dx, the
    # inertia integrated element by element with the consistent mass (a rigid unit
    # translation is w = 1, theta = 0 at both nodes)
    r = res.support_reactions
    _, me, _ = paper_bridge.element_matrices()
    dofs = paper_bridge.element_dofs
    inertia = np.zeros(res.time.size)
    for e in range(paper_bridge.n_elements):
        ue = np.where(dofs[e] >= 0, res.bridge_dof_acceleration[:, np.maximum(dofs[e], 0)], 0.0)
        inertia += ue @ me[e].T @ np.array([1.0, 0.0, 1.0, 0.0])
    on = res.on_bridge(0)
    total = r.sum(axis=0) + np.where(on, res.contact_force[0], 0.0) - inertia
    assert np.max(np.abs(total)) < 1e-6 * 1000.0 * 9.81


def test_dynamic_amplification_of_a_slow_crossing_is_one(paper_bridge):
    # at 0.2 m/s (alpha = 8.7e-4) the crossing is quasi-static: DAF of deflection and
    # moment within alpha-order of 1 (measured below 1 + 2e-3)
    res = db.simulate(paper_bridge, db.SprungMass(1000.0, 1.0), 0.2)
    amp = res.dynamic_amplification()
    assert_allclose(amp.deflection, 1.0, atol=5e-3)
    assert_allclose(amp.moment, 1.0, atol=5e-3)
    # static maximum: P L / 4 and P L^3 / 48 EI at midspan
    assert amp.max_moment[0] == pytest.approx(9810.0 * L / 4, rel=5e-3)
    assert amp.max_deflection[0] == pytest.approx(9810.0 * L**3 / (48 * EI), rel=5e-3)


def test_internal_forces_need_the_bridge_history(paper_bridge):
    res = db.simulate(paper_bridge, db.SprungMass(1000.0, 170e3), 10.0, store_bridge=False)
    with pytest.raises(db.InputError, match="store_bridge=True"):
        res.bending_moment(15.0)
    full = db.simulate(paper_bridge, db.SprungMass(1000.0, 170e3), 10.0)
    with pytest.raises(db.InputError, match="on the bridge"):
        full.shear_force(31.0)


def test_reactions_balance_load_inertia_and_damping_on_a_damped_bridge():
    # 3 % Rayleigh damping: the element end forces carry C_e u', the distributed load
    # alpha m w'; for a rigid translation 1 the stiffness-proportional part cancels
    # (K_e 1 = 0), so R_1 + R_2 + F = sum_e 1^T M_e (u_e'' + alpha u_e') at every step
    bridge = presets.paper_bridge(n_elements=20, damping_ratio=0.03)
    res = db.simulate(bridge, db.SprungMass(1000.0, 170e3, 2e3), 5.0,
                      road=db.RoadProfile.iso8608("B", seed=1))
    assert res.bridge_dof_velocity is not None
    alpha, _ = bridge.rayleigh_coefficients
    _, me, _ = bridge.element_matrices()
    dofs = bridge.element_dofs
    expected = np.zeros(res.time.size)
    one = np.array([1.0, 0.0, 1.0, 0.0])
    for e in range(bridge.n_elements):
        pick = np.maximum(dofs[e], 0)
        a = np.where(dofs[e] >= 0, res.bridge_dof_acceleration[:, pick], 0.0)
        v = np.where(dofs[e] >= 0, res.bridge_dof_velocity[:, pick], 0.0)
        expected += (a + alpha * v) @ me[e].T @ one
    total = res.support_reactions.sum(axis=0) + np.where(res.on_bridge(0),
                                                          res.contact_force[0], 0.0)
    assert np.max(np.abs(total - expected)) < 1e-6 * 9810.0
    # moment: continuous across a node (left and right elements' recovery agree)
    x = bridge.node_positions[7]
    left = res.bending_moment(x - 1e-9)
    right = res.bending_moment(x)
    assert np.max(np.abs(left - right)) < 1e-6 * np.max(np.abs(right))
