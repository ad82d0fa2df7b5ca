"""The compiled kernel against the textbook solver in bench/ (dense, reassembled every
step): the same equations solved two ways, so they agree to round-off."""

import sys
from pathlib import Path

import numpy as np
import pytest

import driveby as db

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from baseline import simulate_plain


@pytest.mark.parametrize("zeta, dampings", [(0.0, [0.0, 0.0]), (0.02, [3e3, 500.0])])
def test_kernel_matches_the_dense_textbook_solver(zeta, dampings):
    bridge = db.Bridge.simply_supported(30.0, 27.5e9, 0.175, 1000.0, 2.0, 10,
                                        damping_ratio=zeta)
    road = db.RoadProfile.iso8608("C", seed=3)
    masses, stiff = [1000.0, 400.0], [170e3, 90e3]
    dt, t_end = 1e-3, 5.0
    time, acc, disp = simulate_plain(bridge, masses, stiff, dampings, 6.0, [0.0, 4.0], road,
                                     dt, t_end)
    cars = [db.SprungMass(m, k, c) for m, k, c in zip(masses, stiff, dampings, strict=True)]
    with pytest.warns(db.TimeStepWarning):
        res = db.simulate(bridge, cars, 6.0, offsets=[0.0, 4.0], road=road, dt=dt)
    assert res.time.size == time.size
    # one linear system per step either way; differences are round-off (~1e-11 measured),
    # amplified at most by the conditioning of K_eff (~1e5 here)
    assert np.max(np.abs(res.vehicle_acceleration - acc)) < 1e-8 * np.max(np.abs(acc))
    assert np.max(np.abs(res.bridge_dof_displacement - disp)) < 1e-8 * np.max(np.abs(disp))
