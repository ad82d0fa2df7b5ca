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
    # mode 2 of the 1 % bridge decays at 0.96 1/s, faster than the search's top (a decay
    # to 1e-6 over the 15 s crossing, 0.921 1/s), and says its rate is outside the range)
    modes = summary["modes"]["numbers"]
    assert modes["mac_smooth_2mps"][0] >= 0.99
    assert "outside the searched range" in modes["mode2_reason"]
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


def test_reproduce_progress_counts_its_sections(monkeypatch, tmp_path, capsys):
    # build() reports (label, done, total) before each section and (done, total, total) at
    # the end, so the command line's bar ends at total/total whatever the sections are
    from driveby.app import cli

    made = []
    for name in ["fig2", "_case", "fig5", "_pair_figure", "example4", "readings",
                 "realistic", "identifiability", "modes"]:
        monkeypatch.setattr(reproduce, name, lambda *a, **k: made.append(1) or object())
    monkeypatch.setattr(reproduce, "_case_verdicts", lambda sections: None)
    calls = []
    sections = reproduce.build(progress=lambda *a: calls.append(a))
    n = len(sections)
    assert n == len(made) and [c[1:] for c in calls] == [(i, n) for i in range(n)] + [(n, n)]
    monkeypatch.setattr(reproduce, "write", lambda sections, tmp: {})
    assert cli.main(["reproduce", "--out", str(tmp_path / "o")]) == 0
    shown = capsys.readouterr().out
    assert f"{n}/{n}" in shown and f"{n + 1}/" not in shown


def _overlap(a, b) -> bool:
    """Whether two display-space boxes intersect."""
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_spectrum_labels_clear_each_other_and_the_other_lines(monkeypatch):
    # Fig. 3's f_v = 2.08 Hz and f_b,1 = 3.83 Hz on a 40 Hz axis: each rotated label sits
    # on a side of its line where it crosses neither another label nor another line
    figs = []
    monkeypatch.setattr(reproduce, "_png", lambda fig: figs.append(fig) or "")
    reproduce._case(presets.paper_bridge(n_elements=10), dict(presets.CASE1_VEHICLE), "fig3",
                    "Fig. 3", "")
    fig = figs[0]
    fig.canvas.draw()
    for ax in fig.axes[1::2]:  # the spectra
        boxes = [t.get_window_extent() for t in ax.texts]
        xs = [ax.transData.transform((line.get_xdata()[0], 1.0))[0] for line in ax.lines[1:]]
        assert len(boxes) == len(xs) == 4
        assert not any(_overlap(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1:])
        # every line but a label's own (its annotation's anchor) is 2 points clear of it
        pt = fig.dpi / 72.0
        for text, box in zip(ax.texts, boxes, strict=True):
            own = ax.transData.transform((text.xy[0], 1.0))[0]
            gaps = [max(box.x0 - x, x - box.x1, 0.0) for x in xs if abs(x - own) > 1e-6]
            assert len(gaps) == 3 and min(gaps) >= 2 * pt, (text.get_text(), gaps)


def test_fig5_shows_the_datas_range_and_its_legend_covers_no_curve(monkeypatch):
    # the smooth road's spectrum falls to ~1e-21 (round-off); the axis keeps both curves'
    # peaks and FIG5_DECADES below the smaller, and the legend sits outside both axes
    figs = []
    monkeypatch.setattr(reproduce, "_png", lambda fig: figs.append(fig) or "")
    reproduce.fig5(presets.paper_bridge(n_elements=10))
    fig = figs[0]
    fig.canvas.draw()
    a1, a2 = fig.axes
    low, high = a2.get_ylim()
    peaks = [float(np.max(line.get_ydata())) for line in a2.get_lines()]
    assert low == pytest.approx(min(peaks) * 10.0 ** -reproduce.FIG5_DECADES)
    assert all(low < p < high for p in peaks) and high / low < 1e9
    legend = fig.legends[0].get_window_extent()
    assert not any(_overlap(legend, a.get_window_extent()) for a in (a1, a2))


def test_the_shapes_legend_is_beside_the_axes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from driveby.app.plotting import shapes_figure

    t = np.arange(0.0, 15.0, 1e-3)
    a = np.sin(np.pi * 2.0 * t / 30.0) * np.cos(2 * np.pi * 3.9 * t)
    ms = db.mode_shapes(t, a, 2.0, 30.0, [3.8])
    fig = shapes_figure(ms, np.sin(np.pi * ms.x / 30.0)[None, :])
    fig.canvas.draw()
    for ax in fig.axes:
        assert not _overlap(ax.get_legend().get_window_extent(), ax.get_window_extent())
    plt.close(fig)
