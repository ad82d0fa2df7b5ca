"""The VBI solver against exact and published solutions (docs/verification.md)."""

import warnings

import numpy as np
import pytest
from conftest import PAPER_ANALYTIC_FREQUENCIES, PAPER_BRIDGE
from numpy.testing import assert_allclose
from reference import fryba_midspan
from scipy.linalg import eigh

import driveby as db
from driveby import presets

L, E, I, MBAR = 30.0, 27.5e9, 0.175, 1000.0


@pytest.mark.parametrize("alpha, ratio", [(0.1, 1.0965), (0.5, 1.7054), (0.617, 1.7317)])
def test_moving_force_matches_fryba_series(paper_bridge, alpha, ratio):
    # A sprung mass on a 1 N/m spring (f_v = 0.005 Hz) is a moving constant force.
    v = alpha * 2 * PAPER_ANALYTIC_FREQUENCIES[0] * L
    res = db.simulate(paper_bridge, db.SprungMass(1000.0, 1.0), v)
    w = res.bridge_displacement(15.0)
    exact = fryba_midspan(res.time, 1000.0 * 9.81, v, L, E * I, MBAR)
    # Hermite elements are exact statically at the nodes; the dynamic error is that of
    # the FE frequencies (< 1e-4) and Newmark (period error <= 1e-3 on mode 3, whose share
    # of the midspan deflection is < 1 %): 0.5 % of the peak is the bound.
    assert np.max(np.abs(w - exact)) < 5e-3 * np.max(np.abs(exact))
    static = 1000.0 * 9.81 * L**3 / (48 * E * I)
    assert static == pytest.approx(1.14662e-3, rel=1e-5)
    # docs/verification.md quotes the dynamic amplification to 4-5 digits
    assert -w.min() / static == pytest.approx(ratio, rel=1e-3)


V01 = dict(presets.V01_BRIDGE)


@pytest.fixture(scope="module")
def v01_bridge():
    return db.Bridge.simply_supported(n_elements=60, **V01)


@pytest.fixture(scope="module")
def ramp():
    # rises linearly by 0.01 m between L/3 and L/2 and stays there; exact slope of the
    # piecewise-linear profile (right-hand slope at the corners)
    return db.RoadProfile.from_samples([-1.0, 25 / 3, 12.5, 26.0], [0.0, 0.0, 0.01, 0.01])


@pytest.mark.parametrize(
    "case, damping, reference, t_peak, rtol",
    [
        # docs/verification.md: 100-mode Newmark reference. 0.1 % for smooth and ramp ...
        ("smooth", 0.0, 4.18545e-4, 0.436, 1e-3),
        ("ramp", 0.0, 4.67210e-4, 0.454, 1e-3),
        # ... 0.3 % with damping: the damper sees the slope jump at the ramp's corners,
        # which each solver samples differently (an exact-slope 100-mode run: -0.09 %)
        ("ramp", 4.0e5, 4.62597e-4, 0.424, 3e-3),
    ],
)
def test_vbi2d_v01_max_midspan_deflection(v01_bridge, ramp, case, damping, reference, t_peak, rtol):
    assert_allclose(v01_bridge.frequencies(3), [4.0915, 16.366, 36.824], rtol=1e-4)
    road = ramp if case == "ramp" else None
    res = db.simulate(v01_bridge, db.SprungMass(5750.0, 1.595e6, damping), 25.0, road=road)
    w = res.bridge_displacement(12.5)
    i = int(np.argmin(w))
    assert -w[i] == pytest.approx(reference, rel=rtol)
    # the time of the peak to within a few steps of the reference's 1 ms grid
    assert res.time[i] == pytest.approx(t_peak, abs=3e-3)


def test_case1_smooth_road_spectrum_peaks(paper_bridge, case1_vehicle):
    res = db.simulate(paper_bridge, case1_vehicle, 2.0)
    spec = res.spectrum(0)
    # T = 15 s: resolution 1/T = 0.067 Hz; a peak lies within one bin of the true line
    res_hz = spec.resolution
    assert res_hz == pytest.approx(1 / 15, rel=1e-3)
    f_v = case1_vehicle.frequency
    assert f_v == pytest.approx(2.0752, rel=1e-4)
    fv_peak, _ = spec.peak(1.5, 2.6)
    assert abs(fv_peak - f_v) <= res_hz
    # mode 1 shifted: f_b,1 +- v/(2L) = 3.795, 3.862 Hz, one bin apart (merged peak)
    fb_peak, fb_amp = spec.peak(3.0, 5.0)
    assert 3.795 - res_hz <= fb_peak <= 3.862 + res_hz
    # and it is the largest line of the spectrum
    assert fb_amp == pytest.approx(spec.amplitude.max())


def _modal_coordinate(bridge, res):
    k, m, _ = bridge.matrices()
    _, vec = eigh(k, m, subset_by_index=[0, 0])
    return res.bridge_dof_displacement @ (m @ vec[:, 0])


@pytest.mark.parametrize("zeta", [0.0, 0.02])
def test_newmark_converges_at_second_order(case1_vehicle, zeta):
    bridge = db.Bridge.simply_supported(n_elements=20, damping_ratio=zeta, **PAPER_BRIDGE)
    dts = (2e-3, 1e-3, 5e-4, 2.5e-4)
    runs = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        for dt in dts:
            r = db.simulate(bridge, case1_vehicle, 2.0, dt=dt)
            s = round(dts[0] / dt)
            runs[dt] = {
                "vehicle displacement": r.vehicle_displacement[0][::s],
                "bridge mode 1": _modal_coordinate(bridge, r)[::s],
                "vehicle acceleration": r.vehicle_acceleration[0][::s],
                "midspan": r.bridge_displacement(15.0)[::s],
            }
    # Undamped, the FE model's highest modes (far above 1/dt) are never resolved and keep
    # ringing; they pollute the midspan and the acceleration but not the vehicle
    # displacement or the first-mode coordinate. Rayleigh damping removes them.
    names = list(runs[dts[0]]) if zeta > 0 else ["vehicle displacement", "bridge mode 1"]
    for name in names:
        err = [np.max(np.abs(runs[a][name] - runs[b][name])) for a, b in zip(dts, dts[1:], strict=False)]
        orders = np.log2(np.array(err[:-1]) / np.array(err[1:]))
        assert_allclose(orders, 2.0, atol=0.1, err_msg=name)


def test_element_doubling_changes_case1_response_little(paper_bridge, case1_vehicle):
    fine = db.Bridge.simply_supported(n_elements=40, **PAPER_BRIDGE)
    coarse_res = db.simulate(paper_bridge, case1_vehicle, 2.0, dt=2.5e-4)
    fine_res = db.simulate(fine, case1_vehicle, 2.0, dt=2.5e-4)

    def rel(a, b):
        return np.max(np.abs(a - b)) / np.max(np.abs(b))

    # measured 0.35 %, 0.006 % and 0.001 %: the vehicle acceleration depends on the
    # deflection right under the load, which converges slowest (kink under the load)
    assert rel(coarse_res.vehicle_acceleration, fine_res.vehicle_acceleration) < 0.01
    assert rel(coarse_res.vehicle_displacement, fine_res.vehicle_displacement) < 1e-3
    assert rel(coarse_res.bridge_displacement(15.0), fine_res.bridge_displacement(15.0)) < 1e-4


def test_rigid_bridge_harmonic_road_matches_closed_form():
    # one harmonic r = d cos(k x + theta) under an undamped sprung mass from rest at
    # x = 0 (start "on-bridge": road at t = 0 not compensated): Duhamel gives
    # q = w^2 d / (w^2 - W^2) [cos(W t + th) - cos th cos w t + (W / w) sin th sin w t]
    # with W = k v (the roughness part of Eq. 21, with its denominator w_v^2).
    bridge = db.Bridge.simply_supported(n_elements=4, **PAPER_BRIDGE)
    d, k, th, v = 0.002, 2 * np.pi * 0.5, 0.7, 2.0
    road = db.RoadProfile.from_harmonics([k], [d], [th])
    car = db.SprungMass(1000.0, 170e3)
    res = db.simulate(bridge, car, v, road=road, rigid_bridge=True, dt=1e-4)
    w, big_w, t = np.sqrt(170.0), k * v, res.time
    amp = w**2 * d / (w**2 - big_w**2)
    q = amp * (np.cos(big_w * t + th) - np.cos(th) * np.cos(w * t)
               + big_w / w * np.sin(th) * np.sin(w * t))
    qdd = amp * (-(big_w**2) * np.cos(big_w * t + th) + w**2 * np.cos(th) * np.cos(w * t)
                 - big_w * w * np.sin(th) * np.sin(w * t))
    # Newmark phase error (w dt)^2 / 12 ~ 1.4e-7 per radian over ~200 rad: < 1e-4
    assert np.max(np.abs(res.vehicle_displacement[0] - q)) < 1e-4 * np.max(np.abs(q))
    assert np.max(np.abs(res.vehicle_acceleration[0] - qdd)) < 1e-4 * np.max(np.abs(qdd))
    # the contact point is the road itself; the force is weight plus spring
    assert_allclose(res.contact_displacement[0], d * np.cos(k * v * t + th), atol=1e-12)
    assert_allclose(res.contact_force[0], -1000 * 9.81 + 170e3 * (q - res.contact_displacement[0]),
                    atol=1e-4 * 170e3 * np.max(np.abs(q)))


def test_contact_acceleration_is_the_second_derivative_of_contact_displacement(paper_bridge):
    road = db.RoadProfile.iso8608("B", seed=2)
    car = db.SprungMass(1000.0, 170e3, 2e3)
    res = db.simulate(paper_bridge, car, db.ConstantAcceleration(1.0, 0.2), road=road)
    u, t = res.contact_displacement[0], res.time
    num = np.gradient(np.gradient(u, t), t)
    inner = slice(10, -10)
    # central differences: error ~ dt^2 u'''' / 12, well under 1 % of the peak here
    scale = np.max(np.abs(res.contact_acceleration[0]))
    assert np.max(np.abs(num[inner] - res.contact_acceleration[0][inner])) < 0.01 * scale
    assert_allclose(np.gradient(u, t)[inner], res.contact_velocity[0][inner],
                    atol=1e-3 * np.max(np.abs(res.contact_velocity[0])))


def test_approach_start_begins_at_rest_on_the_road():
    bridge = db.Bridge.simply_supported(n_elements=10, **PAPER_BRIDGE)
    road = db.RoadProfile.iso8608("C", seed=9)
    qc = db.QuarterCar(body_mass=1000.0, axle_mass=100.0, suspension_stiffness=170e3,
                       suspension_damping=2e3, tyre_stiffness=1e6)
    res = db.simulate(bridge, [qc, qc], 5.0, offsets=[0.0, 6.0], road=road, start="approach",
                      approach_length=4.0, exit_length=1.0)
    x_front = res.front_contact_x[1, 0]
    assert x_front == pytest.approx(-4.0)
    assert res.front_contact_x[0, 0] == pytest.approx(-10.0)
    # static equilibrium on the road: both DOFs displaced by the road's elevation (the
    # solver evaluates the road on a local grid, this call on the full one: they agree to
    # the interpolation error, ~1e-5 of the rms at worst)
    r0 = road.elevation(np.array([-10.0, -4.0]))
    assert_allclose(res.vehicle(0).displacement[:, 0], [r0[0], r0[0]], rtol=1e-4)
    assert_allclose(res.vehicle(0).displacement[:, 0], res.road_elevation[0, 0], rtol=1e-12)
    assert_allclose(res.vehicle(1).velocity[:, 0], 0.0)
    # ends when the rear vehicle has left the bridge plus the exit length
    assert res.front_contact_x[0, -1] == pytest.approx(L + 1.0, abs=5.0 * res.dt)
    assert not res.on_bridge(0)[0] and res.on_bridge(0).any()


def test_time_step_rule_and_warning(paper_bridge, case1_vehicle):
    rule = db.time_step_rule(paper_bridge, [case1_vehicle], 2.0, db.RoadProfile.smooth())
    w3 = 2 * np.pi * paper_bridge.frequencies(3)[-1]
    assert db.model._newmark.period_error(w3 * rule.bridge) == pytest.approx(1e-3, rel=1e-6)
    assert rule.vehicle == pytest.approx(1 / (20 * case1_vehicle.frequency))
    paper_road = db.RoadProfile.iso8608("B", seed=1, convention="paper")  # standard reading
    rough = db.time_step_rule(paper_bridge, [case1_vehicle], 2.0, paper_road)
    assert rough.road == pytest.approx(1 / (20 * 100.02 * 2.0), rel=1e-3)  # 200 Hz
    with pytest.warns(db.TimeStepWarning, match="coarser"):
        db.simulate(paper_bridge, case1_vehicle, 2.0, dt=1e-3)


def test_newmark_period_error_formula_against_a_newmark_oscillator():
    w, dt = 2 * np.pi, 0.05
    c = db.model.AVERAGE_ACCELERATION.constants(dt)
    u, v, a = 1.0, 0.0, -(w**2)
    keff = w**2 + c[0]
    us = [u]
    for _ in range(4000):
        un = (c[0] * u + c[2] * v + c[3] * a) / keff
        an = c[0] * (un - u) - c[2] * v - c[3] * a
        v = v + c[6] * a + c[7] * an
        u, a = un, an
        us.append(u)
    us = np.array(us)
    ups = np.flatnonzero((us[:-1] < 0) & (us[1:] >= 0))
    t_up = (ups + -us[ups] / (us[ups + 1] - us[ups])) * dt
    period = np.mean(np.diff(t_up))
    # zero crossings by linear interpolation: error << the 8e-3 elongation measured
    assert period / 1.0 - 1 == pytest.approx(db.model._newmark.period_error(w * dt), rel=1e-3)


def test_stale_kernel_caches_are_dropped(tmp_path):
    # numba keys a cache by the defining file only: a kernel's cache older than the helpers
    # it compiles in (_steps.py) must go; other modules' caches, .pyc files and caches
    # newer than the helpers stay
    import os
    import time

    from driveby.solver._cache import drop_stale

    (tmp_path / "_steps.py").write_text("")
    module = tmp_path / "_k.py"
    module.write_text("")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    now = time.time()
    old = [cache / "_k.f-1.py311.nbi", cache / "_k.f-1.py311.1.nbc"]
    kept = [cache / "_other.f-1.py311.nbi", cache / "_k.cpython-311.pyc"]
    for p in old + kept:
        p.write_text("x")
        os.utime(p, (now - 100, now - 100))
    fresh = cache / "_k.g-9.py311.nbi"
    fresh.write_text("x")
    os.utime(fresh, (now + 100, now + 100))
    os.utime(tmp_path / "_steps.py", (now, now))
    assert sorted(drop_stale(str(module), ("_steps",))) == sorted(old)
    assert all(p.exists() for p in [*kept, fresh])
    assert drop_stale(str(tmp_path / "_none.py"), ("_missing",)) == []  # never raises


def test_the_kernels_caches_are_not_older_than_their_helpers():
    # after import, no cache file of a kernel predates _steps.py (drop_stale ran)
    from pathlib import Path

    from driveby.solver import _batch_kernel, _kernel, _modal_kernel, _passes_kernel, _steps

    steps = Path(_steps.__file__).stat().st_mtime
    for module in (_kernel, _batch_kernel, _modal_kernel, _passes_kernel):
        here = Path(module.__file__)
        for f in (here.parent / "__pycache__").glob(here.stem + ".*.nb[ic]"):
            assert f.stat().st_mtime >= steps, f
