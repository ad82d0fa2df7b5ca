"""The coupled bridge-vehicle frequencies: what a drive-by test identifies."""

import numpy as np
import pytest

import driveby as db
from driveby import presets


def test_a_light_vehicle_leaves_the_bare_bridge():
    bridge = presets.paper_bridge()
    f = db.coupled_frequencies(bridge, db.SprungMass(1.0, 170.0), [15.0])
    np.testing.assert_allclose(f, bridge.frequencies(3), rtol=2e-5)  # mass ratio 3e-5


def test_vehicle_at_midspan_against_a_two_oscillator_model():
    # mode 1 of the beam (modal mass mbar L / 2, shape 1 at midspan) and the sprung mass:
    # two oscillators coupled by the spring k. Modes 3, 5, ... add flexibility under the
    # load of ~sum 1/n^4 ~ 1.2 % of mode 1's, shifting the ~1.4 % coupling shift by ~1 %
    # of itself: 5e-4 relative bounds it
    bridge = presets.paper_bridge()
    m, k = 1000.0, 170e3
    w1 = 2 * np.pi * bridge.frequencies(1)[0]
    mm = 1000.0 * 30.0 / 2
    kk = np.array([[mm * w1**2 + k, -k], [-k, k]])
    lam = np.linalg.eigvals(np.linalg.solve(np.diag([mm, m]), kk))
    f2 = np.sort(np.sqrt(lam.real)) / (2 * np.pi)
    f = db.coupled_frequencies(bridge, db.SprungMass(m, k), [15.0], n_modes=1)
    assert f[0] == pytest.approx(f2[1], rel=5e-4)
    assert f[0] > bridge.frequencies(1)[0]  # f_v < f_b,1: the bridge-like mode moves up


def test_the_identified_frequency_is_the_coupled_one():
    # smooth road, Case 1: the identified f_b,1 (FE time integration and a spectrum) lies
    # within its uncertainty of the coupled frequency averaged over the crossing
    # (eigen-analysis), and nearer to it than to the bare bridge's
    bridge = presets.paper_bridge()
    car = presets.case1_vehicle()
    res = db.simulate(bridge, car, 2.0)
    on = res.on_bridge(0)
    idn = db.identify(res.time[on], res.vehicle_acceleration[0][on], 2.0, 30.0,
                      bridge.frequencies(3), car.frequency)
    expected = db.expected_identified_frequencies(bridge, car)
    bare = bridge.frequencies(3)
    assert abs(idn.frequencies[0] - expected[0]) <= idn.uncertainty[0]
    assert abs(idn.frequencies[0] - expected[0]) < abs(idn.frequencies[0] - bare[0])
    # two vehicles 3 m apart shift it further (the pair's subtracted record identifies it)
    pair = db.expected_identified_frequencies(bridge, [car, car], [0.0, 3.0])
    assert pair[0] > expected[0] > bare[0]


def test_the_sparse_path_of_a_large_mesh_equals_the_dense_one(monkeypatch):
    # a mesh above DENSE_EIGEN_LIMIT takes shift-invert Lanczos on sparse matrices; forced
    # here on a small mesh, it must give the dense eigensolver's frequencies to round-off
    # (both solve the same eigenproblem to machine precision: 1e-9 relative is ample)
    from driveby.analysis import _coupled as coupled

    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 20)
    fleet = [db.SprungMass(1000.0, 170e3), db.Truck.preset("vbi2d-2A3-A01")]
    positions = np.array([[5.0, 15.0, 25.0], [18.0, 28.0, 29.0]])
    dense = db.coupled_frequencies(bridge, fleet, positions, n_modes=3)
    monkeypatch.setattr(coupled, "DENSE_EIGEN_LIMIT", 0)
    large = db.coupled_frequencies(bridge, fleet, positions, n_modes=3)
    np.testing.assert_allclose(large, dense, rtol=1e-9)
    assert np.all(np.diff(large, axis=1) > 0)  # three distinct bridge-like modes
