"""Size: sparse assembly and eigen-analysis for large meshes, a memory guard, progress."""

import warnings

import numpy as np
import pytest
from conftest import PAPER_ANALYTIC_FREQUENCIES, PAPER_BRIDGE

import driveby as db
from driveby import presets


def test_sparse_eigen_path_matches_beam_theory():
    # 400 elements = 800 DOFs > DENSE_EIGEN_LIMIT: shift-invert Lanczos. Discretisation
    # error ~ (h/L)^4 < 1e-9 here; round-off ~0.02 eps n^4 ~ 1e-7: 1e-6 bounds both.
    bridge = presets.paper_bridge(n_elements=400)
    assert bridge.flexural_dofs.size > db.model._bridge.DENSE_EIGEN_LIMIT
    np.testing.assert_allclose(bridge.frequencies(3), PAPER_ANALYTIC_FREQUENCIES, rtol=1e-6)
    shapes = bridge.modal_analysis(2).vertical_shapes
    x = bridge.node_positions
    for n, shape in enumerate(shapes, start=1):  # sin(n pi x / L), largest value positive
        ref = np.sin(n * np.pi * x / PAPER_BRIDGE["length"])
        ref *= np.sign(ref[np.argmax(np.abs(ref))])
        np.testing.assert_allclose(shape / np.max(np.abs(shape)), ref, atol=1e-6)


def test_five_thousand_elements_are_practical_and_warned_about():
    with pytest.warns(db.MeshWarning, match="round-off"):
        bridge = presets.paper_bridge(n_elements=5000)
    # round-off bound at 5000 elements: 0.02 eps n^4 = 2.8e-3 (measured 6e-4 on mode 1)
    np.testing.assert_allclose(bridge.frequencies(3), PAPER_ANALYTIC_FREQUENCIES, rtol=3e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", db.TimeStepWarning)
        res = db.simulate(bridge, presets.case1_vehicle(), 30.0, store_bridge=False)
    assert np.all(np.isfinite(res.vehicle_acceleration))
    with pytest.raises(db.InputError, match="sparse=True"):
        bridge.matrices()  # 10 000 DOFs dense would be 2.4 GB
    k, _, _ = bridge.matrices(sparse=True)
    assert k.shape == (bridge.flexural_dofs.size,) * 2 and k.nnz < 12 * k.shape[0]


def test_sparse_and_dense_matrices_agree(paper_bridge):
    for dense, sparse in zip(paper_bridge.matrices("free"),
                             paper_bridge.matrices("free", sparse=True), strict=True):
        np.testing.assert_array_equal(dense, sparse.toarray())


def test_runs_beyond_the_memory_limit_are_refused_before_allocating(paper_bridge):
    car = presets.case1_vehicle()
    with pytest.raises(db.InputError, match=r"needs about .* GB.*memory_limit"):
        db.simulate(paper_bridge, car, 2.0, dt=1e-7)  # 150 million steps
    with pytest.raises(db.InputError, match="memory_limit"):
        db.simulate_batch(paper_bridge, car, 2.0, roads=[db.RoadProfile.smooth()] * 1000,
                          keep=("vehicle_acceleration", "vehicle_displacement"),
                          memory_limit=1e8)
    # the limit can be raised (or lowered) by the caller
    with pytest.raises(db.InputError, match="memory_limit"):
        db.simulate(paper_bridge, car, 2.0, memory_limit=1e6)


def test_progress_in_pieces_gives_the_same_run(paper_bridge):
    car, road = presets.case1_vehicle(), db.RoadProfile.iso8608("B", seed=2)
    whole = db.simulate(paper_bridge, car, 4.0, road=road)
    seen = []
    pieces = db.simulate(paper_bridge, car, 4.0, road=road, progress=seen.append)
    assert len(seen) == 100 and seen[-1] == 1.0 and np.all(np.diff(seen) > 0)
    # the same steps in the same order: bit-identical
    assert np.array_equal(whole.vehicle_acceleration, pieces.vehicle_acceleration)
    assert np.array_equal(whole.bridge_dof_displacement, pieces.bridge_dof_displacement)


def test_runs_beyond_the_time_limit_are_refused_before_they_start(paper_bridge):
    from driveby.solver._system import time_estimate

    # the estimate follows the measured step cost (bench/bench_case1.py: 0.042 s for Case 1,
    # 0.65 s for 400 elements): within a factor 2 of both
    assert 0.021 < time_estimate(15001, 1, 1, 40) < 0.084
    assert 0.33 < time_estimate(15001, 1, 1, 800) < 1.3
    with pytest.raises(db.InputError, match="time_limit"):
        db.simulate(paper_bridge, presets.case1_vehicle(), 2.0, dt=1e-7, memory_limit=1e15,
                    time_limit=60.0)


def test_the_time_estimate_grows_with_traffic_as_its_contacts_cubed(paper_bridge):
    # traffic's contacts form one dense system solved every step: measured (11856 steps at
    # 5 m/s: SECONDS_PER_CONTACT3_STEP) 40 vehicles 1.0 s, 80 vehicles 5.6 s, and 160
    # vehicles 45 s (issue 28's report); the estimate must lie within 3x of each, so that a run of 300
    # vehicles (about 4 min) is refused under time_limit = 20 s before it starts
    from driveby.model import TrafficVehicle
    from driveby.solver._system import time_estimate

    for k, measured in ((40, 1.0), (80, 5.6), (160, 45.0)):
        assert measured / 3 < time_estimate(11856, k + 1, k + 1, 40) < 3 * measured, k
    heavy = db.SprungMass(5000.0, 5000.0 * (2 * np.pi * 2.0) ** 2)
    traffic = [TrafficVehicle(heavy, -0.05 * i, 10.0, 1 if i % 2 else -1) for i in range(300)]
    with pytest.raises(db.InputError, match="time_limit = 20 s"):
        db.simulate(paper_bridge, presets.case1_vehicle(), 5.0, traffic=traffic,
                    time_limit=20.0)


# the child's own peak RSS: VmHWM of its address space (reset by exec; ru_maxrss is not:
# a child of a large pytest process inherits the parent's figure)
_PEAK = """
import re, sys
from pathlib import Path
from driveby.app import cli
code = cli.main(["simulate", sys.argv[1], "--out", sys.argv[2], "--quiet"])
hwm = re.search(r"VmHWM:\\s+(\\d+) kB", Path("/proc/self/status").read_text())
print(code, int(hwm.group(1)) * 1024)
"""

_CASE = """
[[vehicles]]
type = "sprung_mass"
mass = 1000.0
stiffness = 170e3
{more}
[motion]
speed = 2.0
[solver]
{dt}
"""


def _peak_rss(tmp_path, name, text):
    import subprocess
    import sys

    f = tmp_path / f"{name}.toml"
    f.write_text(text)
    out = subprocess.run([sys.executable, "-c", _PEAK, str(f), str(tmp_path / name)],
                         capture_output=True, text=True, timeout=600, check=True).stdout.split()
    assert out[0] == "0"
    return float(out[1])


@pytest.mark.slow
def test_the_simulate_commands_memory_estimate_is_its_peak(tmp_path):
    # `driveby simulate` is refused above memory_limit by an estimate of what it allocates
    # (the run and its outputs); on three runs of 300 001 to 750 001 steps the estimate lies
    # within 0.8-1.3x of the peak RSS above the same command's on a 15 001-step run (the
    # interpreter, its libraries and a small run's arrays); measured 0.96-1.08
    from driveby.app.scenario import load_scenario, memory_estimate
    from driveby.solver import RunOptions, assemble

    two = ('[[vehicles]]\ntype = "sprung_mass"\nmass = 1000.0\nstiffness = 170e3\n'
           'offset = 3.0\n[road]\nclass = "C"\n[sensor]\nsampling_rate = 200.0\n'
           'noise_rms = 0.01')
    base = _peak_rss(tmp_path, "tiny", _CASE.format(more="", dt=""))
    for name, more, dt in (("one", "", "dt = 5e-5"), ("two", two, "dt = 5e-5"),
                           ("long", two, "dt = 2e-5")):
        text = _CASE.format(more=more, dt=dt)
        peak = _peak_rss(tmp_path, name, text)
        (tmp_path / f"{name}.toml").write_text(text)
        sc = load_scenario(tmp_path / f"{name}.toml")
        system = assemble(sc.bridge, list(sc.vehicles), sc.speed, list(sc.offsets), [sc.road],
                          RunOptions(**sc.options))
        estimate = sum(memory_estimate(system).values())
        assert 0.8 <= (peak - base) / estimate <= 1.3, (name, (peak - base) / 1e9, estimate / 1e9)
