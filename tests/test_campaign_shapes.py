"""Mode shapes over a campaign's passes (issue 18, items 1 and 4): the shape detector and
the located zone on shapes of known scatter (the FE shapes plus independent noise), and a
campaign's passes' shapes from three connected vehicles."""

import numpy as np
import pytest

import driveby as db
from driveby.campaign import (
    Campaign,
    CampaignShapes,
    Distribution,
    campaign_shapes,
    detect_shape,
    locate_change,
)
from driveby.model import StiffnessLoss, damaged
from driveby.validation import InputError

L = 30.0
X = np.linspace(0.0, L, 101)


def _fe(bridge) -> np.ndarray:
    m = bridge.modal_analysis(1)
    s = np.interp(X, m.node_positions, m.vertical_shapes[0])
    return s / np.max(np.abs(s))


@pytest.fixture(scope="module")
def fine():
    return db.presets.paper_bridge(n_elements=60)


def _campaign(shape, n, sd, rng):
    s = shape[None] + sd * rng.standard_normal((n, X.size))
    return CampaignShapes(X, s[:, None, :], ("",) * n)


def test_the_shape_detector_alarms_at_its_rate_when_nothing_changed(fine):
    # 400 pairs of 20-pass campaigns of one shape with independent noise: alarms within
    # 3 binomial standard deviations of 5 % (20 +- 13 of 400; measured 17)
    rng = np.random.default_rng(0)
    f0 = _fe(fine)
    alarms = sum(detect_shape(_campaign(f0, 20, 0.01, rng), _campaign(f0, 20, 0.01, rng)).alarm
                 for _ in range(400))
    assert 7 <= alarms <= 33


@pytest.mark.parametrize("location", [10.0, 15.0, 22.0])
def test_a_local_loss_bends_the_shape_where_it_is(fine, location):
    # a 30 % loss over 3 m moves mode 1's shape by 1 - MAC = 8e-5 (midspan) to 2.7e-4: with
    # a per-point scatter of 0.005 (per-pass 1 - MAC ~1e-5) every pair alarms. The change
    # of curvature of the mean shapes peaks within the zone (+-1.5 m) at a per-point
    # scatter of 1e-4: the curvature is a second difference on the 0.3 m grid, which
    # multiplies the scatter by ~20 (at 1e-3 the midspan zone, whose change is the
    # smallest, was located 6.6 m off)
    rng = np.random.default_rng(1)
    f0, f1 = _fe(fine), _fe(damaged(fine, StiffnessLoss(location, 3.0, 0.3)))
    hits = [detect_shape(_campaign(f0, 20, 0.005, rng), _campaign(f1, 20, 0.005, rng)).alarm
            for _ in range(20)]
    assert all(hits)
    x, index = locate_change(_campaign(f0, 30, 1e-4, rng), _campaign(f1, 30, 1e-4, rng))
    assert abs(x - location) <= 1.5 and index.shape == X.shape


def test_shapes_need_passes_and_modes(fine):
    rng = np.random.default_rng(2)
    f0 = _fe(fine)
    d = detect_shape(_campaign(f0, 2, 0.01, rng), _campaign(f0, 5, 0.01, rng))
    assert np.isnan(d.statistic) and "too few" in d.reason
    with pytest.raises(InputError, match="`mode` 2"):
        detect_shape(_campaign(f0, 5, 0.01, rng), _campaign(f0, 5, 0.01, rng), mode=2)


def test_a_campaigns_passes_give_shapes_whose_mean_is_better(paper_bridge, case1_vehicle):
    # six passes of three connected cars over a smooth deck, speeds N(5, 0.5) logged at
    # 0.5 m/s, no sensor: every pass gives mode 1 (1 - MAC 1e-6 to 1e-5), and the mean
    # shape is closer to the FE shape than the passes are on average (their errors are
    # mostly the estimator's own, shared, so averaging removes only what changes with the
    # speed); the same seed gives the same shapes
    c = Campaign(paper_bridge, case1_vehicle, db.RoadProfile.smooth(), 6,
                 Distribution.normal(5.0, 0.5, "speed"), speed_step=0.5, spacing=3.0,
                 options={"start": "approach", "approach_length": 10.0})
    runs: dict = {}
    s = campaign_shapes(c, seed=4, runs=runs)
    assert s.n_shapes == 6 and s.reason == ("",) * 6
    fe = _fe(paper_bridge)

    def one_minus_mac(a):
        return 1 - (a @ fe) ** 2 / ((a @ a) * (fe @ fe))

    per_pass = [one_minus_mac(p) for p in s.shapes[:, 0]]
    assert max(per_pass) < 1e-3  # exact records: mode 1 within MAC 0.999
    assert one_minus_mac(s.mean[0]) <= np.mean(per_pass)
    np.testing.assert_array_equal(campaign_shapes(c, seed=4, runs=runs).shapes, s.shapes)
