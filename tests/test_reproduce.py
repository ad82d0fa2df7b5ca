"""driveby reproduce: every listed figure and table, numbers recomputed from the library."""

import csv
import json

import numpy as np
import pytest

import driveby as db
from driveby import presets
from driveby.app import reproduce


@pytest.fixture(scope="module")
def out(reproduce_out):
    return reproduce_out


@pytest.mark.slow
def test_report_has_every_figure_and_table(out):
    page = (out / "report.html").read_text()
    for title in ("Fig. 2", "Fig. 3", "Fig. 4", "Fig. 5", "Fig. 8", "Fig. 9", "Fig. 10",
                  "Fig. 11 and Tables 1-2", "readings tested", "realistic variant",
                  "identifiability study", "Conventions", "ambiguities",
                  "the bridge&#x27;s modes from the vehicle"):
        assert title in page
    # + the study and the identified shapes
    assert page.count("data:image/png;base64,") == 1 + 1 + 1 + 1 + 3 + 1 + 1 + 1
    rows = list(csv.reader((out / "table2.csv").open()))
    assert [r[1] for r in rows[1:]] == ["3", "6", "9", "12", "15"]


@pytest.mark.slow
def test_summary_numbers_are_the_library_numbers(out):
    summary = json.loads((out / "summary.json").read_text())
    bridge = presets.paper_bridge(n_elements=20)
    car = presets.case1_vehicle()
    res = db.simulate(bridge, car, 2.0, road=db.RoadProfile.iso8608(
        "B", seed=1, convention="paper", reading="literal"))
    idn = db.identify(res.time, res.vehicle_acceleration[0], 2.0, 30.0, bridge.frequencies(3),
                      car.frequency)
    got = summary["fig3"]["numbers"]["B"]
    assert got["visibility_db"] == pytest.approx(np.round(idn.visibility, 2).tolist(), abs=1e-9)
    assert got["identified"] == idn.identified.tolist()
    assert got["threshold_db"] == pytest.approx(np.round(idn.threshold, 2).tolist(), abs=1e-9)
    verdicts = {v["claim"]: v for v in summary["fig3"]["verdicts"]}
    b = verdicts["Case 1 class B: f_b,1 visible"]
    assert b["verdict"] in ("holds", "holds by eye", "does not hold")
    assert f"{idn.threshold[0]:.1f} dB" in b["numbers"]  # the threshold stated beside it
    # the readings of Section 8's class A, each with a verdict, and the realistic variant
    assert len(summary["readings"]["verdicts"]) == len(reproduce.READINGS)
    assert set(summary["realistic"]["numbers"]) == {"A, c = 0", "A, c = 5000", "C, c = 0",
                                                    "C, c = 5000"}
    # the modes beyond the paper (measured: mode 1 MAC 0.9997, class A 0.90 from one
    # vehicle, 0.99996 from three vehicles' residuals; damping 1.005 % vs coupled 0.987 %;
    # mode 2 of the 1 % bridge decays before the vehicle leaves at 2 m/s, and says so)
    modes = summary["modes"]["numbers"]
    assert modes["mac_smooth_2mps"][0] >= 0.99 and "decays below" in modes["mode2_reason"]
    assert modes["mac_class_A_three_residuals"] >= 0.99 > modes["mac_class_A_contact"]
    assert abs(modes["damping_mode1"] - modes["damping_coupled"]) <= 0.002
    factor = summary["fig11"]["numbers"]["12"]["spacing_factor"]
    assert factor[0] == pytest.approx(0.17, abs=0.01)  # docs/verification.md


@pytest.mark.parametrize("mode, expected", [
    ({"identified": True, "visibility_db": 30.0}, "identified"),
    ({"identified": False, "visibility_db": 8.8}, "visible"),  # Case 1 class A f_b,2
    ({"identified": False, "visibility_db": 6.0}, "visible"),
    ({"identified": False, "visibility_db": 5.9}, "hidden"),
])
def test_three_grades(mode, expected):
    assert reproduce.grade(mode) == expected


def test_graded_verdicts():
    assert reproduce.graded_verdict(["identified", "identified"]) == "holds"
    assert reproduce.graded_verdict(["identified", "visible"]) == "holds by eye"
    assert reproduce.graded_verdict(["visible", "hidden"]) == "does not hold"
