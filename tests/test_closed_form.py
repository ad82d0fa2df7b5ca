"""The closed-form theory (paper Sections 6-7, corrected) against the FE solver."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import driveby as db
from driveby import closed_form as cf

V = 2.0


def test_light_vehicle_matches_fe_in_time(paper_bridge):
    # A 0.1 kg / 17 N/m vehicle has Case 1's frequency but 1e-4 of its mass: the terms
    # Eq. (15) neglects (dynamic contact force, the vehicle shifting the bridge frequency)
    # vanish, so the closed form must match the FE history itself. Left: Newmark's phase
    # error at dt = 0.25 ms and the FE deflection under the load (both ~0.3 %).
    car = db.SprungMass(0.1, 17.0)
    res = db.simulate(paper_bridge, car, V, dt=2.5e-4)
    a = cf.vehicle_acceleration(paper_bridge, car, V, res.time)
    assert np.max(np.abs(res.vehicle_acceleration[0] - a)) < 0.01 * np.max(np.abs(a))
    u = cf.bridge_displacement(paper_bridge, car, V, res.time, 15.0)
    assert np.max(np.abs(res.bridge_displacement(15.0) - u)) < 0.005 * np.max(np.abs(u))


def test_two_light_vehicles_match_fe_while_both_are_on_the_bridge(paper_bridge):
    # Eqs. (36)-(44); the front vehicle appears at x = 6 m at t = 0 (start "on-bridge") and
    # excites modes the 20-element mesh resolves less well: 2 %.
    cars = [db.SprungMass(0.1, 17.0), db.SprungMass(0.05, 8.5)]
    res = db.simulate(paper_bridge, cars, V, offsets=[0.0, 6.0], dt=2.5e-4)
    t_ok = cf.validity_time(paper_bridge, V, [0.0, 6.0])
    assert t_ok == pytest.approx(12.0)
    sel = res.time <= t_ok
    for j in range(2):
        a = cf.vehicle_acceleration(paper_bridge, cars[j], V, res.time[sel], vehicles=cars,
                                    offsets=[0.0, 6.0], index=j)
        assert np.max(np.abs(res.vehicle_acceleration[j][sel] - a)) < 0.02 * np.max(np.abs(a))


def test_case1_spectrum_peaks_and_maximum(paper_bridge, case1_vehicle):
    # With the real 1000 kg vehicle the histories drift in phase: its suspension adds a
    # negative stiffness k_v / (1 - w_v^2 / w^2) ~ -2.8 % of mode 1's modal stiffness
    # under the load, ~0.7 % lower f_b,1 on average, 0.4 cycle over 15 s. Compare spectra:
    res = db.simulate(paper_bridge, case1_vehicle, V, dt=2.5e-4)
    a_cf = cf.vehicle_acceleration(paper_bridge, case1_vehicle, V, res.time)
    fe = db.amplitude_spectrum(res.time, res.vehicle_acceleration[0])
    th = db.amplitude_spectrum(res.time, a_cf)
    # (centre, half-width, amplitude tolerance): mode 1's two shifted lines are one bin
    # apart and merge; a 0.4-bin shift changes the merged peak by up to ~20 %. The vehicle
    # line sums the free-vibration parts of every term and carries the neglected
    # interaction most (3.5 % against a converged 80-element mesh, 6 % at 20 elements).
    for f0, half, tol in [(2.07, 0.3, 0.1), (3.83, 0.3, 0.2), (15.3, 0.3, 0.05),
                          (34.4, 0.3, 0.15)]:
        f_fe, a_fe = fe.peak(f0 - half, f0 + half)
        f_th, a_th = th.peak(f0 - half, f0 + half)
        assert abs(f_fe - f_th) <= fe.resolution * 1.001
        assert a_th == pytest.approx(a_fe, rel=tol)
    assert np.max(np.abs(a_cf)) == pytest.approx(np.max(np.abs(res.vehicle_acceleration)),
                                                 rel=0.05)


def test_roughness_part_matches_a_rigid_bridge_run(paper_bridge, case1_vehicle):
    road = db.RoadProfile.iso8608("C", seed=1, convention="paper", reading="literal")
    res = db.simulate(paper_bridge, case1_vehicle, V, road=road, rigid_bridge=True)
    a = cf.roughness_acceleration(case1_vehicle, V, road, res.time)
    # Eq. (25) is exact for a rigid bridge; Newmark's period error at the highest roughness
    # frequency (31.8 Hz, 20 steps per period) is 0.8 %, on a small share: 1 %
    assert np.max(np.abs(res.vehicle_acceleration[0] - a)) < 0.01 * np.max(np.abs(a))


def test_components_start_from_rest_and_corrected_frequencies(paper_bridge, case1_vehicle):
    comp = cf.vehicle_components(paper_bridge, case1_vehicle, V, quantity="displacement",
                                 n_modes=5)
    # zero initial conditions: q(0) = 0 (this is what forces A_3 = -(A_1+A_2+A_4+A_5))
    assert abs(comp.evaluate(np.array([0.0]))[0]) < 1e-12 * comp.amplitude.max()
    qdot0 = -np.sum(comp.amplitude * comp.angular_frequency * np.sin(comp.phase))
    assert abs(qdot0) < 1e-9 * np.max(comp.amplitude * comp.angular_frequency)
    # driving frequencies of mode n: 0 and 2 n pi v / L (not (n -+ 1) pi v / L)
    for n in range(1, 6):
        drv = comp.angular_frequency[(comp.family == "driving") & (comp.mode == n)]
        assert_allclose(np.unique(np.round(drv, 12)), [0.0, 2 * n * np.pi * V / 30.0],
                        atol=1e-12)
    sb = comp.angular_frequency[(comp.family == "shifted bridge") & (comp.mode == 2)]
    w2 = 2 * np.pi * paper_bridge.frequencies(2)[1]
    assert_allclose(np.unique(np.round(sb, 9)), [w2 - 2 * np.pi * V / 30, w2 + 2 * np.pi * V / 30],
                    rtol=1e-4)
    # displacement: the quasi-static sag (driving, 0 Hz) dominates; acceleration: mode 1
    assert comp.dominant(1)[0][2] == "driving"
    acc = cf.vehicle_components(paper_bridge, case1_vehicle, V, n_modes=5)
    assert acc.dominant(1)[0][2:] == ("shifted bridge", 1)


def test_roughness_amplitudes_equal_for_equal_frequencies():
    road = db.RoadProfile.iso8608("B", seed=1, convention="paper", reading="literal")
    a1 = cf.roughness_amplitudes(db.SprungMass(1000.0, 170e3), V, road)
    a2 = cf.roughness_amplitudes(db.SprungMass(100.0, 17e3), V, road)  # Example 3's pair
    a3 = cf.roughness_amplitudes(db.SprungMass(1000.0, 250e3), V, road)
    assert_allclose(a1, a2, rtol=1e-12)  # Eq. (47)
    assert not np.allclose(a1, a3, rtol=1e-2)


def test_closed_form_rejects_what_it_cannot_describe(case1_vehicle):
    two = db.Bridge.continuous([20.0, 20.0], 27.5e9, 0.175, 1000.0, 2.0, 10)
    with pytest.raises(db.InputError, match="single simply supported span"):
        cf.vehicle_acceleration(two, case1_vehicle, V, np.arange(3.0))
    qc = db.QuarterCar(1000.0, 100.0, 170e3, 0.0, 1e6)
    one = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 10)
    with pytest.raises(db.InputError, match="SprungMass"):
        cf.vehicle_acceleration(one, qc, V, np.arange(3.0))
