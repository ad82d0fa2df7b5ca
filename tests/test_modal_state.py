"""The bridge's mode shapes and damping from a passing vehicle (issue 17, first part):
checked against the closed form (the moving force on the paper's beam) and the FE model."""

import warnings

import numpy as np
import pytest

import driveby as db
from driveby import closed_form as cf
from driveby.analysis import coupled_damping, mac

L = 30.0


def _on_bridge(res, i=0):
    on = res.on_bridge(i)
    return res.time[on], on


@pytest.fixture(scope="module")
def crossings():
    """Case 1 bridge and vehicle on a smooth road: undamped at 2 and 10 m/s, Rayleigh 1 %
    and 2 % at 2, 5 and 10 m/s (coarse default mesh of 20 elements: its first two modes
    are within 1e-5 of beam theory)."""
    car = db.presets.case1_vehicle()
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        for z in (0.0, 0.01, 0.02):
            bridge = db.presets.paper_bridge(damping_ratio=z)
            for v in ((2.0, 10.0) if z == 0 else (2.0, 5.0, 10.0)):
                out[z, v] = bridge, db.simulate(bridge, car, v)
    return out


def test_the_closed_form_carrier_is_the_mode_shape():
    # the moving force on the paper's beam (closed form, Eqs. 16-19): the free vibration of
    # mode n felt at the force is -D S/(1 - S^2) sin(w_n t) sin(n pi v t / L); the
    # demodulation recovers sin(n pi x / L) from the contact's deflection, the forced
    # (driving) components at 0 and 2 n pi v / L left aside by the fit (MAC 1 - 1e-6:
    # their leakage into the carrier's band over 15 s)
    bridge = db.presets.paper_bridge()
    car = db.presets.case1_vehicle()
    v = 2.0
    t = np.arange(0.0, L / v, 1e-3)
    q = cf.bridge_modal_response(bridge, car, v, t, n_modes=2)
    u = np.einsum("nt,nt->t", q, np.sin(np.arange(1, 3)[:, None] * np.pi * v * t / L))
    f = np.sqrt(27.5e9 * 0.175 / 1000.0) * (np.arange(1, 3) * np.pi / L) ** 2 / (2 * np.pi)
    ms = db.mode_shapes(t, u, v, L, f)
    for n in range(2):
        exact = np.sin((n + 1) * np.pi * ms.x / L)
        assert mac(ms.shapes[n], exact) > 1 - 1e-6
        assert ms.frequencies[n] == pytest.approx(f[n], rel=1e-4)  # the carrier is w_n


def test_a_decaying_carrier_gives_its_damping_and_its_shape():
    # the model of the estimators exactly: phi(x) e^(-xi w t) cos(w t) plus components the
    # fit must leave aside (a vehicle at 2.1 Hz, a quasi-static drift)
    t = np.arange(0.0, 15.0, 1e-3)
    v, f, xi = 2.0, 3.9, 0.008
    x = v * t
    a = (np.sin(np.pi * x / L) * np.exp(-xi * 2 * np.pi * f * t) * np.cos(2 * np.pi * f * t)
         + 0.5 * np.sin(2 * np.pi * 2.1 * t) + 0.2 * np.sin(np.pi * x / L))
    d = db.damping_ratios(t, a, v, L, [3.8])
    # the other components leak ~1e-5 into the decay rate over 15 s
    assert d.ratio[0] == pytest.approx(xi, abs=5e-5) and d.low[0] <= xi <= d.high[0]
    ms = db.mode_shapes(t, a, v, L, [3.8])
    # the shape's envelope decays along the crossing, |phi| e^(-xi w x / v), to 5 % at the
    # exit: four sines represent it to MAC 0.998 (the basis, not the fit, limits it)
    expected = np.sin(np.pi * ms.x / L) * np.exp(-xi * 2 * np.pi * f * ms.x / v)
    assert mac(ms.shapes[0], expected) > 0.995


@pytest.mark.parametrize("sigma, reason", [
    # the grid spans [-0.1, 1] x ln(1e6) / 15 s = [-0.092, 0.921] 1/s: a carrier decaying
    # at 3 x the top or growing at half the bottom's rate pins the search to an edge,
    # which is a bound (the edge's reason); 0.46 1/s lies inside but leaves
    # exp(-0.46 x 15) = 1e-3 < 0.01 of the amplitude at the exit (the floor's reason)
    (2.76, "outside the searched range [-0.0921, 0.921] 1/s (at or above its top"),
    (-0.2, "outside the searched range [-0.0921, 0.921] 1/s (at or below its bottom"),
    (0.46, "decays below 0.01 of its initial amplitude"),
])
def test_a_damping_refusal_gives_its_true_reason(sigma, reason):
    t = np.arange(0.0, 15.0, 1e-3)
    a = np.sin(np.pi * 2.0 * t / L) * np.exp(-sigma * t) * np.cos(2 * np.pi * 3.9 * t)
    d = db.damping_ratios(t, a, 2.0, L, [3.8])
    assert np.isnan(d.ratio[0]) and reason in d.reason[0], d.reason[0]


@pytest.mark.parametrize("v, record, mode, floor", [
    (2.0, "contact", 0, 0.999), (2.0, "contact", 1, 0.999), (2.0, "body", 0, 0.999),
    (10.0, "contact", 0, 0.999), (10.0, "body", 0, 0.999),
])
def test_fe_mode_shapes_from_the_vehicle(crossings, v, record, mode, floor):
    # the paper's Case 1 (FE, smooth road): MAC against the FE eigenvector at the nodes.
    # The issue asks >= 0.99 (modes 1, 2 at 2 m/s from the contact point, mode 1 from the
    # body, mode 1 at 10 m/s); measured 0.9999+ with the demodulation (0.999 asserted:
    # the carrier's frequency drifts ~1 % along the crossing as the vehicle moves)
    bridge, res = crossings[0.0, v]
    t, on = _on_bridge(res)
    rec = res.contact_acceleration[0][on] if record == "contact" else \
        res.vehicle_acceleration[0][on]
    if record == "contact":  # recovered from the body response, as a user would
        rec = db.contact_point_acceleration(t, res.vehicle_acceleration[0][on],
                                            db.presets.case1_vehicle())
    ms = db.mode_shapes(t, rec, v, L, bridge.frequencies(2))
    modal = bridge.modal_analysis(2)
    fe = np.interp(ms.x, modal.node_positions, modal.vertical_shapes[mode])
    assert mac(ms.shapes[mode], fe) >= floor
    assert ms.quality[mode] > 0.95


def test_the_hilbert_envelope_is_the_2014_method_and_falls_behind_at_speed(crossings):
    # the band-pass + Hilbert estimator (the 2014 paper's) on the same records: good at
    # 2 m/s, behind the demodulation at 10 m/s (the filter's transients and band)
    out = {}
    for v in (2.0, 10.0):
        bridge, res = crossings[0.0, v]
        t, on = _on_bridge(res)
        rec = res.contact_acceleration[0][on]
        fe = np.sin(np.pi * np.linspace(0, L, 101) / L)
        h = db.mode_shapes(t, rec, v, L, bridge.frequencies(1), method="hilbert")
        d = db.mode_shapes(t, rec, v, L, bridge.frequencies(1))
        out[v] = mac(h.shapes[0], fe), mac(d.shapes[0], fe)
    assert out[2.0][0] > 0.99 and out[10.0][0] > 0.98
    assert out[10.0][1] > out[10.0][0]


def test_a_two_span_bridge_signed_first_mode():
    # two equal spans: the first mode is antisymmetric (each span a half sine, opposite
    # signs); the signs are restored across the interior support. MAC >= 0.98 asked.
    bridge = db.Bridge.continuous([20.0, 20.0], 27.5e9, 0.175, 1000.0, 2.0, 10)
    car = db.presets.case1_vehicle()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        res = db.simulate(bridge, car, 4.0)
    t, on = _on_bridge(res)
    ms = db.mode_shapes(t, res.contact_acceleration[0][on], 4.0, 40.0, bridge.frequencies(1))
    modal = bridge.modal_analysis(1)
    fe = np.interp(ms.x, modal.node_positions, modal.vertical_shapes[0])
    assert mac(ms.shapes[0], fe) >= 0.98
    left, right = ms.shapes[0][ms.x < 20.0], ms.shapes[0][ms.x > 20.0]
    assert np.sign(left[np.argmax(np.abs(left))]) == -np.sign(right[np.argmax(np.abs(right))])


@pytest.mark.parametrize("z, v", [(0.01, 2.0), (0.01, 5.0), (0.01, 10.0), (0.02, 5.0),
                                  (0.02, 10.0)])
def test_fe_damping_from_the_vehicle(crossings, z, v):
    # Rayleigh 1 % / 2 % (modes 1 and 2), smooth road: mode 1 within +-0.2 percentage
    # points of the coupled system's damping (the vehicle's mass lowers it ~2 % at
    # midspan: 0.976 % for 1 %; the crossing's average ~0.985 %), which the issue asks
    bridge, res = crossings[z, v]
    t, on = _on_bridge(res)
    d = db.damping_ratios(t, res.contact_acceleration[0][on], v, L, bridge.frequencies(1))
    coupled = np.mean([coupled_damping(bridge, db.presets.case1_vehicle(), [x], 1)[0][0]
                       for x in np.linspace(3.0, 27.0, 9)])
    assert d.reason[0] == ""
    assert abs(d.ratio[0] - coupled) <= 0.002
    assert abs(d.ratio[0] - z) <= 0.002


def test_the_limit_low_speed_high_damping_is_said_not_hidden(crossings):
    # at 2 m/s (15 s on the bridge) a 2 % mode 1 decays to exp(-0.02 * 24.3 * 15) = 7e-4 of
    # its initial amplitude before the vehicle leaves: below the default floor (1 %), the
    # estimate is refused with the reason (xi < ln(100) / (w T) = 1.26 % here)
    bridge, res = crossings[0.02, 2.0]
    t, on = _on_bridge(res)
    d = db.damping_ratios(t, res.contact_acceleration[0][on], 2.0, L, bridge.frequencies(1))
    assert np.isnan(d.ratio[0]) and "decays below" in d.reason[0]


def test_coupled_damping_of_a_light_vehicle_is_the_bridges():
    # a 1 kg vehicle changes next to nothing: the Rayleigh ratio of modes 1 and 2 (the
    # state-space eigenproblem against the ratio the damping was built from) to 1e-6, the
    # damped frequencies to 5e-5 (the vehicle's 1 kg on a 30 t bridge: ~1.5e-5)
    bridge = db.presets.paper_bridge(damping_ratio=0.02)
    ratio, freq = coupled_damping(bridge, db.SprungMass(1.0, 170.0), [15.0], 2)
    assert ratio == pytest.approx([0.02, 0.02], abs=1e-6)
    wd = bridge.frequencies(2) * np.sqrt(1 - 0.02**2)
    assert freq == pytest.approx(wd, rel=5e-5)


@pytest.mark.parametrize("kw, message", [
    ({"method": "svd"}, "`method` must be one of"),
    ({"frequencies": [-1.0]}, "`frequencies` must be positive"),
    ({"speed": 0.0}, "`speed` must be > 0"),
    ({"frequencies": [3.8, 600.0]}, r"`frequencies` \[600.0\] Hz lie outside the record's band"),
    ({"frequencies": [0.1]}, "outside the record's band"),
    ({"time": np.arange(0.0, 5.0, 1e-3)}, "shorter than half a crossing"),
    ({"positions": np.minimum(2.0 * np.arange(0.0, 15.0, 1e-3), 20.0)},
     "must increase on the bridge.*x = 20 m"),
])
def test_bad_input_is_named(kw, message):
    t = kw.get("time", np.arange(0.0, 15.0, 1e-3))
    args = dict(time=t, acceleration=np.sin(t), speed=2.0, bridge_length=L,
                frequencies=[3.8]) | kw
    with pytest.raises(db.InputError, match=message):
        db.mode_shapes(**args)
    if "method" not in kw:  # the damping takes the same record, checked the same way
        with pytest.raises(db.InputError, match=message):
            db.damping_ratios(**args)


def test_several_sensors_fitted_together_see_one_shape():
    # two sensors 4 m apart feel one free vibration through one shape: the joint fit
    # recovers it exactly (the model of the estimator), the carrier common to both
    t = np.arange(0.0, 20.0, 1e-3)
    x = np.stack([2.0 * t - 4.0, 2.0 * t])  # rear sensor 4 m behind the front one
    q = np.cos(2 * np.pi * 3.9 * t + 0.3)
    a = np.where((x >= 0) & (x <= L), np.sin(np.pi * x / L), 0.0) * q
    ms = db.mode_shapes(t, a, 2.0, L, [3.8], positions=x)
    assert mac(ms.shapes[0], np.sin(np.pi * ms.x / L)) > 1 - 1e-9
    with pytest.raises(db.InputError, match="hilbert estimator takes one record"):
        db.mode_shapes(t, a, 2.0, L, [3.8], positions=x, method="hilbert")
    # the short-time FDD on the same sensors, the free vibration decaying (which it does
    # not model: ratios at one instant cancel it): its segments (2 to 6 periods) blur
    # sin(pi x / L) by their Hann-weighted travel, ~1e-5 of MAC measured
    decaying = a * np.exp(-0.2 * t)
    st = db.mode_shapes(t, decaying, 2.0, L, [3.8], positions=x, method="stfdd")
    assert mac(st.shapes[0], np.sin(np.pi * st.x / L)) > 1 - 1e-4
    with pytest.raises(db.InputError, match="stfdd estimator needs several sensors"):
        db.mode_shapes(t, a[1], 2.0, L, [3.8], method="stfdd")
    with pytest.raises(db.InputError, match="need their `positions`"):
        db.mode_shapes(t, a, 2.0, L, [3.8])


def test_a_trucks_axles_as_sensors():
    # VBI-2D's two-axle truck (12.3 t) built from parts, smooth road, 5 m/s: each axle's
    # contact-point record (positions: its wheel's x) and the axles fitted together give
    # mode 1 with MAC >= 0.98 (issue 17), once the carrier follows the coupled frequency
    # along the crossing (a 12 t truck moves it by ~10 %: `carrier`); without it the
    # carrier is sought near the bare frequency and missed
    bridge = db.presets.paper_bridge()
    truck = db.Truck.preset("vbi2d-2axle-E01")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        res = db.simulate(bridge, truck, 5.0, start="approach", approach_length=1.0)
    front = res.front_contact_x[0]
    grid = np.linspace(front.min(), front.max(), 61)
    path = db.coupled_frequencies(bridge, truck, grid[None, :], 1)[:, 0]
    carrier = np.interp(front, grid, path)[None, :]
    modal = bridge.modal_analysis(1)
    fe = np.interp(np.linspace(0, L, 101), modal.node_positions, modal.vertical_shapes[0])
    for j in range(truck.n_contacts):
        ms = db.mode_shapes(res.time, res.contact_acceleration[j], 5.0, L,
                            bridge.frequencies(1), positions=res.contact_x[j], carrier=carrier)
        assert mac(ms.shapes[0], fe) >= 0.98
    joint = db.mode_shapes(res.time, res.contact_acceleration, 5.0, L, bridge.frequencies(1),
                           positions=res.contact_x, carrier=carrier)
    assert mac(joint.shapes[0], fe) >= 0.98
    assert joint.frequencies[0] == pytest.approx(path.mean(), rel=0.02)
    # the short-time FDD of the two axles (ratios at one instant): 0.99997 measured, above
    # the joint demodulation's 0.992 (the truck's weight changes the carrier's amplitude
    # along the crossing, which ratios cancel)
    stfdd = db.mode_shapes(res.time, res.contact_acceleration, 5.0, L, bridge.frequencies(1),
                           positions=res.contact_x, carrier=carrier, method="stfdd")
    assert mac(stfdd.shapes[0], fe) >= 0.999 > mac(joint.shapes[0], fe)
    assert stfdd.quality[0] > 0.9
    blind = db.mode_shapes(res.time, res.contact_acceleration, 5.0, L, bridge.frequencies(1),
                           positions=res.contact_x)
    assert mac(blind.shapes[0], fe) < 0.5
    with pytest.raises(db.InputError, match="`carrier` must be"):
        db.mode_shapes(res.time, res.contact_acceleration, 5.0, L, bridge.frequencies(1),
                       positions=res.contact_x, carrier=carrier[:, :10])


def test_sweeps_run_the_estimators_they_name_and_the_report_shows_them(tmp_path):
    # a sweep's [run] estimators adds each estimator's columns (declared once, in
    # analysis._estimators) to its rows, on its method's record. The paper's class A
    # preset at 5 m/s, Rayleigh 1 %: mode 1's shape, its decay modelled with the damping
    # of the same record, at MAC 0.998 from the contact point and the body, 0.987 from the
    # pair residual (its envelope's factor changes where the second vehicle enters:
    # docs/identification.md) and 0.99993 from the two vehicles as sensors (STFDD); the
    # roughness realisation moves these by ~1e-3 (asserted with that margin)
    from driveby.analysis import estimators
    from driveby.app import report, sweep
    from driveby.app.sweep import storage

    spec = sweep.parse_spec({"bridge": {"damping_ratio": 0.01},
                             "run": {"estimators": ["shape", "shape_single", "shape_pair",
                                                    "shape_sensors", "damping"], "n_modes": 1,
                                     "convention": "paper", "reading": "literal"},
                             "grid": {"speed": [5.0], "seed": [1, 2], "road_class": ["A"]}})
    rows = sweep.evaluate_points(spec, spec.points())
    shape, damping = (e for e in estimators() if e.name in ("shape", "damping"))
    for est in (shape, damping):
        for name, _, _ in est.columns(1):
            assert name in rows[0], name
    for r in rows:
        assert r["shape_status"] == "ok" and r["shape_mac_1"] > 0.99
        assert r["shape_single_mac_1"] > 0.99 and r["shape_pair_mac_1"] > 0.97
        assert r["shape_sensors_status"] == "ok" and r["shape_sensors_mac_1"] > 0.999
        # measured 0.975 % and 1.062 % (coupled 0.987 %): the 0.2 points
        assert r["damping_status"] == "ok" and abs(r["damping_error_1"]) < 0.002
        assert r["damping_coupled_1"] == pytest.approx(0.00987, abs=2e-4)
    d = tmp_path / "runs"
    d.mkdir()
    storage.write_part(d, rows, 0, sweep=storage.mark_sweep(d, spec))
    page = report.write_report(d).read_text()
    assert "mode shape (contact point)" in page and "2 of 2 rows estimated" in page
    # none asked: no columns, no cost
    plain = sweep.parse_spec({"grid": {"speed": [5.0], "seed": [1]}, "run": {"n_modes": 1}})
    assert not any(k.startswith("shape_") for k in sweep.evaluate_points(plain, plain.points())[0])
    with pytest.raises(db.InputError, match="not an estimator"):
        sweep.parse_spec({"grid": {"speed": [5.0]}, "run": {"estimators": ["svd"]}})


def test_identify_gives_shapes_and_damping_on_the_command_line(crossings, tmp_path, capsys):
    # `driveby identify REC --shapes --damping --bridge FILE`: the body record of the Case 1
    # vehicle (2 m/s, Rayleigh 1 %) through --mass/--stiffness (the contact-point
    # response), its shapes against the FE ones of the file's [bridge] (MAC >= 0.99 for
    # mode 1, as the library test asks of the same record) and the damping within 0.2 points
    from driveby.app import cli

    bridge, res = crossings[0.01, 2.0]
    t, on = _on_bridge(res)
    rec = tmp_path / "rec.csv"
    rows = np.column_stack([t, res.vehicle_acceleration[0][on], res.front_contact_x[0][on]])
    np.savetxt(rec, rows, delimiter=",", header="time,acceleration,position", comments="")
    spec = tmp_path / "bridge.toml"
    spec.write_text("[bridge]\ndamping_ratio = 0.01\n")
    car = db.presets.case1_vehicle()
    out = tmp_path / "id"
    args = ["identify", str(rec), "--bridge-length", "30", "--speed", "2", "--expected",
            ",".join(f"{f:.4f}" for f in bridge.frequencies(2)), "--mass", str(car.mass),
            "--stiffness", str(car.stiffness), "--shapes", "--damping", "--bridge", str(spec),
            "--out", str(out)]
    assert cli.main(args) == 0
    printed = capsys.readouterr().out
    assert "mode shapes (demodulation)" in printed and "damping ratios" in printed
    import re

    # each interval written [low, high] (a dash would read as a minus sign)
    assert re.search(r"\(95 %: \[-?\d+\.\d{3}, -?\d+\.\d{3}\] %\)", printed), printed
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["shapes"][0]["mac"] >= 0.99
    assert abs(summary["damping"][0]["ratio"] - 0.01) <= 0.002
    table = np.loadtxt(out / "shapes.csv", delimiter=",", skiprows=1)
    assert table.shape[1] == 1 + 2 + 2 and (out / "shapes.png").stat().st_size > 0
    # bad input: one line, status 2
    for extra, message in ((["--shapes"], "--shapes/--damping need --expected"),
                           (["--bridge", str(spec)], "--bridge gives the reference shapes")):
        base = ["identify", str(rec), "--bridge-length", "30", "--speed", "2"]
        if "--bridge" in extra:
            base += ["--expected", "4.1"]
        assert cli.main(base + extra) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and "\n" not in err, err


def test_a_damped_bridges_shape_needs_its_decay_taken_out(crossings):
    # Rayleigh 1 % at 2 m/s: the free vibration of mode 1 decays to e^-3.6 over the
    # crossing, so the carrier's envelope is the shape times the decay (MAC 0.70 measured);
    # with the damping of the same record passed in, the fit models the decay and the
    # shape is mode 1's again (0.9997 measured; >= 0.99 asked, as for the undamped bridge)
    bridge, res = crossings[0.01, 2.0]
    t, on = _on_bridge(res)
    a = res.contact_acceleration[0][on]
    fb = bridge.frequencies(1)
    modal = bridge.modal_analysis(1)
    plain = db.mode_shapes(t, a, 2.0, L, fb)
    d = db.damping_ratios(t, a, 2.0, L, fb)
    decayed = db.mode_shapes(t, a, 2.0, L, fb, damping=d.ratio)
    fe = np.interp(plain.x, modal.node_positions, modal.vertical_shapes[0])
    assert mac(plain.shapes[0], fe) < 0.9  # the bias is real
    assert mac(decayed.shapes[0], fe) >= 0.99
    with pytest.raises(db.InputError, match="`damping` must hold one ratio per frequency"):
        db.mode_shapes(t, a, 2.0, L, fb, damping=[0.01, 0.02])
    # the estimate itself: its carriers reused (no second search), its ratios the decay
    reused = db.mode_shapes(t, a, 2.0, L, fb, damping=d)
    # the searches find the same carrier on the same record to a fraction of their
    # 0.1/T grid; the shape's MAC then differs only by that
    assert reused.frequencies[0] == pytest.approx(decayed.frequencies[0], abs=0.01 / 15.0)
    assert mac(reused.shapes[0], decayed.shapes[0]) > 1 - 1e-6
    with pytest.raises(db.InputError, match="`damping` estimates 1 modes"):
        db.mode_shapes(t, a, 2.0, L, bridge.frequencies(2), damping=d)


def test_the_searches_helpers_against_their_direct_forms():
    # the sines by recurrence against np.sin (round-off: ~k ulp a step); the Butterworth
    # sections paired by conjugates against scipy's "sos" (same response to round-off)
    from scipy.signal import butter, sosfreqz

    from driveby.analysis._carrier import lowpass_sos, sines

    x = np.linspace(0.0, L, 997)
    ks = np.array([1, 2, 3, 5, 8, 13])
    assert np.allclose(sines(x, L, ks), np.sin(np.outer(x, ks) * np.pi / L), atol=1e-12)
    for wn in (0.002, 0.05, 0.5):
        _, ours = sosfreqz(lowpass_sos(8, wn), 2048)
        _, theirs = sosfreqz(butter(8, wn, output="sos"), 2048)
        assert np.max(np.abs(ours - theirs)) < 1e-9


def test_the_baseband_search_finds_a_carrier_among_others():
    # a carrier at 3.93 Hz (shape sin(pi x / L)), a stronger vehicle component at 3.4 Hz
    # inside the search span's reach and white noise: the search on the baseband record
    # finds 3.93 Hz to 0.02/T (a fifth of its grid; the noise moves it less); near 6 Hz,
    # where there is no carrier, the fit is the noise's: each of its 5 coefficients
    # ~0.3 sqrt(2 / N) = 0.0025 m/s^2 (N = 30 000 samples), their sum along x < 0.05
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 15.0, 5e-4)
    x = 2.0 * t
    a = (np.sin(np.pi * x / L) * np.cos(2 * np.pi * 3.93 * t + 0.4)
         + 2.0 * np.sin(2 * np.pi * 3.4 * t) + 0.3 * rng.standard_normal(t.size))
    ms = db.mode_shapes(t, a, 2.0, L, [3.8, 6.0])
    assert ms.frequencies[0] == pytest.approx(3.93, abs=0.02 / 15.0)
    assert mac(ms.shapes[0], np.sin(np.pi * ms.x / L)) > 0.999
    assert ms.quality[0] > 0.99
    assert np.max(ms.envelope[1]) < 0.05 < 0.9 < np.max(ms.envelope[0])


def test_three_connected_vehicles_residuals_give_the_shape_on_a_rough_road():
    # He, Yang and Yan (2023): three Case 1 vehicles 7 m apart, ISO class C (standard
    # reading), 10 m approach, 5 m/s. Each vehicle's own contact-point record is swamped by
    # the roughness (MAC 0.005 measured for mode 1); the residuals of consecutive vehicles,
    # at one instant, are phi(x_i) times one common factor with the roughness removed, and
    # their short-time FDD gives mode 1 at MAC 0.99995 (0.99 asked of a smooth road)
    bridge = db.presets.paper_bridge()
    car = db.presets.case1_vehicle()
    road = db.RoadProfile.iso8608("C", seed=1, convention="iso", reading="standard")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        res = db.simulate(bridge, [car, car, car], 5.0, offsets=[0.0, 7.0, 14.0], road=road,
                          start="approach", approach_length=10.0)
    fb = bridge.frequencies(1)
    modal = bridge.modal_analysis(1)
    fe = np.interp(np.linspace(0, L, 101), modal.node_positions, modal.vertical_shapes[0])
    r = db.analysis.connected_residuals(res)
    assert r.acceleration.shape == r.position.shape == (2, r.time.size)
    assert r.spacing == pytest.approx(7.0, rel=1e-9)
    assert np.all(np.abs(r.position[1] - r.position[0] - 7.0) < 1e-6)  # one instant
    st = db.mode_shapes(r.time, r.acceleration, 5.0, L, fb, positions=r.position,
                        method="stfdd")
    assert mac(st.shapes[0], fe) >= 0.99
    own = db.contact_point_acceleration(res.time, res.vehicle_acceleration[0], car)
    on = res.on_bridge(0)
    alone = db.mode_shapes(res.time[on], own[on], 5.0, L, fb, positions=res.contact_x[0][on])
    assert mac(alone.shapes[0], fe) < 0.5  # what the residuals remove
    with pytest.raises(db.InputError, match="three or more vehicles"):
        db.analysis.connected_residuals(db.simulate(bridge, [car, car], 5.0, offsets=[0.0, 7.0]))
    with pytest.raises(db.InputError, match="equal spacings"):
        db.analysis.connected_residuals(db.simulate(bridge, [car, car, car], 5.0,
                                           offsets=[0.0, 7.0, 10.0]))


def test_a_sweep_maps_the_three_vehicle_residuals_batched_as_point_by_point():
    # "shape_residuals" asks for a third run per point (three vehicles at the spacing):
    # batched (one simulate_batch per group, a class a scale of its seed's road) and point
    # by point they agree to round-off (1e-9 asserted; 1e-12 measured); on ISO A and C with
    # a 200 Hz sensor and its noise, mode 1 at MAC 0.9995-0.99999 measured where the two
    # vehicles as sensors give 0.05-0.43 (the roughness in each record)
    from driveby.app import sweep
    from driveby.app.sweep.run import evaluate_point

    spec = sweep.parse_spec({
        "bridge": {"damping_ratio": 0.01},
        "run": {"estimators": ["shape_residuals", "shape_sensors"], "n_modes": 1,
                "convention": "iso", "reading": "standard"},
        "grid": {"speed": [5.0], "seed": [1, 2], "road_class": ["A", "C"], "spacing": [7.0],
                 "approach_length": [10.0], "noise_rms": [1e-3], "sampling_rate": [200.0]}})
    points = spec.points()
    rows = sweep.evaluate_points(spec, points)
    for p, r in zip(points, rows, strict=True):
        assert r["shape_residuals_status"] == "ok" and r["shape_residuals_mac_1"] > 0.99
        assert r["shape_sensors_mac_1"] < 0.9
        alone = evaluate_point(spec, p)
        assert alone["shape_residuals_mac_1"] == pytest.approx(r["shape_residuals_mac_1"],
                                                              abs=1e-9)


def test_the_damping_interval_covers_the_truth_at_its_rate():
    # a decaying carrier (xi = 0.8 %) in white noise (0.2 m/s^2 rms at 1 kHz), 40 seeds:
    # the 95 % interval covers the truth in >= 34 of 40 (at a true 95 %, P(<= 33) = 3 %),
    # and is no wider than three times the estimates' spread (measured 1.1 times: the
    # interval uses the in-band residual, whose correlation the band's filter sets; the
    # filters' mirror padding keeps the edges' transients out of it)
    t = np.arange(0.0, 15.0, 1e-3)
    v, f, xi = 2.0, 3.9, 0.008
    clean = (np.sin(np.pi * v * t / L) * np.exp(-xi * 2 * np.pi * f * t)
             * np.cos(2 * np.pi * f * t))
    est, covered, half = [], 0, []
    for seed in range(40):
        a = clean + 0.2 * np.random.default_rng(seed).standard_normal(t.size)
        d = db.damping_ratios(t, a, v, L, [3.8])
        est.append(d.ratio[0])
        covered += int(d.low[0] <= xi <= d.high[0])
        half.append((d.high[0] - d.low[0]) / 2 / 1.96)
    assert covered >= 34
    assert np.mean(half) < 3 * np.std(est)
    assert abs(np.mean(est) - xi) < 3 * np.std(est) / np.sqrt(40)  # unbiased to its spread


def test_the_pair_residuals_shape_is_limited_by_what_it_covers_and_its_factor():
    # two Case 1 vehicles 7 m apart, smooth road, 5 m/s. Under the on-bridge start the
    # front vehicle starts at x = 7 m: the residual covers [7, 30] m only (`observed`),
    # and the shape beyond it is extrapolation (MAC 0.07 over the whole bridge). From a
    # 10 m approach it covers the bridge, and mode 1's MAC is 0.983 measured (the
    # residual's envelope factor |q(t) - q(t - s / v)| changes where the rear vehicle
    # enters and the front one leaves); a single vehicle's contact point gives 0.9999
    bridge = db.presets.paper_bridge()
    car = db.presets.case1_vehicle()
    fb = bridge.frequencies(1)
    modal = bridge.modal_analysis(1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for start, low, high in (({}, 0.0, 0.2), ({"start": "approach",
                                                   "approach_length": 10.0}, 0.95, 0.999)):
            two = db.simulate(bridge, [car, car], 5.0, offsets=[0.0, 7.0], **start)
            p = db.subtract_pair(two, response="contact")
            ms = db.mode_shapes(p.time, p.acceleration, 5.0, L, fb, positions=p.position)
            fe = np.interp(ms.x, modal.node_positions, modal.vertical_shapes[0])
            assert low <= mac(ms.shapes[0], fe) <= high
            if not start:
                assert ms.observed[0] == pytest.approx(7.0, abs=0.01)
            else:
                assert ms.observed[0] < 0.01 and ms.observed[1] > L - 0.01


def test_a_speed_history_takes_its_positions_from_the_motion():
    # Case 1 accelerating from 2 m/s at 0.4 m/s^2 (8.2 s on the bridge, leaving at 5.3 m/s),
    # smooth road: with the contact's positions from the motion, modes 1 and 2 at MAC
    # 0.99997 / 0.99998 measured; read as v t from the initial speed, 0.23 / 0.41
    bridge = db.presets.paper_bridge()
    car = db.presets.case1_vehicle()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        res = db.simulate(bridge, car, db.ConstantAcceleration(2.0, 0.4))
    on = res.on_bridge(0)
    t, a, x = res.time[on], res.contact_acceleration[0][on], res.contact_x[0][on]
    modal = bridge.modal_analysis(2)
    moved = db.mode_shapes(t, a, 2.0, L, bridge.frequencies(2), positions=x)
    naive = db.mode_shapes(t, a, 2.0, L, bridge.frequencies(2))
    for k in range(2):
        fe = np.interp(moved.x, modal.node_positions, modal.vertical_shapes[k])
        assert mac(moved.shapes[k], fe) >= 0.999 > 0.9 > mac(naive.shapes[k], fe)
