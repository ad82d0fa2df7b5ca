"""Campaigns (issue 18, first part): damage as stiffness loss and support springs, their
frequency shifts against closed forms, many passes over one road, and a detector whose
false-alarm rate and power are checked by repetition."""

from dataclasses import replace

import numpy as np
import pytest

import driveby as db
from driveby.campaign import (
    Campaign,
    DetectionRate,
    Distribution,
    Temperature,
    detect,
    detection_rate,
    minimum_detectable_damage,
    run_campaign,
)
from driveby.model import StiffnessLoss, damaged, first_order_shift, strain_energy_share

L = 30.0


def test_a_uniform_loss_scales_the_frequencies_by_its_square_root():
    # K -> (1 - alpha) K with M unchanged: omega -> omega sqrt(1 - alpha), exactly (to the
    # eigensolver's ~1e-11)
    bridge = db.presets.paper_bridge()
    for alpha in (0.1, 0.3):
        hurt = damaged(bridge, StiffnessLoss(L / 2, L, alpha))
        np.testing.assert_allclose(hurt.frequencies(3) / bridge.frequencies(3),
                                   np.sqrt(1 - alpha), rtol=1e-9)


def test_a_local_loss_shifts_the_frequency_as_its_strain_energy_share():
    # a 3 m zone at midspan of the paper's bridge (60 elements of 0.5 m: the zone is six).
    # The zone's share of mode 1's strain energy in closed form (phi'' ~ sin(pi x / L)):
    # int_zone sin^2 / int_0^L sin^2, against the FE's element energies (1e-3: the mesh).
    # The first order -alpha share / 2 against the FE shift: its relative error grows as
    # alpha (the softened zone draws the curvature in; measured 1.7 % at 0.02, 9.3 % at
    # 0.1, 52 % at 0.4); holding the moments (flexibility form) stays within 0.5 %
    bridge = db.presets.paper_bridge(n_elements=60)
    lo, hi = L / 2 - 1.5, L / 2 + 1.5
    x = np.linspace(lo, hi, 20001)
    share = np.trapezoid(np.sin(np.pi * x / L) ** 2, x) / (L / 2)
    np.testing.assert_allclose(strain_energy_share(bridge, (lo, hi), 1)[0], share, rtol=1e-3)
    errors, flexible = [], []
    for alpha in (0.02, 0.05, 0.1, 0.2, 0.4):
        hurt = damaged(bridge, StiffnessLoss(L / 2, 3.0, alpha))
        shift = hurt.frequencies(1)[0] / bridge.frequencies(1)[0] - 1
        errors.append(abs(shift / first_order_shift(share, alpha) - 1))
        flexible.append(abs(shift / first_order_shift(share, alpha, form="flexibility") - 1))
    assert errors[0] < 0.03 and errors[2] < 0.10  # first order: to ~10 % up to alpha 0.1
    assert np.all(np.diff(errors) > 0)
    assert max(flexible) < 0.005


def test_a_stiff_support_spring_makes_a_simple_span_pinned_clamped():
    # a rotational spring at one support: from 0 (simply supported, f ratio 1) to very stiff
    # (pinned-clamped: (3.9266 / pi)^2 = 1.5622, the first root of tan(bL) = tanh(bL));
    # 60 elements: the FE's own discretisation ~1e-5
    bridge = db.presets.paper_bridge(n_elements=60)
    f0 = bridge.frequencies(1)[0]
    ei = float(bridge.flexural_rigidity[0])
    ratios = [damaged(bridge, support_springs=[k * ei / L, 0.0]).frequencies(1)[0] / f0
              for k in (0.0, 1.0, 10.0, 1e6)]
    beta = 3.926602312047919  # tan(x) = tanh(x), first root
    assert ratios[0] == pytest.approx(1.0, abs=1e-12)
    assert ratios[-1] == pytest.approx((beta / np.pi) ** 2, rel=1e-4)
    assert np.all(np.diff(ratios) > 0)
    with pytest.raises(db.InputError, match="one stiffness per support"):
        damaged(bridge, support_springs=[1.0])


def test_bad_damage_and_campaigns_are_named():
    bridge = db.presets.paper_bridge()
    with pytest.raises(db.InputError, match=r"`severity` must lie in \(0, 1\)"):
        StiffnessLoss(15.0, 2.0, 1.2)
    with pytest.raises(db.InputError, match="reaches outside the 30 m bridge"):
        damaged(bridge, StiffnessLoss(29.5, 2.0, 0.1))
    car = db.presets.case1_vehicle()
    with pytest.raises(db.InputError, match="`n_passes` must be"):
        Campaign(bridge, car, None, 0, Distribution.fixed(5.0))
    with pytest.raises(db.InputError, match=r"scale .* must be >= 0"):
        Distribution.normal(5.0, -1.0, "speed")
    with pytest.raises(db.InputError, match=r"drew .* m/s"):
        run_campaign(Campaign(bridge, car, None, 50, Distribution.normal(0.5, 2.0, "speed")),
                     seed=1)
    # a law that moves E beyond [0.5, 1.5] over its season is refused when made; a
    # temperature outside the season that would make E non-positive, when evaluated
    with pytest.raises(db.InputError, match=r"stiffness factor reaches \[-0.25, -0.25\]"):
        Temperature(-0.05, Distribution.fixed(40.0))
    with pytest.raises(db.InputError, match="non-positive stiffness"):
        Temperature(-0.003, Distribution.fixed(15.0)).factor(400.0)


def _noisy(bridge, n_passes, *, temperature=None, speed=None, noise=0.01):
    """Case 1 over a smooth road at 5 m/s, a 200 Hz sensor with ``noise`` m/s^2 rms."""
    return Campaign(bridge, db.presets.case1_vehicle(), db.RoadProfile.smooth(), n_passes,
                    speed or Distribution.fixed(5.0, "speed"),
                    sensor=db.Sensor(200.0, noise_rms=noise), temperature=temperature)


@pytest.mark.slow
def test_the_pooled_estimate_falls_as_one_over_root_n():
    # sensor noise only (one road, one speed: every pass the same crossing): the spread of
    # the pooled mode-1 frequency over 60 campaigns of 4 and of 64 passes is in the ratio
    # sqrt(64 / 4) = 4; each spread from 60 campaigns is known to ~9 %, so their ratio to
    # ~13 % (4.15 measured on these seeds; 2.8-5.6 asserted, about 3 sigma); the campaign's
    # own standard error `pooled_error` matches the spread it predicts (30 %)
    bridge = db.presets.paper_bridge()
    spreads, errors = {}, {}
    for n in (4, 64):
        runs = [run_campaign(_noisy(bridge, n), seed=s) for s in range(60)]
        assert all(r.identified[0] == n for r in runs)
        spreads[n] = np.std([r.pooled[0] for r in runs], ddof=1)
        errors[n] = np.mean([r.pooled_error[0] for r in runs])
    assert 2.8 < spreads[4] / spreads[64] < 5.6
    assert errors[64] == pytest.approx(spreads[64], rel=0.3)


@pytest.mark.slow
def test_the_detector_alarms_at_its_rate_on_healthy_campaigns_and_sees_damage():
    # two healthy campaigns of 6 passes, 200 pairs: alarms at the stated 5 % (binomial:
    # 3-19 alarms of 200 hold 99.8 % of outcomes; 9 measured); a 10 % loss over 3 m at
    # midspan (mode 1 -1.08 %, 0.042 Hz, against a pass's 0.020 Hz scatter) is detected in
    # every one of 20 pairs
    bridge = db.presets.paper_bridge()
    healthy = detection_rate(lambda s: run_campaign(_noisy(bridge, 6), seed=s),
                             lambda s: run_campaign(_noisy(bridge, 6), seed=s), 200, seed=10)
    assert healthy.trials == 200 and 3 <= healthy.alarms <= 19
    assert healthy.low <= 0.05 <= healthy.high
    hurt = damaged(bridge, StiffnessLoss(L / 2, 3.0, 0.1))
    seen = detection_rate(lambda s: run_campaign(_noisy(bridge, 6), seed=s),
                          lambda s: run_campaign(_noisy(hurt, 6), seed=s), 20, seed=1000)
    assert seen.alarms == 20


@pytest.mark.slow
def test_temperature_is_compensated_by_the_baseline_regression():
    # E falling 0.3 % per deg C, seasons N(15, 8) deg C: a pass's mode 1 moves by
    # ~0.15 %/deg C (0.006 Hz), more than the sensor noise. Healthy against healthy over
    # 60 pairs of 8 passes (each pass its own run): the temperature-compensated detector
    # alarms at its rate (0-9 of 60 hold 99.7 % at 5 %; 2 measured), and a 10 % midspan
    # loss is seen in every pair
    bridge = db.presets.paper_bridge()
    law = Temperature(-0.003, Distribution.normal(15.0, 8.0, "temperature"))
    healthy = detection_rate(lambda s: run_campaign(_noisy(bridge, 8, temperature=law), seed=s),
                             lambda s: run_campaign(_noisy(bridge, 8, temperature=law), seed=s),
                             60, seed=20)
    assert healthy.alarms <= 9
    hurt = damaged(bridge, StiffnessLoss(L / 2, 3.0, 0.1))
    seen = detection_rate(lambda s: run_campaign(_noisy(bridge, 8, temperature=law), seed=s),
                          lambda s: run_campaign(_noisy(hurt, 8, temperature=law), seed=s),
                          10, seed=2000)
    assert seen.alarms == 10
    r = run_campaign(_noisy(bridge, 8, temperature=law), seed=3)
    # each pass looked near the bridge's frequency at its temperature
    np.testing.assert_allclose(r.expected[:, 0] / bridge.frequencies(1)[0],
                               np.sqrt(law.factor(r.temperature)), rtol=1e-9)


def test_the_minimum_detectable_damage_is_the_smallest_severity_reaching_the_target():
    def rate(p):  # on 20 trials: enough to be read (MIN_TRIALS)
        return DetectionRate(p, p, p, round(20 * p), 20, 0)

    s = [0.02, 0.05, 0.1, 0.2]
    assert minimum_detectable_damage(s, [rate(0.1), rate(0.5), rate(0.95), rate(1.0)]) == 0.1
    assert minimum_detectable_damage(s, [rate(0.9), rate(0.8), rate(0.95), rate(1.0)]) == 0.1
    assert np.isnan(minimum_detectable_damage(s, [rate(0.1)] * 4))


def test_detect_names_what_it_cannot_do():
    bridge = db.presets.paper_bridge()
    r = run_campaign(_noisy(bridge, 1), seed=1)
    d = detect(r, r)
    assert np.isnan(d.statistic) and "too few" in d.reason and not d.alarm
    with pytest.raises(db.InputError, match="`false_alarm` must lie in"):
        detect(r, r, false_alarm=0.7)


def test_campaign_api_misuse_is_named():
    # each named, not a bare TypeError, ValueError or MemoryError
    from driveby.campaign import Campaign, detection_curve

    bridge = db.presets.paper_bridge()
    good = _noisy(bridge, 3)
    for kw, match in [({"bridge": "x"}, "`bridge` must be a driveby.Bridge"),
                      ({"options": {"speed": 3}}, "`options` must be a dict of simulate"),
                      ({"vehicle": 3}, "`vehicle` must be a driveby vehicle"),
                      ({"n_passes": 10**9}, "more than 10000 passes")]:
        with pytest.raises(db.InputError, match=match):
            replace(good, **kw)
    with pytest.raises(db.InputError, match="`season` must be a Distribution"):
        Temperature(-0.003, 15.0)
    r = run_campaign(good, seed=1)
    with pytest.raises(db.InputError, match="`baseline` must be a CampaignResult"):
        detect("x", r)
    with pytest.raises(db.InputError, match="`seed` must be >= 0"):
        detection_curve(good, lambda s: bridge, [0.1], [3], 2, seed=-1)
    with pytest.raises(db.InputError, match=r"`damage\(0.1\)` must return the damaged"):
        detection_curve(good, lambda s: 0.5, [0.1], [3], 2)
    with pytest.raises(db.InputError, match=r"`campaign` must be a driveby\.campaign\.Campaign"):
        detection_curve("x", lambda s: bridge, [0.1], [3], 2)
    with pytest.raises(db.InputError, match="non-empty list of pass counts"):
        detection_curve(good, lambda s: bridge, [0.1], [], 2)
    assert Campaign is type(good)


@pytest.mark.parametrize("value", [1e-300, 1e-239, 0.0, 0.5, float("nan"), True, "0.05"])
def test_a_false_alarm_rate_that_cannot_be_honoured_is_refused(value):
    # below MIN_FALSE_ALARM (1e-12) Student's t quantile is +inf for some degrees of freedom
    # (1e-300 at 5): an alarm on every pair; refused in detect, detection_curve (before
    # any campaign runs) and a campaign file, naming the range
    from driveby.campaign import MIN_FALSE_ALARM, detection_curve
    from driveby.campaign._detect import false_alarm_rate

    bridge = db.presets.paper_bridge()
    r = run_campaign(_noisy(bridge, 3), seed=1)
    with pytest.raises(db.InputError, match=r"`false_alarm` must lie in \[1e-12, 0.5\)"):
        detect(r, r, false_alarm=value)
    with pytest.raises(db.InputError, match=r"`false_alarm` must lie in \[1e-12, 0.5\)"):
        detection_curve(_noisy(bridge, 3), lambda s: 1 / 0, [0.1], [3], 2, false_alarm=value)
    assert false_alarm_rate(MIN_FALSE_ALARM) == 1e-12


def test_the_threshold_is_finite_down_to_the_floor():
    # the t quantile at the floor is finite for every degree of freedom a campaign can have
    from scipy.stats import t as student

    from driveby.campaign import MIN_FALSE_ALARM

    dof = np.unique(np.r_[np.arange(1, 200), np.logspace(2, 7, 100).astype(int)])
    assert np.all(np.isfinite(student.ppf(MIN_FALSE_ALARM, dof)))


@pytest.mark.parametrize("value", [0.0, 1.0, 2.0, -1.0, float("nan")])
def test_a_target_outside_0_1_is_refused(value):
    from driveby.campaign import detection_curve

    good = DetectionRate.counted(20, 20, 0)
    with pytest.raises(db.InputError, match=r"`target` must lie in \(0, 1\)"):
        minimum_detectable_damage([0.1], [good], target=value)
    with pytest.raises(db.InputError, match=r"`target` must lie in \(0, 1\)"):
        detection_curve(_noisy(db.presets.paper_bridge(), 3), lambda s: 1 / 0, [0.1], [3], 2,
                        target=value)


def test_campaigns_run_together_equal_campaigns_run_alone():
    # run_campaigns batches the runs of every campaign that differ only in temperature
    # and road (one simulate_batch, columns of their own stiffness) and identifies their
    # passes together; each result is what run_campaign gives. A column's numbers do not
    # depend on its batch but for round-off (the kernel's vectorised lanes; records agree
    # to ~1e-10 relative), which moves a parabola-refined peak by ~1e-12 of it: rtol 1e-9
    from driveby.campaign import run_campaigns

    bridge = db.presets.paper_bridge()
    law = Temperature(-0.003, Distribution.normal(15.0, 8.0, "temperature"))
    logged = replace(_noisy(bridge, 5, temperature=law,
                            speed=Distribution.normal(5.0, 0.5, "speed")),
                     speed_step=0.5, temperature_step=5.0)
    jobs = [(logged, s) for s in range(4)]
    together = run_campaigns(jobs)
    for (c, s), got in zip(jobs, together, strict=True):
        alone = run_campaign(c, seed=s)
        np.testing.assert_allclose(got.frequencies, alone.frequencies, rtol=1e-9)
        np.testing.assert_array_equal(got.speed, alone.speed)
        assert np.all(np.abs(got.temperature / 5.0 - np.round(got.temperature / 5.0)) < 1e-12)


def test_a_detection_curve_finds_the_minimum_detectable_damage():
    # 6 passes, fixed speed, noise only, 30 repeats: the healthy pairs alarm at most 6 times
    # (5 % of 30: 0-6 hold 99.6 %); a 10 % midspan loss (-1.08 %) is always detected and a
    # 0.5 % one (-0.05 %, 0.002 Hz, a tenth of a pass's scatter) rarely: the minimum
    # detectable damage of the two is 0.1
    from driveby.campaign import detection_curve

    bridge = db.presets.paper_bridge()
    curve = detection_curve(_noisy(bridge, 6), lambda s: damaged(bridge, StiffnessLoss(
        L / 2, 3.0, s)), [0.005, 0.1], [6], 30, seed=3)
    assert curve.false_alarms[0].alarms <= 6 and curve.false_alarms[0].trials == 30
    assert curve.probability[0, 1] == 1.0 and curve.probability[0, 0] < 0.5
    assert curve.minimum[0] == 0.1


def test_a_fleet_gives_each_pass_its_vehicle():
    # two cars (the paper's Case 1, 2.07 Hz, and a 6 Hz one) in the ratio 1:3 over 200
    # passes (binomial: 50 +- 6 of the first expected; 32-68 asserted, 3 sigma); each pass
    # is run with its own vehicle, and one healthy fleet campaign against another alarms
    # no more than the detector's rate allows (a fleet adds scatter, not bias); a fleet of
    # vehicles drawn from parameter distributions is the same for the same seed
    from driveby.campaign import Fleet

    bridge = db.presets.paper_bridge()
    fast = db.SprungMass(1000.0, 1000.0 * (2 * np.pi * 6.0) ** 2)
    fleet = Fleet((db.presets.case1_vehicle(), fast), weights=(1.0, 3.0))
    c = replace(_noisy(bridge, 200), vehicle=fleet)
    r = run_campaign(c, seed=5)
    assert 32 <= int(np.sum(r.vehicle == 0)) <= 68
    assert r.identified[0] > 150
    # the passes of either car find mode 1 inside its own coupled band (the lowest to the
    # highest coupled frequency during the crossing): 3.829-3.881 Hz for the 2.07 Hz car
    # (3.869 measured), 3.641-3.829 Hz for the 6 Hz one, which acts as an added mass
    # (3.679 measured); the bands do not overlap, so each pass was run with its own car
    from driveby.analysis import coupled_frequency_band

    for j, car in enumerate(fleet.vehicles):
        f = np.nanmedian(r.frequencies[r.vehicle == j, 0])
        low, high = coupled_frequency_band(bridge, car, [0.0], 1)
        assert low[0] <= f <= high[0]
    made = [Fleet.drawn(lambda g: db.SprungMass(g.uniform(800, 1200), 170e3), 3, seed=7)
            for _ in range(2)]
    assert [v.mass for v in made[0].vehicles] == [v.mass for v in made[1].vehicles]
    with pytest.raises(db.InputError, match="one non-negative weight per vehicle"):
        Fleet((fast,), weights=(1.0, 2.0))


SMALL = """\
[[vehicles]]
type = "sprung_mass"
mass = 1000.0
stiffness = 170e3
[sensor]
sampling_rate = 200.0
noise_rms = 0.01
[campaign]
passes = [4]
repeats = 12
speed_mean = 5.0
[damage]
location = 15.0
length = 3.0
severities = [0.005, 0.3]
"""


def test_the_campaign_command_writes_its_curve_and_report(tmp_path, capsys):
    # the command line over the same machinery: 12 pairs of 4-pass campaigns; a 30 %
    # midspan loss (-3.4 %) is detected in every pair, a 0.5 % one (-0.05 %) rarely
    import json

    from driveby.app import cli

    f = tmp_path / "c.toml"
    f.write_text(SMALL)
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["p_detect"][0][1] == 1.0 and summary["p_detect"][0][0] < 0.5
    assert summary["minimum_detectable_damage"] == [0.3]
    assert (tmp_path / "o" / "curve.csv").read_text().startswith("passes,severity,p_alarm")
    assert "P(detect)" in (tmp_path / "o" / "report.html").read_text()
    assert cli.main(["example-campaign"]) == 0
    example = tmp_path / "e.toml"
    example.write_text(capsys.readouterr().out)
    from driveby.app.campaign import load_campaign

    assert load_campaign(example).passes == (3, 10, 30)  # the example parses
    # its commented [traffic_stream] and [wander] tables, uncommented, give the campaign them
    text = example.read_text()
    lines = text.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("# [traffic_stream]"))
    opened = lines[:start] + [ln[2:] if ln.startswith("# ") else ln for ln in lines[start:]]
    # (wander asks for a rough road: on the smooth one it would have no effect, refused)
    example.write_text("\n".join(opened).replace('type = "smooth"', 'class = "A"') + "\n")
    spec = load_campaign(example).campaign
    assert spec.traffic.flow == 600.0 and spec.traffic.mass.b == 20000.0
    assert spec.wander.offset.b == 0.2 and spec.wander.step == 0.05


@pytest.mark.slow
def test_a_campaign_grid_runs_each_point_and_names_a_bad_one(tmp_path, capsys):
    # [grid] over the speed and the severities' zone: four points, each its own curve
    # (the same as the file with those values alone: point (5, 15) is SMALL itself)
    import json

    from driveby.app import cli

    f = tmp_path / "g.toml"
    f.write_text(SMALL.replace("[damage]", "[grid]\n\"campaign.speed_mean\" = [5.0, 8.0]\n"
                               "\"damage.location\" = [15.0, 8.0]\n[damage]"))
    # the points as tasks of a local Dask cluster (two workers: the default here), and in
    # this process (--workers 1): the same numbers
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o1"), "--quiet",
                     "--workers", "1"]) == 0
    out = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert out == json.loads((tmp_path / "o1" / "summary.json").read_text())
    assert out["grid"] == ["campaign.speed_mean", "damage.location"]
    assert [p["point"] for p in out["points"]] == [
        {"campaign.speed_mean": a, "damage.location": b} for a in (5.0, 8.0) for b in (15.0, 8.0)]
    f2 = tmp_path / "c.toml"
    f2.write_text(SMALL)
    assert cli.main(["campaign", str(f2), "--out", str(tmp_path / "o2"), "--quiet"]) == 0
    alone = json.loads((tmp_path / "o2" / "summary.json").read_text())
    assert out["points"][0]["p_detect"] == alone["p_detect"]
    csv = (tmp_path / "o" / "curve.csv").read_text().splitlines()
    assert csv[0].startswith("campaign.speed_mean,damage.location,passes,severity")
    assert len(csv) == 1 + 4 * 3  # per point: the healthy row and two severities
    # a point that is bad is named with its values; a key that is not one is refused
    f.write_text(SMALL.replace("[damage]", "[grid]\n\"damage.location\" = [15.0, 29.5]\n"
                               "[damage]"))
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o3")]) == 2
    err = capsys.readouterr().err
    assert "[grid] point damage.location = 29.5" in err and "outside" in err
    f.write_text(SMALL.replace("[damage]", "[grid]\nspeed = [1.0]\n[damage]"))
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o4")]) == 2
    assert "a key is \"table.key\"" in capsys.readouterr().err


def test_a_campaign_grid_compares_whole_vehicle_tables(tmp_path):
    # "vehicles" = [tables]: each point with its own vehicle (here two sprung masses, one
    # given by its frequency); the report opens with the grid's table
    import json

    from driveby.app import cli

    f = tmp_path / "v.toml"
    f.write_text(SMALL.replace("[damage]", "[grid]\nvehicles = [{type = \"sprung_mass\", "
                               "mass = 1000.0, stiffness = 170e3}, {type = \"sprung_mass\", "
                               "mass = 2000.0, frequency = 2.5}]\n[damage]"))
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o"), "--quiet",
                     "--workers", "1"]) == 0
    out = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert [p["point"]["vehicles"]["mass"] for p in out["points"]] == [1000.0, 2000.0]
    assert "driveby campaign: the grid" in (tmp_path / "o" / "report.html").read_text()
    f.write_text(SMALL.replace("[damage]", "[grid]\nvehicles = [1.0]\n[damage]"))
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o2")]) == 2


def test_the_campaign_command_reports_shapes_and_the_located_zone(tmp_path):
    # [campaign] shapes = true: the shape detector and located zone at the largest pass
    # count, in summary.json and the report (3 pairs of 4 passes: the machinery, not the
    # physics, which docs/campaigns.md measures)
    import json

    from driveby.app import cli

    f = tmp_path / "s.toml"
    f.write_text(SMALL.replace("speed_mean = 5.0", "speed_mean = 5.0\nshapes = true\n"
                               "shape_repeats = 3\n[identification]\nspacing = 3.0"))
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    shapes = json.loads((tmp_path / "o" / "summary.json").read_text())["shapes"]
    assert shapes["passes"] == 4 and shapes["repeats"] == 3
    assert len(shapes["p_detect"]) == 2 and shapes["true_zone_m"] == [13.5, 16.5]
    assert all(m is None or 0.0 <= m <= 30.0 for m in shapes["located_median_m"])
    assert "located zone" in (tmp_path / "o" / "report.html").read_text()


@pytest.mark.parametrize("edit, message", [
    (("severities = [0.005, 0.3]", "severities = [0.005, 1.5]"), r"`severity` must lie in \(0, 1\)"),
    (("location = 15.0", "location = 29.5"), "reaches outside the 30 m bridge"),
    (("passes = [4]", "passes = [0]"), "passes must be pass counts >= 1"),
    (("speed_mean = 5.0", "speed_mean = 5.0\nspeed_sd = -1.0"), "must be >= 0"),
    (("[damage]", "[motion]\nspeed = 3.0\n[damage]"), "a campaign draws its speeds"),
    (("sampling_rate = 200.0\n", ""), "a campaign needs its instrument"),
    (("[damage]", "[output]\ncsv = true\n[damage]"), r"unknown section \[output\]"),
    (("[damage]", "[traffic_stream]\nflow = 90000.0\nmass_min = 1e3\nmass_max = 2e3\n"
                  "speed_mean = 10.0\n[damage]"),
     r"\[traffic_stream\].*denser than the bridge can hold"),
    (("[damage]", "[traffic_stream]\nflow = 100.0\n[damage]"),
     r"\[traffic_stream\] mass_min: missing"),
    (("[damage]", "[wander]\nsd = 0.2\nstep = -0.1\n[damage]"), r"\[wander\].*wander step"),
    (("speed_mean = 5.0", "speed_mean = 5.0\nshapes = true"), "spacing must exceed"),
    # a grid whose keys set one field twice, whose lists repeat a value, or whose product is
    # too large (refused before a point is made: 465^3 = 1.0e8 points)
    (("[damage]", '[grid]\n"vehicles.0.mass" = [2000.0, 3000.0]\nvehicles = [{type = '
                  '"sprung_mass", mass = 1000.0, stiffness = 170e3}]\n[damage]'),
     r"\[grid\] vehicles and vehicles.0.mass both set the vehicle's fields"),
    (("[damage]", '[grid]\n"campaign.seed" = [1, 1]\n[damage]'),
     r"\[grid\] campaign.seed: 1 is listed twice"),
    (("[damage]", '[grid]\n"campaign.speed_mean" = [5, 5.0]\n[damage]'), "listed twice"),
    (("[damage]", '[grid]\nvehicles = [{type = "sprung_mass", mass = 1.0e3, stiffness = 1.7e5},'
                  ' {type = "sprung_mass", mass = 1000.0, stiffness = 170e3}]\n[damage]'),
     "listed twice"),
    # sizes and seeds refused before any run (else a traceback or a 3-8 GB allocation)
    (("passes = [4]", "passes = [4]\nseed = -1"), "`seed` must be >= 0"),
    (("repeats = 12", "repeats = 9223372036854775807"), "more than 1000000"),
    (("repeats = 12", "repeats = 1000000000"), "more than 1000000"),
    (("passes = [4]", "passes = [9223372036854775807]"), "more than 10000 passes"),
    (("passes = [4]", "passes = [4]\nbaseline_passes = 1000000000"), "more than 10000 passes"),
    (("passes = [4]", "passes = []"), "passes must be pass counts >= 1"),
    (("passes = [4]", "passes = 4"), "passes must be a list"),
    (("passes = [4]", "passes = [1]"), "needs >= 2 passes for its scatter"),
    (("passes = [4]", "passes = [4]\nbaseline_passes = 1"), "needs >= 2 passes"),
    (("passes = [4]", "passes = [4]\nshape_repeats = 3"), "shape_repeats: has no effect"),
    (("speed_mean = 5.0", "speed_mean = 5.0\nshapes = true\nshape_repeats = 1000000000\n"
                          "[identification]\nspacing = 5.0\n"), "shape_repeats must be an integer in"),
    (("[damage]", "[wander]\nsd = 1e300\n[damage]"), r"\[wander\].*wheel paths lie within"),
    (("[damage]", "[wander]\nsd = 1000.0\n[damage]"), "wheel paths lie within 2 m"),
    (("[damage]", "[wander]\nsd = 0.2\nstep = 1e-9\n[damage]"), "lines across the lane"),
    # values refused by the key they are, not by what they later break
    (("speed_mean = 5.0", "speed_mean = 1e300"), r"`speed` reaches 1e\+300 m/s"),
    (("sampling_rate = 200.0", "sampling_rate = 1.0"), "sensor's sampling_rate 1 Hz samples"),
    (("[damage]", "[temperature]\ncoefficient = -0.003\nmean = 15.0\nreference = 1e6\n"
                  "[damage]"), "stiffness factor reaches"),
    (("[damage]", "[identification]\nmethod = \"pair\"\nspacing = 1e6\n[damage]"),
     r"`spacing` 1e\+06 m: both vehicles of the pair start on the bridge"),
    (("[damage]", "[traffic_stream]\nflow = 100.0\nmass_min = -5.0\nmass_max = 2e3\n"
                  "speed_mean = 10.0\n[damage]"), "traffic `mass` must be > 0 kg"),
    (("[damage]", "[bridge]\ndamping_ratio = 1.0\n[damage]"), "a damping ratio must be < 1"),
    # keys that would have no effect, or a meaningless value
    (("noise_rms = 0.01", "noise_rms = 0.01\nseed = 3"), r"\[sensor\] seed: has no effect"),
    (("[damage]", "[identification]\nspacing = nan\n[damage]"),
     r"\[identification\] spacing must be a distance > 0"),
    (("[damage]", "[identification]\nspacing = -3.0\n[damage]"), "spacing must be a distance"),
    # the one grammar: a 0.1 campaign file's keys name their new spelling; a key another
    # command reads is refused here
    (("speed_mean = 5.0", "speed_mean = 5.0\nmethod = \"pair\""),
     r"\[campaign\] method is now \[identification\] method .driveby upgrade"),
    (("[damage]", "[traffic]\nflow = 100.0\n[damage]"),
     r"campaign's \[traffic\] .drawn per pass. is now \[traffic_stream\]"),
    (("[damage]", '[grid]\n"vehicles.mass" = [2000.0]\n[damage]'),
     r'\[grid\] vehicles.mass is now "vehicles.0.mass"'),
    (("[damage]", "[identification]\nfalse_alarm = 0.1\n[damage]"),
     r"\[identification\] false_alarm: has no effect in a campaign .it is a sweep's"),
    (("[damage]", "[[traffic]]\nmass = 1e3\n[damage]"), r"\[\[traffic\]\] .timed vehicles"),
    (("speed_mean = 5.0", "speed_mean = 5.0\nbridge_modes = 1000"),
     "`bridge_modes` 1000: the bridge's mesh has"),
    (("[damage]", "[wander]\nsd = 0.2\n[damage]"), "`wander` has no effect on a smooth road"),
    (("stiffness = 170e3", "stiffness = 170e3\noffset = 500.0"),
     r"offset: unknown key for sprung_mass"),
    (("[[vehicles]]\ntype = \"sprung_mass\"\nmass = 1000.0\nstiffness = 170e3",
      "[[vehicles]]\ntype = \"truck\"\npreset = \"vbi2d-2A3-A01\"\noffset = 500.0"),
     "offset: unknown key for truck"),
    (("passes = [4]", "passes = [4]\nfalse_alarm = 1e-300"),
     r"\[campaign\] false_alarm must lie in \[1e-12, 0.5\)"),
    (("passes = [4]", "passes = [4]\ntarget = 1.0"), r"\[campaign\] target must lie in"),
    (("[damage]", "[grid]\n" + "".join(f'"campaign.{k}" = {list(range(1, 466))}\n'
                                        for k in ("seed", "repeats", "baseline_passes"))
      + "[damage]"), "makes 100544625 points, more than 64"),
])
def test_bad_campaign_files_are_one_line_errors(tmp_path, capsys, edit, message):
    from driveby.app import cli

    f = tmp_path / "c.toml"
    assert edit[0] in SMALL
    f.write_text(SMALL.replace(edit[0], edit[1], 1))
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    import re

    assert re.search(message, err), err
    assert not (tmp_path / "o").exists()


def test_a_campaign_by_pairs_sees_the_bridge_where_single_passes_see_the_road():
    # ISO class A (standard), 10 m approach, N(10, 1) m/s: each single pass's "mode 1" is
    # the road's peak in the search window (3.02-3.56 Hz measured, the bridge at 3.83: the
    # same road every pass, so the same wrong peak), while the residual of two connected
    # cars 3 m apart (the declared "pair" method) finds the bridge (3.68-4.02 Hz): the
    # median within 5 % of the bare frequency, the single passes' more than 10 % off
    bridge = db.presets.paper_bridge()
    road = db.RoadProfile.iso8608("A", seed=1, convention="iso", reading="standard")
    base = Campaign(bridge, db.presets.case1_vehicle(), road, 8,
                    Distribution.normal(10.0, 1.0, "speed"),
                    sensor=db.Sensor(200.0, noise_rms=0.01),
                    options={"start": "approach", "approach_length": 10.0}, speed_step=0.25)
    f0 = bridge.frequencies(1)[0]
    single = run_campaign(base, seed=3).frequencies[:, 0]
    pair = run_campaign(replace(base, method="pair", spacing=3.0), seed=3).frequencies[:, 0]
    assert abs(np.nanmedian(single) / f0 - 1) > 0.10
    assert abs(np.nanmedian(pair) / f0 - 1) < 0.05 and np.isfinite(pair).sum() >= 6
    with pytest.raises(db.InputError, match=r"`method`: method 'svd' is not registered"):
        replace(base, method="svd")
    with pytest.raises(db.InputError, match="`spacing` must be > 0"):
        replace(base, method="pair")
    with pytest.raises(db.InputError, match=r"must exceed the longest vehicle's length 5\.85 m"):
        replace(base, vehicle=db.Truck.preset("example-rigid-3axle-26t"), method="pair",
                spacing=3.0)


def test_a_campaign_keeps_the_modes_its_sensor_can_see():
    # bridge_modes="sensor" (default): the modes below twice the sensor's cut-off (200 Hz
    # sensor, cut-off 80 Hz: the paper bridge's modes 1-6, 3.8-138 Hz; mode 7 is 188 Hz);
    # "all" keeps the 40; a count is taken as given. The truncation moves the identified
    # frequencies by the left-out modes' static part only (docs/verification.md "Modal
    # truncation": ~1e-4 Hz at most, 1e-3 of the resolution 1/T = 0.17 Hz; bound 1e-3 Hz)
    # and is not nothing (the check is not vacuous)
    from driveby.campaign._runs import kept_modes

    bridge = db.presets.paper_bridge()
    c = replace(_noisy(bridge, 12), speed=Distribution.normal(5.0, 0.5, "speed"))
    assert kept_modes(c) == 6
    assert kept_modes(replace(c, bridge_modes="all")) is None
    assert kept_modes(replace(c, bridge_modes=9)) == 9
    assert kept_modes(replace(c, sensor=None)) is None
    some = run_campaign(c, seed=2).frequencies
    every = run_campaign(replace(c, bridge_modes="all"), seed=2).frequencies
    both = np.isfinite(some) & np.isfinite(every)
    assert both.sum() >= 10
    diff = np.abs(some[both] - every[both])
    assert 0.0 < np.max(diff) < 1e-3
    for bad, match in (("most", "`bridge_modes` must be one of"), (0, "`bridge_modes` must be"),
                       (True, "`bridge_modes` must be an integer")):
        with pytest.raises(db.InputError, match=match):
            replace(c, bridge_modes=bad)


def test_a_pass_step_is_set_by_its_campaign_not_by_its_company():
    # the spatial step of a pass: the rule at the speed distribution's floor (a normal's
    # mean - 3 sd, at least a quarter of the mean) or the pass's own speed if slower, on
    # the bridge stiffened by RULE_FACTOR or its own if stiffer; without a temperature law
    # the bridge as it is. Then a pass gives the same numbers alone and among others
    # (round-off; test_campaigns_run_together_equal_campaigns_run_alone)
    from driveby.campaign._runs import RULE_FACTOR, rule_factor, speed_floor, step_speed

    bridge = db.presets.paper_bridge()
    law = Temperature(-0.003, Distribution.normal(15.0, 8.0, "temperature"))
    c = replace(_noisy(bridge, 5, temperature=law), speed=Distribution.normal(5.0, 0.5, "speed"))
    assert speed_floor(c) == pytest.approx(3.5)
    assert step_speed(c, 6.0) == pytest.approx(3.5) and step_speed(c, 3.0) == 3.0
    assert speed_floor(replace(c, speed=Distribution.normal(2.0, 1.0, "speed"))) == 0.5
    assert speed_floor(replace(c, speed=Distribution.uniform(4.0, 6.0, "speed"))) == 4.0
    assert rule_factor(c, 0.95) == RULE_FACTOR and rule_factor(c, 1.2) == 1.2
    assert rule_factor(replace(c, temperature=None), 1.0) == 1.0


def test_a_rate_on_too_few_trials_is_shown_as_such_and_not_read():
    # MIN_TRIALS (10): 9 trials is too few, 10 is enough; the minimum detectable damage
    # skips a too-few cell even when its rate reaches the target
    from driveby.campaign import MIN_TRIALS

    few = DetectionRate.counted(1, 1, 19)
    assert few.pairs == 20 and not few.enough()
    assert few.shown() == "too few identified passes (1 of 20 pairs)"
    assert not DetectionRate.counted(9, 9, 0).enough() and DetectionRate.counted(0, 10, 2).enough()
    assert DetectionRate.counted(17, 20, 0).shown() == "0.85 [0.64, 0.95] (20 of 20 pairs)"
    good = DetectionRate.counted(20, 20, 0)
    assert minimum_detectable_damage([0.1, 0.2], [few, good]) == 0.2
    assert np.isnan(minimum_detectable_damage([0.1, 0.2], [good, few]))
    assert minimum_detectable_damage([0.1, 0.2], [few, good], min_trials=1) == 0.1
    assert MIN_TRIALS == 10


def test_campaign_outputs_carry_trials_and_hide_too_few(tmp_path, capsys, monkeypatch):
    # a curve whose 3-pass cells rest on one pair of 20 (the others had no statistic):
    # stdout, summary.json, report.html and curve.csv give the counts and no number for
    # them, and no minimum detectable damage is read from them
    import json

    from driveby.app import campaign as app_campaign
    from driveby.app import cli
    from driveby.campaign import DetectionCurve

    few, zero = DetectionRate.counted(0, 1, 19), DetectionRate.counted(0, 20, 0)
    full = DetectionRate.counted(20, 20, 0)
    curve = DetectionCurve(np.array([0.005, 0.3]), np.array([3, 10]),
                           ((few, few), (zero, full)), (few, zero), np.array([np.nan, 0.3]),
                           0.9, np.zeros((2, 3, 20)), np.zeros((2, 3, 20)))
    def fake(spec, progress=None):  # the curve, its two pass counts reported as done
        for k in (1, 2):
            progress(k, 2)
        return curve

    monkeypatch.setattr(app_campaign, "_curve", fake)
    f = tmp_path / "c.toml"
    f.write_text(SMALL.replace("passes = [4]", "passes = [3, 10]"))
    calls = []
    app_campaign.run_campaign_file(app_campaign.load_campaign(f), tmp_path,
                                   progress=lambda *a: calls.append(a))
    assert calls == [(0, 2), (1, 2), (2, 2)]
    from driveby.app import html_page

    drawn = []
    real_figure = html_page.figure
    monkeypatch.setattr(html_page, "figure",
                        lambda fig, alt: drawn.append((alt, fig.axes[:])) or real_figure(fig, alt))
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    # the minimum detectable damage's axis spans the severities tried from none (one point
    # at 0.3 would otherwise autoscale to 0.29-0.31)
    mdd = next(axes for alt, axes in drawn if alt.startswith("P(detect)"))[1]
    assert mdd.get_ylim() == pytest.approx((0.0, 1.05 * 0.3))
    assert ("3 passes: minimum detectable damage not determined: too few identified passes "
            "at severity 0.005, 0.3; false alarms too few identified passes (1 of 20 pairs)") in out
    assert "10 passes: minimum detectable damage 0.3; false alarms 0.00 (20 of 20 pairs)" in out
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["p_detect"] == [[None, None], [0.0, 1.0]]
    assert summary["p_detect_counts"][0] == {"trials": [1, 1], "unavailable": [19, 19]}
    assert summary["false_alarms"] == [None, 0.0] and summary["min_trials"] == 10
    assert summary["minimum_detectable_damage"] == [None, 0.3]
    rows = (tmp_path / "o" / "curve.csv").read_text().splitlines()
    assert rows[0] == "passes,severity,p_alarm,low,high,alarms,trials,unavailable,note"
    assert rows[2] == "3,0.005,,,,0,1,19,too few identified passes (1 of 20 pairs)"
    assert rows[6].startswith("10,0.3,1.0,") and rows[6].endswith(",20,20,0,")
    page = (tmp_path / "o" / "report.html").read_text()
    assert "too few identified passes (1 of 20 pairs)" in page
    assert "1.00 [0.84, 1.00] (20 of 20 pairs)" in page


def test_workers_without_a_grid_are_refused(tmp_path, capsys):
    # --workers 2 on a file of one point would change nothing: refused
    from driveby.app import cli

    f = tmp_path / "c.toml"
    f.write_text(SMALL)
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "o"), "--workers", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--workers 2: has no effect without a [grid]" in err
    assert not (tmp_path / "o").exists()


def test_a_campaign_file_runs_its_passes_together(tmp_path):
    # a file's campaign states the run's dt as the rule's (None) and a flexible bridge:
    # its passes are one simulate_passes call, as the API's are (0.1's files ran each
    # speed by simulate_batch); a dt of the file's own keeps simulate_batch
    from driveby.app.campaign import load_campaign
    from driveby.campaign._runs import passes_apply

    f = tmp_path / "c.toml"
    f.write_text(SMALL)
    assert passes_apply(load_campaign(f).campaign)
    f.write_text(SMALL.replace("[campaign]", "[solver]\ndt = 1e-3\n[campaign]"))
    assert not passes_apply(load_campaign(f).campaign)
