"""The bridge's mode shapes over a campaign's passes: averaged, compared, and where they
changed.

Each pass also drives three of its vehicles ``spacing`` apart, connected (the
`driveby.analysis.residual_sensors` configuration: their consecutive residuals share one
factor at each instant, the roughness removed), through the campaign's sensor with its
own noise; the shapes come from the short-time FDD of the two residuals
(`driveby.mode_shapes(method="stfdd")`), on one grid of ``n_x`` points along the bridge.
The campaign's shape is the passes' mean, normalised to max |phi| = 1.

A shape detector: each test pass's 1 - MAC against the baseline's mean shape, against
each baseline pass's 1 - MAC against the mean of the other baseline passes (leave one
out: no pass is compared with itself). Their logarithms (1 - MAC is positive and skewed)
are compared by a one-sided two-sample Student t: damage bends the shape away from the
baseline's, so the test's values rise. Under "no change" the two samples are alike
(exact for normal log-scatter, up to the leave-one-out's slightly noisier reference).

Where it changed: a stiffness loss over a zone concentrates curvature there (the moment
is continuous; the curvature is M / EI). With both mean shapes scaled to one another by
least squares, the change of curvature |phi_t'' - phi_b''| peaks at the zone; its argmax
is the located zone. The estimator's shape basis (a few sines per mode) and its segments
(an eighth of mode 1's half-wave) blur the curvature over a few metres: the location's
resolution is that, not the mesh's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import InputError, as_generator, positive, positive_int
from ._detect import Detection, detector_arguments
from ._spec import Campaign

__all__ = ["CampaignShapes", "ShapeDetection", "campaign_shapes", "detect_shape",
           "locate_change", "shape_detection"]


@dataclass(frozen=True, eq=False)
class CampaignShapes:
    """The passes' mode shapes.

    Attributes
    ----------
    x : ndarray
        (n_x,) positions along the bridge (m).
    shapes : ndarray
        (n_passes, n_modes, n_x) each pass's shapes (max |phi| = 1, the sign convention of
        `driveby.analysis.ModeShapes`); NaN rows where a pass gave none.
    reason : tuple of str
        Per pass, "" or why it gave no shapes.
    """

    x: np.ndarray
    shapes: np.ndarray
    reason: tuple

    @property
    def mean(self) -> np.ndarray:
        """(n_modes, n_x) the passes' mean shape, normalised to max |phi| = 1."""
        return _normalised(np.nanmean(self.shapes, axis=0))

    @property
    def n_shapes(self) -> int:
        """Passes that gave shapes."""
        return int(np.sum(np.all(np.isfinite(self.shapes[:, 0]), axis=1)))


def _normalised(phi: np.ndarray) -> np.ndarray:
    scale = np.max(np.abs(phi), axis=-1, keepdims=True)
    return phi / np.where(scale > 0, scale, 1.0)


def campaign_shapes(campaign: Campaign, seed=None, *, runs: dict | None = None,
                    n_x: int = 101) -> CampaignShapes:
    """Every pass's shapes from three connected vehicles (module docstring): the passes
    drawn from ``seed`` as `run_campaign` draws them, the three vehicles' noise from each
    pass's noise seed (a stream apart from its frequency record's).

    Parameters
    ----------
    campaign : Campaign
        Its ``spacing`` (> the vehicle's length) spaces the three vehicles.
    seed : int or numpy.random.Generator, optional
    runs : dict, optional
        The run cache shared with `run_campaign`.
    n_x : int
        Points of the shapes along the bridge.

    Returns
    -------
    CampaignShapes
    """
    from ..analysis import contact_point_acceleration, mode_shapes, residual_sensors
    from ._run import pass_run, plan_passes

    n_x = positive_int("n_x", n_x)
    positive("spacing", campaign.spacing)
    cache = {} if runs is None else runs
    plan = plan_passes(campaign, as_generator(seed), cache)
    length = campaign.bridge.length
    out = np.full((plan.n, campaign.n_modes, n_x), np.nan)
    reasons = []
    x_grid = np.linspace(0.0, length, n_x)
    for i in range(plan.n):
        t, a, x, fb = pass_run(plan, i, cache, n_connected=3)
        rng = np.random.default_rng([int(plan.noise_seeds[i]), 3])
        vehicle = plan.vehicles[i]
        rows = [row + campaign.sensor.noise(t.size, rng) if campaign.sensor is not None
                else row for row in a]
        try:
            acc = np.stack([contact_point_acceleration(t, row, vehicle) for row in rows])
            r = residual_sensors(t, x, acc, length)
            ms = mode_shapes(r.time, r.acceleration, float(plan.speeds[i]), length, fb,
                             positions=r.position, method="stfdd", n_x=n_x)
        except InputError as exc:
            reasons.append(str(exc))
            continue
        out[i] = np.array([np.interp(x_grid, ms.x, s) for s in ms.shapes])
        reasons.append("")
    return CampaignShapes(x_grid, out, tuple(reasons))


def one_minus_mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """1 - MAC of each row of ``a`` against ``b`` (real shapes)."""
    num = (a @ b) ** 2
    den = np.sum(a * a, axis=-1) * float(b @ b)
    return np.clip(1.0 - num / den, 1e-300, None)


def detect_shape(baseline: CampaignShapes, test: CampaignShapes, *, mode: int = 1,
                 false_alarm: float = 0.05) -> Detection:
    """Compare a test campaign's shapes with a healthy baseline's (module docstring).

    Returns
    -------
    Detection
        ``statistic`` (mean_b - mean_t) / se of log(1 - MAC): negative when the test's
        shapes moved away; ``alarm`` below the t distribution's ``false_alarm`` quantile;
        ``shift`` the difference of the means of log10(1 - MAC) (test - baseline).
    """
    from scipy.stats import t as student

    p, m = detector_arguments(false_alarm, mode, min(baseline.shapes.shape[1],
                                                     test.shapes.shape[1]), "have")
    b = baseline.shapes[:, m][np.all(np.isfinite(baseline.shapes[:, m]), axis=1)]
    t = test.shapes[:, m][np.all(np.isfinite(test.shapes[:, m]), axis=1)]
    n_b, n_t = len(b), len(t)
    dof = n_b + n_t - 2
    threshold = float(student.ppf(p, max(dof, 1)))
    if n_b < 3 or n_t < 1:
        return Detection(np.nan, threshold, False, np.nan,
                         f"mode {mode} shapes from {n_b} baseline and {n_t} test passes: too "
                         "few (at least 3 and 1)")
    total = b.sum(axis=0)
    loo = np.array([one_minus_mac(b[i][None], (total - b[i]) / (n_b - 1))[0]
                    for i in range(n_b)])
    db_ = np.log10(loo)
    dt_ = np.log10(one_minus_mac(t, total / n_b))
    shift = float(dt_.mean() - db_.mean())
    ss = float(np.sum((db_ - db_.mean()) ** 2) + np.sum((dt_ - dt_.mean()) ** 2))
    se = np.sqrt(ss / dof * (1.0 / n_b + 1.0 / n_t)) if dof > 0 else np.nan
    if not se > 0:
        return Detection(np.nan, threshold, False, shift,
                         f"mode {mode}: the passes' shapes do not scatter")
    stat = -shift / se
    return Detection(float(stat), threshold, bool(stat < threshold), shift)


def locate_change(baseline: CampaignShapes, test: CampaignShapes, *, mode: int = 1
                  ) -> tuple[float, np.ndarray]:
    """Where the test's mean shape bent away from the baseline's (module docstring).

    Returns
    -------
    x : float
        The position (m) of the largest change of curvature.
    index : ndarray
        (n_x,) |phi_t'' - phi_b''| along ``baseline.x`` (1/m^2, of shapes of max 1).
    """
    m = positive_int("mode", mode) - 1
    pb, pt = baseline.mean[m], test.mean[m]
    pt = pt * float(pb @ pt) / float(pt @ pt)  # scaled onto the baseline's by least squares
    x = baseline.x
    change = np.abs(np.gradient(np.gradient(pt - pb, x), x))
    inner = slice(2, -2)  # the second differences' ends are one-sided
    k = int(np.argmax(change[inner])) + 2
    return float(x[k]), change


@dataclass(frozen=True, eq=False)
class ShapeDetection:
    """The shape detector and the located zone over repeated campaign pairs.

    Attributes
    ----------
    severities : ndarray
        (n_s,) the damage severities tried.
    passes : int
        Passes per campaign.
    false_alarms : DetectionRate
        Healthy against healthy.
    rates : tuple of DetectionRate
        Per severity, the shape detector's alarms.
    located : ndarray
        (n_s, repeats) the located zone's position in each damaged pair (m).
    """

    severities: np.ndarray
    passes: int
    false_alarms: object
    rates: tuple
    located: np.ndarray


def shape_detection(campaign: Campaign, damage, severities, passes: int, repeats: int, *,
                    mode: int = 1, false_alarm: float = 0.05, seed: int = 0) -> ShapeDetection:
    """`detect_shape` and `locate_change` over ``repeats`` campaign pairs of ``passes``
    passes: for each repeat one healthy baseline against a healthy test and against a test
    on ``damage(s)`` for each severity (the seeds as `detection_curve` derives them; runs
    shared through one cache)."""
    from dataclasses import replace

    from ._detect import DetectionRate

    sev = np.asarray(severities, dtype=float)
    n = positive_int("passes", passes)
    reps = positive_int("repeats", repeats)
    cache: dict = {}
    base = replace(campaign, n_passes=n)
    tests = [base] + [replace(campaign, bridge=damage(float(s)), n_passes=n) for s in sev]
    tallies = np.zeros((len(tests), 3), dtype=int)  # alarms, trials, unavailable
    located = np.full((sev.size, reps), np.nan)
    for r in range(reps):
        b = campaign_shapes(base, np.random.default_rng([seed, n, r, 0]), runs=cache)
        for j, c in enumerate(tests):
            t = campaign_shapes(c, np.random.default_rng([seed, n, r, j + 1]), runs=cache)
            d = detect_shape(b, t, mode=mode, false_alarm=false_alarm)
            if d.reason:
                tallies[j, 2] += 1
            else:
                tallies[j, 0] += int(d.alarm)
                tallies[j, 1] += 1
            if j and b.n_shapes and t.n_shapes:
                located[j - 1, r] = locate_change(b, t, mode=mode)[0]
    rate = DetectionRate.counted
    return ShapeDetection(sev, n, rate(*tallies[0]),
                          tuple(rate(*tallies[j + 1]) for j in range(sev.size)), located)
