import numpy as np
import pytest
from conftest import PAPER_ANALYTIC_FREQUENCIES, PAPER_BRIDGE
from numpy.testing import assert_allclose
from scipy.linalg import eigh

import driveby as db
from driveby.model._bridge import hermite


def test_paper_bridge_frequencies_within_0p1_percent(paper_bridge):
    # docs/verification.md: 3.8288, 15.3152, 34.4592 Hz. Cubic Hermite elements converge as
    # h^4 in frequency; 20 elements leave < 0.01 % on mode 3, well inside the 0.1 % asked.
    assert_allclose(PAPER_ANALYTIC_FREQUENCIES, [3.8288, 15.3152, 34.4592], rtol=2e-5)
    assert_allclose(paper_bridge.frequencies(3), PAPER_ANALYTIC_FREQUENCIES, rtol=1e-3)


def test_two_span_continuous_beam_exact_frequencies():
    # docs/verification.md: antisymmetric modes = simply supported span l; symmetric modes =
    # clamped-pinned span, beta l = 3.9266, 7.0686.
    span, ei, m = 25.0, 27.5e9 * 0.175, 1000.0
    bridge = db.Bridge.continuous([span, span], E=27.5e9, I=0.175, mass_per_length=m,
                                  area=2.0, elements_per_span=20)
    c = np.sqrt(ei / m) / (2 * np.pi)
    exact = np.sort([(np.pi / span) ** 2 * c, (3.9266 / span) ** 2 * c,
                     (2 * np.pi / span) ** 2 * c, (7.0686 / span) ** 2 * c])
    # beta l is quoted to 5 digits (rel. 1e-5 on f); FE error < 1e-4 with 20 el/span.
    assert_allclose(bridge.frequencies(4), exact, rtol=3e-4)
    assert_allclose(bridge.midspans, [12.5, 37.5])


def test_axial_dofs_uncoupled_and_axial_modes_excluded(paper_bridge):
    k, m, _ = paper_bridge.matrices("free")
    free = paper_bridge.free_dofs
    axial = free % 3 == 0
    # straight horizontal beam: no coupling between axial and flexural DOFs at all
    assert np.all(k[np.ix_(axial, ~axial)] == 0) and np.all(m[np.ix_(axial, ~axial)] == 0)
    lam, vec = eigh(k, m)
    f_all = np.sqrt(lam) / (2 * np.pi)
    axial_energy = np.einsum("ij,ik,kj->j", vec[axial], m[np.ix_(axial, axial)], vec[axial])
    f_axial = f_all[axial_energy > 0.5]
    # first axial mode of a pinned-roller bar (fixed-free): sqrt(EA/m) / (4 L) = 61.8 Hz,
    # close to flexural mode 4 (61.3 Hz): it must not appear among the flexural modes.
    f_bar = np.sqrt(27.5e9 * 2.0 / 1000.0) / (4 * 30.0)
    assert f_axial[0] == pytest.approx(f_bar, rel=1e-3)
    flex = paper_bridge.frequencies(6)
    # two eigensolvers on matrices with entries spanning ~1e12: round-off ~1e-10
    assert_allclose(flex, f_all[axial_energy < 0.5][:6], rtol=1e-8)
    assert np.min(np.abs(flex - f_axial[0])) > 0.3


def test_rayleigh_damping_hits_the_two_ratios():
    bridge = db.Bridge.simply_supported(n_elements=20, damping_ratio=(0.02, 0.03),
                                        damping_modes=(1, 3), **PAPER_BRIDGE)
    k, m, c = bridge.matrices()
    lam, vec = eigh(k, m)
    omega = np.sqrt(lam)
    zeta = np.einsum("ij,ik,kj->j", vec, c, vec) / (2 * omega)
    assert_allclose(zeta[[0, 2]], [0.02, 0.03], rtol=1e-9)
    assert 0.02 > zeta[1] > 0.0  # Rayleigh: lower between the two anchored modes


def test_uniform_stiffness_factor_scales_frequencies_by_its_root(paper_bridge):
    weak = paper_bridge.with_stiffness_factor(0.5, x_range=(0.0, 30.0))
    assert_allclose(weak.frequencies(3), paper_bridge.frequencies(3) * np.sqrt(0.5), rtol=1e-10)
    local = paper_bridge.with_stiffness_factor(0.5, x_range=(13.0, 17.0))
    assert np.all(local.frequencies(3) < paper_bridge.frequencies(3))


def test_mesh_doubling_changes_frequencies_by_less_than_1e_4(paper_bridge):
    fine = db.Bridge.simply_supported(n_elements=40, **PAPER_BRIDGE)
    change = np.abs(fine.frequencies(3) / paper_bridge.frequencies(3) - 1)
    assert np.all(change < 1e-4), change


def test_hermite_interpolates_cubics_exactly():
    # w = x^3 - 2 x^2 + x on an element [0, 2]: nodal w and w' reproduce it exactly
    le = 2.0
    xi = np.linspace(0, 1, 11)
    x = xi * le
    w, dw, ddw = (lambda s: s**3 - 2 * s**2 + s), (lambda s: 3 * s**2 - 4 * s + 1), (
        lambda s: 6 * s - 4)
    nodal = np.array([w(0.0), dw(0.0), w(le), dw(le)])
    n, dn, ddn = hermite(xi, le)
    assert_allclose(n @ nodal, w(x), atol=1e-12)
    assert_allclose(dn @ nodal, dw(x), atol=1e-12)
    assert_allclose(ddn @ nodal, ddw(x), atol=1e-12)


def test_shape_functions_are_zero_off_the_bridge(paper_bridge):
    e, n, dn, _ = paper_bridge.shape_functions(np.array([-1.0, 31.0, 15.0]))
    assert list(e[:2]) == [-1, -1] and e[2] >= 0
    assert np.all(n[:2] == 0) and np.all(dn[:2] == 0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(length=-30.0), "length"),
        (dict(n_elements=0), "n_elements"),
        (dict(E=float("nan")), "E"),
        (dict(mass_per_length=0.0), "mass_per_length"),
        (dict(damping_ratio=-0.01), "damping_ratio"),
    ],
)
def test_bad_bridge_input_names_the_parameter(kwargs, match):
    args = dict(PAPER_BRIDGE, n_elements=20) | kwargs
    with pytest.raises(db.InputError, match=match):
        db.Bridge.simply_supported(**args)


def test_frequencies_rejects_too_many_modes(paper_bridge):
    with pytest.raises(db.InputError, match="n_modes"):
        paper_bridge.frequencies(1000)
